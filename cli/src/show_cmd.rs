//! `robodyn show MODEL [--format text|latex] [--stats]`: the model for people — coordinates,
//! parameters, the minimal coefficients with their closed forms, `M(q)` and `Y_M(q, q̈)` written
//! with those coefficients, the way a textbook solution does; `--stats` adds operation counts of
//! every generated function.

use crate::model_arg;
use robodyn_codegen::derivation::{CoefficientSet, Derivation};
use robodyn_codegen::emit::stats;
use robodyn_codegen::expr::poly;
use robodyn_codegen::expr::print::{Style, render};
use robodyn_codegen::expr::{Arena, Id, Var};

/// Output format.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Format {
    /// Plain text.
    #[default]
    Text,
    /// LaTeX (a body to paste into a document: `aligned` environments).
    Latex,
}

/// Arguments of `robodyn show`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  robodyn show models/planar_2r_elastic.toml\n  robodyn show models/planar_2r_elastic.toml --format latex\n  robodyn show models/panda.toml --stats"
)]
pub struct ShowArgs {
    /// Model file (`default` for the bundled seed model).
    pub model: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Print operation counts (multiplications, additions, sin/cos) of every generated function.
    #[arg(long)]
    pub stats: bool,
    /// Show the reduced model with these coordinates held fixed (comma-separated names).
    #[arg(long, value_delimiter = ',')]
    pub fix: Vec<String>,
}

impl ShowArgs {
    /// What `robodyn` without a subcommand shows.
    pub fn default_model() -> Self {
        ShowArgs {
            model: "default".into(),
            format: Format::Text,
            stats: false,
            fix: Vec::new(),
        }
    }
}

/// Largest expansion printed as a formula.
const TERM_BUDGET: usize = 48;

struct Printer {
    /// The model's coordinate names.
    names: Vec<String>,
    style: Style,
    /// Coordinate `i` of the printed expressions is coordinate `coords[i]` of the model.
    coords: Vec<usize>,
    /// Parameter names (a reduced model appends the fixed coordinates).
    params: Vec<String>,
}

impl Printer {
    fn coord(&self, i: usize) -> String {
        let n = &self.names[self.coords[i]];
        match self.style {
            Style::Text => n.clone(),
            Style::Latex => latex_name(n),
        }
    }
    fn name(&self, v: Var, set: Option<&CoefficientSet>) -> String {
        match v {
            Var::Param(i) => {
                let n = &self.params[i as usize];
                if self.style == Style::Latex {
                    latex_name(n)
                } else {
                    n.clone()
                }
            }
            Var::Q(i) => self.coord(i as usize),
            Var::Qd(i) => match self.style {
                Style::Text => format!("d{}", self.coord(i as usize)),
                Style::Latex => accent("\\dot", &self.coord(i as usize)),
            },
            Var::Qdd(i) => match self.style {
                Style::Text => format!("dd{}", self.coord(i as usize)),
                Style::Latex => accent("\\ddot", &self.coord(i as usize)),
            },
            Var::Coef(k) => {
                let pos = set
                    .and_then(|s| s.position(k as usize))
                    .map_or(0, |p| p + 1);
                match self.style {
                    Style::Text => format!("a{pos}"),
                    Style::Latex => format!("a_{{{pos}}}"),
                }
            }
            Var::Input(i) => format!("u{i}"),
            Var::Base(i) => {
                use robodyn_codegen::emit::floating::{BASE_CONFIGURATION, BASE_VELOCITY};
                let i = i as usize;
                let (n, dots) = match i {
                    0..7 => (BASE_CONFIGURATION[i], 0),
                    7..13 => (BASE_VELOCITY[i - 7], 0),
                    _ => (BASE_VELOCITY[(i - 13) % 6], 1),
                };
                match (self.style, dots) {
                    (Style::Text, 0) => n.to_string(),
                    (Style::Text, _) => format!("d{n}"),
                    (Style::Latex, 0) => format!("\\mathrm{{{}}}", n.replace('_', "\\_")),
                    (Style::Latex, _) => format!("\\dot{{\\mathrm{{{}}}}}", n.replace('_', "\\_")),
                }
            }
        }
    }
    /// An expression, expanded into a canonical sum when small enough.
    fn expr(&self, arena: &mut Arena, e: Id, set: Option<&CoefficientSet>) -> String {
        let shown = match poly::expand(arena, e, TERM_BUDGET) {
            Ok(p) => poly::to_expr(arena, &p),
            Err(_) => {
                let c = stats::count(arena, &[e]);
                return format!(
                    "({} mul, {} add, {} sin/cos: see `robodyn generate`)",
                    c.mul, c.add, c.trig
                );
            }
        };
        render(arena, shown, self.style, &|v| self.name(v, set))
    }
}

/// `\\dot` over the symbol only, not its subscript: `\\dot{\\theta}_{m2}`.
fn accent(cmd: &str, name: &str) -> String {
    match name.find("_{") {
        Some(k) => format!("{cmd}{{{}}}{}", &name[..k], &name[k..]),
        None => format!("{cmd}{{{name}}}"),
    }
}

fn latex_name(n: &str) -> String {
    // theta1 -> \theta_{1}, thetam2 -> \theta_{m2}, dc1 -> d_{c1}, Im2 -> I_{m2}, l1 -> l_{1}
    let greek = [
        "alpha", "beta", "gamma", "delta", "theta", "lambda", "mu", "phi", "psi", "omega",
    ];
    let split = n
        .find(|c: char| c.is_ascii_digit() || c == '_')
        .unwrap_or(n.len());
    let (mut head, mut tail) = (
        n[..split].to_string(),
        n[split..].trim_start_matches('_').to_string(),
    );
    for g in greek {
        if head.starts_with(g) && head.len() > g.len() {
            tail = format!("{}{tail}", &head[g.len()..]);
            head = g.to_string();
        }
    }
    if head.len() > 1 && !greek.contains(&head.as_str()) {
        tail = format!("{}{tail}", &head[1..]);
        head = head[..1].to_string();
    }
    let head = if greek.contains(&head.as_str()) {
        format!("\\{head}")
    } else {
        head
    };
    if tail.is_empty() {
        head
    } else {
        format!("{head}_{{{tail}}}")
    }
}

/// Runs the subcommand.
pub fn run(args: &ShowArgs) -> Result<(), String> {
    let robot = model_arg::load(&args.model)?;
    if robot.is_floating() {
        return show_floating(&robot, args);
    }
    let d = model_arg::derive(&args.model)?;
    let style = match args.format {
        Format::Text => Style::Text,
        Format::Latex => Style::Latex,
    };
    if !args.fix.is_empty() {
        return show_reduced(d, style, &args.fix);
    }
    let p = Printer {
        names: d.robot.coordinate_names(),
        style,
        coords: (0..d.robot.dof()).collect(),
        params: d.robot.symbols.iter().map(|s| s.name.clone()).collect(),
    };
    let mut arena = d.arena.clone();
    let r = &d.robot;
    let coords: Vec<String> = (0..r.dof()).map(|i| p.coord(i)).collect();
    let mut out = String::new();
    let latex = style == Style::Latex;
    let line = |out: &mut String, s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    if latex {
        line(
            &mut out,
            format!("% robodyn show {} --format latex", r.path),
        );
        line(
            &mut out,
            format!(
                "\\paragraph{{Model \\texttt{{{}}}.}} {}.",
                r.name.replace('_', "\\_"),
                r.description
                    .clone()
                    .unwrap_or_default()
                    .trim_end_matches('.')
            ),
        );
        line(
            &mut out,
            format!("Coordinates $q = ({})$.\n", coords.join(", ")),
        );
    } else {
        line(
            &mut out,
            format!(
                "model {}{}",
                r.name,
                r.description
                    .as_ref()
                    .map(|s| format!(": {s}"))
                    .unwrap_or_default()
            ),
        );
        if let Some(s) = &r.source {
            line(&mut out, format!("source: {s}"));
        }
        line(
            &mut out,
            format!("coordinates: q = ({})", coords.join(", ")),
        );
        if !r.elastic().is_empty() {
            line(&mut out, "  (link coordinates, then motor coordinates of the elastic joints, reflected through the gear)".into());
        }
        line(
            &mut out,
            format!(
                "rotor model: {}",
                if r.simplified_rotors {
                    "simplified (carrier angular velocity neglected in rotor kinetic energy)"
                } else {
                    "complete (rotor spin coupled with the carrying link)"
                }
            ),
        );
        if let Some(e) = &d.jets.elastic {
            line(
                &mut out,
                match &e.unsupported {
                    None => format!(
                        "elastic inverse dynamics: from the link jet up to q^({})",
                        e.order
                    ),
                    Some(why) => format!("elastic inverse dynamics: not generated: {why}"),
                },
            );
        }
        line(&mut out, "parameters:".into());
        for s in &r.symbols {
            line(
                &mut out,
                format!(
                    "  {:<8} nominal {:<10} {}",
                    s.name,
                    s.nominal.map_or("-".into(), |v| v.to_string()),
                    s.doc.clone().unwrap_or_default()
                ),
            );
        }
    }
    for (title, set, is_inertial) in [
        ("inertial term M(q) q'' = Y_M(q, q'') a", &d.inertial, true),
        ("full model tau = Y(q, q', q'') a", &d.dynamic, false),
    ] {
        if latex {
            line(
                &mut out,
                format!(
                    "\\paragraph{{Coefficients of the {}.}} $p = {}$:",
                    if is_inertial {
                        "inertial term $M(q)\\ddot q = Y_M(q,\\ddot q)\\,a$"
                    } else {
                        "full model $\\tau = Y(q,\\dot q,\\ddot q)\\,a$"
                    },
                    set.len()
                ),
            );
            line(&mut out, "\\begin{align*}".into());
            for (k, &v) in set.values.iter().enumerate() {
                let sep = if k + 1 < set.len() { " \\\\" } else { "" };
                line(
                    &mut out,
                    format!("a_{{{}}} &= {}{sep}", k + 1, p.expr(&mut arena, v, None)),
                );
            }
            line(&mut out, "\\end{align*}".into());
        } else {
            line(
                &mut out,
                format!("\ncoefficients of the {title}: p = {}", set.len()),
            );
            for (k, (n, &v)) in set.names.iter().zip(&set.values).enumerate() {
                line(
                    &mut out,
                    format!("  a{} = {}  [{n}]", k + 1, p.expr(&mut arena, v, None)),
                );
            }
        }
    }
    let n = r.dof();
    if latex {
        line(
            &mut out,
            "\\paragraph{Inertia matrix} (upper triangle, with the inertial coefficients):".into(),
        );
        line(&mut out, "\\begin{align*}".into());
    } else {
        line(
            &mut out,
            "\ninertia matrix M(q) (upper triangle; a_i are the inertial coefficients):".into(),
        );
    }
    let mut rows = Vec::new();
    for i in 0..n {
        for j in i..n {
            let e = p.expr(&mut arena, d.mass_matrix[i][j], Some(&d.inertial));
            rows.push(if latex {
                format!("M_{{{}{}}} &= {e}", i + 1, j + 1)
            } else {
                format!("  M{}{} = {e}", i + 1, j + 1)
            });
        }
    }
    if latex {
        let len = rows.len();
        for (k, r) in rows.into_iter().enumerate() {
            line(&mut out, if k + 1 < len { format!("{r} \\\\") } else { r });
        }
        line(&mut out, "\\end{align*}".into());
        line(
            &mut out,
            "\\paragraph{Inertial regressor} $Y_M(q, \\ddot q)$, nonzero entries:".into(),
        );
        line(&mut out, "\\begin{align*}".into());
    } else {
        for r in rows {
            line(&mut out, r);
        }
        line(
            &mut out,
            "\ninertial regressor Y_M(q, q'') (nonzero entries; column k multiplies a_k):".into(),
        );
    }
    let mut ym = Vec::new();
    for i in 0..n {
        for (k, &e) in d.inertial_regressor[i].iter().enumerate() {
            if arena.is_zero(e) {
                continue;
            }
            let s = p.expr(&mut arena, e, Some(&d.inertial));
            ym.push(if latex {
                format!("Y_{{M,{}{}}} &= {s}", i + 1, k + 1)
            } else {
                format!("  Y_M[{}][{}] = {s}", i + 1, k + 1)
            });
        }
    }
    if latex {
        let len = ym.len();
        for (k, r) in ym.into_iter().enumerate() {
            line(&mut out, if k + 1 < len { format!("{r} \\\\") } else { r });
        }
        line(&mut out, "\\end{align*}".into());
    } else {
        for r in ym {
            line(&mut out, r);
        }
    }
    if args.stats {
        line(&mut out, String::new());
        line(
            &mut out,
            "operation counts: generated code, and the numeric recursion it replaces on the same model (generic numbers)".into(),
        );
        line(
            &mut out,
            format!(
                "{:<40} {:>8} {:>8} {:>8}   {:>10} {:>10}",
                "function", "mul", "add", "sin/cos", "rec. mul", "rec. add"
            ),
        );
        for (name, c, rc) in robodyn_codegen::mechanics::reference::side_by_side(&d) {
            line(
                &mut out,
                format!(
                    "{name:<40} {:>8} {:>8} {:>8}   {:>10} {:>10}",
                    c.mul, c.add, c.trig, rc.mul, rc.add
                ),
            );
        }
        for (name, c) in robodyn_codegen::derivatives::counts(&d) {
            line(
                &mut out,
                format!(
                    "{name:<40} {:>8} {:>8} {:>8}   {:>10} {:>10}",
                    c.mul, c.add, c.trig, "-", "-"
                ),
            );
        }
    }
    crate::model_arg::emit(&out)?;
    Ok(())
}

/// `show` of a floating-base model: its coordinates, its coefficients with their closed forms
/// and, with `--stats`, the operation counts beside the numeric recursions'.
fn show_floating(robot: &robodyn_codegen::model::Robot, args: &ShowArgs) -> Result<(), String> {
    use robodyn_codegen::emit::floating::{configuration_names, velocity_names};
    if !args.fix.is_empty() {
        let style = match args.format {
            Format::Text => Style::Text,
            Format::Latex => Style::Latex,
        };
        return show_reduced_floating(robot, style, &args.fix);
    }
    let d = robodyn_codegen::floating::FloatingDerivation::new(robot).map_err(|e| e.to_string())?;
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    line(format!("model {} (floating base)", robot.name));
    line(format!(
        "configuration q ({}): {}",
        robot.dof() + 7,
        configuration_names(&d).join(", ")
    ));
    line(format!(
        "velocity v ({}): {}",
        robot.dof() + 6,
        velocity_names(&d).join(", ")
    ));
    let names = |v: Var| -> String {
        match v {
            Var::Param(i) => robot.symbols[i as usize].name.clone(),
            other => format!("{other:?}"),
        }
    };
    for (label, set) in [
        ("inertial coefficients a_M", &d.inertial),
        ("coefficients a", &d.dynamic),
    ] {
        line(format!("{label} (p = {}):", set.len()));
        for (k, (n, &v)) in set.names.iter().zip(&set.values).enumerate() {
            line(format!(
                "  a{} = {n} = {}",
                k + 1,
                render(&d.arena, v, Style::Text, &names)
            ));
        }
    }
    if args.stats {
        line(String::new());
        line("operation counts: generated code, and the numeric recursion it replaces on the same model (generic numbers)".into());
        line(format!(
            "{:<40} {:>8} {:>8} {:>8}   {:>10} {:>10}",
            "function", "mul", "add", "sin/cos", "rec. mul", "rec. add"
        ));
        for (name, c, rc) in robodyn_codegen::mechanics::reference::floating_side_by_side(&d) {
            line(format!(
                "{name:<40} {:>8} {:>8} {:>8}   {:>10} {:>10}",
                c.mul, c.add, c.trig, rc.mul, rc.add
            ));
        }
    }
    crate::model_arg::emit(&out)
}

/// `show --fix`: the reduced model's blocks, written with the inertial (M) and dynamic (n)
/// coefficients of the full model.
fn show_reduced(mut d: Derivation, style: Style, fix: &[String]) -> Result<(), String> {
    let fixed: Vec<&str> = fix.iter().map(|s| s.trim()).collect();
    let red =
        robodyn_codegen::reduction::reduce(&mut d, "reduced", &fixed).map_err(|e| e.to_string())?;
    let sets = (&d.inertial, &d.dynamic);
    print_reduced(&d.robot, style, d.arena.clone(), &red, sets)
}

/// `show --fix` of a floating-base model: the base stays free, its six velocity coordinates
/// first in the blocks.
fn show_reduced_floating(
    robot: &robodyn_codegen::model::Robot,
    style: Style,
    fix: &[String],
) -> Result<(), String> {
    let mut d =
        robodyn_codegen::floating::FloatingDerivation::new(robot).map_err(|e| e.to_string())?;
    let fixed: Vec<&str> = fix.iter().map(|s| s.trim()).collect();
    let red = robodyn_codegen::reduction::reduce_floating(&mut d, "reduced", &fixed)
        .map_err(|e| e.to_string())?;
    let sets = (&d.inertial, &d.dynamic);
    print_reduced(&d.robot, style, d.arena.clone(), &red, sets)
}

/// Writes the blocks of `red`, a reduction of `robot` (a floating base's six velocity
/// coordinates lead its free block; they are not in `red.free`).
fn print_reduced(
    robot: &robodyn_codegen::model::Robot,
    style: Style,
    mut arena: Arena,
    red: &robodyn_codegen::reduction::Reduction,
    (inertial, dynamic): (&CoefficientSet, &CoefficientSet),
) -> Result<(), String> {
    let p = Printer {
        names: robot.coordinate_names(),
        style,
        coords: red.free.clone(),
        params: red.symbols.iter().map(|s| s.name.clone()).collect(),
    };
    let free: Vec<String> = red.free.iter().map(|&i| p.names[i].clone()).collect();
    let (heading, base) = if robot.is_floating() {
        let h = format!(
            "reduced model of {} (floating base): v_a = (base's six: {}; {}) free",
            robot.name,
            robodyn_codegen::emit::floating::BASE_VELOCITY.join(", "),
            free.join(", ")
        );
        (h, 6)
    } else {
        let h = format!(
            "reduced model of {}: q_a = ({}) free",
            robot.name,
            free.join(", ")
        );
        (h, 0)
    };
    let path = &robot.path;
    let fixed_names: Vec<String> = red.fixed.iter().map(|&i| p.names[i].clone()).collect();
    let latex = p.style == Style::Latex;
    let mut out = String::new();
    if latex {
        out.push_str(&format!(
            "% robodyn show {path} --fix {}\n",
            fixed_names.join(",")
        ));
        out.push_str("\\begin{align*}\n");
    } else {
        out.push_str(&format!(
            "{heading}, q_b = ({}) held at q_b,d (parameters named after the coordinates)\n",
            fixed_names.join(", ")
        ));
        out.push_str(
            "  M_aa(q_a) qdd_a + n_a(q_a, qd_a) = tau_a;  lambda = M_ab^T qdd_a + n_b - tau_b\n",
        );
        out.push_str("  (a_i in M: inertial coefficients; a_i in n: dynamic coefficients, see `robodyn show`)\n");
    }
    let mut lines: Vec<String> = Vec::new();
    let (na, nb) = (base + red.free.len(), red.fixed.len());
    for i in 0..na {
        for j in i..na {
            let e = p.expr(&mut arena, red.m_aa[i][j], Some(inertial));
            lines.push(if latex {
                format!("M_{{aa,{}{}}} &= {e}", i + 1, j + 1)
            } else {
                format!("  M_aa[{}][{}] = {e}", i + 1, j + 1)
            });
        }
    }
    for i in 0..na {
        for j in 0..nb {
            let e = p.expr(&mut arena, red.m_ab[i][j], Some(inertial));
            lines.push(if latex {
                format!("M_{{ab,{}{}}} &= {e}", i + 1, j + 1)
            } else {
                format!("  M_ab[{}][{}] = {e}", i + 1, j + 1)
            });
        }
    }
    for (label, v) in [("a", &red.n_a), ("b", &red.n_b)] {
        for (i, &e) in v.iter().enumerate() {
            let s = p.expr(&mut arena, e, Some(dynamic));
            lines.push(if latex {
                format!("n_{{{label},{}}} &= {s}", i + 1)
            } else {
                format!("  n_{label}[{}] = {s}", i + 1)
            });
        }
    }
    let len = lines.len();
    for (k, l) in lines.into_iter().enumerate() {
        out.push_str(&l);
        if latex && k + 1 < len {
            out.push_str(" \\\\");
        }
        out.push('\n');
    }
    if latex {
        out.push_str("\\end{align*}\n");
    }
    crate::model_arg::emit(&out)?;
    Ok(())
}
