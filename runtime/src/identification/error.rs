//! The errors of identification: every one names the file, line and column, the value or the
//! coefficients concerned.

/// A coefficient that the data does not excite, and the coordinates whose motion would.
#[derive(Debug, Clone, PartialEq)]
pub struct Unexcited {
    /// Coefficient name.
    pub name: String,
    /// Coordinates whose position, velocity or acceleration changes the coefficient's column of
    /// the regressor (moving them excites it).
    pub excited_by: Vec<String>,
}

impl std::fmt::Display for Unexcited {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.excited_by.is_empty() {
            write!(f, "{} (no motion changes its column)", self.name)
        } else {
            write!(f, "{} (move {})", self.name, self.excited_by.join(", "))
        }
    }
}

fn list(v: &[Unexcited]) -> String {
    v.iter()
        .map(|u| u.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Why a log could not be read or identified.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentificationError {
    /// The input has no header or no data row.
    #[error("{source_name}: {what}")]
    Empty {
        /// File name or label.
        source_name: String,
        /// What is missing.
        what: String,
    },
    /// Required columns are absent.
    #[error("{source_name}: missing column(s) {}{}", columns.join(", "), hint.as_deref().map(|h| format!(" ({h})")).unwrap_or_default())]
    MissingColumns {
        /// File name or label.
        source_name: String,
        /// The missing column names.
        columns: Vec<String>,
        /// Why they are needed, when it is not obvious.
        hint: Option<String>,
    },
    /// A header names a column twice, or a column nobody reads.
    #[error("{source_name}:1: column `{column}`: {message}")]
    BadColumn {
        /// File name or label.
        source_name: String,
        /// The column's header.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A row has the wrong number of fields.
    #[error("{source_name}:{line}: {found} fields, the header has {expected}")]
    RowLength {
        /// File name or label.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// Fields found.
        found: usize,
        /// Fields expected.
        expected: usize,
    },
    /// A field is not a finite number.
    #[error("{source_name}:{line}: column `{column}`: `{text}` is not a finite number")]
    BadValue {
        /// File name or label.
        source_name: String,
        /// 1-based line number (the header is line 1).
        line: usize,
        /// The column's header.
        column: String,
        /// The field as written.
        text: String,
    },
    /// Timestamps are repeated, decreasing or not uniformly spaced.
    #[error("{source_name}:{line}: column `t`: {message}")]
    Timestamps {
        /// File name or label.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Slices handed to [`crate::identification::dataset::Dataset::new`] disagree in size.
    #[error("{what} has {found} entries, expected {expected}")]
    Dimension {
        /// Which input.
        what: String,
        /// Its size.
        found: usize,
        /// The expected size.
        expected: usize,
    },
    /// Not enough samples for the requested step.
    #[error("{found} samples {why}: at least {needed} are needed")]
    TooFewSamples {
        /// Samples available.
        found: usize,
        /// Samples needed.
        needed: usize,
        /// Which step needs them.
        why: String,
    },
    /// A preprocessing option is out of range.
    #[error("{option} = {value}: {message}")]
    BadOption {
        /// The option.
        option: String,
        /// Its value.
        value: f64,
        /// The valid range.
        message: String,
    },
    /// The observation matrix is rank deficient: these coefficients are not excited.
    #[error("the data does not excite {} coefficient(s): {}", unexcited.len(), list(unexcited))]
    RankDeficient {
        /// The coefficients (combinations) the data cannot separate, with the coordinates to move.
        unexcited: Vec<Unexcited>,
    },
    /// The hold-out data belongs to another model (other coordinates or coefficients).
    #[error("hold-out data: {0}")]
    Mismatch(String),
}
