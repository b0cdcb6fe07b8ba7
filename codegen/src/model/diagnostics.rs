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
