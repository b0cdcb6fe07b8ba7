//! Turns a model file's text into a validated [`Robot`]: parses the TOML against the schema of
//! [`super::file`], resolves parameters (symbolic, numeric, derived) and expression strings, and
//! checks the physics (masses, inertia tensors, stiffness, ratios) with nominal values where it can.
//! Every problem found is collected; the error lists them all with file, line and column.

use super::diagnostics::{self, Diagnostic, ModelError};
use super::file::{self, ModelFile, ParamSpec, SScalar};
use super::robot::{
    Base, Frame, Friction, Geometry, Joint, JointKind, Limits, Link, Motor, Robot, Symbol,
};
use super::scalar::{self, ParseError, Scalar, Unresolved};
use crate::expr::Number;
use std::collections::{HashMap, HashSet};
use std::ops::Range;
use toml::Spanned;

/// Reads and resolves a model file from disk. `path` is kept as given in the robot (use relative
/// paths for reproducible output).
pub fn load(path: &std::path::Path) -> Result<Robot, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    parse_str(&text, &path.display().to_string(), stem)
}

/// Resolves model text. `path` names the file in messages; `default_name` is used when the file
/// has no `[model] name`.
pub fn parse_str(text: &str, path: &str, default_name: &str) -> Result<Robot, ModelError> {
    let raw: ModelFile = match toml::from_str(text) {
        Ok(r) => r,
        Err(e) => {
            return Err(ModelError::invalid(
                path,
                text,
                vec![diagnostics::from_toml(text, &e)],
            ));
        }
    };
    let mut r = Resolver {
        text,
        diags: Vec::new(),
        params: HashMap::new(),
        symbols: Vec::new(),
        derived_stack: Vec::new(),
        raw_params: HashMap::new(),
        failed: HashSet::new(),
    };
    let robot = r.robot(&raw, path, default_name);
    if r.diags.is_empty() {
        Ok(robot)
    } else {
        Err(ModelError::invalid(path, text, r.diags))
    }
}

#[derive(Clone)]
enum Param {
    Symbol(usize),
    Value(Scalar),
}

struct Resolver<'t> {
    text: &'t str,
    diags: Vec<Diagnostic>,
    params: HashMap<String, Param>,
    symbols: Vec<Symbol>,
    derived_stack: Vec<String>,
    raw_params: HashMap<String, (String, Range<usize>)>,
    /// Parameters whose definition is wrong (already reported): uses of them fail silently.
    failed: HashSet<String>,
}

const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
];
const RESERVED: &[&str] = &["pi", "sin", "cos", "sqrt"];
/// Deepest chain of derived parameters defined through one another (`a = "b"`, `b = "c"`, ...):
/// resolution recurses along the chain.
const MAX_DERIVED_NESTING: usize = 64;

/// What is wrong with `s` as a name in generated code, if anything: "is a Rust keyword" or
/// "is not a valid identifier".
fn name_problem(s: &str) -> Option<&'static str> {
    if KEYWORDS.contains(&s) || s == "_" {
        Some("is a Rust keyword")
    } else if !is_identifier(s) {
        Some("is not a valid identifier")
    } else {
        None
    }
}

/// True if `s` can be used as a Rust identifier (and is not a keyword).
pub fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
        && !KEYWORDS.contains(&s)
        && s != "_"
}

impl Resolver<'_> {
    fn err(&mut self, span: Range<usize>, msg: impl Into<String>) {
        self.diags.push(Diagnostic::new(span, msg));
    }
    fn err_help(&mut self, span: Range<usize>, msg: impl Into<String>, help: impl Into<String>) {
        self.diags.push(Diagnostic::new(span, msg).with_help(help));
    }
    /// 1-based line of a byte offset.
    fn line_of(&self, offset: usize) -> usize {
        self.text[..offset.min(self.text.len())]
            .matches('\n')
            .count()
            + 1
    }

    fn robot(&mut self, raw: &ModelFile, path: &str, default_name: &str) -> Robot {
        self.parameters(raw);

        let name = match &raw.model.name {
            Some(n) => {
                if !is_snake_case(n.get_ref()) {
                    self.err_help(
                        n.span(),
                        format!(
                            "model name `{}` is not a snake_case identifier",
                            n.get_ref()
                        ),
                        "use lowercase letters, digits and `_`, starting with a letter (it names the generated module and types)",
                    );
                }
                n.get_ref().clone()
            }
            None => {
                if !is_snake_case(default_name) {
                    self.err_help(0..0, format!("the file name `{default_name}` is not a snake_case identifier and the file has no `[model] name`"), "add `[model]` with `name = \"my_robot\"`");
                }
                default_name.to_string()
            }
        };

        let gravity = match &raw.model.gravity {
            Some(g) => self.vec3(g, "gravity").unwrap_or_else(zero3),
            None => zero3(),
        };

        let base = self.base(raw);

        let mut joints = Vec::new();
        let mut seen: HashMap<String, Range<usize>> = HashMap::new();
        for j in &raw.joints {
            joints.push(self.joint(j, &mut seen));
        }
        self.parents(&raw.joints, &mut joints);
        if raw.joints.is_empty() {
            self.err_help(
                0..0,
                "the model has no joints",
                "add at least one `[[joints]]` table",
            );
        }
        // motor coordinate names must not collide with joint names
        for (j, spec) in joints.iter().zip(&raw.joints) {
            if j.stiffness.is_some() {
                let m = super::robot::motor_name(&j.name);
                if let Some(other) = seen.get(&m) {
                    let line = self.line_of(other.start);
                    self.err_help(
                        spec.get_ref().name.span(),
                        format!("the motor coordinate of elastic joint `{}` would be named `{m}`, which is the name of the joint on line {line}", j.name),
                        "rename one of the joints",
                    );
                }
            }
        }

        let mut frames = Vec::new();
        let mut frame_names: HashMap<String, Range<usize>> = HashMap::new();
        let mut frame_variants: HashMap<String, (String, Range<usize>)> = HashMap::new();
        for f in &raw.frames {
            let fr = f.get_ref();
            let fname = fr.name.get_ref();
            if let Some(problem) = name_problem(fname) {
                self.err_help(
                    fr.name.span(),
                    format!("frame name `{fname}` {problem}"),
                    "use letters, digits and `_`, starting with a letter",
                );
            }
            let variant = crate::emit::names::camel_case(fname);
            if let Some(first) = frame_names.get(fname) {
                let line = self.line_of(first.start);
                self.err(
                    fr.name.span(),
                    format!("duplicate frame name `{fname}` (already used on line {line})"),
                );
            } else if let Some((other, span)) = frame_variants.get(&variant) {
                let line = self.line_of(span.start);
                self.err_help(
                    fr.name.span(),
                    format!(
                        "frames `{fname}` and `{other}` (line {line}) would both be `Frame::{variant}` in the generated code"
                    ),
                    "rename one of them (the variant drops the underscores and capitalizes each word)",
                );
            } else {
                frame_names.insert(fname.clone(), fr.name.span());
                frame_variants.insert(variant, (fname.clone(), fr.name.span()));
            }
            let parent = if fr.parent.get_ref() == "base" {
                None
            } else {
                match joints.iter().position(|j| j.name == *fr.parent.get_ref()) {
                    Some(i) => Some(i),
                    None => {
                        let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
                        self.err_help(
                            fr.parent.span(),
                            format!(
                                "frame parent `{}` is neither `base` nor a joint of this model",
                                fr.parent.get_ref()
                            ),
                            format!("use `base` or one of the joints: {}", names.join(", ")),
                        );
                        None
                    }
                }
            };
            let xyz = fr
                .xyz
                .as_ref()
                .and_then(|v| self.vec3(v, "xyz"))
                .unwrap_or_else(zero3);
            let rpy = fr
                .rpy
                .as_ref()
                .and_then(|v| self.vec3(v, "rpy"))
                .unwrap_or_else(zero3);
            frames.push(Frame {
                name: fname.clone(),
                parent,
                xyz,
                rpy,
            });
        }

        let mut robot = Robot {
            name,
            path: path.to_string(),
            description: raw.model.description.clone(),
            source: raw.model.source.clone(),
            symbols: self.symbols.clone(),
            gravity,
            base,
            simplified_rotors: raw.model.simplified_rotors.unwrap_or(false),
            joints,
            frames,
            snapped: Vec::new(),
            forward_dynamics: raw
                .model
                .forward_dynamics
                .as_ref()
                .map_or(Default::default(), |f| *f.get_ref()),
            forward_dynamics_derivatives: raw
                .model
                .forward_dynamics_derivatives
                .as_ref()
                .map_or(Default::default(), |f| *f.get_ref()),
        };
        if let Some(f) = &raw.model.forward_dynamics_derivatives {
            if *f.get_ref() == super::robot::ForwardDerivatives::Program && robot.is_floating() {
                self.err_help(
                    f.span(),
                    "forward_dynamics_derivatives = \"program\" is for fixed bases: a floating base's forward-dynamics derivatives are always composed from the forward dynamics, ∂τ/∂(q, v) and M⁻¹",
                    "remove the key, or use \"auto\" or \"composed\"",
                );
            }
        }
        if let Some(f) = &raw.model.forward_dynamics {
            if *f.get_ref() == super::robot::ForwardDynamics::ArticulatedBody {
                let elastic = robot.joints.iter().any(|j| j.stiffness.is_some());
                let coupled = !robot.simplified_rotors
                    && robot.joints.iter().skip(1).any(|j| j.motor.is_some());
                if elastic || coupled {
                    self.err_help(
                        f.span(),
                        format!(
                            "forward_dynamics = \"articulated_body\" needs a chain whose bodies form a tree: this model has {}",
                            if elastic {
                                "elastic joints (their motors are coordinates of their own)"
                            } else {
                                "rotors coupled with their carriers (complete rotor model)"
                            }
                        ),
                        if elastic {
                            "use \"auto\" or \"factorization\""
                        } else {
                            "use \"auto\" or \"factorization\", or `simplified_rotors = true`"
                        },
                    );
                }
            }
        }
        if raw.model.snap_angles == Some(true) {
            robot.snapped = super::angles::snap(&mut robot);
        }
        robot
    }

    /// The `[base]` table: fixed (the default) or floating with the base body's mass properties.
    fn base(&mut self, raw: &ModelFile) -> Base {
        let Some(spec) = &raw.base else {
            return Base::Fixed;
        };
        let b = spec.get_ref();
        let floating = match &b.kind {
            None => false,
            Some(k) => match k.get_ref().as_str() {
                "fixed" => false,
                "floating" => true,
                other => {
                    self.err_help(
                        k.span(),
                        format!("unknown base type `{other}`"),
                        "use `type = \"fixed\"` (the default) or `type = \"floating\"`",
                    );
                    return Base::Fixed;
                }
            },
        };
        match (&b.link, floating) {
            (Some(l), true) => Base::Floating {
                link: Box::new(self.link(l, "base")),
            },
            (None, true) => {
                self.err_help(
                    spec.span(),
                    "a floating base needs the mass properties of its body",
                    "add `link = { mass = ..., com = [...], inertia = { ... } }` under `[base]` (mass 0 for a massless base)",
                );
                Base::Fixed
            }
            (Some(l), false) => {
                self.err_help(
                    l.span(),
                    "a fixed base has no dynamics: its `link` would be ignored",
                    "remove `link`, or make the base free with `type = \"floating\"`",
                );
                Base::Fixed
            }
            (None, false) => Base::Fixed,
        }
    }

    /// Resolves each joint's `parent` key (omitted: the previous joint). A parent must be declared
    /// before its children, so that coordinates are numbered from the root outwards (as in
    /// Pinocchio and Featherstone's regular numbering); a parent that is the joint itself or
    /// leads back to it is a cycle.
    fn parents(&mut self, specs: &[Spanned<file::JointSpec>], joints: &mut [Joint]) {
        let names: Vec<String> = joints.iter().map(|j| j.name.clone()).collect();
        let named: Vec<Option<&Spanned<String>>> =
            specs.iter().map(|s| s.get_ref().parent.as_ref()).collect();
        for j in 0..specs.len() {
            let Some(p) = named[j] else {
                joints[j].parent = j.checked_sub(1);
                continue;
            };
            let pname = p.get_ref();
            if pname == "base" {
                joints[j].parent = None;
                continue;
            }
            match names.iter().position(|n| n == pname) {
                Some(i) if i < j => joints[j].parent = Some(i),
                Some(i) => {
                    if let Some(path) = cycle_back(&names, &named, j, i) {
                        self.err_help(
                            p.span(),
                            format!(
                                "joint `{}` is its own ancestor: the parents form a cycle ({})",
                                names[j],
                                path.join(" -> ")
                            ),
                            "every chain of parents must end at `base`",
                        );
                    } else {
                        let line = self.line_of(specs[i].get_ref().name.span().start);
                        self.err_help(
                            p.span(),
                            format!(
                                "parent `{pname}` of joint `{}` is declared after it (line {line})",
                                names[j]
                            ),
                            "declare every joint after its parent: coordinates are numbered from the base outwards",
                        );
                    }
                }
                None => {
                    let close = closest(pname, names.iter().map(String::as_str));
                    self.err_help(
                        p.span(),
                        format!(
                            "parent `{pname}` of joint `{}` is neither `base` nor a joint of this model",
                            names[j]
                        ),
                        match close {
                            Some(c) => format!("did you mean `{c}`? (or `base`)"),
                            None => format!("use `base` or one of: {}", names.join(", ")),
                        },
                    );
                }
            }
        }
    }

    /// The `[parameters]` table: symbols and numbers first, then derived expressions (which may
    /// refer to parameters defined anywhere in the table).
    fn parameters(&mut self, raw: &ModelFile) {
        for (name, spec) in &raw.parameters {
            let span = spec.span();
            let problem = if RESERVED.contains(&name.as_str()) {
                Some("is reserved for the expression language")
            } else {
                name_problem(name)
            };
            if let Some(problem) = problem {
                let key = self.key_span(span.start, name);
                self.err_help(key, format!("parameter name `{name}` {problem}"), "use letters, digits and `_`, starting with a letter; Rust keywords and `pi`, `sin`, `cos`, `sqrt` are reserved");
                self.failed.insert(name.clone());
                continue;
            }
            match spec.get_ref() {
                ParamSpec::Symbol(s) => {
                    if let Some(v) = s.nominal {
                        if !v.is_finite() {
                            let at = self.value_span(span.clone(), "nominal");
                            self.err(
                                at,
                                format!(
                                    "nominal value of `{name}` is {v}, which is not a finite number"
                                ),
                            );
                        }
                    }
                    self.params
                        .insert(name.clone(), Param::Symbol(self.symbols.len()));
                    self.symbols.push(Symbol {
                        name: name.clone(),
                        nominal: s.nominal,
                        doc: s.doc.clone(),
                    });
                }
                ParamSpec::Int(i) => {
                    self.params
                        .insert(name.clone(), Param::Value(Scalar::int(*i)));
                }
                ParamSpec::Float(x) => match self.float(*x, span.clone()) {
                    Some(s) => {
                        self.params.insert(name.clone(), Param::Value(s));
                    }
                    None => {
                        self.failed.insert(name.clone());
                    }
                },
                ParamSpec::Expr(e) => {
                    self.raw_params
                        .insert(name.clone(), (e.clone(), span.clone()));
                }
            }
        }
        let derived: Vec<String> = raw
            .parameters
            .keys()
            .filter(|k| self.raw_params.contains_key(*k))
            .cloned()
            .collect();
        for name in derived {
            self.derived(&name);
        }
    }

    /// The span of `key` where a `key = value` entry starts before `value_start` (the value's
    /// span when the key cannot be found on the same line).
    fn key_span(&self, value_start: usize, key: &str) -> Range<usize> {
        let line_start = self.text[..value_start].rfind('\n').map_or(0, |i| i + 1);
        match self.text[line_start..value_start].find(key) {
            Some(i) => line_start + i..line_start + i + key.len(),
            None => value_start..value_start + 1,
        }
    }

    /// The span of the value of `key = value` inside the table at `within` (all of `within` when
    /// the key is not found).
    fn value_span(&self, within: Range<usize>, key: &str) -> Range<usize> {
        let Some(body) = self.text.get(within.clone()) else {
            return within;
        };
        let mut from = 0;
        while let Some(i) = body[from..].find(key) {
            let after = from + i + key.len();
            let rest = &body[after..];
            let trimmed = rest.trim_start_matches([' ', '\t']);
            if let Some(v) = trimmed.strip_prefix('=') {
                let v_trim = v.trim_start_matches([' ', '\t']);
                let start = after + (rest.len() - v_trim.len());
                let len = v_trim.find([',', '}', '\n', '#']).unwrap_or(v_trim.len());
                let end = start + v_trim[..len].trim_end().len();
                return within.start + start..within.start + end.max(start + 1);
            }
            from = after;
        }
        within
    }

    fn derived(&mut self, name: &str) -> Option<Scalar> {
        if let Some(Param::Value(v)) = self.params.get(name) {
            return Some(v.clone());
        }
        if self.failed.contains(name) {
            return None;
        }
        let (text, span) = self.raw_params.get(name)?.clone();
        if self.derived_stack.len() >= MAX_DERIVED_NESTING {
            self.err_help(
                span,
                format!("parameter `{name}` is defined through more than {MAX_DERIVED_NESTING} nested derived parameters"),
                "define it from fewer intermediate parameters",
            );
            self.failed.insert(name.to_string());
            return None;
        }
        self.derived_stack.push(name.to_string());
        let s = self.expr(&text, span);
        self.derived_stack.pop();
        match &s {
            Some(v) => {
                self.params
                    .insert(name.to_string(), Param::Value(v.clone()));
            }
            None => {
                self.failed.insert(name.to_string());
            }
        }
        s
    }

    fn lookup(&mut self, name: &str) -> Result<Scalar, Unresolved> {
        match self.params.get(name).cloned() {
            Some(Param::Symbol(i)) => return Ok(Scalar::Param(i)),
            Some(Param::Value(v)) => return Ok(v),
            None => {}
        }
        if self.failed.contains(name) {
            return Err(Unresolved::Reported);
        }
        if self.raw_params.contains_key(name) {
            if let Some(k) = self.derived_stack.iter().position(|n| n == name) {
                let members = &self.derived_stack[k..];
                let (message, help) = if members.len() == 1 {
                    (
                        format!("parameter `{name}` is defined in terms of itself"),
                        "give it a value (a number or a symbolic parameter) or a formula over other parameters",
                    )
                } else {
                    let list: Vec<String> = members.iter().map(|m| format!("`{m}`")).collect();
                    (
                        format!(
                            "parameters {} are defined in terms of each other ({} -> {name})",
                            list.join(", "),
                            members.join(" -> ")
                        ),
                        "give one of them a value (a number or a symbolic parameter)",
                    )
                };
                return Err(Unresolved::Unknown {
                    message,
                    help: Some(help.into()),
                });
            }
            return self.derived(name).ok_or(Unresolved::Reported);
        }
        let mut known: Vec<&str> = self
            .params
            .keys()
            .chain(self.raw_params.keys())
            .map(|s| s.as_str())
            .collect();
        known.sort();
        known.dedup();
        let help = if let Some(c) = closest(name, known.iter().copied()) {
            format!("did you mean `{c}`? Otherwise define `{name}` under [parameters]")
        } else if known.is_empty() {
            format!("define `{name}` under [parameters] (the model has none)")
        } else {
            format!(
                "define `{name}` under [parameters]; the parameters are: {}",
                known.join(", ")
            )
        };
        Err(Unresolved::Unknown {
            message: format!("unknown parameter `{name}`"),
            help: Some(help),
        })
    }

    /// Where the text of the expression string at `span` starts in the source, if the string is
    /// written verbatim (no escapes), so that offsets inside the expression map to the source.
    fn string_content_start(&self, span: &Range<usize>, expr: &str) -> Option<usize> {
        let raw = self.text.get(span.clone())?;
        let delim = if raw.starts_with("\"\"\"") || raw.starts_with("'''") {
            3
        } else if raw.starts_with('"') || raw.starts_with('\'') {
            1
        } else {
            return None;
        };
        let mut start = span.start + delim;
        if delim == 3 {
            if self.text[start..].starts_with("\r\n") {
                start += 2;
            } else if self.text[start..].starts_with('\n') {
                start += 1;
            }
        }
        let end = span.end.checked_sub(delim)?;
        (self.text.get(start..end)? == expr).then_some(start)
    }

    /// Resolves an expression string written at `span`; `None` (with the problem reported,
    /// unless it was reported before) if it is not a valid, finite value.
    fn expr(&mut self, text: &str, span: Range<usize>) -> Option<Scalar> {
        // Resolve every identifier first (derived parameters recursively), then parse with the
        // answers.
        let mut answers: HashMap<String, Result<Scalar, Unresolved>> = HashMap::new();
        for n in scalar::identifiers(text) {
            if let std::collections::hash_map::Entry::Vacant(e) = answers.entry(n.clone()) {
                e.insert(self.lookup(&n));
            }
        }
        let parsed = scalar::parse(text, &mut |n| {
            answers.get(n).cloned().unwrap_or(Err(Unresolved::Reported))
        });
        match parsed {
            Ok(s) => self.finite(s, span),
            Err(ParseError::Reported) => None,
            Err(ParseError::At {
                range,
                message,
                help,
            }) => {
                let at = match self.string_content_start(&span, text) {
                    Some(start) => start + range.start..start + range.end,
                    None => span,
                };
                let mut d = Diagnostic::new(at, message);
                d.help = help;
                self.diags.push(d);
                None
            }
        }
    }

    /// `s` if it is finite: constants must be, and so must symbolic expressions at the nominal
    /// values when every parameter in them has one.
    fn finite(&mut self, s: Scalar, span: Range<usize>) -> Option<Scalar> {
        if !s.is_symbolic() {
            let v = s.eval(&|_| f64::NAN);
            if !v.is_finite() {
                self.err_help(
                    span,
                    format!("this expression evaluates to {v}, which is not a finite number"),
                    "check square roots of negative numbers and divisions by zero",
                );
                return None;
            }
        } else if let Some(v) = self.nominal_eval(&s) {
            if !v.is_finite() {
                self.err_help(
                    span,
                    format!("this expression is {v} at the nominal parameter values"),
                    "check the nominal values of the parameters it uses",
                );
                return None;
            }
        }
        Some(s)
    }

    fn float(&mut self, x: f64, span: Range<usize>) -> Option<Scalar> {
        let src = self.text.get(span.clone()).unwrap_or("").trim().to_string();
        if !x.is_finite() {
            self.err_help(
                span,
                format!("`{src}` is not a finite number"),
                "model values must be finite numbers",
            );
            return None;
        }
        Some(Scalar::Num(
            Number::parse_decimal(&src)
                .filter(|n| (n.to_f64() - x).abs() <= 1e-15 * x.abs())
                .unwrap_or(Number::Float(x)),
        ))
    }

    /// A scalar field's value; `None` when it is invalid (the problem is reported).
    fn value(&mut self, s: &SScalar) -> Option<Scalar> {
        let span = s.span();
        match s.get_ref() {
            file::Scalar::Int(i) => Some(Scalar::int(*i)),
            file::Scalar::Float(x) => self.float(*x, span),
            file::Scalar::Expr(e) => self.expr(e, span),
        }
    }

    /// A scalar field's value, zero when invalid (for fields that need no further check).
    fn scalar(&mut self, s: &SScalar) -> Scalar {
        self.value(s).unwrap_or_else(Scalar::zero)
    }

    /// A 3-vector; `None` when it is invalid (every problem is reported).
    fn vec3(&mut self, v: &Spanned<Vec<SScalar>>, what: &str) -> Option<[Scalar; 3]> {
        let items = v.get_ref();
        if items.len() != 3 {
            self.err_help(
                v.span(),
                format!(
                    "`{what}` must have exactly 3 components, found {}",
                    items.len()
                ),
                "write `[x, y, z]`",
            );
            return None;
        }
        let (x, y, z) = (
            self.value(&items[0]),
            self.value(&items[1]),
            self.value(&items[2]),
        );
        Some([x?, y?, z?])
    }

    /// The value of `s` at the nominal parameter values; `None` if some parameter in it has no
    /// (finite) nominal value.
    fn nominal_eval(&self, s: &Scalar) -> Option<f64> {
        let missing = std::cell::Cell::new(false);
        let v = s.eval(&|i| match self.symbols[i].nominal {
            Some(x) if x.is_finite() => x,
            _ => {
                missing.set(true);
                f64::NAN
            }
        });
        (!missing.get()).then_some(v)
    }

    /// The finite nominal value of `s`, if it has one.
    fn nominal(&self, s: &Scalar) -> Option<f64> {
        self.nominal_eval(s).filter(|v| v.is_finite())
    }

    /// A value for a message: `-2`, or `-2 at the nominal parameter values` for expressions of
    /// symbolic parameters.
    fn shown(s: &Scalar, v: f64) -> String {
        if s.is_symbolic() {
            format!("{v} at the nominal parameter values")
        } else {
            format!("{v}")
        }
    }

    /// Adds "check the nominal values" to a diagnostic about the value of a symbolic expression.
    fn nominal_help(d: Diagnostic, s: &Scalar) -> Diagnostic {
        if s.is_symbolic() {
            d.with_help("the check uses the `nominal` values of the parameters in the expression")
        } else {
            d
        }
    }

    /// An optional field that must be non-negative (or positive) where its value is known.
    fn checked(
        &mut self,
        x: &Option<SScalar>,
        what: impl Fn() -> String,
        positive: bool,
    ) -> Option<Scalar> {
        let s = x.as_ref()?;
        let v = self.value(s)?;
        if let Some(val) = self.nominal(&v) {
            if val < 0.0 || (positive && val == 0.0) {
                let need = if positive { "positive" } else { "non-negative" };
                let msg = format!("{} must be {need} (found {})", what(), Self::shown(&v, val));
                self.diags
                    .push(Self::nominal_help(Diagnostic::new(s.span(), msg), &v));
            }
        }
        Some(v)
    }

    fn joint(
        &mut self,
        j: &Spanned<file::JointSpec>,
        seen: &mut HashMap<String, Range<usize>>,
    ) -> Joint {
        let js = j.get_ref();
        let name = js.name.get_ref().clone();
        if let Some(problem) = name_problem(&name) {
            self.err_help(js.name.span(), format!("joint name `{name}` {problem}"), "joint names become coordinate names in generated code: use letters, digits and `_`, starting with a letter");
        }
        if let Some(first) = seen.get(&name) {
            let line = self.line_of(first.start);
            self.err(
                js.name.span(),
                format!("duplicate joint name `{name}` (already used on line {line})"),
            );
        } else {
            seen.insert(name.clone(), js.name.span());
        }
        let kind = match js.kind.get_ref().as_str() {
            "revolute" | "continuous" => JointKind::Revolute,
            "prismatic" => JointKind::Prismatic,
            other => {
                let help = if other == "fixed" {
                    "a fixed joint is not a chain joint: add its link's mass properties to the parent link (`robodyn import` does this for URDFs)"
                } else {
                    "supported types: \"revolute\", \"continuous\" (same as revolute), \"prismatic\""
                };
                self.err_help(
                    js.kind.span(),
                    format!("unknown joint type `{other}`"),
                    help,
                );
                JointKind::Revolute
            }
        };
        let given: Vec<(&str, Range<usize>)> = [
            ("dh", js.dh.as_ref().map(|d| d.span())),
            ("mdh", js.mdh.as_ref().map(|d| d.span())),
            ("origin", js.origin.as_ref().map(|d| d.span())),
        ]
        .into_iter()
        .filter_map(|(k, s)| s.map(|s| (k, s)))
        .collect();
        const GEOMETRY_HELP: &str = "`dh = { a, alpha, d, theta }` (standard DH), `mdh = { a, alpha, d, theta }` (modified DH), or `origin = { xyz, rpy }` with `axis` (URDF style)";
        match given.as_slice() {
            [] => self.err_help(
                js.name.span(),
                format!("joint `{name}` has no geometry: give one of `dh`, `mdh` or `origin`"),
                GEOMETRY_HELP,
            ),
            [_] => {}
            [first, rest @ ..] => {
                let names: Vec<String> = rest.iter().map(|(k, _)| format!("`{k}`")).collect();
                self.err_help(
                    rest[0].1.clone(),
                    format!(
                        "joint `{name}` gives `{}` and {}: give exactly one geometry",
                        first.0,
                        names.join(" and ")
                    ),
                    GEOMETRY_HELP,
                );
            }
        }
        if let (Some(ax), None) = (&js.axis, &js.origin) {
            self.err_help(
                ax.span(),
                format!("joint `{name}`: `axis` is only meaningful with `origin`"),
                "DH joints always move about (or along) their z axis: remove `axis`, or place the joint with `origin = { xyz, rpy }`",
            );
        }
        let geometry = self.geometry(js, &name);

        let link = self.link(&js.link, &name);

        let motor = js.motor.as_ref().map(|m| {
            let ms = m.get_ref();
            let of = |what: &'static str| {
                let name = name.clone();
                move || format!("motor {what} of joint `{name}`")
            };
            let mass = self.checked(&ms.mass, of("mass"), false);
            let inertia = self.checked(&ms.inertia, of("inertia"), false);
            let transverse = self.checked(&ms.transverse_inertia, of("transverse inertia"), false);
            let ratio = self.checked(&ms.ratio, of("ratio"), true);
            Motor {
                mass: mass.unwrap_or_else(Scalar::zero),
                inertia: inertia.unwrap_or_else(Scalar::zero),
                transverse: transverse.unwrap_or_else(Scalar::zero),
                ratio: ratio.unwrap_or_else(|| Scalar::int(1)),
            }
        });
        let stiffness = js.stiffness.as_ref().map(|s| {
            let v = self.value(s);
            if let Some(k) = v.as_ref().and_then(|v| self.nominal(v)) {
                if k <= 0.0 {
                    let shown = Self::shown(v.as_ref().unwrap_or(&Scalar::zero()), k);
                    self.err_help(
                        s.span(),
                        format!("stiffness of joint `{name}` must be positive (found {shown})"),
                        "remove `stiffness` to make the joint rigid",
                    );
                }
            }
            v.unwrap_or_else(Scalar::zero)
        });
        if let (Some(s), None) = (&js.stiffness, &js.motor) {
            self.err_help(
                s.span(),
                format!("elastic joint `{name}` has no motor"),
                "the motor angle of an elastic joint is a coordinate of its own: add `motor = { inertia = ... }` (or a [joints.motor] table), or remove `stiffness` to make the joint rigid",
            );
        }
        let friction = match &js.friction {
            Some(f) => {
                let f = f.get_ref();
                let of = |what: &'static str| {
                    let name = name.clone();
                    move || format!("{what} friction of joint `{name}`")
                };
                Friction {
                    viscous: self.checked(&f.viscous, of("viscous"), false),
                    coulomb: self.checked(&f.coulomb, of("Coulomb"), false),
                }
            }
            None => Friction::default(),
        };
        let limits = match &js.limits {
            Some(l) => self.limits(l.get_ref(), &name),
            None => Limits::default(),
        };
        if let (Some(lo), Some(hi)) = (limits.lower, limits.upper) {
            if lo > hi {
                let span = js.limits.as_ref().map(|s| s.span()).unwrap_or(0..0);
                self.err(
                    span,
                    format!("joint `{name}`: lower limit {lo} is above upper limit {hi}"),
                );
            }
        }
        Joint {
            name,
            parent: None,
            kind,
            geometry,
            link,
            motor,
            stiffness,
            friction,
            limits,
        }
    }

    /// Mass properties of a link (`what` names its owner in messages: "joint `q1`", "the base").
    fn link(&mut self, spec: &Spanned<file::LinkSpec>, name: &str) -> Link {
        let what = if name == "base" {
            "the base".to_string()
        } else {
            format!("joint `{name}`")
        };
        let ls = spec.get_ref();
        let mass = match &ls.mass {
            Some(m) => {
                let v = self.value(m);
                if let Some(x) = v.as_ref().and_then(|v| self.nominal(v).map(|x| (v, x))) {
                    if x.1 < 0.0 {
                        let msg = if name == "base" {
                            format!("mass of the base is negative ({})", Self::shown(x.0, x.1))
                        } else {
                            format!(
                                "mass of link `{name}` is negative ({})",
                                Self::shown(x.0, x.1)
                            )
                        };
                        self.diags
                            .push(Self::nominal_help(Diagnostic::new(m.span(), msg), x.0));
                    }
                }
                v.unwrap_or_else(Scalar::zero)
            }
            None => {
                self.err_help(
                    spec.span(),
                    format!("link of {what} has no `mass`"),
                    "add `mass = ...` (0 for a massless link)",
                );
                Scalar::zero()
            }
        };
        let com = ls
            .com
            .as_ref()
            .and_then(|v| self.vec3(v, "com"))
            .unwrap_or_else(zero3);
        let inertia = match &ls.inertia {
            Some(i) => self.inertia(i, name),
            None => std::array::from_fn(|_| Scalar::zero()),
        };

        Link { mass, com, inertia }
    }

    fn geometry(&mut self, js: &file::JointSpec, name: &str) -> Geometry {
        if let Some(dh) = js.dh.as_ref().or(js.mdh.as_ref()) {
            let d = dh.get_ref();
            let (a, alpha, dd, theta) = (
                self.scalar(&d.a),
                self.scalar(&d.alpha),
                self.scalar(&d.d),
                self.scalar(&d.theta),
            );
            return if js.dh.is_some() {
                Geometry::Dh {
                    a,
                    alpha,
                    d: dd,
                    theta,
                }
            } else {
                Geometry::Mdh {
                    a,
                    alpha,
                    d: dd,
                    theta,
                }
            };
        }
        let Some(o) = &js.origin else {
            return Geometry::Dh {
                a: Scalar::zero(),
                alpha: Scalar::zero(),
                d: Scalar::zero(),
                theta: Scalar::zero(),
            };
        };
        let xyz = o
            .get_ref()
            .xyz
            .as_ref()
            .and_then(|v| self.vec3(v, "xyz"))
            .unwrap_or_else(zero3);
        let rpy = o
            .get_ref()
            .rpy
            .as_ref()
            .and_then(|v| self.vec3(v, "rpy"))
            .unwrap_or_else(zero3);
        let axis = match &js.axis {
            None => [0.0, 0.0, 1.0],
            Some(ax) => match self.vec3(ax, "axis") {
                None => [0.0, 0.0, 1.0],
                Some(v) if v.iter().any(Scalar::is_symbolic) => {
                    self.err(
                        ax.span(),
                        format!("the axis of joint `{name}` must be numeric (symbolic axes are not supported)"),
                    );
                    [0.0, 0.0, 1.0]
                }
                Some(v) => {
                    let [x, y, z] = v.map(|s| s.eval(&|_| f64::NAN));
                    let n = (x * x + y * y + z * z).sqrt();
                    if n < 1e-12 {
                        self.err_help(
                            ax.span(),
                            format!("the axis of joint `{name}` is the zero vector"),
                            "give the direction of the joint axis in the joint frame, such as `[0, 0, 1]`",
                        );
                        [0.0, 0.0, 1.0]
                    } else {
                        [x / n, y / n, z / n]
                    }
                }
            },
        };
        Geometry::Origin { xyz, rpy, axis }
    }

    fn inertia(&mut self, i: &Spanned<file::InertiaSpec>, name: &str) -> [Scalar; 6] {
        let t = i.get_ref();
        let parts = [&t.ixx, &t.iyy, &t.izz, &t.ixy, &t.ixz, &t.iyz];
        let vals: Vec<Option<Scalar>> = parts
            .iter()
            .map(|x| match x {
                Some(s) => self.value(s),
                None => Some(Scalar::zero()),
            })
            .collect();
        let nominal: Option<Vec<f64>> = vals
            .iter()
            .map(|v| v.as_ref().and_then(|v| self.nominal(v)))
            .collect();
        if let Some(v) = nominal {
            if let Some(why) = inertia_problem(&v) {
                let at = if vals.iter().flatten().any(Scalar::is_symbolic) {
                    " at the nominal parameter values"
                } else {
                    ""
                };
                self.err_help(
                    i.span(),
                    format!("inertia of link `{name}` is not physically valid{at}: {why}"),
                    "give the tensor about the centre of mass, in the link frame, with ixy = -∫xy dm; it must be positive semi-definite",
                );
            }
        }
        let mut it = vals.into_iter().map(|v| v.unwrap_or_else(Scalar::zero));
        std::array::from_fn(|_| it.next().unwrap_or_else(Scalar::zero))
    }

    fn limits(&mut self, l: &file::LimitsSpec, name: &str) -> Limits {
        let num = |s: &mut Self, x: &Option<SScalar>, what: &str, positive: bool| {
            let spec = x.as_ref()?;
            let v = s.value(spec)?;
            let Some(r) = s.nominal(&v) else {
                s.err_help(
                    spec.span(),
                    format!("the {what} limit of joint `{name}` must evaluate to a number"),
                    "limits are numbers: write the number, or use parameters with a `nominal` value",
                );
                return None;
            };
            if positive && r <= 0.0 {
                s.err(
                    spec.span(),
                    format!("the {what} limit of joint `{name}` must be positive (found {r})"),
                );
            }
            Some(r)
        };
        Limits {
            lower: num(self, &l.lower, "lower", false),
            upper: num(self, &l.upper, "upper", false),
            velocity: num(self, &l.velocity, "velocity", true),
            acceleration: num(self, &l.acceleration, "acceleration", true),
            effort: num(self, &l.effort, "effort", true),
        }
    }
}

/// True for a snake_case identifier (no uppercase letters).
/// The first of `known` within a few edits of `name` (the "did you mean" of the messages).
fn closest<'a>(name: &str, mut known: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    known.find(|k| edit_distance(k, name) <= 1 + name.len() / 4)
}

/// When joint `j` names the later joint `i` as its parent: the names along the parents from `i`
/// back to `j` (starting `j -> i -> …`) if they lead back to `j` (a cycle), `None` if they end
/// at the base. `named[k]` is joint `k`'s `parent` key (omitted: the previous joint).
fn cycle_back(
    names: &[String],
    named: &[Option<&Spanned<String>>],
    j: usize,
    i: usize,
) -> Option<Vec<String>> {
    let mut path = vec![names[j].clone(), names[i].clone()];
    let mut k = i;
    for _ in 0..names.len() {
        if k == j {
            return Some(path);
        }
        k = match named[k] {
            Some(n) if n.get_ref() == "base" => return None,
            Some(n) => names.iter().position(|x| x == n.get_ref())?,
            None => k.checked_sub(1)?,
        };
        path.push(names[k].clone());
    }
    None
}

fn is_snake_case(s: &str) -> bool {
    is_identifier(s) && !s.chars().any(|c| c.is_ascii_uppercase())
}

/// Levenshtein distance, for "did you mean" suggestions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

fn zero3() -> [Scalar; 3] {
    [Scalar::zero(), Scalar::zero(), Scalar::zero()]
}

/// Why a tensor `[xx, yy, zz, xy, xz, yz]` is not a physical inertia, if it is not: it must be
/// positive semi-definite, i.e. every principal minor is non-negative (with a relative tolerance
/// of 1e-9 of the largest diagonal entry).
pub fn inertia_problem(v: &[f64]) -> Option<String> {
    let (xx, yy, zz, xy, xz, yz) = (v[0], v[1], v[2], v[3], v[4], v[5]);
    let scale = xx.abs().max(yy.abs()).max(zz.abs()).max(1e-300);
    let tol = 1e-9 * scale;
    for (name, d) in [("ixx", xx), ("iyy", yy), ("izz", zz)] {
        if d < -tol {
            return Some(format!("{name} = {d} is negative"));
        }
    }
    let minors = [
        ("ixx·iyy − ixy²", xx * yy - xy * xy),
        ("ixx·izz − ixz²", xx * zz - xz * xz),
        ("iyy·izz − iyz²", yy * zz - yz * yz),
    ];
    for (what, m) in minors {
        if m < -tol * scale {
            return Some(format!(
                "{what} = {m:.3e} is negative, so the tensor is not positive semi-definite"
            ));
        }
    }
    let det = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
    if det < -tol * scale * scale {
        return Some(format!(
            "its determinant {det:.3e} is negative, so the tensor is not positive semi-definite"
        ));
    }
    None
}
