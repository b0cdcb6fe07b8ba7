//! `robodyn reduce MODEL --fix NAME,... --q ... --qd ... --tau ...`: the reduced dynamics of a
//! model whose coordinates `q_b` (the fixed ones) are held at their values in `--q`
//! (`h(q) = q_b − q_b,d = 0`): free accelerations, constraint forces and the torque for which
//! the constraint force vanishes, as JSON.

use crate::model_arg;
use nalgebra::{DMatrix, DVector};
use robodyn::constrained::{CoordinatePartition, PartitionedModel};
use robodyn_codegen::numeric::Evaluator;
use serde_json::json;

/// Arguments of `robodyn reduce`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  robodyn reduce models/planar_4r.toml --fix q3,q4 --q=0.1,0.2,0.3,0.4 --qd=1,-1,0,0 --tau=1,0.5,0,0"
)]
pub struct ReduceArgs {
    /// Model file (`default` for the bundled seed model).
    pub model: String,
    /// Coordinates held fixed (names, comma-separated).
    #[arg(long, value_delimiter = ',', required = true)]
    pub fix: Vec<String>,
    /// Full configuration q (the fixed coordinates' values are q_b,d). Default: zeros.
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Full velocity q̇ (the fixed coordinates' components must be 0). Default: zeros.
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Full generalized force τ. Default: zeros.
    #[arg(long, allow_hyphen_values = true)]
    pub tau: Option<String>,
    /// Overrides a symbolic parameter's nominal value (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

/// Indices of the fixed coordinates named in `fix`.
pub fn fixed_indices(names: &[String], fix: &[String]) -> Result<Vec<usize>, String> {
    let mut out = Vec::new();
    for f in fix {
        let f = f.trim();
        let i = names.iter().position(|n| n == f).ok_or_else(|| {
            format!(
                "--fix: `{f}` is not a coordinate of the model (coordinates: {})",
                names.join(", ")
            )
        })?;
        if out.contains(&i) {
            return Err(format!("--fix: `{f}` is given twice"));
        }
        out.push(i);
    }
    out.sort_unstable();
    if out.len() == names.len() {
        return Err("--fix: at least one coordinate must stay free".into());
    }
    Ok(out)
}

/// Runs the subcommand.
pub fn run(args: &ReduceArgs) -> Result<(), String> {
    let d = model_arg::derive(&args.model)?;
    let names = d.robot.coordinate_names();
    let n = names.len();
    let fixed = fixed_indices(&names, &args.fix)?;
    let free: Vec<usize> = (0..n).filter(|i| !fixed.contains(i)).collect();
    let q = model_arg::vector_of(args.q.as_deref(), n, "--q", &names)?;
    let qd = model_arg::vector_of(args.qd.as_deref(), n, "--qd", &names)?;
    let tau = model_arg::vector_of(args.tau.as_deref(), n, "--tau", &names)?;
    for &b in &fixed {
        if qd[b] != 0.0 {
            return Err(format!(
                "--qd: the velocity of fixed coordinate `{}` is {}, but a fixed coordinate cannot move (give 0)",
                names[b], qd[b]
            ));
        }
    }
    let params = model_arg::parameter_values(&d.robot, &args.set)?;
    let ev = Evaluator::new(&d, params);
    let m = ev.mass_matrix(&q);
    let bias = ev.inverse_dynamics(&q, &qd, &vec![0.0; n]);
    let m = DMatrix::from_fn(n, n, |i, j| m[i][j]);
    let bias = DVector::from_vec(bias);
    let part = CoordinatePartition::new(&free, &fixed).map_err(|e| e.to_string())?;
    let model = PartitionedModel::new(&part, &m, &bias).map_err(|e| e.to_string())?;
    let tau_v = DVector::from_vec(tau.clone());
    let motion = model.forward_dynamics(&tau_v).map_err(|e| e.to_string())?;
    let qdd = model
        .full_acceleration(&motion.qdd_free)
        .map_err(|e| e.to_string())?;
    let tau_a = DVector::from_iterator(free.len(), free.iter().map(|&i| tau[i]));
    let tau_zero = model.zero_force_torque(&tau_a).map_err(|e| e.to_string())?;
    let out = json!({
        "model": d.robot.name,
        "coordinates": names,
        "free": free.iter().map(|&i| names[i].clone()).collect::<Vec<_>>(),
        "fixed": fixed.iter().map(|&i| names[i].clone()).collect::<Vec<_>>(),
        "qdd": qdd.iter().copied().collect::<Vec<_>>(),
        "lambda": motion.lambda.iter().copied().collect::<Vec<_>>(),
        "tau_zero_force": tau_zero.iter().copied().collect::<Vec<_>>(),
    });
    crate::model_arg::emit(&format!(
        "{}\n",
        serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
    ))?;
    Ok(())
}
