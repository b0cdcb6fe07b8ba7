//! The image-based visual servoing law `ξ = −k Ĵ⁺ (s − s*)` for n point features.

use nalgebra::DVector;

use super::centroid::{check_points, stacked_unchecked};
use super::error::VisualError;
use super::point_feature::{ImagePlane, ImagePoint, Twist};

/// Default relative rank tolerance of [`IbvsLaw`]: a singular value `σ` of `Ĵ` counts as zero when
/// `σ ≤ 1e-9 · σ_max`.
///
/// This is a numerical-rank guard (duplicated points, collinear configurations and other exact
/// degeneracies give ratios near machine precision). It is not a conditioning guard: the columns of
/// `Ĵ` carry different units (translation columns scale with `1/Z`), so a meaningful threshold for
/// ill-conditioning depends on the scene; raise [`IbvsLaw::rank_tolerance`] to get one.
pub const DEFAULT_RANK_TOLERANCE: f64 = 1e-9;

/// Which interaction matrix the IBVS law inverts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InteractionEstimate {
    /// `Ĵ = J(s, Z)`: the current features and current depths (needs depth estimates at run time).
    Current,
    /// `Ĵ = J(s*, Z*)`: the desired features and depths (constant along the task).
    Desired,
    /// `Ĵ = (J(s, Z) + J(s*, Z*)) / 2`.
    Mean,
}

/// The classical IBVS law for point features.
///
/// With the stacked feature vector `s = (u_1, v_1, …, u_n, v_n)`, its desired value `s*` and the
/// error `e = s − s*`, the commanded camera twist (linear velocity first, camera frame) is
///
/// ```text
/// ξ = (V, Ω) = −k Ĵ⁺ e
/// ```
///
/// where `Ĵ` is a 2n×6 interaction-matrix estimate ([`InteractionEstimate`]) and `Ĵ⁺` its
/// Moore–Penrose pseudo-inverse. With `Ĵ = J` and `e` in the range of `J` the error obeys
/// `ė = −k e`, an exponential decay. `Ĵ` must have full rank `min(2n, 6)` (three or more points in
/// general position for full 6-DOF control); otherwise [`VisualError::RankDeficient`] is returned.
///
/// ```
/// use robodyn::visual::{IbvsLaw, ImagePlane, ImagePoint, InteractionEstimate};
/// let plane = ImagePlane::Pixels { focal: 500.0 };
/// let desired = [(-50.0, -50.0), (50.0, -50.0), (50.0, 50.0), (-50.0, 50.0)]
///     .map(|(u, v)| ImagePoint::new(u, v, 1.0));
/// let current = desired.map(|p| ImagePoint::new(p.u + 5.0, p.v, p.depth));
/// let cmd = IbvsLaw::new(0.5, InteractionEstimate::Desired).command(&current, &desired, plane)?;
/// // A pure horizontal image shift is corrected by a sideways motion and/or a rotation about y.
/// assert!(cmd.twist.iter().all(|x| x.is_finite()));
/// # Ok::<(), robodyn::visual::VisualError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IbvsLaw {
    /// Gain `k > 0` (1/s): the rate of the exponential decay of the error.
    pub gain: f64,
    /// Which interaction matrix to invert.
    pub estimate: InteractionEstimate,
    /// Relative rank tolerance in `[0, 1)`; see [`DEFAULT_RANK_TOLERANCE`].
    pub rank_tolerance: f64,
}

/// The output of one IBVS step.
#[derive(Clone, Debug, PartialEq)]
pub struct IbvsCommand {
    /// Commanded camera twist `(V, Ω)` in the camera frame.
    pub twist: Twist,
    /// Feature error `e = s − s*`, stacked `(u_1 − u_1*, v_1 − v_1*, …)`.
    pub error: DVector<f64>,
    /// Singular values of `Ĵ`, in descending order.
    pub singular_values: DVector<f64>,
}

impl IbvsLaw {
    /// An IBVS law with gain `gain`, estimate `estimate` and the [`DEFAULT_RANK_TOLERANCE`].
    pub fn new(gain: f64, estimate: InteractionEstimate) -> Self {
        Self {
            gain,
            estimate,
            rank_tolerance: DEFAULT_RANK_TOLERANCE,
        }
    }

    /// The camera twist `−k Ĵ⁺ (s − s*)` for the `current` and `desired` features.
    ///
    /// Depths of `current` points are used only by [`InteractionEstimate::Current`] and
    /// [`InteractionEstimate::Mean`], those of `desired` points only by
    /// [`InteractionEstimate::Desired`] and [`InteractionEstimate::Mean`]; unused depths are not
    /// checked. Coordinates are always checked.
    pub fn command(
        &self,
        current: &[ImagePoint],
        desired: &[ImagePoint],
        plane: ImagePlane,
    ) -> Result<IbvsCommand, VisualError> {
        if !(self.gain.is_finite() && self.gain > 0.0) {
            return Err(VisualError::InvalidGain { gain: self.gain });
        }
        if !(self.rank_tolerance.is_finite() && (0.0..1.0).contains(&self.rank_tolerance)) {
            return Err(VisualError::InvalidTolerance {
                tolerance: self.rank_tolerance,
            });
        }
        if current.len() != desired.len() {
            return Err(VisualError::PointCountMismatch {
                current: current.len(),
                desired: desired.len(),
            });
        }
        let (use_current, use_desired) = match self.estimate {
            InteractionEstimate::Current => (true, false),
            InteractionEstimate::Desired => (false, true),
            InteractionEstimate::Mean => (true, true),
        };
        check_list(current, plane, "current point", use_current)?;
        check_list(desired, plane, "desired point", use_desired)?;

        let j_hat = match self.estimate {
            InteractionEstimate::Current => stacked_unchecked(current, plane),
            InteractionEstimate::Desired => stacked_unchecked(desired, plane),
            InteractionEstimate::Mean => {
                (stacked_unchecked(current, plane) + stacked_unchecked(desired, plane)) * 0.5
            }
        };
        if !j_hat.iter().all(|x| x.is_finite()) {
            return Err(VisualError::NonFiniteResult {
                what: "interaction matrix estimate",
            });
        }
        let error = DVector::from_iterator(
            2 * current.len(),
            current
                .iter()
                .zip(desired)
                .flat_map(|(c, d)| [c.u - d.u, c.v - d.v]),
        );
        if !error.iter().all(|x| x.is_finite()) {
            return Err(VisualError::NonFiniteResult {
                what: "feature error",
            });
        }

        let svd = j_hat.svd(true, true);
        let singular_values = svd.singular_values.clone();
        let largest = singular_values.max();
        let threshold = self.rank_tolerance * largest;
        let required = singular_values.len(); // min(2n, 6)
        let rank = singular_values.iter().filter(|&&s| s > threshold).count();
        if rank < required {
            return Err(VisualError::RankDeficient {
                rank,
                required,
                smallest_singular_value: singular_values.min(),
                largest_singular_value: largest,
                tolerance: self.rank_tolerance,
            });
        }
        let step = svd
            .solve(&error, threshold)
            .map_err(|_| VisualError::NonFiniteResult {
                what: "pseudo-inverse",
            })?;
        let twist = Twist::from_iterator(step.iter().map(|x| -self.gain * x));
        if !twist.iter().all(|x| x.is_finite()) {
            return Err(VisualError::NonFiniteResult {
                what: "camera twist",
            });
        }
        Ok(IbvsCommand {
            twist,
            error,
            singular_values,
        })
    }
}

/// Checks a point list; when its depths are not used, only coordinates are checked.
fn check_list(
    points: &[ImagePoint],
    plane: ImagePlane,
    set: &'static str,
    depths_used: bool,
) -> Result<(), VisualError> {
    if depths_used {
        check_points(points, plane, set)
    } else {
        let with_unit_depth: Vec<ImagePoint> = points
            .iter()
            .map(|p| ImagePoint::new(p.u, p.v, 1.0))
            .collect();
        check_points(&with_unit_depth, plane, set)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn square(depth: f64) -> [ImagePoint; 4] {
        [(-50.0, -50.0), (50.0, -50.0), (50.0, 50.0), (-50.0, 50.0)]
            .map(|(u, v)| ImagePoint::new(u, v, depth))
    }

    const PLANE: ImagePlane = ImagePlane::Pixels { focal: 500.0 };

    #[test]
    fn bad_inputs_give_named_errors() {
        let d = square(1.0);
        let law = IbvsLaw::new(1.0, InteractionEstimate::Current);
        let mut c = d;
        c[2].depth = -1.0;
        assert_eq!(
            law.command(&c, &d, PLANE),
            Err(VisualError::InvalidDepth {
                set: "current point",
                index: 2,
                depth: -1.0
            })
        );
        // The desired estimate does not use current depths ...
        assert!(
            IbvsLaw::new(1.0, InteractionEstimate::Desired)
                .command(&c, &d, PLANE)
                .is_ok()
        );
        // ... but the mean does.
        assert!(
            IbvsLaw::new(1.0, InteractionEstimate::Mean)
                .command(&c, &d, PLANE)
                .is_err()
        );
        let mut c = d;
        c[0].v = f64::NAN;
        assert!(matches!(
            law.command(&c, &d, PLANE),
            Err(VisualError::NonFiniteCoordinate {
                set: "current point",
                index: 0,
                coordinate: "v",
                ..
            })
        ));
        assert_eq!(
            law.command(&d[..3], &d, PLANE),
            Err(VisualError::PointCountMismatch {
                current: 3,
                desired: 4
            })
        );
        assert_eq!(law.command(&[], &[], PLANE), Err(VisualError::NoPoints));
        for gain in [0.0, -1.0, f64::NAN] {
            let law = IbvsLaw::new(gain, InteractionEstimate::Current);
            assert!(matches!(
                law.command(&d, &d, PLANE),
                Err(VisualError::InvalidGain { .. })
            ));
        }
        let law = IbvsLaw {
            rank_tolerance: 1.0,
            ..IbvsLaw::new(1.0, InteractionEstimate::Current)
        };
        assert!(matches!(
            law.command(&d, &d, PLANE),
            Err(VisualError::InvalidTolerance { .. })
        ));
    }

    #[test]
    fn coincident_points_are_rank_deficient() {
        // Four copies of one point: the 8×6 matrix has rank 2.
        let d = [ImagePoint::new(10.0, 20.0, 1.0); 4];
        let c = [ImagePoint::new(12.0, 20.0, 1.0); 4];
        let err = IbvsLaw::new(1.0, InteractionEstimate::Current)
            .command(&c, &d, PLANE)
            .unwrap_err();
        match err {
            VisualError::RankDeficient { rank, required, .. } => {
                assert_eq!((rank, required), (2, 6));
            }
            other => panic!("expected RankDeficient, got {other}"),
        }
    }

    #[test]
    fn at_the_goal_the_command_is_zero_and_one_point_is_full_row_rank() {
        let d = square(1.0);
        let cmd = IbvsLaw::new(1.0, InteractionEstimate::Mean)
            .command(&d, &d, PLANE)
            .unwrap();
        assert_eq!(cmd.twist, Twist::zeros());
        // One point: 2×6, rank 2 = min(2, 6) is full rank; the minimum-norm twist reproduces −k e.
        let c = [ImagePoint::new(3.0, -4.0, 2.0)];
        let g = [ImagePoint::new(0.0, 0.0, 2.0)];
        let cmd = IbvsLaw::new(2.0, InteractionEstimate::Current)
            .command(&c, &g, PLANE)
            .unwrap();
        let j = crate::visual::pixel_interaction_matrix(3.0, -4.0, 2.0, 500.0).unwrap();
        let s_dot = j * cmd.twist;
        assert!((s_dot[0] + 6.0).abs() < 1e-9 && (s_dot[1] - 8.0).abs() < 1e-9);
    }
}
