//! Turns a model file's text into a validated [`Robot`]: parses the TOML against the schema of
//! [`super::file`], resolves parameters (symbolic, numeric, derived) and expression strings, and
//! checks the physics (masses, inertia tensors, stiffness, ratios) with nominal values where it can.
//! Every problem found is collected; the error lists them all with file, line and column.

use super::diagnostics::{Diagnostic, ModelError};
use super::file::{self, ModelFile, ParamSpec, SScalar};
use super::robot::{
    Frame, Friction, Geometry, Joint, JointKind, Limits, Link, Motor, Robot, Symbol,
};
use super::scalar::{self, Scalar};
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
            let span = e.span().unwrap_or(0..0);
            let msg = e.message().trim().to_string();
            let help = if msg.contains("unknown field") {
                Some("check the spelling against docs/model-format.md".to_string())
            } else {
                None
            };
            let mut d = Diagnostic::new(span, msg);
            d.help = help;
            return Err(ModelError::invalid(path, text, vec![d]));
        }
    };
    let mut r = Resolver {
        text,
        diags: Vec::new(),
        params: HashMap::new(),
        symbols: Vec::new(),
        derived_stack: Vec::new(),
        raw_params: HashMap::new(),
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
}

const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
];
const RESERVED: &[&str] = &["pi", "sin", "cos", "sqrt"];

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

    fn robot(&mut self, raw: &ModelFile, path: &str, default_name: &str) -> Robot {
        // parameters
        for (name, spec) in &raw.parameters {
            let span = spec.span();
            if !is_identifier(name) || RESERVED.contains(&name.as_str()) {
                self.err_help(span.clone(), format!("parameter name `{name}` is not a valid identifier"), "use letters, digits and `_`, starting with a letter; `pi`, `sin`, `cos`, `sqrt` are reserved");
                continue;
            }
            match spec.get_ref() {
                ParamSpec::Symbol(s) => {
                    if let Some(v) = s.nominal {
                        if !v.is_finite() {
                            self.err(
                                span.clone(),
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
                ParamSpec::Float(x) => {
                    let s = self.float(*x, span.clone());
                    self.params.insert(name.clone(), Param::Value(s));
                }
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

        let name = match &raw.model.name {
            Some(n) => {
                if !is_identifier(n.get_ref())
                    || n.get_ref().chars().any(|c| c.is_ascii_uppercase())
                {
                    self.err_help(
                        n.span(),
                        format!(
                            "model name `{}` is not a snake_case identifier",
                            n.get_ref()
                        ),
                        "use lowercase letters, digits and `_`",
                    );
                }
                n.get_ref().clone()
            }
            None => {
                if !is_identifier(default_name)
                    || default_name.chars().any(|c| c.is_ascii_uppercase())
                {
                    self.err_help(0..0, format!("the file name `{default_name}` is not a snake_case identifier and the file has no `[model] name`"), "add `[model]` with `name = \"my_robot\"`");
                }
                default_name.to_string()
            }
        };

        let gravity = match &raw.model.gravity {
            Some(g) => self.vec3(g, "gravity"),
            None => [Scalar::zero(), Scalar::zero(), Scalar::zero()],
        };

        let mut joints = Vec::new();
        let mut seen: HashSet<String> = HashSet::new();
        for j in &raw.joints {
            if let Some(joint) = self.joint(j, &mut seen) {
                joints.push(joint);
            }
        }
        if raw.joints.is_empty() {
            self.err_help(
                0..0,
                "the model has no joints",
                "add at least one `[[joints]]` table",
            );
        }
        // motor coordinate names must not collide with joint names
        for j in &joints {
            if j.stiffness.is_some() {
                let m = super::robot::motor_name(&j.name);
                if seen.contains(&m) {
                    let span = raw
                        .joints
                        .iter()
                        .find(|r| *r.get_ref().name.get_ref() == j.name)
                        .map(|r| r.get_ref().name.span())
                        .unwrap_or(0..0);
                    self.err(span, format!("the motor coordinate of elastic joint `{}` would be named `{m}`, which is already a joint name", j.name));
                }
            }
        }

        let mut frames = Vec::new();
        let mut frame_names: HashSet<String> = HashSet::new();
        for f in &raw.frames {
            let fr = f.get_ref();
            let fname = fr.name.get_ref();
            if !is_identifier(fname) {
                self.err(
                    fr.name.span(),
                    format!("frame name `{fname}` is not a valid identifier"),
                );
            }
            if !frame_names.insert(fname.clone()) {
                self.err(fr.name.span(), format!("duplicate frame name `{fname}`"));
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
                            format!("joints are: {}", names.join(", ")),
                        );
                        None
                    }
                }
            };
            let xyz = fr
                .xyz
                .as_ref()
                .map(|v| self.vec3(v, "xyz"))
                .unwrap_or_else(zero3);
            let rpy = fr
                .rpy
                .as_ref()
                .map(|v| self.vec3(v, "rpy"))
                .unwrap_or_else(zero3);
            frames.push(Frame {
                name: fname.clone(),
                parent,
                xyz,
                rpy,
            });
        }

        Robot {
            name,
            path: path.to_string(),
            description: raw.model.description.clone(),
            source: raw.model.source.clone(),
            symbols: self.symbols.clone(),
            gravity,
            simplified_rotors: raw.model.simplified_rotors.unwrap_or(false),
            joints,
            frames,
        }
    }

    fn derived(&mut self, name: &str) -> Option<Scalar> {
        if let Some(Param::Value(v)) = self.params.get(name) {
            return Some(v.clone());
        }
        let (text, span) = self.raw_params.get(name)?.clone();
        if self.derived_stack.iter().any(|n| n == name) {
            let cycle = format!("{} -> {name}", self.derived_stack.join(" -> "));
            self.err(
                span,
                format!("parameter `{name}` is defined in terms of itself ({cycle})"),
            );
            return None;
        }
        self.derived_stack.push(name.to_string());
        let s = self.expr(&text, span);
        self.derived_stack.pop();
        let s = s?;
        self.params
            .insert(name.to_string(), Param::Value(s.clone()));
        Some(s)
    }

    fn lookup(&mut self, name: &str) -> Result<Scalar, String> {
        match self.params.get(name).cloned() {
            Some(Param::Symbol(i)) => Ok(Scalar::Param(i)),
            Some(Param::Value(v)) => Ok(v),
            None if self.raw_params.contains_key(name) => {
                if self.derived_stack.iter().any(|n| n == name) {
                    Err(format!("parameter `{name}` is defined in terms of itself"))
                } else {
                    self.derived(name)
                        .ok_or_else(|| format!("parameter `{name}` has an invalid definition"))
                }
            }
            None => Err(format!("unknown parameter `{name}`")),
        }
    }

    fn expr(&mut self, text: &str, span: Range<usize>) -> Option<Scalar> {
        // First pass: collect the identifiers; then resolve each (derived parameters recursively);
        // second pass: parse with the answers.
        let mut names: Vec<String> = Vec::new();
        let _ = scalar::parse(text, &mut |n| {
            names.push(n.to_string());
            Ok(Scalar::zero())
        });
        let mut answers: HashMap<String, Result<Scalar, String>> = HashMap::new();
        for n in names {
            if let std::collections::hash_map::Entry::Vacant(e) = answers.entry(n.clone()) {
                e.insert(self.lookup(&n));
            }
        }
        let parsed = scalar::parse(text, &mut |n| {
            answers
                .get(n)
                .cloned()
                .unwrap_or_else(|| Err(format!("unknown parameter `{n}`")))
        });
        match parsed {
            Ok(s) => Some(s),
            Err((off, msg)) => {
                // offset inside the string: the value span starts at the opening quote.
                let start = (span.start + 1 + off).min(span.end);
                let help = if msg.starts_with("unknown parameter") {
                    let mut names: Vec<&String> =
                        self.params.keys().chain(self.raw_params.keys()).collect();
                    names.sort();
                    names.dedup();
                    Some(format!(
                        "define it under [parameters]; known: {}",
                        names
                            .iter()
                            .map(|s| s.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                } else {
                    None
                };
                let mut d = Diagnostic::new(start..start + 1, msg);
                d.help = help;
                self.diags.push(d);
                None
            }
        }
    }

    fn float(&mut self, x: f64, span: Range<usize>) -> Scalar {
        if !x.is_finite() {
            self.err(span, format!("{x} is not a finite number"));
            return Scalar::zero();
        }
        let src = self.text.get(span.clone()).unwrap_or("");
        Scalar::Num(
            Number::parse_decimal(src)
                .filter(|n| (n.to_f64() - x).abs() <= 1e-15 * x.abs())
                .unwrap_or(Number::Float(x)),
        )
    }

    fn scalar(&mut self, s: &SScalar) -> Scalar {
        let span = s.span();
        match s.get_ref() {
            file::Scalar::Int(i) => Scalar::int(*i),
            file::Scalar::Float(x) => self.float(*x, span),
            file::Scalar::Expr(e) => self.expr(e, span).unwrap_or_else(Scalar::zero),
        }
    }

    fn vec3(&mut self, v: &Spanned<Vec<SScalar>>, what: &str) -> [Scalar; 3] {
        if v.get_ref().len() != 3 {
            self.err(
                v.span(),
                format!(
                    "`{what}` must have exactly 3 components, found {}",
                    v.get_ref().len()
                ),
            );
            return zero3();
        }
        let items = v.get_ref();
        [
            self.scalar(&items[0]),
            self.scalar(&items[1]),
            self.scalar(&items[2]),
        ]
    }

    /// The nominal value of a scalar, if every symbol in it has one.
    fn nominal(&self, s: &Scalar) -> Option<f64> {
        let v = s.eval(&|i| self.symbols[i].nominal.unwrap_or(f64::NAN));
        v.is_finite().then_some(v)
    }

    fn opt(&mut self, s: &Option<SScalar>) -> Option<(Scalar, Range<usize>)> {
        s.as_ref().map(|x| (self.scalar(x), x.span()))
    }

    fn joint(&mut self, j: &Spanned<file::JointSpec>, seen: &mut HashSet<String>) -> Option<Joint> {
        let js = j.get_ref();
        let name = js.name.get_ref().clone();
        if !is_identifier(&name) {
            self.err_help(js.name.span(), format!("joint name `{name}` is not a valid identifier"), "joint names become coordinate names in generated code: use letters, digits and `_`");
        }
        if !seen.insert(name.clone()) {
            self.err(js.name.span(), format!("duplicate joint name `{name}`"));
        }
        let kind = match js.kind.get_ref().as_str() {
            "revolute" | "continuous" => JointKind::Revolute,
            "prismatic" => JointKind::Prismatic,
            other => {
                self.err_help(js.kind.span(), format!("unknown joint type `{other}`"), "supported types: \"revolute\", \"continuous\" (same as revolute), \"prismatic\"");
                JointKind::Revolute
            }
        };
        let given = [js.dh.is_some(), js.mdh.is_some(), js.origin.is_some()]
            .iter()
            .filter(|&&b| b)
            .count();
        if given != 1 {
            self.err_help(j.span().start..j.span().start + 1, format!("joint `{name}` must give exactly one of `dh`, `mdh` or `origin` (found {given})"), "dh = { a, alpha, d, theta } for standard DH, mdh = {...} for modified DH, or origin = { xyz, rpy } with axis");
        }
        if js.axis.is_some() && js.origin.is_none() {
            let span = js.axis.as_ref().map(|a| a.span()).unwrap_or(0..0);
            self.err_help(
                span,
                "`axis` is only meaningful with `origin`",
                "DH joints always move about (or along) their z axis",
            );
        }
        let geometry = if let Some(dh) = js.dh.as_ref().or(js.mdh.as_ref()) {
            let d = dh.get_ref();
            let (a, alpha, dd, theta) = (
                self.scalar(&d.a),
                self.scalar(&d.alpha),
                self.scalar(&d.d),
                self.scalar(&d.theta),
            );
            if js.dh.is_some() {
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
            }
        } else if let Some(o) = &js.origin {
            let xyz = o
                .get_ref()
                .xyz
                .as_ref()
                .map(|v| self.vec3(v, "xyz"))
                .unwrap_or_else(zero3);
            let rpy = o
                .get_ref()
                .rpy
                .as_ref()
                .map(|v| self.vec3(v, "rpy"))
                .unwrap_or_else(zero3);
            let axis = match &js.axis {
                None => [0.0, 0.0, 1.0],
                Some(ax) => {
                    let v = self.vec3(ax, "axis");
                    let vals: Vec<Option<f64>> = v
                        .iter()
                        .map(|s| {
                            if s.is_symbolic() {
                                None
                            } else {
                                Some(s.eval(&|_| f64::NAN))
                            }
                        })
                        .collect();
                    match (vals[0], vals[1], vals[2]) {
                        (Some(x), Some(y), Some(z)) => {
                            let n = (x * x + y * y + z * z).sqrt();
                            if n < 1e-12 || !n.is_finite() {
                                self.err(ax.span(), "joint axis must be a non-zero vector");
                                [0.0, 0.0, 1.0]
                            } else {
                                [x / n, y / n, z / n]
                            }
                        }
                        _ => {
                            self.err(
                                ax.span(),
                                "joint axis must be numeric (symbolic axes are not supported)",
                            );
                            [0.0, 0.0, 1.0]
                        }
                    }
                }
            };
            Geometry::Origin { xyz, rpy, axis }
        } else {
            Geometry::Dh {
                a: Scalar::zero(),
                alpha: Scalar::zero(),
                d: Scalar::zero(),
                theta: Scalar::zero(),
            }
        };

        let ls = js.link.get_ref();
        let mass = match &ls.mass {
            Some(m) => {
                let v = self.scalar(m);
                if let Some(x) = self.nominal(&v) {
                    if x < 0.0 {
                        self.err(m.span(), format!("mass of link `{name}` is negative ({x})"));
                    }
                }
                v
            }
            None => {
                self.err_help(
                    js.link.span(),
                    format!("link of joint `{name}` has no `mass`"),
                    "add `mass = ...` (0 for a massless link)",
                );
                Scalar::zero()
            }
        };
        let com = ls
            .com
            .as_ref()
            .map(|v| self.vec3(v, "com"))
            .unwrap_or_else(zero3);
        let inertia = match &ls.inertia {
            Some(i) => {
                let t = i.get_ref();
                let f = |s: &mut Self, x: &Option<SScalar>| {
                    s.opt(x).map(|p| p.0).unwrap_or_else(Scalar::zero)
                };
                let ine = [
                    f(self, &t.ixx),
                    f(self, &t.iyy),
                    f(self, &t.izz),
                    f(self, &t.ixy),
                    f(self, &t.ixz),
                    f(self, &t.iyz),
                ];
                let vals: Vec<Option<f64>> = ine.iter().map(|s| self.nominal(s)).collect();
                if vals.iter().all(|v| v.is_some()) {
                    let v: Vec<f64> = vals.into_iter().flatten().collect();
                    if let Some(why) = inertia_problem(&v) {
                        self.err_help(i.span(), format!("inertia of link `{name}` is not physically valid: {why}"), "give the tensor about the centre of mass; it must be positive semi-definite");
                    }
                }
                ine
            }
            None => [
                Scalar::zero(),
                Scalar::zero(),
                Scalar::zero(),
                Scalar::zero(),
                Scalar::zero(),
                Scalar::zero(),
            ],
        };

        let motor = js.motor.as_ref().map(|m| {
            let ms = m.get_ref();
            let get = |s: &mut Self,
                       x: &Option<SScalar>,
                       what: &str,
                       default: Scalar,
                       positive: bool|
             -> Scalar {
                match s.opt(x) {
                    Some((v, span)) => {
                        if let Some(val) = s.nominal(&v) {
                            if val < 0.0 || (positive && val == 0.0) {
                                s.err(
                                    span,
                                    format!(
                                        "motor {what} of joint `{name}` must be {} (found {val})",
                                        if positive { "positive" } else { "non-negative" }
                                    ),
                                );
                            }
                        }
                        v
                    }
                    None => default,
                }
            };
            Motor {
                mass: get(self, &ms.mass, "mass", Scalar::zero(), false),
                inertia: get(self, &ms.inertia, "inertia", Scalar::zero(), false),
                transverse: get(
                    self,
                    &ms.transverse_inertia,
                    "transverse inertia",
                    Scalar::zero(),
                    false,
                ),
                ratio: get(self, &ms.ratio, "ratio", Scalar::int(1), true),
            }
        });
        let stiffness = self.opt(&js.stiffness).map(|(v, span)| {
            if let Some(k) = self.nominal(&v) {
                if k <= 0.0 {
                    self.err(
                        span,
                        format!("stiffness of joint `{name}` must be positive (found {k})"),
                    );
                }
            }
            v
        });
        if stiffness.is_some() && js.motor.is_none() {
            let span = js.stiffness.as_ref().map(|s| s.span()).unwrap_or(0..0);
            self.err_help(
                span,
                format!("elastic joint `{name}` has no motor"),
                "add [joints.motor] with the rotor's mass and inertia",
            );
        }
        let friction = match &js.friction {
            Some(f) => Friction {
                viscous: self.opt(&f.get_ref().viscous).map(|p| p.0),
                coulomb: self.opt(&f.get_ref().coulomb).map(|p| p.0),
            },
            None => Friction::default(),
        };
        let limits = match &js.limits {
            Some(l) => {
                let l = l.get_ref();
                let num = |s: &mut Self, x: &Option<SScalar>| -> Option<f64> {
                    let (v, span) = s.opt(x)?;
                    let r = s.nominal(&v);
                    if r.is_none() {
                        s.err(span, "limits must evaluate to numbers (numeric, or parameters with nominal values)");
                    }
                    r
                };
                Limits {
                    lower: num(self, &l.lower),
                    upper: num(self, &l.upper),
                    velocity: num(self, &l.velocity),
                    acceleration: num(self, &l.acceleration),
                    effort: num(self, &l.effort),
                }
            }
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
        Some(Joint {
            name,
            kind,
            geometry,
            link: Link { mass, com, inertia },
            motor,
            stiffness,
            friction,
            limits,
        })
    }
}

fn zero3() -> [Scalar; 3] {
    [Scalar::zero(), Scalar::zero(), Scalar::zero()]
}

/// Why a tensor `[xx, yy, zz, xy, xz, yz]` is not a physical inertia, if it is not.
pub fn inertia_problem(v: &[f64]) -> Option<String> {
    let (xx, yy, zz, xy, xz, yz) = (v[0], v[1], v[2], v[3], v[4], v[5]);
    let scale = xx.abs().max(yy.abs()).max(zz.abs()).max(1e-300);
    let tol = 1e-9 * scale;
    if xx < -tol || yy < -tol || zz < -tol {
        return Some(format!(
            "a diagonal entry is negative (ixx = {xx}, iyy = {yy}, izz = {zz})"
        ));
    }
    let m2 = [xx * yy - xy * xy, xx * zz - xz * xz, yy * zz - yz * yz];
    let det = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
    if m2.iter().any(|&m| m < -tol * scale) || det < -tol * scale * scale {
        return Some("it is not positive semi-definite".to_string());
    }
    None
}
