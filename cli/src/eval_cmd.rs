//! `robodyn eval MODEL --q ... [--qd ...] [--qdd ...] [--set NAME=VALUE ...]`: evaluates the
//! model's dynamics at one state and prints one JSON object: `M`, `tau`, `c`, `g`, the
//! derivatives `dtau_dq`, `dtau_dqd`, `dg_dq`, `Minv`, and `dqdd_dq`, `dqdd_dqd` of the forward
//! dynamics at `tau` (where it returns `qdd`), the regressors, and per frame pose, `J`, `Jdot_qd`
//! and `Jdot`. For a floating-base model `--q` has the configuration's entries (the base's
//! position and quaternion `x y z w`, then the joints), `--qd` and `--qdd` the velocity's (the
//! base's linear and angular velocity in the base frame, then the joints), and the object has
//! `configuration`, `coordinates` (the velocity coordinates), `M`, `tau`, `c`, `C`, `g`,
//! `qdd_forward` (the forward dynamics at `tau`), the same derivative keys as for a fixed base
//! (derivatives in `q` on the configuration's tangent space, Pinocchio's convention), `Ag`, `Ag_dot_v`, `com`, `Jcom`, `mass`, the
//! regressors and per frame `position`, `rotation`, `J`, `Jdot_v`.

use crate::model_arg;
use robodyn_codegen::numeric::Evaluator;
use serde_json::{Value, json};

/// Arguments of `robodyn eval`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  robodyn eval models/planar_2r_elastic.toml --q=0.1,0.2,0.1,0.2 --qd=1,0,0,0 --set m2=2.0"
)]
pub struct EvalArgs {
    /// Model file (`default` for the bundled seed model).
    pub model: String,
    /// Generalized coordinates, comma-separated (links, then motors). Default: zeros.
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Generalized velocities. Default: zeros.
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Generalized accelerations. Default: zeros.
    #[arg(long, allow_hyphen_values = true)]
    pub qdd: Option<String>,
    /// Overrides a symbolic parameter's nominal value (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

fn matrix(m: &[Vec<f64>]) -> Value {
    Value::from(m.iter().map(|r| Value::from(r.clone())).collect::<Vec<_>>())
}

/// Runs the subcommand.
pub fn run(args: &EvalArgs) -> Result<(), String> {
    let robot = model_arg::load(&args.model)?;
    if robot.is_floating() {
        return run_floating(&robot, args);
    }
    let d = model_arg::derive(&args.model)?;
    let robot = &d.robot;
    let names = robot.coordinate_names();
    let n = names.len();
    let q = model_arg::vector_of(args.q.as_deref(), n, "--q", &names)?;
    let qd = model_arg::vector_of(args.qd.as_deref(), n, "--qd", &names)?;
    let qdd = model_arg::vector_of(args.qdd.as_deref(), n, "--qdd", &names)?;
    let params = model_arg::parameter_values(robot, &args.set)?;
    let ev = Evaluator::new(&d, params.clone());
    let mut frames = serde_json::Map::new();
    for (k, f) in d.frames.iter().enumerate() {
        let v = ev.frame(k, &q, &qd);
        frames.insert(
            f.name.clone(),
            json!({ "position": v.position, "rotation": matrix(&v.rotation), "J": matrix(&v.jacobian), "Jdot_qd": v.jdot_qd, "Jdot": matrix(&ev.jacobian_dot(k, &q, &qd)) }),
        );
    }
    let (dtau_dq, dtau_dqd) = ev.inverse_dynamics_derivatives(&q, &qd, &qdd);
    let tau = ev.inverse_dynamics(&q, &qd, &qdd);
    // the forward dynamics' derivatives at τ = τ(q, q̇, q̈), where q̈ = FD(q, q̇, τ)
    let fd = ev
        .forward_dynamics_derivatives(&q, &qd, &tau)
        .ok_or_else(|| {
            "the inertia matrix is not positive definite at this state: check masses and inertias"
                .to_string()
        })?;
    let out = json!({
        "model": robot.name,
        "coordinates": names,
        "parameters": robot.symbols.iter().zip(&params).map(|(s, v)| (s.name.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "q": q, "qd": qd, "qdd": qdd,
        "M": matrix(&ev.mass_matrix(&q)),
        "tau": tau,
        "dtau_dq": matrix(&dtau_dq),
        "dtau_dqd": matrix(&dtau_dqd),
        "dg_dq": matrix(&ev.gravity_derivative(&q)),
        "Minv": matrix(&ev.mass_matrix_inverse(&q)),
        "dqdd_dq": matrix(&fd.dqdd_dq),
        "dqdd_dqd": matrix(&fd.dqdd_dqd),
        "c": ev.coriolis(&q, &qd),
        "g": ev.gravity(&q),
        "inertial": {
            "names": d.inertial.names,
            "values": ev.inertial_coefficients(),
            "Y_M": matrix(&ev.inertial_regressor(&q, &qdd)),
        },
        "dynamic": {
            "names": d.dynamic.names,
            "values": ev.coefficients(),
            "Y": matrix(&ev.regressor(&q, &qd, &qdd)),
        },
        "frames": frames,
    });
    print_json(&out)
}

/// `eval` of a floating-base model: `--q` has the configuration's entries (the base's seven:
/// position and quaternion `x y z w`, then the joints; default the neutral configuration),
/// `--qd` and `--qdd` the velocity's (the base's six, then the joints); `coordinates` names the
/// velocity coordinates.
fn run_floating(robot: &robodyn_codegen::model::Robot, args: &EvalArgs) -> Result<(), String> {
    use robodyn_codegen::emit::floating::{configuration_names, velocity_names};
    use robodyn_codegen::numeric::FloatingEvaluator as E;
    let d = robodyn_codegen::floating::FloatingDerivation::new(robot).map_err(|e| e.to_string())?;
    let (cnames, vnames) = (configuration_names(&d), velocity_names(&d));
    let (nq, nv) = (cnames.len(), vnames.len());
    let q = match args.q.as_deref() {
        None => robodyn::floating::neutral(nv),
        Some(t) => model_arg::vector_of(Some(t), nq, "--q", &cnames)?,
    };
    robodyn::floating::orientation(&q).map_err(|e| format!("--q: {e}"))?;
    let v = model_arg::vector_of(args.qd.as_deref(), nv, "--qd", &vnames)?;
    let a = model_arg::vector_of(args.qdd.as_deref(), nv, "--qdd", &vnames)?;
    let params = model_arg::parameter_values(robot, &args.set)?;
    let ev = E::new(&d, params.clone());
    let dy = |outs: &[robodyn_codegen::expr::Id]| ev.eval(outs, true, &q, &v, &a, &[]);
    let mut frames = serde_json::Map::new();
    for f in &d.frames {
        frames.insert(
            f.name.clone(),
            json!({
                "position": dy(&f.position),
                "rotation": matrix(&E::rows(dy(&f.rotation.concat()), 3)),
                "J": matrix(&E::rows(dy(&f.jacobian.concat()), nv)),
                "Jdot_v": dy(&f.jdot_v),
            }),
        );
    }
    let tau = dy(&d.inverse_dynamics);
    let mat = |m: &[Vec<robodyn_codegen::expr::Id>], dynamic: bool| {
        E::rows(ev.eval(&m.concat(), dynamic, &q, &v, &a, &[]), nv)
    };
    let (dtau_dq, dtau_dv) = (mat(&d.dtau_dq, true), mat(&d.dtau_dv, true));
    let minv = mat(&d.mass_matrix_inverse, false);
    // the forward dynamics' derivatives at τ = τ(q, v, a), where FD(q, v, τ) = a
    let neg_minv_times = |m: &[Vec<f64>]| -> Vec<Vec<f64>> {
        (0..nv)
            .map(|i| {
                (0..nv)
                    .map(|j| -(0..nv).map(|k| minv[i][k] * m[k][j]).sum::<f64>())
                    .collect()
            })
            .collect()
    };
    let out = json!({
        "model": robot.name,
        "floating_base": true,
        "configuration": cnames,
        "coordinates": vnames,
        "parameters": robot.symbols.iter().zip(&params).map(|(s, v)| (s.name.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "q": q, "qd": v, "qdd": a,
        "M": matrix(&E::rows(ev.eval(&d.mass_matrix.concat(), false, &q, &v, &a, &[]), nv)),
        "tau": tau,
        "c": dy(&d.coriolis),
        "C": matrix(&E::rows(ev.eval(&d.coriolis_matrix.concat(), false, &q, &v, &a, &[]), nv)),
        "g": dy(&d.gravity),
        "qdd_forward": ev.eval(&d.forward_dynamics, true, &q, &v, &a, &tau),
        "dtau_dq": matrix(&dtau_dq),
        "dtau_dqd": matrix(&dtau_dv),
        "dg_dq": matrix(&mat(&d.dg_dq, true)),
        "Minv": matrix(&minv),
        "dqdd_dq": matrix(&neg_minv_times(&dtau_dq)),
        "dqdd_dqd": matrix(&neg_minv_times(&dtau_dv)),
        "Ag": matrix(&E::rows(dy(&d.centroidal_map.concat()), nv)),
        "Ag_dot_v": dy(&d.centroidal_drift),
        "com": dy(&d.com),
        "Jcom": matrix(&E::rows(dy(&d.com_jacobian.concat()), nv)),
        "mass": dy(&[d.total_mass])[0],
        "inertial": {
            "names": d.inertial.names,
            "values": ev.inertial_coefficients(),
            "Y_M": matrix(&E::rows(ev.eval(&d.inertial_regressor.concat(), false, &q, &v, &a, &[]), d.inertial.len())),
        },
        "dynamic": {
            "names": d.dynamic.names,
            "values": ev.coefficients(),
            "Y": matrix(&E::rows(dy(&d.regressor.concat()), d.dynamic.len())),
        },
        "frames": frames,
    });
    print_json(&out)
}

/// Prints `out` as pretty JSON on standard output.
fn print_json(out: &Value) -> Result<(), String> {
    crate::model_arg::emit(&format!(
        "{}\n",
        serde_json::to_string_pretty(out).map_err(|e| e.to_string())?
    ))
}
