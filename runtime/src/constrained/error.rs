//! The error type of the constrained-dynamics module: every rejected input names the offending
//! matrix and, where there is one, the offending entry.

use std::fmt;

/// Why a constrained-dynamics computation was refused.
///
/// `what` fields name the input (`"M"`, `"n"`, `"A"`, `"Ȧq̇"`, `"τ"`, `"D"`, …).
#[derive(Clone, Debug, PartialEq)]
pub enum ConstraintError {
    /// A matrix or vector has the wrong shape.
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Expected `(rows, columns)`.
        expected: (usize, usize),
        /// Actual `(rows, columns)`.
        found: (usize, usize),
    },
    /// An entry is NaN or infinite.
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry (0 for vectors).
        col: usize,
        /// The rejected value.
        value: f64,
    },
    /// The system has no coordinates (`n = 0`).
    NoCoordinates,
    /// There are no constraints (`k = 0`): use the unconstrained dynamics instead.
    NoConstraints,
    /// More constraints than the operation allows (`k ≤ n` for the KKT solve, `k < n` for a
    /// reduced model, which needs at least one free pseudo-velocity).
    TooManyConstraints {
        /// Number of constraints `k`.
        constraints: usize,
        /// Number of coordinates `n`.
        dof: usize,
    },
    /// `M` is not symmetric: `|M_ij − M_ji| > tolerance · max|M|`.
    MassNotSymmetric {
        /// Row of the worst entry.
        row: usize,
        /// Column of the worst entry.
        col: usize,
        /// `|M_ij − M_ji|`.
        asymmetry: f64,
        /// The relative tolerance applied.
        tolerance: f64,
    },
    /// The named matrix (`M`, or a reduced inertia such as `FᵀMF` or `M_aa`) is not positive
    /// definite (its Cholesky factorization failed).
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
    },
    /// `A` does not have full row rank `k`: its constraints are redundant or conflicting.
    RankDeficientJacobian {
        /// Numerical rank found.
        rank: usize,
        /// Number of constraints `k`.
        constraints: usize,
        /// Smallest singular value of `A`.
        smallest_singular_value: f64,
        /// Largest singular value of `A`.
        largest_singular_value: f64,
        /// The relative tolerance applied.
        tolerance: f64,
    },
    /// Static-size KKT only: `A M⁻¹ Aᵀ` is singular or its condition number estimate exceeds the
    /// limit, i.e. the constraints are (nearly) redundant.
    IllConditionedConstraints {
        /// Estimated `κ∞(A M⁻¹ Aᵀ)` (infinite when the factorization failed).
        condition_estimate: f64,
        /// The limit it exceeded.
        limit: f64,
    },
    /// The bordered matrix `(A; D)` is singular or too ill-conditioned to invert.
    SingularBordering {
        /// Estimated reciprocal condition number `σ_min / σ_max` .
        reciprocal_condition: f64,
        /// The threshold it fell below.
        tolerance: f64,
    },
    /// A coordinate-partition index is `≥ n`.
    PartitionIndexOutOfRange {
        /// The rejected index.
        index: usize,
        /// Number of coordinates `n`.
        dof: usize,
    },
    /// A coordinate appears twice in a partition.
    PartitionDuplicateIndex {
        /// The repeated index.
        index: usize,
    },
    /// A coordinate appears in neither set of a partition.
    PartitionMissingIndex {
        /// The missing index.
        index: usize,
    },
    /// One of the two index sets of a partition is empty.
    EmptyPartitionSet {
        /// `"free"` or `"locked"`.
        set: &'static str,
    },
    /// The inputs were accepted but the result overflowed to a non-finite value.
    NonFiniteResult {
        /// What was being computed.
        what: &'static str,
    },
}

impl fmt::Display for ConstraintError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::DimensionMismatch {
                what,
                expected,
                found,
            } => write!(
                f,
                "{what} is {}×{} but must be {}×{}",
                found.0, found.1, expected.0, expected.1
            ),
            Self::NonFinite {
                what,
                row,
                col,
                value,
            } => write!(f, "{what}[{row}, {col}] = {value} is not finite"),
            Self::NoCoordinates => write!(f, "the system has no coordinates (n = 0)"),
            Self::NoConstraints => write!(
                f,
                "there are no constraints (A has 0 rows): use the unconstrained dynamics"
            ),
            Self::TooManyConstraints { constraints, dof } => write!(
                f,
                "{constraints} constraints on {dof} coordinates: too many for this operation"
            ),
            Self::MassNotSymmetric {
                row,
                col,
                asymmetry,
                tolerance,
            } => write!(
                f,
                "M is not symmetric: |M[{row}, {col}] − M[{col}, {row}]| = {asymmetry:e} exceeds \
                 {tolerance:e} × max|M|"
            ),
            Self::NotPositiveDefinite { what } => write!(f, "{what} is not positive definite"),
            Self::RankDeficientJacobian {
                rank,
                constraints,
                smallest_singular_value,
                largest_singular_value,
                tolerance,
            } => write!(
                f,
                "constraint Jacobian A is rank deficient: rank {rank} < {constraints} constraints \
                 (singular value {smallest_singular_value:e} <= {tolerance:e} × largest \
                 {largest_singular_value:e}); remove redundant constraints"
            ),
            Self::IllConditionedConstraints {
                condition_estimate,
                limit,
            } => write!(
                f,
                "A M⁻¹ Aᵀ is singular or ill-conditioned (condition estimate {condition_estimate:e} \
                 > {limit:e}): the constraints are (nearly) redundant"
            ),
            Self::SingularBordering {
                reciprocal_condition,
                tolerance,
            } => write!(
                f,
                "(A; D) is singular: reciprocal condition number {reciprocal_condition:e} <= \
                 {tolerance:e}; the rows of D must complete those of A to a basis"
            ),
            Self::PartitionIndexOutOfRange { index, dof } => write!(
                f,
                "partition index {index} is out of range for {dof} coordinates"
            ),
            Self::PartitionDuplicateIndex { index } => {
                write!(
                    f,
                    "coordinate {index} appears more than once in the partition"
                )
            }
            Self::PartitionMissingIndex { index } => {
                write!(
                    f,
                    "coordinate {index} is in neither the free nor the locked set"
                )
            }
            Self::EmptyPartitionSet { set } => write!(f, "the {set} coordinate set is empty"),
            Self::NonFiniteResult { what } => write!(f, "{what} is not finite (overflow)"),
        }
    }
}

impl std::error::Error for ConstraintError {}
