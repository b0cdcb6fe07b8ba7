//! Errors about model files: every problem found in a file is a [`Diagnostic`] with a byte span;
//! [`ModelError`] renders them all at once as `file:line:column: error: …` with the source line
//! and a caret, in the style of rustc. [`from_toml`] turns the TOML reader's errors (syntax,
//! unknown keys, value types) into diagnostics that speak the model format's language.

use super::file::SymbolSpec;
use serde::Deserialize;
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
    /// The source line, or a window of it around the problem (see [`CONTEXT_CHARS`]).
    pub source_line: String,
    /// 1-based character position of the problem in `source_line` (equal to `column` unless the
    /// line was cut).
    pub caret: usize,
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
        let lines = LineIndex::new(source);
        // Problems are sorted: columns on a shared line are counted on from the previous one.
        let mut cursor = None;
        ModelError::Invalid {
            path: path.to_string(),
            problems: diags
                .iter()
                .map(|d| lines.locate(source, d, &mut cursor))
                .collect(),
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

/// Characters of context kept on each side of a problem in [`Located::source_line`]: a problem on
/// a very long line (a one-line table) shows a window of the line, not all of it.
pub const CONTEXT_CHARS: usize = 80;

/// Resolves a byte span to line, column and the line's text (a window of at most
/// [`CONTEXT_CHARS`] characters each side of the span's start).
pub fn locate(source: &str, d: &Diagnostic) -> Located {
    LineIndex::new(source).locate(source, d, &mut None)
}

/// Where the previous problem was: line index, byte offset and its 1-based column.
type Cursor = Option<(usize, usize, usize)>;

/// Byte offsets of line starts, so that locating many problems costs a binary search each
/// instead of a scan of the file.
struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    fn new(source: &str) -> Self {
        let starts = std::iter::once(0)
            .chain(source.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        LineIndex { starts }
    }

    fn locate(&self, source: &str, d: &Diagnostic, cursor: &mut Cursor) -> Located {
        let mut start = d.span.start.min(source.len());
        while !source.is_char_boundary(start) {
            start -= 1;
        }
        let k = self.starts.partition_point(|&s| s <= start) - 1;
        let line_start = self.starts[k];
        let line_end = self.starts.get(k + 1).map_or(source.len(), |&s| s - 1);
        let before = &source[line_start..start];
        let column = match *cursor {
            Some((line, at, col)) if line == k && at <= start => {
                col + source[at..start].chars().count()
            }
            _ => before.chars().count() + 1,
        };
        *cursor = Some((k, start, column));
        let window_start = before
            .char_indices()
            .rev()
            .nth(CONTEXT_CHARS - 1)
            .map_or(line_start, |(i, _)| line_start + i);
        let after = &source[start..line_end];
        let window_end = after
            .char_indices()
            .nth(CONTEXT_CHARS)
            .map_or(line_end, |(i, _)| start + i);
        let end = d.span.end.clamp(start, window_end);
        let end = (end..=window_end)
            .find(|&e| source.is_char_boundary(e))
            .unwrap_or(window_end);
        let width = source[start..end].chars().count().max(1);
        Located {
            line: k + 1,
            column,
            caret: source[window_start..start].chars().count() + 1,
            message: d.message.clone(),
            help: d.help.clone(),
            source_line: source[window_start..window_end]
                .trim_end_matches('\r')
                .to_string(),
            width,
        }
    }
}

/// A diagnostic for an error of the TOML reader over `text`: syntax errors and unknown keys as
/// the reader words them (with a help line), value-type errors of scalar fields and parameters
/// reworded to name what the format expects, and missing required keys with the key to add.
pub fn from_toml(text: &str, e: &toml::de::Error) -> Diagnostic {
    let span = e.span().unwrap_or(0..0);
    let msg = e.message().trim().to_string();
    let found = text.get(span.clone()).unwrap_or("");
    if msg.contains("untagged enum ParamSpec") {
        return parameter_diagnostic(text, span);
    }
    if msg.contains("untagged enum Scalar") {
        return Diagnostic::new(
            span,
            format!(
                "expected a number or an expression string such as \"l1/2\", found {}",
                describe(found)
            ),
        );
    }
    if msg == "duplicate key" {
        return Diagnostic::new(span, format!("duplicate key `{found}`"))
            .with_help("each key may appear once in a table");
    }
    if let Some(rest) = msg.strip_prefix("invalid type: ") {
        let d = Diagnostic::new(span, format!("invalid type: {}", plain_types(rest)));
        return if rest.starts_with("map, expected a sequence") && !found.starts_with("[[") {
            d.with_help("`joints` and `frames` are arrays of tables: write `[[joints]]` (double brackets) before each joint")
        } else {
            d
        };
    }
    let msg = plain_keys(&msg);
    let d = Diagnostic::new(span, msg.clone());
    if msg.starts_with("unknown key") {
        return d.with_help("check the spelling against docs/model-format.md");
    }
    if let Some(rest) = msg.strip_prefix("missing key `") {
        let field = rest.split('`').next().unwrap_or("");
        let help = match field {
            "name" => "add `name = \"...\"` (a Rust identifier: letters, digits and `_`)",
            "type" => "add `type = \"revolute\"` (or \"continuous\", \"prismatic\")",
            "link" => "add `link = { mass = ... }` or a `[joints.link]` table with the link's mass",
            "parent" => {
                "add `parent = \"<joint name>\"` (the joint whose link carries the frame) or `parent = \"base\"`"
            }
            _ => "see docs/model-format.md for the required keys",
        };
        return d.with_help(help);
    }
    d
}

/// serde's "field" in TOML's words.
fn plain_keys(msg: &str) -> String {
    msg.replacen("unknown field", "unknown key", 1)
        .replacen("missing field", "missing key", 1)
}

/// serde's type names in TOML's words.
fn plain_types(msg: &str) -> String {
    msg.replace("expected f64", "expected a number")
        .replace("expected i64", "expected an integer")
        .replace("a map", "a table")
        .replace("a sequence", "an array")
        .replace("map", "table")
        .replace("sequence", "array")
}

/// What a TOML value's source text is, for "found …" in messages.
fn describe(found: &str) -> String {
    let value = toml::from_str::<toml::Table>(&format!("v = {found}"))
        .ok()
        .and_then(|mut t| t.remove("v"));
    match value {
        Some(toml::Value::Boolean(b)) => format!("the boolean `{b}`"),
        Some(toml::Value::Array(_)) => "an array".to_string(),
        Some(toml::Value::Table(_)) => "a table".to_string(),
        Some(toml::Value::Datetime(_)) => format!("the date `{found}`"),
        Some(_) => format!("`{found}`"),
        None if found.starts_with('[') => "a table".to_string(),
        None => format!("`{found}`"),
    }
}

/// One symbolic parameter written as `p = { ... }`, re-read on its own to find what is wrong in it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LoneSymbol {
    #[serde(rename = "p")]
    _p: SymbolSpec,
}

/// A parameter value that is none of number, string or `{ nominal, doc }` table: when it is a
/// table, the problem inside it (unknown key, wrong type of `nominal` or `doc`); otherwise what
/// a parameter may be.
fn parameter_diagnostic(text: &str, span: Range<usize>) -> Diagnostic {
    let found = text.get(span.clone()).unwrap_or("");
    let inner = if found.starts_with('{') {
        let prefix = "p = ";
        toml::from_str::<LoneSymbol>(&format!("{prefix}{found}"))
            .err()
            .map(|e| (e, span.start as isize - prefix.len() as isize))
    } else if found.starts_with('[') {
        // a `[parameters.name]` table: its keys run from the line after the header to the next
        // table header
        let start = text[span.start..]
            .find('\n')
            .map_or(text.len(), |i| span.start + i + 1);
        let end = text[start..]
            .find("\n[")
            .map_or(text.len(), |i| start + i + 1);
        toml::from_str::<SymbolSpec>(&text[start..end])
            .err()
            .map(|e| (e, start as isize))
    } else {
        None
    };
    if let Some((e, shift)) = inner {
        if let Some(r) = e.span() {
            let start = (r.start as isize + shift).max(0) as usize;
            let end = (r.end as isize + shift).max(0) as usize;
            let msg = plain_keys(&plain_types(e.message().trim()));
            let d = Diagnostic::new(start..end, format!("in a symbolic parameter: {msg}"));
            return if msg.starts_with("unknown key") {
                d.with_help("a symbolic parameter has `nominal` (a number) and `doc` (a string)")
            } else {
                d
            };
        }
    }
    Diagnostic::new(
        span,
        format!("a parameter must be a number, an expression string or a table, found {}", describe(found)),
    )
    .with_help("`l = 0.5` is a constant, `h = \"l/2\"` is derived, `m = { nominal = 1.5, doc = \"mass [kg]\" }` is symbolic")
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
            " ".repeat(p.caret - 1),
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
