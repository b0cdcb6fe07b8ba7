//! The error type of the examples: a failed dynamics or SNS computation, or a figure that could not
//! be written.

use std::fmt;

use robodyn::model::DynamicsError;
use robodyn::sns::SnsError;

/// Why an example stopped.
#[derive(Debug)]
pub enum ExampleError {
    /// Forward dynamics failed at time `t` [s].
    Dynamics {
        /// Simulation time of the failure [s].
        t: f64,
        /// The runtime's error.
        source: DynamicsError,
    },
    /// An SNS problem could not be built or solved at time `t` [s].
    Sns {
        /// Simulation time of the failure [s].
        t: f64,
        /// The runtime's error.
        source: SnsError,
    },
    /// A constrained-dynamics computation failed.
    Constraint(robodyn::constrained::ConstraintError),
    /// A simulation setting is out of range (named, with its value).
    InvalidSetting {
        /// The setting.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// Drawing the figure failed.
    Plot(String),
    /// A file or folder could not be written.
    Io {
        /// The path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl fmt::Display for ExampleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Dynamics { t, source } => write!(f, "forward dynamics at t = {t} s: {source}"),
            Self::Sns { t, source } => write!(f, "SNS at t = {t} s: {source}"),
            Self::Constraint(source) => write!(f, "constrained dynamics: {source}"),
            Self::InvalidSetting { what, value } => {
                write!(f, "{what} = {value} is out of range")
            }
            Self::Plot(msg) => write!(f, "drawing the figure: {msg}"),
            Self::Io { path, source } => write!(f, "{path}: {source}"),
        }
    }
}

impl ExampleError {
    /// A constrained-dynamics error (for `map_err`).
    pub fn constraint(source: robodyn::constrained::ConstraintError) -> Self {
        Self::Constraint(source)
    }
}

impl std::error::Error for ExampleError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Dynamics { source, .. } => Some(source),
            Self::Sns { source, .. } => Some(source),
            Self::Constraint(source) => Some(source),
            Self::Io { source, .. } => Some(source),
            Self::InvalidSetting { .. } | Self::Plot(_) => None,
        }
    }
}

/// Checks that a time step and a horizon are positive and finite, and that the horizon holds at
/// least one step.
pub(crate) fn check_horizon(dt: f64, duration: f64) -> Result<usize, ExampleError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ExampleError::InvalidSetting {
            what: "time step",
            value: dt,
        });
    }
    if !(duration.is_finite() && duration >= dt) {
        return Err(ExampleError::InvalidSetting {
            what: "duration",
            value: duration,
        });
    }
    Ok((duration / dt).round() as usize)
}
