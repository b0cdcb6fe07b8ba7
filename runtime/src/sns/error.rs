//! The error type of the SNS module: every way a problem can be rejected or a solve can fail.
//!
//! All variants carry plain data (no heap), so the allocation-free fixed-size path can return them.

use core::fmt;

/// Why an SNS problem was rejected or could not be solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SnsError {
    /// The task has no rows (`m = 0`).
    EmptyTask,
    /// The robot has no joints (`n = 0`).
    NoJoints,
    /// The task has more rows than there are joints (`m > n`); such a task cannot be executed
    /// exactly by any joint command.
    MoreRowsThanJoints {
        /// Number of task rows `m`.
        rows: usize,
        /// Number of joints `n`.
        joints: usize,
    },
    /// A vector or matrix has the wrong size.
    DimensionMismatch {
        /// Which input (for example `"task"`, `"lower bounds"`).
        what: &'static str,
        /// The size it must have.
        expected: usize,
        /// The size it has.
        found: usize,
    },
    /// An input holds NaN or an infinity.
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Position of the offending entry (column-major for matrices).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A joint has a lower bound above its upper bound.
    InvertedBounds {
        /// The joint (0-based).
        joint: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// A limit that must be non-negative (a symmetric bound, a velocity or acceleration limit) is
    /// negative.
    NegativeLimit {
        /// Which limit.
        what: &'static str,
        /// The joint (0-based).
        joint: usize,
        /// The offending value.
        value: f64,
    },
    /// A tolerance or sampling time is out of its documented range.
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// No task scaling `s` in `[0, 1]` admits a joint command within the bounds: even `s = 0`
    /// (that is, `J u = −drift`) is impossible. Without drift this means the bounds exclude `u = 0`
    /// in a way no null-space motion can repair.
    Infeasible,
    /// A heuristic method (basic SNS, or the scaled pseudoinverse) found no admissible scaling. This
    /// can only happen when `s = 0` is not trivially feasible for it (drift, or bounds that exclude
    /// zero); the problem may still be feasible: [`Method::Optimal`](super::Method::Optimal) decides
    /// it exactly.
    NoAdmissibleScale {
        /// The method (`"basic"` or `"scaled"`).
        method: &'static str,
    },
    /// Bound shaping produced a lower bound above the upper bound for a joint (for example a joint
    /// moving toward its position limit faster than its acceleration limit can stop it within one
    /// sampling period), and the strict policy was requested.
    InconsistentShapedBounds {
        /// The joint (0-based).
        joint: usize,
        /// The shaped lower bound.
        lower: f64,
        /// The shaped upper bound.
        upper: f64,
    },
    /// An iterative stage reached its iteration cap before it could certify its result; no result
    /// is reported rather than an unverified one.
    IterationLimit {
        /// The stage (`"basic SNS"`, `"maximum-scale simplex"`, `"minimum-norm active set"`).
        stage: &'static str,
        /// The cap that was reached.
        limit: usize,
    },
    /// A factorization met a numerically singular system where theory rules it out (a symptom of
    /// an extremely ill-conditioned problem).
    NumericalBreakdown {
        /// Where it happened.
        stage: &'static str,
    },
    /// A workspace passed to the solver is too small for the problem size (an internal error).
    WorkspaceTooSmall,
}

impl fmt::Display for SnsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::EmptyTask => write!(f, "the task has no rows (m = 0)"),
            Self::NoJoints => write!(f, "the robot has no joints (n = 0)"),
            Self::MoreRowsThanJoints { rows, joints } => write!(
                f,
                "the task has {rows} rows but there are only {joints} joints (m must not exceed n)"
            ),
            Self::DimensionMismatch {
                what,
                expected,
                found,
            } => write!(f, "{what} has {found} entries, expected {expected}"),
            Self::NonFinite { what, index, value } => {
                write!(
                    f,
                    "{what} entry {index} is {value}, expected a finite number"
                )
            }
            Self::InvertedBounds {
                joint,
                lower,
                upper,
            } => write!(
                f,
                "joint {joint}: lower bound {lower} is greater than upper bound {upper}"
            ),
            Self::NegativeLimit { what, joint, value } => {
                write!(f, "joint {joint}: {what} {value} is negative")
            }
            Self::InvalidParameter { what, value } => write!(f, "invalid {what}: {value}"),
            Self::Infeasible => write!(
                f,
                "infeasible: no task scaling s in [0, 1] keeps every joint within its bounds \
                 (even s = 0 is impossible)"
            ),
            Self::NoAdmissibleScale { method } => write!(
                f,
                "the {method} method found no admissible task scaling; the problem may still be \
                 feasible (the optimal method decides it exactly)"
            ),
            Self::InconsistentShapedBounds {
                joint,
                lower,
                upper,
            } => write!(
                f,
                "joint {joint}: shaped bounds are inconsistent (lower {lower} > upper {upper})"
            ),
            Self::IterationLimit { stage, limit } => {
                write!(
                    f,
                    "{stage} reached its iteration cap of {limit} without a certified result"
                )
            }
            Self::NumericalBreakdown { stage } => {
                write!(
                    f,
                    "numerical breakdown in {stage} (the problem is too ill-conditioned)"
                )
            }
            Self::WorkspaceTooSmall => write!(f, "internal error: SNS workspace too small"),
        }
    }
}

impl std::error::Error for SnsError {}
