//! Errors about model files: every problem found in a file is a [`Diagnostic`] with a byte span;
//! [`ModelError`] renders them all at once as `file:line:column: error: …` with the source line
//! and a caret, in the style of rustc.

use std::fmt;
use std::ops::Range;

/// One problem in a model file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Byte range in the source (empty ranges point before a character).
    pub span: Range<usize>,
    /// What is wrong.
    pub message: String,
    /// How to fix it, when obvious.
    pub help: Option<String>,
}

impl Diagnostic {
    /// A diagnostic without help.
    pub fn new(span: Range<usize>, message: impl Into<String>) -> Self {
        Diagnostic {
            span,
            message: message.into(),
            help: None,
        }
    }
    /// Adds a help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

/// A diagnostic resolved to line and column, with the line's text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Located {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub help: Option<String>,
    /// The source line.
    pub source_line: String,
    /// Width of the caret underline (characters, at least 1).
    pub width: usize,
}

/// Everything that can go wrong reading a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{path}: cannot read model file: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file was read but has problems (all of them are listed).
    #[error("{}", render(path, problems))]
    Invalid {
        /// The path as given.
        path: String,
        /// Every problem found, in source order.
        problems: Vec<Located>,
    },
    /// A URDF could not be imported.
    #[error("{path}: {message}")]
    Urdf {
        /// The path as given.
        path: String,
        /// What went wrong.
        message: String,
    },
}

impl ModelError {
    /// Builds the `Invalid` error from raw diagnostics over `source`.
    pub fn invalid(path: &str, source: &str, mut diags: Vec<Diagnostic>) -> Self {
        diags.sort_by_key(|d| d.span.start);
        diags.dedup();
        ModelError::Invalid {
            path: path.to_string(),
            problems: diags.iter().map(|d| locate(source, d)).collect(),
        }
    }
    /// The located problems (empty for I/O errors).
    pub fn problems(&self) -> &[Located] {
        match self {
            ModelError::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

/// Resolves a byte span to line, column and the line's text.
pub fn locate(source: &str, d: &Diagnostic) -> Located {
    let start = d.span.start.min(source.len());
    let line_start = source[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = source[start..]
        .find('\n')
        .map_or(source.len(), |i| start + i);
    let line = source[..start].matches('\n').count() + 1;
    let column = source[line_start..start].chars().count() + 1;
    let end = d.span.end.clamp(start, line_end);
    let width = source[start..end].chars().count().max(1);
    Located {
        line,
        column,
        message: d.message.clone(),
        help: d.help.clone(),
        source_line: source[line_start..line_end]
            .trim_end_matches('\r')
            .to_string(),
        width,
    }
}

fn render(path: &str, problems: &[Located]) -> String {
    let mut s = String::new();
    for (k, p) in problems.iter().enumerate() {
        if k > 0 {
            s.push('\n');
        }
        s.push_str(&format!(
            "{path}:{}:{}: error: {}\n",
            p.line, p.column, p.message
        ));
        let gutter = p.line.to_string().len();
        s.push_str(&format!(
            "{:gutter$} |\n{} | {}\n{:gutter$} | {}{}",
            "",
            p.line,
            p.source_line,
            "",
            " ".repeat(p.column - 1),
            "^".repeat(p.width)
        ));
        if let Some(h) = &p.help {
            s.push_str(&format!("\n{:gutter$} = help: {h}", ""));
        }
    }
    if problems.len() > 1 {
        s.push_str(&format!("\n{path}: {} problems", problems.len()));
    }
    s
}

impl fmt::Display for Located {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.line, self.column, self.message)
    }
}
