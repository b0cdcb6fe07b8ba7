//! `robodyn elastic MODEL --trajectory traj.csv -o ref.csv`: the exact motor trajectory and
//! motor torques that make the links of an elastic-joint robot follow a link trajectory (the
//! generated `elastic_inverse_dynamics`, evaluated from the derivation).
//!
//! Input: `t`, `q.<joint>` per joint, optionally `qd.`, `qdd.`, `q3.`, `q4.`, … columns up to
//! the order the model needs (4 under the reduced rotor model, more under the complete one;
//! [`robodyn::trajectory`]); missing derivatives come from a local polynomial fit. Output, per
//! sample: `t`, `theta.<joint>`, `theta_dot.<joint>`, `theta_ddot.<joint>` for the elastic joints
//! (motor angles reflected through the gear) and `u.<joint>` for every joint (motor torque of an
//! elastic joint, joint torque of a rigid one).

use crate::model_arg;
use robodyn::trajectory::{Trajectory, prefix};
use robodyn_codegen::numeric::Evaluator;

/// Arguments of `robodyn elastic`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  robodyn elastic tests/models/planar_2r_elastic_simplified.toml --trajectory traj.csv -o ref.csv"
)]
pub struct ElasticArgs {
    /// Model file with elastic joints (either rotor model).
    pub model: String,
    /// Link trajectory (CSV: `t`, `q.<joint>`, optional `qd.`, `qdd.`, `q3.`, `q4.`, … columns).
    #[arg(long)]
    pub trajectory: String,
    /// Where to write the reference (CSV).
    #[arg(short = 'o', long = "output")]
    pub output: String,
    /// Overrides a symbolic parameter's nominal value (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

/// Runs the subcommand.
pub fn run(args: &ElasticArgs) -> Result<(), String> {
    let d = model_arg::derive(&args.model)?;
    let robot = &d.robot;
    let e = d
        .jets
        .elastic
        .as_ref()
        .ok_or_else(|| format!("{}: the model has no elastic joints", args.model))?;
    if let Some(why) = &e.unsupported {
        return Err(format!(
            "{}: no exact elastic inverse dynamics: {why}",
            args.model
        ));
    }
    let order = e.order;
    let params = model_arg::parameter_values(robot, &args.set)?;
    let ev = Evaluator::new(&d, params);
    let joints: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
    let text = std::fs::read_to_string(&args.trajectory)
        .map_err(|err| format!("{}: {err}", args.trajectory))?;
    let tr = Trajectory::from_csv(&args.trajectory, &text, &joints, order)
        .map_err(|err| err.to_string())?;
    if !tr.fitted.is_empty() {
        let names: Vec<String> = tr
            .fitted
            .iter()
            .map(|&k| format!("{}.*", prefix(k)))
            .collect();
        eprintln!(
            "{}: {} computed from a local polynomial fit of the positions",
            args.trajectory,
            names.join(", ")
        );
    }
    let elastic: Vec<&String> = robot.elastic().iter().map(|&j| &joints[j]).collect();
    let mut out = String::from("t");
    for what in ["theta", "theta_dot", "theta_ddot"] {
        for j in &elastic {
            out.push_str(&format!(",{what}.{j}"));
        }
    }
    for j in &joints {
        out.push_str(&format!(",u.{j}"));
    }
    out.push('\n');
    let program = ev.elastic_program();
    for i in 0..tr.t.len() {
        let jet: Vec<&[f64]> = (0..=order)
            .map(|k| tr.derivatives[k][i].as_slice())
            .collect();
        let v = ev.elastic_inverse_dynamics(&program, &jet);
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "{}: sample {} (t = {}): the reference is not finite (output {k})",
                args.trajectory,
                i + 1,
                tr.t[i]
            ));
        }
        out.push_str(&format!("{}", tr.t[i]));
        for x in v {
            out.push_str(&format!(",{x:e}"));
        }
        out.push('\n');
    }
    std::fs::write(&args.output, out).map_err(|err| format!("{}: {err}", args.output))?;
    Ok(())
}
