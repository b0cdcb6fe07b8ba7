//! The interaction matrix of a single point feature, in normalized and in pixel image coordinates.

use nalgebra::{SMatrix, SVector, Vector3};

use super::error::VisualError;

/// A 2×6 interaction matrix: `(ṡ₁, ṡ₂) = J (V, Ω)`.
pub type InteractionMatrix = SMatrix<f64, 2, 6>;

/// A camera twist `(vx, vy, vz, ωx, ωy, ωz)` in the camera frame: linear velocity first.
pub type Twist = SVector<f64, 6>;

/// A point feature: image coordinates and the depth of its pre-image.
///
/// In pixel coordinates `(u, v)` are pixels from the principal point; in normalized coordinates the
/// same fields hold `x = X/Z` and `y = Y/Z`. `depth` is the `Z` coordinate of the 3-D point in the
/// camera frame (same length unit as the camera translation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImagePoint {
    /// Horizontal image coordinate (`u` in pixels, or `x`).
    pub u: f64,
    /// Vertical image coordinate (`v` in pixels, or `y`).
    pub v: f64,
    /// Depth `Z > 0` of the observed point in the camera frame.
    pub depth: f64,
}

impl ImagePoint {
    /// A point feature with image coordinates `(u, v)` and depth `depth`.
    pub const fn new(u: f64, v: f64, depth: f64) -> Self {
        Self { u, v, depth }
    }
}

/// Which image coordinates a feature is expressed in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImagePlane {
    /// Normalized coordinates `x = X/Z`, `y = Y/Z` (a camera with unit focal length).
    Normalized,
    /// Pixel coordinates `u = λ X/Z`, `v = λ Y/Z` from the principal point, square pixels.
    Pixels {
        /// Focal length `λ > 0` in pixels.
        focal: f64,
    },
}

impl ImagePlane {
    /// The focal length these coordinates correspond to: `λ`, or 1 for normalized coordinates.
    pub fn focal(&self) -> f64 {
        match self {
            Self::Normalized => 1.0,
            Self::Pixels { focal } => *focal,
        }
    }

    /// Perspective projection of a point `p = (X, Y, Z)` given in the camera frame:
    /// `(λ X/Z, λ Y/Z, Z)`.
    ///
    /// ```
    /// use robodyn::visual::{ImagePlane, ImagePoint};
    /// use robodyn::nalgebra::Vector3;
    /// let s = ImagePlane::Pixels { focal: 500.0 }.project(&Vector3::new(0.1, -0.2, 2.0))?;
    /// assert_eq!(s, ImagePoint::new(25.0, -50.0, 2.0));
    /// # Ok::<(), robodyn::visual::VisualError>(())
    /// ```
    pub fn project(&self, p: &Vector3<f64>) -> Result<ImagePoint, VisualError> {
        self.validate()?;
        if !(p.z.is_finite() && p.z > 0.0) {
            return Err(VisualError::InvalidDepth {
                set: "point",
                index: 0,
                depth: p.z,
            });
        }
        let (cu, cv) = self.coordinate_names();
        for (name, value) in [(cu, p.x), (cv, p.y)] {
            if !value.is_finite() {
                return Err(VisualError::NonFiniteCoordinate {
                    set: "point",
                    index: 0,
                    coordinate: name,
                    value,
                });
            }
        }
        let scale = self.focal() / p.z;
        let point = ImagePoint::new(scale * p.x, scale * p.y, p.z);
        if point.u.is_finite() && point.v.is_finite() {
            Ok(point)
        } else {
            Err(VisualError::NonFiniteResult { what: "projection" })
        }
    }

    pub(super) fn validate(&self) -> Result<(), VisualError> {
        let focal = self.focal();
        if focal.is_finite() && focal > 0.0 {
            Ok(())
        } else {
            Err(VisualError::InvalidFocal { focal })
        }
    }

    pub(super) fn coordinate_names(&self) -> (&'static str, &'static str) {
        match self {
            Self::Normalized => ("x", "y"),
            Self::Pixels { .. } => ("u", "v"),
        }
    }
}

/// Interaction matrix of a point in normalized coordinates `(x, y)` at depth `Z`:
///
/// ```text
/// ⎡ẋ⎤   ⎡ −1/Z    0    x/Z    x y    −(1 + x²)    y ⎤ ⎡V⎤
/// ⎣ẏ⎦ = ⎣   0   −1/Z   y/Z  1 + y²     −x y      −x ⎦ ⎣Ω⎦
/// ```
///
/// for a static point and the camera twist `(V, Ω)` in the camera frame (see the
/// [module conventions](super)).
///
/// ```
/// use robodyn::visual::normalized_interaction_matrix;
/// let j = normalized_interaction_matrix(0.1, -0.2, 2.0)?;
/// assert!((j[(0, 0)] + 0.5).abs() < 1e-15); // −1/Z
/// assert!((j[(1, 3)] - 1.04).abs() < 1e-15); // 1 + y²
/// # Ok::<(), robodyn::visual::VisualError>(())
/// ```
pub fn normalized_interaction_matrix(
    x: f64,
    y: f64,
    depth: f64,
) -> Result<InteractionMatrix, VisualError> {
    let point = ImagePoint::new(x, y, depth);
    check_point(&point, ImagePlane::Normalized, "point", 0)?;
    finite_matrix(normalized_unchecked(x, y, depth))
}

/// Interaction matrix of a point in pixel coordinates `(u, v)` (from the principal point, square
/// pixels, focal length `λ` in pixels) at depth `Z`:
///
/// ```text
/// ⎡u̇⎤   ⎡ −λ/Z    0    u/Z      u v/λ       −(λ² + u²)/λ    v ⎤ ⎡V⎤
/// ⎣v̇⎦ = ⎣   0   −λ/Z   v/Z   (λ² + v²)/λ       −u v/λ      −u ⎦ ⎣Ω⎦
/// ```
///
/// It equals `λ ·` [`normalized_interaction_matrix`]`(u/λ, v/λ, Z)`.
///
/// ```
/// use robodyn::visual::pixel_interaction_matrix;
/// let j = pixel_interaction_matrix(-30.0, 40.0, 1.5, 500.0)?;
/// assert!((j[(0, 3)] - (-30.0 * 40.0 / 500.0)).abs() < 1e-12); // u v / λ
/// assert!((j[(1, 5)] - 30.0).abs() < 1e-12); // −u
/// # Ok::<(), robodyn::visual::VisualError>(())
/// ```
pub fn pixel_interaction_matrix(
    u: f64,
    v: f64,
    depth: f64,
    focal: f64,
) -> Result<InteractionMatrix, VisualError> {
    let plane = ImagePlane::Pixels { focal };
    plane.validate()?;
    check_point(&ImagePoint::new(u, v, depth), plane, "point", 0)?;
    finite_matrix(pixel_unchecked(u, v, depth, focal))
}

/// Interaction matrix of `point` in the coordinates `plane`: [`normalized_interaction_matrix`] or
/// [`pixel_interaction_matrix`].
pub fn point_interaction_matrix(
    point: &ImagePoint,
    plane: ImagePlane,
) -> Result<InteractionMatrix, VisualError> {
    match plane {
        ImagePlane::Normalized => normalized_interaction_matrix(point.u, point.v, point.depth),
        ImagePlane::Pixels { focal } => {
            pixel_interaction_matrix(point.u, point.v, point.depth, focal)
        }
    }
}

/// Checks that a point has finite coordinates and a finite positive depth.
pub(super) fn check_point(
    point: &ImagePoint,
    plane: ImagePlane,
    set: &'static str,
    index: usize,
) -> Result<(), VisualError> {
    let (cu, cv) = plane.coordinate_names();
    for (coordinate, value) in [(cu, point.u), (cv, point.v)] {
        if !value.is_finite() {
            return Err(VisualError::NonFiniteCoordinate {
                set,
                index,
                coordinate,
                value,
            });
        }
    }
    if point.depth.is_finite() && point.depth > 0.0 {
        Ok(())
    } else {
        Err(VisualError::InvalidDepth {
            set,
            index,
            depth: point.depth,
        })
    }
}

/// The interaction matrix of an already validated point in an already validated plane.
pub(super) fn matrix_unchecked(point: &ImagePoint, plane: ImagePlane) -> InteractionMatrix {
    match plane {
        ImagePlane::Normalized => normalized_unchecked(point.u, point.v, point.depth),
        ImagePlane::Pixels { focal } => pixel_unchecked(point.u, point.v, point.depth, focal),
    }
}

pub(super) fn finite_matrix(j: InteractionMatrix) -> Result<InteractionMatrix, VisualError> {
    if j.iter().all(|x| x.is_finite()) {
        Ok(j)
    } else {
        Err(VisualError::NonFiniteResult {
            what: "interaction matrix",
        })
    }
}

fn normalized_unchecked(x: f64, y: f64, z: f64) -> InteractionMatrix {
    let iz = 1.0 / z;
    #[rustfmt::skip]
    let j = InteractionMatrix::new(
        -iz, 0.0, x * iz, x * y, -(1.0 + x * x), y,
        0.0, -iz, y * iz, 1.0 + y * y, -x * y, -x,
    );
    j
}

fn pixel_unchecked(u: f64, v: f64, z: f64, focal: f64) -> InteractionMatrix {
    let iz = 1.0 / z;
    let il = 1.0 / focal;
    #[rustfmt::skip]
    let j = InteractionMatrix::new(
        -focal * iz, 0.0, u * iz, u * v * il, -(focal * focal + u * u) * il, v,
        0.0, -focal * iz, v * iz, (focal * focal + v * v) * il, -u * v * il, -u,
    );
    j
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_depth_coordinates_and_focal() {
        for depth in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = pixel_interaction_matrix(1.0, 2.0, depth, 500.0).unwrap_err();
            assert!(matches!(err, VisualError::InvalidDepth { .. }), "{err}");
            assert!(normalized_interaction_matrix(0.1, 0.2, depth).is_err());
        }
        let err = pixel_interaction_matrix(f64::NAN, 2.0, 1.0, 500.0).unwrap_err();
        assert!(
            matches!(
                err,
                VisualError::NonFiniteCoordinate {
                    coordinate: "u",
                    ..
                }
            ),
            "{err}"
        );
        let err = normalized_interaction_matrix(0.0, f64::NEG_INFINITY, 1.0).unwrap_err();
        assert!(
            matches!(
                err,
                VisualError::NonFiniteCoordinate {
                    coordinate: "y",
                    ..
                }
            ),
            "{err}"
        );
        for focal in [0.0, -500.0, f64::NAN] {
            let err = pixel_interaction_matrix(1.0, 2.0, 1.0, focal).unwrap_err();
            assert!(matches!(err, VisualError::InvalidFocal { .. }), "{err}");
        }
        let msg = pixel_interaction_matrix(1.0, 2.0, -0.5, 500.0)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("-0.5"), "{msg}");
    }

    #[test]
    fn overflow_is_an_error_not_an_infinity() {
        let err = pixel_interaction_matrix(1e200, 1e200, 1.0, 500.0).unwrap_err();
        assert!(matches!(err, VisualError::NonFiniteResult { .. }), "{err}");
        let err = normalized_interaction_matrix(0.0, 0.0, 1e-320).unwrap_err();
        assert!(matches!(err, VisualError::NonFiniteResult { .. }), "{err}");
    }

    #[test]
    fn projection_matches_hand_values_and_rejects_points_behind() {
        let plane = ImagePlane::Pixels { focal: 400.0 };
        let s = plane.project(&Vector3::new(-0.3, 0.6, 1.2)).unwrap();
        assert!((s.u + 100.0).abs() < 1e-12 && (s.v - 200.0).abs() < 1e-12);
        let s = ImagePlane::Normalized
            .project(&Vector3::new(-0.3, 0.6, 1.2))
            .unwrap();
        assert!((s.u + 0.25).abs() < 1e-15 && (s.v - 0.5).abs() < 1e-15);
        assert!(plane.project(&Vector3::new(0.0, 0.0, -1.0)).is_err());
    }

    #[test]
    fn pixel_matrix_at_principal_point_matches_hand_values() {
        // u = v = 0, Z = 2, λ = 500: only the −λ/Z and ±λ entries survive.
        let j = pixel_interaction_matrix(0.0, 0.0, 2.0, 500.0).unwrap();
        #[rustfmt::skip]
        let expected = InteractionMatrix::new(
            -250.0, 0.0, 0.0, 0.0, -500.0, 0.0,
            0.0, -250.0, 0.0, 500.0, 0.0, 0.0,
        );
        assert_eq!(j, expected);
    }
}
