//! robodyn side of the robodyn/Pinocchio comparison (benches/pinocchio/README.md): times the
//! generated functions of the chains Panda, UR5, xArm7 and iiwa and of the kinematic trees
//! Allegro hand and Panda with free fingers with the same plain `Instant` loop as
//! `benches/pinocchio/driver.cpp` (not criterion, so both sides are measured identically), and
//! times the generation of the complete Panda model. The frame Jacobian and drift timed are the
//! `tool` frame's on a chain and one fingertip's on a tree (`link_3_0_tip`, `panda_leftfinger`);
//! the JSON keys stay `tool_jacobian` and `tool_jacobian_dot_qdot` for both.
//!
//! One timing sample is one sweep over all states (one call per state) between two `Instant`
//! readings; ns/call = sweep time / number of states; the minimum and the median over the samples
//! are reported. Inputs and outputs pass through `std::hint::black_box`.
//!
//! Environment (all optional; `cargo bench -p robodyn-tests --bench compare` runs standalone):
//! - `ROBODYN_COMPARE_STATES`: directory with `panda.txt`, `ur5.txt`, `xarm7.txt`, `iiwa.txt`,
//!   `allegro_hand.txt` and `panda_fingers.txt` written by `benches/pinocchio/harness.py`;
//!   without it, 64 random states per robot (fixed seed).
//! - `ROBODYN_COMPARE_JSON`: write timings and the values at every state to this file.
//! - `ROBODYN_COMPARE_PANDA_RS`: write the generated Panda module source to this file.
//! - `ROBODYN_COMPARE_SAMPLES` (default 2000), `ROBODYN_COMPARE_WARMUP` (default 200): sweeps.
//! - `ROBODYN_COMPARE_GENERATIONS` (default 3): how many times the Panda model is generated.

use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn_codegen::model::urdf::names::identifier;
use robodyn_tests::{allegro_hand, iiwa, panda, panda_fingers, ur5, xarm7};
use serde_json::{Value, json};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Number of random states per robot when no states file is given.
const DEFAULT_STATES: usize = 64;

/// The generated functions under test, forwarded to the inherent methods of a generated type
/// (`tool_jacobian` and `tool_jacobian_dot_qdot` forward to the compared frame's functions).
trait Timed<const N: usize, const P: usize> {
    const COORDINATES: [&'static str; N];
    fn coefficients(&self) -> SVector<f64, P>;
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    fn inverse_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N>;
    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N>;
    fn tool_jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, 6, N>;
    fn tool_jacobian_dot_qdot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, 6>;
    fn regressor(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SMatrix<f64, N, P>;
    fn inverse_dynamics_derivatives(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>);
    fn gravity_derivative(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    fn mass_matrix_inverse(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, robodyn::model::DynamicsError>;
    #[allow(clippy::type_complexity)]
    fn forward_dynamics_derivatives(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<
        (SMatrix<f64, N, N>, SMatrix<f64, N, N>, SMatrix<f64, N, N>),
        robodyn::model::DynamicsError,
    >;
}

macro_rules! forward_timed {
    ($module:ident :: $ty:ident) => {
        forward_timed!($module::$ty, tool_jacobian, tool_jacobian_dot_qdot);
    };
    ($module:ident :: $ty:ident, $jacobian:ident, $drift:ident) => {
        impl Timed<{ $module::NQ }, { $module::P }> for $module::$ty {
            const COORDINATES: [&'static str; $module::NQ] = $module::COORDINATES;
            #[inline(always)]
            fn coefficients(&self) -> SVector<f64, { $module::P }> {
                $module::$ty::coefficients(self)
            }
            #[inline(always)]
            fn mass_matrix(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, { $module::NQ }, { $module::NQ }> {
                $module::$ty::mass_matrix(self, q)
            }
            #[inline(always)]
            fn inverse_dynamics(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                qd: &SVector<f64, { $module::NQ }>,
                qdd: &SVector<f64, { $module::NQ }>,
            ) -> SVector<f64, { $module::NQ }> {
                $module::$ty::inverse_dynamics(self, q, qd, qdd)
            }
            #[inline(always)]
            fn gravity(&self, q: &SVector<f64, { $module::NQ }>) -> SVector<f64, { $module::NQ }> {
                $module::$ty::gravity(self, q)
            }
            #[inline(always)]
            fn tool_jacobian(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, 6, { $module::NQ }> {
                $module::$ty::$jacobian(self, q)
            }
            #[inline(always)]
            fn tool_jacobian_dot_qdot(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                qd: &SVector<f64, { $module::NQ }>,
            ) -> SVector<f64, 6> {
                $module::$ty::$drift(self, q, qd)
            }
            #[inline(always)]
            fn regressor(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                qd: &SVector<f64, { $module::NQ }>,
                qdd: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, { $module::NQ }, { $module::P }> {
                $module::$ty::regressor(self, q, qd, qdd)
            }
            #[inline(always)]
            fn inverse_dynamics_derivatives(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                qd: &SVector<f64, { $module::NQ }>,
                qdd: &SVector<f64, { $module::NQ }>,
            ) -> (
                SMatrix<f64, { $module::NQ }, { $module::NQ }>,
                SMatrix<f64, { $module::NQ }, { $module::NQ }>,
            ) {
                $module::$ty::inverse_dynamics_derivatives(self, q, qd, qdd)
            }
            #[inline(always)]
            fn gravity_derivative(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, { $module::NQ }, { $module::NQ }> {
                $module::$ty::gravity_derivative(self, q)
            }
            #[inline(always)]
            fn mass_matrix_inverse(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, { $module::NQ }, { $module::NQ }> {
                $module::$ty::mass_matrix_inverse(self, q)
            }
            #[inline(always)]
            fn forward_dynamics(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                qd: &SVector<f64, { $module::NQ }>,
                tau: &SVector<f64, { $module::NQ }>,
            ) -> Result<SVector<f64, { $module::NQ }>, robodyn::model::DynamicsError> {
                $module::$ty::forward_dynamics(self, q, qd, tau)
            }
            #[inline(always)]
            fn forward_dynamics_derivatives(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                qd: &SVector<f64, { $module::NQ }>,
                tau: &SVector<f64, { $module::NQ }>,
            ) -> Result<
                (
                    SMatrix<f64, { $module::NQ }, { $module::NQ }>,
                    SMatrix<f64, { $module::NQ }, { $module::NQ }>,
                    SMatrix<f64, { $module::NQ }, { $module::NQ }>,
                ),
                robodyn::model::DynamicsError,
            > {
                $module::$ty::forward_dynamics_derivatives(self, q, qd, tau)
            }
        }
    };
}

forward_timed!(panda::Panda);
forward_timed!(ur5::Ur5);
forward_timed!(xarm7::Xarm7);
forward_timed!(iiwa::Iiwa);
// Trees: one fingertip frame each (URDF links `link_3.0_tip` and `panda_leftfinger`).
forward_timed!(
    allegro_hand::AllegroHand,
    link_3_0_tip_jacobian,
    link_3_0_tip_jacobian_dot_qdot
);
forward_timed!(
    panda_fingers::PandaFingers,
    panda_leftfinger_jacobian,
    panda_leftfinger_jacobian_dot_qdot
);

/// Run settings read from the environment.
struct Settings {
    samples: usize,
    warmup: usize,
    generations: usize,
    states_dir: Option<PathBuf>,
    json_out: Option<PathBuf>,
    panda_rs_out: Option<PathBuf>,
}

fn env_count(name: &str, default: usize, min: usize) -> Result<usize, String> {
    match std::env::var(name) {
        Err(_) => Ok(default),
        Ok(text) => match text.trim().parse::<usize>() {
            Ok(n) if n >= min => Ok(n),
            _ => Err(format!("{name} = {text:?}: expected an integer >= {min}")),
        },
    }
}

impl Settings {
    fn from_env() -> Result<Self, String> {
        let path = |name: &str| std::env::var_os(name).map(PathBuf::from);
        Ok(Settings {
            samples: env_count("ROBODYN_COMPARE_SAMPLES", 2000, 1)?,
            warmup: env_count("ROBODYN_COMPARE_WARMUP", 200, 0)?,
            generations: env_count("ROBODYN_COMPARE_GENERATIONS", 3, 1)?,
            states_dir: path("ROBODYN_COMPARE_STATES"),
            json_out: path("ROBODYN_COMPARE_JSON"),
            panda_rs_out: path("ROBODYN_COMPARE_PANDA_RS"),
        })
    }
}

/// One state: joint angles, velocities and accelerations.
struct State<const N: usize> {
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    qdd: SVector<f64, N>,
}

/// Reads a states file of harness.py: `robot NAME`, `joints N NAME...`, `states K`, then K lines
/// of 3N numbers (q, q̇, q̈). The joint names are Pinocchio's (the URDF's); each turned into an
/// identifier as `robodyn import` does (`joint_0.0` → `joint_0_0`) must be the model's
/// coordinate, in order.
fn read_states<const N: usize>(
    path: &Path,
    robot: &str,
    coordinates: &[&str; N],
) -> Result<Vec<State<N>>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let err = |what: String| format!("{}: {what}", path.display());
    let mut tokens = text.split_whitespace();
    if tokens.next() != Some("robot") {
        return Err(err("expected `robot`".into()));
    }
    let name = tokens
        .next()
        .ok_or_else(|| err("missing robot name".into()))?;
    if name != robot {
        return Err(err(format!("robot is `{name}`, expected `{robot}`")));
    }
    if tokens.next() != Some("joints") {
        return Err(err("expected `joints`".into()));
    }
    let n: usize = tokens
        .next()
        .and_then(|t| t.parse().ok())
        .ok_or_else(|| err("bad joint count".into()))?;
    if n != N {
        return Err(err(format!("{n} joints, the model has {N}")));
    }
    for (k, expected) in coordinates.iter().enumerate() {
        let got = tokens.next().unwrap_or("");
        if identifier(got) != *expected {
            return Err(err(format!(
                "joint {k} is `{got}` (identifier `{}`), the model's coordinate is `{expected}`",
                identifier(got)
            )));
        }
    }
    if tokens.next() != Some("states") {
        return Err(err("expected `states`".into()));
    }
    let count: usize = tokens
        .next()
        .and_then(|t| t.parse().ok())
        .ok_or_else(|| err("bad state count".into()))?;
    let mut number = |s: usize| -> Result<f64, String> {
        let t = tokens
            .next()
            .ok_or_else(|| err(format!("truncated at state {s}")))?;
        t.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| err(format!("state {s}: `{t}` is not a finite number")))
    };
    let mut states = Vec::with_capacity(count);
    for s in 0..count {
        let mut v = [SVector::<f64, N>::zeros(); 3];
        for vec in &mut v {
            for x in vec.iter_mut() {
                *x = number(s)?;
            }
        }
        let [q, qd, qdd] = v;
        states.push(State { q, qd, qdd });
    }
    if states.is_empty() {
        return Err(err("no states".into()));
    }
    Ok(states)
}

/// Random states for a standalone run: q in [−π, π], q̇ in [−2, 2], q̈ in [−3, 3].
fn random_states<const N: usize>(seed: u64) -> Vec<State<N>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pi = std::f64::consts::PI;
    (0..DEFAULT_STATES)
        .map(|_| State {
            q: SVector::from_fn(|_, _| rng.gen_range(-pi..pi)),
            qd: SVector::from_fn(|_, _| rng.gen_range(-2.0..2.0)),
            qdd: SVector::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
        })
        .collect()
}

/// Minimum and median ns per call.
#[derive(Clone, Copy)]
struct Timing {
    min_ns: f64,
    median_ns: f64,
}

/// Times `call(k)` for every state index k per sample (one sweep), after `warmup` sweeps.
fn time_sweeps(count: usize, settings: &Settings, mut call: impl FnMut(usize)) -> Timing {
    for _ in 0..settings.warmup {
        for k in 0..count {
            call(k);
        }
    }
    let mut per_call: Vec<f64> = (0..settings.samples)
        .map(|_| {
            let t0 = Instant::now();
            for k in 0..count {
                call(k);
            }
            t0.elapsed().as_secs_f64() * 1e9 / count as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    Timing {
        min_ns: per_call[0],
        median_ns: per_call[per_call.len() / 2],
    }
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Value {
    json!(
        (0..R)
            .map(|i| (0..C).map(|j| m[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    )
}

fn entries<const R: usize>(v: &SVector<f64, R>) -> Value {
    json!(v.iter().copied().collect::<Vec<_>>())
}

/// Timings, values and a self-check of one robot.
struct RobotReport {
    name: &'static str,
    timings: Vec<(&'static str, Timing)>,
    values: Vec<Value>,
    /// max over states of |Y a − τ| / |τ| (robodyn's regressor against its own inverse dynamics).
    regressor_residual: f64,
}

fn bench_robot<const N: usize, const P: usize, R: Timed<N, P>>(
    name: &'static str,
    robot: &R,
    seed: u64,
    settings: &Settings,
) -> Result<RobotReport, String> {
    let states = match &settings.states_dir {
        Some(dir) => read_states(&dir.join(format!("{name}.txt")), name, &R::COORDINATES)?,
        None => random_states::<N>(seed),
    };
    let n = states.len();
    let s = &states;
    let timings = vec![
        (
            "mass_matrix",
            time_sweeps(n, settings, |k| {
                black_box(robot.mass_matrix(black_box(&s[k].q)));
            }),
        ),
        (
            "inverse_dynamics",
            time_sweeps(n, settings, |k| {
                let st = black_box(&s[k]);
                black_box(robot.inverse_dynamics(&st.q, &st.qd, &st.qdd));
            }),
        ),
        (
            "gravity",
            time_sweeps(n, settings, |k| {
                black_box(robot.gravity(black_box(&s[k].q)));
            }),
        ),
        (
            "tool_jacobian",
            time_sweeps(n, settings, |k| {
                black_box(robot.tool_jacobian(black_box(&s[k].q)));
            }),
        ),
        (
            "tool_jacobian_dot_qdot",
            time_sweeps(n, settings, |k| {
                let st = black_box(&s[k]);
                black_box(robot.tool_jacobian_dot_qdot(&st.q, &st.qd));
            }),
        ),
        (
            "regressor",
            time_sweeps(n, settings, |k| {
                let st = black_box(&s[k]);
                black_box(robot.regressor(&st.q, &st.qd, &st.qdd));
            }),
        ),
        (
            "inverse_dynamics_derivatives",
            time_sweeps(n, settings, |k| {
                let st = black_box(&s[k]);
                black_box(robot.inverse_dynamics_derivatives(&st.q, &st.qd, &st.qdd));
            }),
        ),
        (
            "gravity_derivative",
            time_sweeps(n, settings, |k| {
                black_box(robot.gravity_derivative(black_box(&s[k].q)));
            }),
        ),
        (
            "mass_matrix_inverse",
            time_sweeps(n, settings, |k| {
                black_box(robot.mass_matrix_inverse(black_box(&s[k].q)));
            }),
        ),
        // the forward dynamics' torque is the state's q̈ vector read as torques (as the driver)
        (
            "forward_dynamics",
            time_sweeps(n, settings, |k| {
                let st = black_box(&s[k]);
                let _ = black_box(robot.forward_dynamics(&st.q, &st.qd, &st.qdd));
            }),
        ),
        (
            "forward_dynamics_derivatives",
            time_sweeps(n, settings, |k| {
                let st = black_box(&s[k]);
                let _ = black_box(robot.forward_dynamics_derivatives(&st.q, &st.qd, &st.qdd));
            }),
        ),
    ];
    let a = robot.coefficients();
    let mut regressor_residual: f64 = 0.0;
    let values = states
        .iter()
        .map(|st| {
            let tau = robot.inverse_dynamics(&st.q, &st.qd, &st.qdd);
            let y_a = robot.regressor(&st.q, &st.qd, &st.qdd) * a;
            regressor_residual =
                regressor_residual.max((y_a - tau).norm() / tau.norm().max(f64::MIN_POSITIVE));
            json!({
                "M": rows(&robot.mass_matrix(&st.q)),
                "tau": entries(&tau),
                "g": entries(&robot.gravity(&st.q)),
                "J": rows(&robot.tool_jacobian(&st.q)),
                "Jdot_qd": entries(&robot.tool_jacobian_dot_qdot(&st.q, &st.qd)),
                "regressor_tau": entries(&y_a),
                "dtau_dq": rows(&robot.inverse_dynamics_derivatives(&st.q, &st.qd, &st.qdd).0),
                "qdd_forward": robot
                    .forward_dynamics(&st.q, &st.qd, &st.qdd)
                    .map(|v| entries(&v))
                    .unwrap_or(Value::Null),
                "dqdd_dq": robot
                    .forward_dynamics_derivatives(&st.q, &st.qd, &st.qdd)
                    .map(|d| rows(&d.0))
                    .unwrap_or(Value::Null),
            })
        })
        .collect();
    Ok(RobotReport {
        name,
        timings,
        values,
        regressor_residual,
    })
}

/// Generation time of the complete Panda model (parse, derive M, c, g, τ, Y, a, J, J̇q̇, emit).
struct Generation {
    derive_ms: Vec<f64>,
    total_ms: Vec<f64>,
    source: String,
}

fn time_generation(settings: &Settings) -> Result<Generation, String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/panda.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let label = "models/panda.toml";
    let mut derive_ms = Vec::new();
    let mut total_ms = Vec::new();
    let mut source = String::new();
    for _ in 0..settings.generations {
        let t0 = Instant::now();
        let robot = robodyn_codegen::model::parse_str(&text, label, "panda")
            .map_err(|e| format!("{label}: {e}"))?;
        let d = robodyn_codegen::derivation::Derivation::new(&robot)
            .map_err(|e| format!("{label}: {e}"))?;
        black_box(&d);
        derive_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        let t0 = Instant::now();
        source = robodyn_codegen::generate_str(&text, label, "panda")
            .map_err(|e| format!("{label}: {e}"))?;
        total_ms.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    Ok(Generation {
        derive_ms,
        total_ms,
        source,
    })
}

fn min_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// The instruction-set features this binary was compiled with (e.g. by `-C target-cpu=native`).
fn target_features() -> Vec<&'static str> {
    let mut f = Vec::new();
    if cfg!(target_feature = "avx2") {
        f.push("avx2");
    }
    if cfg!(target_feature = "fma") {
        f.push("fma");
    }
    if cfg!(target_feature = "avx512f") {
        f.push("avx512f");
    }
    f
}

fn run() -> Result<(), String> {
    let settings = Settings::from_env()?;
    let reports = [
        bench_robot("panda", &panda::Panda::default(), 11, &settings)?,
        bench_robot("ur5", &ur5::Ur5::default(), 12, &settings)?,
        bench_robot("xarm7", &xarm7::Xarm7::default(), 13, &settings)?,
        bench_robot("iiwa", &iiwa::Iiwa::default(), 14, &settings)?,
        bench_robot(
            "allegro_hand",
            &allegro_hand::AllegroHand::default(),
            15,
            &settings,
        )?,
        bench_robot(
            "panda_fingers",
            &panda_fingers::PandaFingers::default(),
            16,
            &settings,
        )?,
    ];
    let generation = time_generation(&settings)?;
    if let Some(path) = &settings.panda_rs_out {
        std::fs::write(path, &generation.source).map_err(|e| format!("{}: {e}", path.display()))?;
    }

    eprintln!(
        "robodyn (features: {:?}), {} samples of one sweep over the states:",
        target_features(),
        settings.samples
    );
    eprintln!(
        "{:<24} {:<13} {:>12} {:>12}",
        "function", "robot", "min ns", "median ns"
    );
    for r in &reports {
        for (f, t) in &r.timings {
            eprintln!(
                "{f:<24} {:<13} {:>12.1} {:>12.1}",
                r.name, t.min_ns, t.median_ns
            );
        }
        eprintln!(
            "{}: {} states, max |Y a - tau| / |tau| = {:.1e}",
            r.name,
            r.values.len(),
            r.regressor_residual
        );
    }
    eprintln!(
        "Panda generation (models/panda.toml): parse + derive min {:.0} ms, complete (with emission) min {:.0} ms over {} runs; {} bytes, {} lines",
        min_of(&generation.derive_ms),
        min_of(&generation.total_ms),
        generation.total_ms.len(),
        generation.source.len(),
        generation.source.lines().count()
    );

    if let Some(path) = &settings.json_out {
        let robots: serde_json::Map<String, Value> = reports
            .iter()
            .map(|r| {
                let timings: serde_json::Map<String, Value> = r
                    .timings
                    .iter()
                    .map(|(f, t)| {
                        (
                            (*f).to_string(),
                            json!({"min_ns": t.min_ns, "median_ns": t.median_ns}),
                        )
                    })
                    .collect();
                (
                    r.name.to_string(),
                    json!({
                        "states": r.values.len(),
                        "timings": timings,
                        "regressor_residual": r.regressor_residual,
                        "values": r.values,
                    }),
                )
            })
            .collect();
        let doc = json!({
            "side": "robodyn",
            "target_features": target_features(),
            "samples": settings.samples,
            "warmup": settings.warmup,
            "robots": robots,
            "generation": {
                "model": "models/panda.toml",
                "parse_derive_ms": generation.derive_ms,
                "total_ms": generation.total_ms,
                "source_bytes": generation.source.len(),
                "source_lines": generation.source.lines().count(),
            },
        });
        let text = serde_json::to_string(&doc).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("compare: {e}");
        std::process::exit(1);
    }
}
