//! The single-task SNS problem (`J`, task, drift, joint bounds), the choice of method, and the
//! numerical options, with validation of every input.

use nalgebra::{DMatrix, DVector};

use super::error::SnsError;

/// Box bounds `lower ≤ u ≤ upper` on the joint command `u` (velocities or accelerations).
///
/// The box need not contain `u = 0` (shaped acceleration bounds may exclude it).
///
/// ```
/// use robodyn::sns::Bounds;
/// let b = Bounds::symmetric(&[9.0, 6.0, 4.0, 2.0]).unwrap();
/// assert_eq!(b.lower().as_slice(), &[-9.0, -6.0, -4.0, -2.0]);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    lower: DVector<f64>,
    upper: DVector<f64>,
}

impl Bounds {
    /// Bounds from explicit lower and upper vectors; every entry finite and `lower_i ≤ upper_i`.
    pub fn new(lower: DVector<f64>, upper: DVector<f64>) -> Result<Self, SnsError> {
        if lower.len() != upper.len() {
            return Err(SnsError::DimensionMismatch {
                what: "upper bounds",
                expected: lower.len(),
                found: upper.len(),
            });
        }
        check_finite("lower bounds", lower.as_slice())?;
        check_finite("upper bounds", upper.as_slice())?;
        for (joint, (&lo, &hi)) in lower.iter().zip(upper.iter()).enumerate() {
            if lo > hi {
                return Err(SnsError::InvertedBounds {
                    joint,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        Ok(Self { lower, upper })
    }

    /// Symmetric bounds `−limit_i ≤ u_i ≤ limit_i`; every limit finite and non-negative.
    pub fn symmetric(limits: &[f64]) -> Result<Self, SnsError> {
        check_finite("limits", limits)?;
        for (joint, &value) in limits.iter().enumerate() {
            if value < 0.0 {
                return Err(SnsError::NegativeLimit {
                    what: "symmetric limit",
                    joint,
                    value,
                });
            }
        }
        let upper = DVector::from_column_slice(limits);
        Ok(Self {
            lower: -&upper,
            upper,
        })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// True when there are no joints.
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// The lower bounds.
    pub fn lower(&self) -> &DVector<f64> {
        &self.lower
    }

    /// The upper bounds.
    pub fn upper(&self) -> &DVector<f64> {
        &self.upper
    }
}

/// One task with joint bounds: find `u` with `lower ≤ u ≤ upper` and
///
/// `J u + drift = s · task`, with the scale `s ∈ [0, 1]` as large as possible.
///
/// At the velocity level `u = q̇`, `task = ẋ` and the drift is zero. At the acceleration level
/// `u = q̈`, `task = ẍ` and `drift = J̇ q̇`, so that the executed task acceleration
/// `J q̈ + J̇ q̇` equals `s · ẍ`: the scale applies to the commanded task, never to the drift.
///
/// `J` is `m × n` with `1 ≤ m ≤ n`. A rank-deficient `J` (a singular configuration) is accepted:
/// the part of the task outside the range of `J` cannot be executed, and the solvers work on the
/// numerically achievable part (see [`Options::rank_tolerance`] and
/// [`Solution::task_residual`](super::Solution::task_residual)).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    jacobian: DMatrix<f64>,
    task: DVector<f64>,
    drift: Option<DVector<f64>>,
    bounds: Bounds,
}

impl Problem {
    /// A problem without drift. Checks sizes (`task` has `m` entries, `bounds` has `n` joints,
    /// `1 ≤ m ≤ n`) and that every entry is finite.
    pub fn new(
        jacobian: DMatrix<f64>,
        task: DVector<f64>,
        bounds: Bounds,
    ) -> Result<Self, SnsError> {
        let (m, n) = jacobian.shape();
        check_shape(m, n)?;
        check_len("task", task.len(), m)?;
        check_len("bounds", bounds.len(), n)?;
        check_finite("jacobian", jacobian.as_slice())?;
        check_finite("task", task.as_slice())?;
        Ok(Self {
            jacobian,
            task,
            drift: None,
            bounds,
        })
    }

    /// The same problem with a drift term (`J̇ q̇` at the acceleration level), `m` finite entries.
    pub fn with_drift(mut self, drift: DVector<f64>) -> Result<Self, SnsError> {
        check_len("drift", drift.len(), self.task.len())?;
        check_finite("drift", drift.as_slice())?;
        self.drift = Some(drift);
        Ok(self)
    }

    /// The task Jacobian `J` (`m × n`).
    pub fn jacobian(&self) -> &DMatrix<f64> {
        &self.jacobian
    }

    /// The desired task vector (`ẋ` or `ẍ`).
    pub fn task(&self) -> &DVector<f64> {
        &self.task
    }

    /// The drift (`J̇ q̇`), if any.
    pub fn drift(&self) -> Option<&DVector<f64>> {
        self.drift.as_ref()
    }

    /// The joint bounds.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Number of task rows `m`.
    pub fn rows(&self) -> usize {
        self.jacobian.nrows()
    }

    /// Number of joints `n`.
    pub fn joints(&self) -> usize {
        self.jacobian.ncols()
    }
}

/// Which resolution scheme to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Flacco–De Luca–Khatib basic SNS: saturate the most critical joint one at a time and
    /// remember the best scaled solution. Fast (at most `n + 1` factorizations) but a heuristic:
    /// it can stop at a smaller scale than the best possible one, and a feasible solution it finds
    /// need not have minimum norm.
    Basic,
    /// Optimal SNS: the largest possible scale `s` (exact) and, at that scale, the minimum-norm
    /// joint command (checked through the sign of the KKT multipliers of the saturated joints,
    /// releasing wrongly saturated ones).
    Optimal,
    /// The conventional alternative: `u = J⁺(s·task − drift)` with the largest `s ≤ 1` that keeps
    /// the bounds; no joint is saturated on purpose, the whole solution is shrunk.
    ScaledPseudoinverse,
}

impl Method {
    /// A short lower-case name (`"basic"`, `"optimal"`, `"scaled"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Basic => "basic",
            Self::Optimal => "optimal",
            Self::ScaledPseudoinverse => "scaled",
        }
    }
}

/// Numerical options shared by every method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative tolerance of the numerical rank. In the Householder QR with column pivoting of the
    /// (free part of the) transposed Jacobian, a pivot counts only when its norm exceeds
    /// `rank_tolerance × (largest row norm of J)`. Default `1e-10`. A free-joint Jacobian whose rank
    /// falls below the number of task rows ends basic SNS; a full `J` of lower rank is compressed to
    /// its achievable rows.
    pub rank_tolerance: f64,
    /// Relative slack of the bound checks: joint `i` counts as within its bounds while it exceeds
    /// them by at most `bound_tolerance × max(|lower_i|, |upper_i|)`; such round-off excursions are
    /// then clipped, so returned solutions satisfy the bounds exactly. Default `1e-12`.
    pub bound_tolerance: f64,
    /// Relative tolerance of the sign test of KKT multipliers (optimal method): a multiplier counts
    /// as negative when below `−multiplier_tolerance × max(‖u‖∞, 1e-4 β)`, with `β` the largest
    /// bound magnitude (the floor keeps round-off of a near-zero solution from looking like a
    /// multiplier). Default `1e-10`.
    pub multiplier_tolerance: f64,
    /// Record a step-by-step [`Trace`](super::Trace) in the solution. Default `false`.
    pub trace: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rank_tolerance: 1e-10,
            bound_tolerance: 1e-12,
            multiplier_tolerance: 1e-10,
            trace: false,
        }
    }
}

impl Options {
    /// Default options with the trace switched on.
    pub fn traced() -> Self {
        Self {
            trace: true,
            ..Self::default()
        }
    }

    /// Checks that every tolerance lies in `[0, 0.1]`.
    pub fn validate(&self) -> Result<(), SnsError> {
        for (what, value) in [
            ("rank tolerance", self.rank_tolerance),
            ("bound tolerance", self.bound_tolerance),
            ("multiplier tolerance", self.multiplier_tolerance),
        ] {
            if !(0.0..=0.1).contains(&value) {
                return Err(SnsError::InvalidParameter { what, value });
            }
        }
        Ok(())
    }
}

pub(crate) fn check_shape(m: usize, n: usize) -> Result<(), SnsError> {
    if n == 0 {
        return Err(SnsError::NoJoints);
    }
    if m == 0 {
        return Err(SnsError::EmptyTask);
    }
    if m > n {
        return Err(SnsError::MoreRowsThanJoints { rows: m, joints: n });
    }
    Ok(())
}

pub(crate) fn check_len(what: &'static str, found: usize, expected: usize) -> Result<(), SnsError> {
    if found != expected {
        return Err(SnsError::DimensionMismatch {
            what,
            expected,
            found,
        });
    }
    Ok(())
}

pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), SnsError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SnsError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

pub(crate) fn check_bounds(lower: &[f64], upper: &[f64]) -> Result<(), SnsError> {
    check_finite("lower bounds", lower)?;
    check_finite("upper bounds", upper)?;
    for (joint, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
        if lo > hi {
            return Err(SnsError::InvertedBounds {
                joint,
                lower: lo,
                upper: hi,
            });
        }
    }
    Ok(())
}
