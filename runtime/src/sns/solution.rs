//! What a solve returns: the joint command, the task scale, which joints sit at which bound, and
//! (optionally) the trace of the steps taken.

use nalgebra::DVector;

use super::problem::Method;
use super::trace::Trace;

/// Which side of its box a joint is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Bound {
    /// At its lower bound.
    Lower,
    /// At its upper bound.
    Upper,
}

impl Bound {
    /// `"lower"` or `"upper"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lower => "lower",
            Self::Upper => "upper",
        }
    }
}

/// The state of one joint: free (strictly inside its bounds, or not fixed by the algorithm) or at
/// one of its bounds. Used for saturation sets and in the allocation-free result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum JointStatus {
    /// Not at a bound.
    #[default]
    Free,
    /// At its lower bound.
    AtLower,
    /// At its upper bound.
    AtUpper,
}

impl JointStatus {
    /// The bound, if the joint is at one.
    pub fn bound(self) -> Option<Bound> {
        match self {
            Self::Free => None,
            Self::AtLower => Some(Bound::Lower),
            Self::AtUpper => Some(Bound::Upper),
        }
    }
}

/// A joint at one of its bounds in a returned solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Saturation {
    /// The joint (0-based index).
    pub joint: usize,
    /// Which bound it is at.
    pub bound: Bound,
}

/// Relative distance below which a joint of a returned solution is reported at a bound:
/// `|u_i − bound_i| ≤ AT_BOUND_TOLERANCE × max(|lower_i|, |upper_i|)`. A joint with equal bounds
/// is reported at its upper bound.
pub const AT_BOUND_TOLERANCE: f64 = 1e-9;

/// The result of a single-task solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The joint command `u` (velocities or accelerations); `lower ≤ u ≤ upper` holds exactly.
    pub u: DVector<f64>,
    /// The task scale `s ∈ [0, 1]`: `J u + drift = s · task` (on the achievable part of the task).
    /// `s = 1` means the task is executed unscaled (always the case for a zero task within feasible
    /// bounds).
    pub scale: f64,
    /// The joints at a bound in `u`, by increasing index (see [`AT_BOUND_TOLERANCE`]).
    pub saturated: Vec<Saturation>,
    /// Euclidean norm `‖u‖`.
    pub norm: f64,
    /// Numerical rank of `J` (see [`Options::rank_tolerance`](super::Options::rank_tolerance)).
    pub rank: usize,
    /// `‖J u + drift − s · task‖`: round-off for a full-rank `J`; in a singular configuration, the
    /// part of the (scaled) task outside the range of `J`, which no joint command can execute.
    pub task_residual: f64,
    /// The method that produced this solution.
    pub method: Method,
    /// The steps taken, when [`Options::trace`](super::Options::trace) was set.
    pub trace: Option<Trace>,
}

impl Solution {
    /// The saturated joint indices alone (0-based, increasing).
    pub fn saturated_joints(&self) -> Vec<usize> {
        self.saturated.iter().map(|s| s.joint).collect()
    }
}

/// Joint status of each entry of `u` against its bounds, with [`AT_BOUND_TOLERANCE`].
pub(crate) fn classify(u: &[f64], lower: &[f64], upper: &[f64], out: &mut [JointStatus]) {
    for i in 0..u.len() {
        let tol = AT_BOUND_TOLERANCE * lower[i].abs().max(upper[i].abs());
        out[i] = if u[i] >= upper[i] - tol {
            JointStatus::AtUpper
        } else if u[i] <= lower[i] + tol {
            JointStatus::AtLower
        } else {
            JointStatus::Free
        };
    }
}
