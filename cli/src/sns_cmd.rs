//! `robodyn sns`: SNS redundancy resolution of one task under joint bounds, from numbers given on
//! the command line; prints JSON (`solution`, `scale`, `saturated`, `norm`, ...) or, with
//! `--explain`, the steps as readable text.
//!
//! With a positional `MODEL`, J and J̇q̇ come from the model's kinematics at `--q` (and `--qd`):
//! `robodyn sns models/planar_4r.toml --q=0,1.5708,0,1.5708 --frame tool --rows 0,1 --task 5,0
//! --bounds 9,6,4,2`; `--rows` picks task components of the 6×N Jacobian (0–2 linear velocity,
//! 3–5 angular velocity, base frame).

use clap::{Args, ValueEnum};
use robodyn::nalgebra::{DMatrix, DVector};
use robodyn::sns::{Bounds, Method, Options, Problem, solve};
use serde_json::json;

/// Arguments of `robodyn sns`.
#[derive(Args, Debug, Clone)]
#[command(about = "SNS (saturation in the null space) for one task under joint bounds")]
pub struct SnsArgs {
    /// A model file: J and J̇q̇ of `--frame` at `--q`/`--qd` (instead of --jacobian/--drift).
    pub model: Option<String>,
    /// Task Jacobian J as a JSON array of rows, e.g. '[[-0.4,-0.4,-0.2,0],[0,-0.2,-0.2,-0.2]]'.
    #[arg(
        long,
        value_name = "ROWS",
        allow_hyphen_values = true,
        required_unless_present = "model",
        conflicts_with = "model"
    )]
    pub jacobian: Option<String>,
    /// With MODEL: the configuration q (comma-separated).
    #[arg(long, allow_hyphen_values = true, requires = "model")]
    pub q: Option<String>,
    /// With MODEL: the velocity q̇; the drift J̇q̇ of the frame is then used (acceleration level).
    #[arg(long, allow_hyphen_values = true, requires = "model")]
    pub qd: Option<String>,
    /// With MODEL: the frame whose Jacobian is the task Jacobian (default: the model's first frame).
    #[arg(long, requires = "model")]
    pub frame: Option<String>,
    /// With MODEL: task rows of the 6×N frame Jacobian (0–2 linear, 3–5 angular), e.g. 0,1.
    #[arg(long, value_delimiter = ',', requires = "model")]
    pub rows: Vec<usize>,
    /// With MODEL: overrides a symbolic parameter's nominal value (repeatable).
    #[arg(
        long = "set",
        value_name = "NAME=VALUE",
        allow_hyphen_values = true,
        requires = "model"
    )]
    pub set: Vec<String>,
    /// Desired task vector (ẋ, or ẍ at the acceleration level), comma-separated: 5,0.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub task: String,
    /// Symmetric joint bounds |u_i| ≤ b_i, comma-separated (alternative to --lower/--upper).
    #[arg(long, value_name = "B", allow_hyphen_values = true, conflicts_with_all = ["lower", "upper"])]
    pub bounds: Option<String>,
    /// Lower joint bounds, comma-separated (with --upper).
    #[arg(
        long,
        value_name = "LO",
        allow_hyphen_values = true,
        requires = "upper"
    )]
    pub lower: Option<String>,
    /// Upper joint bounds, comma-separated (with --lower).
    #[arg(
        long,
        value_name = "HI",
        allow_hyphen_values = true,
        requires = "lower"
    )]
    pub upper: Option<String>,
    /// Drift J̇q̇ (acceleration level): the executed task is J u + drift = s·task.
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    pub drift: Option<String>,
    /// Resolution method.
    #[arg(long, value_enum, default_value_t = MethodArg::Optimal)]
    pub method: MethodArg,
    /// Print the steps of the method as readable text instead of JSON.
    #[arg(long)]
    pub explain: bool,
}

/// The `--method` values.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodArg {
    /// Basic SNS (Flacco et al.): saturate the most critical joint one at a time.
    Basic,
    /// Optimal SNS: largest task scale, then minimum norm.
    Optimal,
    /// Scaled pseudoinverse: u = J⁺(s·task − drift), largest admissible s.
    Scaled,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Basic => Method::Basic,
            MethodArg::Optimal => Method::Optimal,
            MethodArg::Scaled => Method::ScaledPseudoinverse,
        }
    }
}

/// A failure of the command: the message for stderr and the process exit code (1: bad input or
/// no admissible solution; usage errors are clap's, with code 2).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommandError {
    /// What went wrong.
    pub message: String,
    /// Exit code.
    pub code: u8,
}

impl CommandError {
    fn input(message: String) -> Self {
        Self { message, code: 1 }
    }
}

/// Parses a comma-separated list of finite numbers given to option `--{name}`.
fn parse_list(name: &str, text: &str) -> Result<Vec<f64>, CommandError> {
    let text = text.trim();
    if text.is_empty() {
        return Err(CommandError::input(format!("--{name}: no values given")));
    }
    text.split(',')
        .enumerate()
        .map(|(i, item)| {
            let item = item.trim();
            match item.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(CommandError::input(format!(
                    "--{name}: entry {} is {v}, expected a finite number",
                    i + 1
                ))),
                Err(_) => Err(CommandError::input(format!(
                    "--{name}: entry {} ('{item}') is not a number",
                    i + 1
                ))),
            }
        })
        .collect()
}

/// Parses the JSON array of rows given to `--jacobian`.
fn parse_matrix(text: &str) -> Result<DMatrix<f64>, CommandError> {
    let value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| CommandError::input(format!("--jacobian: not valid JSON ({e})")))?;
    let rows = value.as_array().ok_or_else(|| {
        CommandError::input("--jacobian: expected an array of rows, e.g. [[1,0],[0,1]]".into())
    })?;
    if rows.is_empty() {
        return Err(CommandError::input("--jacobian: no rows".into()));
    }
    let mut data: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
    for (r, row) in rows.iter().enumerate() {
        let entries = row.as_array().ok_or_else(|| {
            CommandError::input(format!("--jacobian: row {} is not an array", r + 1))
        })?;
        let mut out = Vec::with_capacity(entries.len());
        for (c, entry) in entries.iter().enumerate() {
            let v = entry.as_f64().ok_or_else(|| {
                CommandError::input(format!(
                    "--jacobian: row {}, column {} ({entry}) is not a number",
                    r + 1,
                    c + 1
                ))
            })?;
            out.push(v);
        }
        if out.is_empty() {
            return Err(CommandError::input(format!(
                "--jacobian: row {} is empty",
                r + 1
            )));
        }
        if let Some(first) = data.first() {
            if first.len() != out.len() {
                return Err(CommandError::input(format!(
                    "--jacobian: row {} has {} entries but row 1 has {} (ragged matrix)",
                    r + 1,
                    out.len(),
                    first.len()
                )));
            }
        }
        data.push(out);
    }
    let (m, n) = (data.len(), data[0].len());
    Ok(DMatrix::from_fn(m, n, |r, c| data[r][c]))
}

fn check_len(name: &str, values: &[f64], expected: usize, what: &str) -> Result<(), CommandError> {
    if values.len() != expected {
        return Err(CommandError::input(format!(
            "--{name}: {} values given, expected {expected} (one per {what})",
            values.len()
        )));
    }
    Ok(())
}

/// J (selected rows of the frame Jacobian) and, with `--qd`, the drift J̇q̇ from a model.
fn model_jacobian(
    args: &SnsArgs,
    model: &str,
) -> Result<(DMatrix<f64>, Option<Vec<f64>>), CommandError> {
    let d = crate::model_arg::derive(model).map_err(CommandError::input)?;
    let names = d.robot.coordinate_names();
    let n = names.len();
    let q = crate::model_arg::vector_of(args.q.as_deref(), n, "--q", &names)
        .map_err(CommandError::input)?;
    let qd = crate::model_arg::vector_of(args.qd.as_deref(), n, "--qd", &names)
        .map_err(CommandError::input)?;
    let params =
        crate::model_arg::parameter_values(&d.robot, &args.set).map_err(CommandError::input)?;
    if d.frames.is_empty() {
        return Err(CommandError::input(format!(
            "model `{}` has no [[frames]]: add one (e.g. `tool`) to take its Jacobian",
            d.robot.name
        )));
    }
    let k = match &args.frame {
        None => 0,
        Some(f) => d.frames.iter().position(|x| &x.name == f).ok_or_else(|| {
            let known: Vec<&str> = d.frames.iter().map(|x| x.name.as_str()).collect();
            CommandError::input(format!(
                "--frame: model `{}` has no frame `{f}` (frames: {})",
                d.robot.name,
                known.join(", ")
            ))
        })?,
    };
    let rows: Vec<usize> = if args.rows.is_empty() {
        (0..6).collect()
    } else {
        args.rows.clone()
    };
    if let Some(&r) = rows.iter().find(|&&r| r > 5) {
        return Err(CommandError::input(format!(
            "--rows: {r} is not a row of the 6×N Jacobian (0–2 linear, 3–5 angular)"
        )));
    }
    let ev = robodyn_codegen::numeric::Evaluator::new(&d, params);
    let fv = ev.frame(k, &q, &qd);
    let j = DMatrix::from_fn(rows.len(), n, |r, c| fv.jacobian[rows[r]][c]);
    let drift = args
        .qd
        .as_ref()
        .map(|_| rows.iter().map(|&r| fv.jdot_qd[r]).collect());
    Ok((j, drift))
}

/// Builds the problem from the arguments, with a clear message for every kind of bad input.
pub fn build_problem(args: &SnsArgs) -> Result<Problem, CommandError> {
    let (j, model_drift) = match (&args.model, &args.jacobian) {
        (Some(model), _) => model_jacobian(args, model)?,
        (None, Some(text)) => (parse_matrix(text)?, None),
        (None, None) => {
            return Err(CommandError::input(
                "give --jacobian, or a MODEL file".into(),
            ));
        }
    };
    let (m, n) = j.shape();
    let task = parse_list("task", &args.task)?;
    check_len("task", &task, m, "Jacobian row")?;
    let bounds = match (&args.bounds, &args.lower, &args.upper) {
        (Some(b), None, None) => {
            let b = parse_list("bounds", b)?;
            check_len("bounds", &b, n, "joint (Jacobian column)")?;
            Bounds::symmetric(&b)
        }
        (None, Some(lo), Some(hi)) => {
            let lo = parse_list("lower", lo)?;
            let hi = parse_list("upper", hi)?;
            check_len("lower", &lo, n, "joint (Jacobian column)")?;
            check_len("upper", &hi, n, "joint (Jacobian column)")?;
            Bounds::new(DVector::from_vec(lo), DVector::from_vec(hi))
        }
        _ => {
            return Err(CommandError::input(
                "give the joint bounds with --bounds (symmetric) or with --lower and --upper"
                    .into(),
            ));
        }
    }
    .map_err(|e| CommandError::input(format!("bounds: {e}")))?;
    let mut problem = Problem::new(j, DVector::from_vec(task), bounds)
        .map_err(|e| CommandError::input(e.to_string()))?;
    let drift = match (&args.drift, model_drift) {
        (Some(d), _) => Some(parse_list("drift", d)?),
        (None, d) => d,
    };
    if let Some(d) = drift {
        check_len("drift", &d, m, "Jacobian row")?;
        problem = problem
            .with_drift(DVector::from_vec(d))
            .map_err(|e| CommandError::input(e.to_string()))?;
    }
    Ok(problem)
}

/// Runs the command and returns what to print on stdout.
pub fn run(args: &SnsArgs) -> Result<String, CommandError> {
    let problem = build_problem(args)?;
    let method = Method::from(args.method);
    let options = Options {
        trace: args.explain,
        ..Options::default()
    };
    let sol = solve(&problem, method, &options).map_err(|e| CommandError {
        message: e.to_string(),
        code: 1,
    })?;
    if args.explain {
        return Ok(sol.trace.map(|t| t.to_string()).unwrap_or_default());
    }
    let out = json!({
        "solution": sol.u.as_slice(),
        "scale": sol.scale,
        "saturated": sol.saturated_joints(),
        "saturated_bounds": sol.saturated.iter().map(|s| s.bound.name()).collect::<Vec<_>>(),
        "norm": sol.norm,
        "method": method.name(),
        "rank": sol.rank,
        "task_residual": sol.task_residual,
    });
    Ok(out.to_string())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn lists_reject_nan_and_garbage() {
        assert_eq!(parse_list("task", "-5, 0").unwrap(), vec![-5.0, 0.0]);
        assert!(
            parse_list("task", "1,NaN")
                .unwrap_err()
                .message
                .contains("entry 2 is NaN")
        );
        assert!(
            parse_list("task", "1,x")
                .unwrap_err()
                .message
                .contains("('x')")
        );
        assert!(parse_list("task", "").is_err());
    }

    #[test]
    fn ragged_matrix_is_rejected() {
        let e = parse_matrix("[[1,2],[3]]").unwrap_err();
        assert!(e.message.contains("ragged"), "{}", e.message);
        assert!(parse_matrix("[[1,\"a\"]]").is_err());
        assert!(parse_matrix("[]").is_err());
        assert_eq!(parse_matrix("[[1,2],[3,4]]").unwrap()[(1, 0)], 3.0);
    }
}
