//! The error type of the visual-servoing module: every rejected input names the offending value.

use std::fmt;

/// Why an interaction matrix or an IBVS command could not be computed.
///
/// `set` fields say which list of points the offending one belongs to (`"point"` for plain
/// interaction matrices, `"current point"` / `"desired point"` for [`IbvsLaw`](super::IbvsLaw)), and
/// `index` is its 0-based position in that list.
#[derive(Clone, Debug, PartialEq)]
pub enum VisualError {
    /// The focal length must be finite and strictly positive.
    InvalidFocal {
        /// The rejected focal length (pixels).
        focal: f64,
    },
    /// A depth must be finite and strictly positive (the point must be in front of the camera).
    InvalidDepth {
        /// Which list the point belongs to.
        set: &'static str,
        /// Position of the point in its list.
        index: usize,
        /// The rejected depth `Z`.
        depth: f64,
    },
    /// An image coordinate is NaN or infinite.
    NonFiniteCoordinate {
        /// Which list the point belongs to.
        set: &'static str,
        /// Position of the point in its list.
        index: usize,
        /// `"u"` or `"v"` (`x` or `y` in normalized coordinates).
        coordinate: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// At least one point is needed.
    NoPoints,
    /// The current and desired point lists of an IBVS step differ in length.
    PointCountMismatch {
        /// Number of current points.
        current: usize,
        /// Number of desired points.
        desired: usize,
    },
    /// The IBVS gain must be finite and strictly positive.
    InvalidGain {
        /// The rejected gain.
        gain: f64,
    },
    /// The relative rank tolerance must be finite and in `[0, 1)`.
    InvalidTolerance {
        /// The rejected tolerance.
        tolerance: f64,
    },
    /// The interaction-matrix estimate `Ĵ` has fewer than `min(2n, 6)` singular values above
    /// `tolerance · σ_max`, so its pseudo-inverse would amplify noise without bound.
    RankDeficient {
        /// Numerical rank found.
        rank: usize,
        /// Rank required, `min(2n, 6)`.
        required: usize,
        /// Smallest singular value of the `required` largest ones.
        smallest_singular_value: f64,
        /// Largest singular value.
        largest_singular_value: f64,
        /// The relative tolerance that was applied.
        tolerance: f64,
    },
    /// The inputs were finite but the result overflowed (e.g. a depth close to zero or huge
    /// coordinates).
    NonFiniteResult {
        /// What was being computed.
        what: &'static str,
    },
}

impl fmt::Display for VisualError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidFocal { focal } => {
                write!(
                    f,
                    "focal length {focal} is invalid: it must be finite and > 0"
                )
            }
            Self::InvalidDepth { set, index, depth } => write!(
                f,
                "{set} {index}: depth Z = {depth} is invalid: it must be finite and > 0 \
                 (the point must lie in front of the camera)"
            ),
            Self::NonFiniteCoordinate {
                set,
                index,
                coordinate,
                value,
            } => write!(
                f,
                "{set} {index}: coordinate {coordinate} = {value} is not finite"
            ),
            Self::NoPoints => write!(f, "at least one point feature is required"),
            Self::PointCountMismatch { current, desired } => write!(
                f,
                "{current} current points but {desired} desired points: the lists must match"
            ),
            Self::InvalidGain { gain } => {
                write!(f, "IBVS gain {gain} is invalid: it must be finite and > 0")
            }
            Self::InvalidTolerance { tolerance } => write!(
                f,
                "rank tolerance {tolerance} is invalid: it must be finite and in [0, 1)"
            ),
            Self::RankDeficient {
                rank,
                required,
                smallest_singular_value,
                largest_singular_value,
                tolerance,
            } => write!(
                f,
                "interaction matrix estimate is rank deficient: numerical rank {rank} < {required} \
                 (singular value {smallest_singular_value:e} <= {tolerance:e} x largest \
                 {largest_singular_value:e})"
            ),
            Self::NonFiniteResult { what } => {
                write!(
                    f,
                    "{what} is not finite (overflow): check depths and coordinates"
                )
            }
        }
    }
}

impl std::error::Error for VisualError {}
