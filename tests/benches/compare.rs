//! robodyn side of the robodyn/Pinocchio comparison (benches/pinocchio/README.md): times the
//! generated functions of the chains Panda, UR5, xArm7 and iiwa, of the kinematic trees Allegro
//! hand and Panda with free fingers and of the floating bases solo12 and TALOS reduced with the
//! same plain `Instant` loop as `benches/pinocchio/driver.cpp` (not criterion, so both sides are
//! measured identically), and times the generation of the complete Panda model. The frame
//! Jacobian and drift timed are the `tool` frame's on a chain, one fingertip's on a tree
//! (`link_3_0_tip`, `panda_leftfinger`) and one foot's on a floating base (`fl_foot`,
//! `left_sole_link`; the drift is `<frame>_jacobian_dot_v` there); the JSON keys stay
//! `tool_jacobian` and `tool_jacobian_dot_qdot` for all. Every robot: M, τ, g, J, J̇v, Y and the
//! forward dynamics; a fixed base also the derivatives and M⁻¹, a floating base `A_g` and
//! `C(q, v)` (robodyn generates no derivatives for a floating base yet). Built with
//! `ROBODYN_BENCH_RANDOM_CHAINS=1` (tests/build.rs), also the seeded random chains of 6, 12 and 24
//! generic revolute joints `random_6_1`, `random_12_1`, `random_24_1` (chains: the `tool` frame).
//!
//! One timing sample is one sweep over all states (one call per state) between two `Instant`
//! readings; ns/call = sweep time / number of states; the minimum and the median over the samples
//! are reported. Inputs and outputs pass through `std::hint::black_box`.
//!
//! Environment (all optional; `cargo bench -p robodyn-tests --bench compare` runs standalone):
//! - `ROBODYN_COMPARE_STATES`: directory with `<robot>.txt` for each robot (`panda`, `ur5`,
//!   `xarm7`, `iiwa`, `allegro_hand`, `panda_fingers`, `solo12`, `talos_reduced`, and the random
//!   chains when built) written by
//!   `benches/pinocchio/harness.py`; without it, 64 random states per robot (fixed seed).
//! - `ROBODYN_COMPARE_ROBOTS`: comma-separated robots to run (default: all).
//! - `ROBODYN_COMPARE_JSON`: write timings and the values at every state to this file.
//! - `ROBODYN_COMPARE_PANDA_RS`: write the generated Panda module source to this file.
//! - `ROBODYN_COMPARE_SAMPLES` (default 2000), `ROBODYN_COMPARE_WARMUP` (default 200): sweeps.
//! - `ROBODYN_COMPARE_GENERATIONS` (default 3): how many times the Panda model is generated.
//! - `ROBODYN_COMPARE_RANDOM_OUT`: write the random chains' URDF, model file and module to this
//!   directory and time their generation instead of timing anything else.

use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::model::DynamicsError;
use robodyn_codegen::model::urdf::names::identifier;
use robodyn_tests::{allegro_hand, iiwa, panda, panda_fingers, solo12, talos_reduced, ur5, xarm7};
#[cfg(robodyn_random_chains)]
use robodyn_tests::{random_6_1, random_12_1, random_24_1};
use serde_json::{Map, Value, json};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Number of random states per robot when no states file is given.
const DEFAULT_STATES: usize = 64;

/// The generated functions timed on every robot, forwarded to the inherent methods of a generated
/// type (`tool_jacobian` and `tool_jacobian_dot_qdot` forward to the compared frame's functions).
/// `q` has `NQ` entries, velocities, accelerations and forces `NV` (`NQ = NV` on a fixed base;
/// a floating base's `q` starts with its position and quaternion x y z w, `NQ = NV + 1`).
trait Timed<const NQ: usize, const NV: usize, const P: usize> {
    /// Whether the base floats (Pinocchio's free-flyer convention).
    const FLOATING: bool;
    /// The velocity coordinates (a floating base's six first, then the joints).
    const COORDINATES: [&'static str; NV];
    fn coefficients(&self) -> SVector<f64, P>;
    fn mass_matrix(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NV, NV>;
    fn inverse_dynamics(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
    ) -> SVector<f64, NV>;
    fn gravity(&self, q: &SVector<f64, NQ>) -> SVector<f64, NV>;
    fn tool_jacobian(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, 6, NV>;
    fn tool_jacobian_dot_qdot(&self, q: &SVector<f64, NQ>, v: &SVector<f64, NV>)
    -> SVector<f64, 6>;
    fn regressor(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
    ) -> SMatrix<f64, NV, P>;
    fn forward_dynamics(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        tau: &SVector<f64, NV>,
    ) -> Result<SVector<f64, NV>, DynamicsError>;
}

/// The derivatives and `M⁻¹` (every base; a floating base's `q` columns on the tangent space).
trait TimedDerivatives<const NQ: usize, const NV: usize, const P: usize>: Timed<NQ, NV, P> {
    fn inverse_dynamics_derivatives(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
    ) -> (SMatrix<f64, NV, NV>, SMatrix<f64, NV, NV>);
    fn gravity_derivative(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NV, NV>;
    fn mass_matrix_inverse(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NV, NV>;
    #[allow(clippy::type_complexity)]
    fn forward_dynamics_derivatives(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        tau: &SVector<f64, NV>,
    ) -> Result<
        (
            SMatrix<f64, NV, NV>,
            SMatrix<f64, NV, NV>,
            SMatrix<f64, NV, NV>,
        ),
        DynamicsError,
    >;
}

/// A floating base's further functions: the centroidal momentum matrix `A_g` and `C(q, v)`.
trait TimedFloating<const NQ: usize, const NV: usize, const P: usize>:
    TimedDerivatives<NQ, NV, P>
{
    fn centroidal_map(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, 6, NV>;
    fn coriolis_matrix(&self, q: &SVector<f64, NQ>, v: &SVector<f64, NV>) -> SMatrix<f64, NV, NV>;
}

macro_rules! forward_timed {
    (fixed $module:ident :: $ty:ident) => {
        forward_timed!(fixed $module::$ty, tool_jacobian, tool_jacobian_dot_qdot);
    };
    (fixed $module:ident :: $ty:ident, $jacobian:ident, $drift:ident) => {
        forward_timed!(@core $module::$ty, NQ, false, $jacobian, $drift);
        forward_timed!(@derivatives $module::$ty, NQ);
    };
    (floating $module:ident :: $ty:ident, $jacobian:ident, $drift:ident) => {
        forward_timed!(@core $module::$ty, NV, true, $jacobian, $drift);
        forward_timed!(@derivatives $module::$ty, NV);
        impl TimedFloating<{ $module::NQ }, { $module::NV }, { $module::P }> for $module::$ty {
            #[inline(always)]
            fn centroidal_map(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, 6, { $module::NV }> {
                $module::$ty::centroidal_map(self, q)
            }
            #[inline(always)]
            fn coriolis_matrix(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                v: &SVector<f64, { $module::NV }>,
            ) -> SMatrix<f64, { $module::NV }, { $module::NV }> {
                $module::$ty::coriolis_matrix(self, q, v)
            }
        }
    };
    // `$nv`: the module's constant for the number of velocities (`NQ` on a fixed base).
    (@derivatives $module:ident :: $ty:ident, $nv:ident) => {
        impl TimedDerivatives<{ $module::NQ }, { $module::$nv }, { $module::P }> for $module::$ty {
            #[inline(always)]
            fn inverse_dynamics_derivatives(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                v: &SVector<f64, { $module::$nv }>,
                a: &SVector<f64, { $module::$nv }>,
            ) -> (
                SMatrix<f64, { $module::$nv }, { $module::$nv }>,
                SMatrix<f64, { $module::$nv }, { $module::$nv }>,
            ) {
                $module::$ty::inverse_dynamics_derivatives(self, q, v, a)
            }
            #[inline(always)]
            fn gravity_derivative(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, { $module::$nv }, { $module::$nv }> {
                $module::$ty::gravity_derivative(self, q)
            }
            #[inline(always)]
            fn mass_matrix_inverse(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, { $module::$nv }, { $module::$nv }> {
                $module::$ty::mass_matrix_inverse(self, q)
            }
            #[inline(always)]
            fn forward_dynamics_derivatives(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                v: &SVector<f64, { $module::$nv }>,
                tau: &SVector<f64, { $module::$nv }>,
            ) -> Result<
                (
                    SMatrix<f64, { $module::$nv }, { $module::$nv }>,
                    SMatrix<f64, { $module::$nv }, { $module::$nv }>,
                    SMatrix<f64, { $module::$nv }, { $module::$nv }>,
                ),
                DynamicsError,
            > {
                $module::$ty::forward_dynamics_derivatives(self, q, v, tau)
            }
        }
    };
    (@core $module:ident :: $ty:ident, $nv:ident, $floating:literal, $jacobian:ident, $drift:ident) => {
        impl Timed<{ $module::NQ }, { $module::$nv }, { $module::P }> for $module::$ty {
            const FLOATING: bool = $floating;
            const COORDINATES: [&'static str; $module::$nv] = $module::COORDINATES;
            #[inline(always)]
            fn coefficients(&self) -> SVector<f64, { $module::P }> {
                $module::$ty::coefficients(self)
            }
            #[inline(always)]
            fn mass_matrix(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, { $module::$nv }, { $module::$nv }> {
                $module::$ty::mass_matrix(self, q)
            }
            #[inline(always)]
            fn inverse_dynamics(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                v: &SVector<f64, { $module::$nv }>,
                a: &SVector<f64, { $module::$nv }>,
            ) -> SVector<f64, { $module::$nv }> {
                $module::$ty::inverse_dynamics(self, q, v, a)
            }
            #[inline(always)]
            fn gravity(&self, q: &SVector<f64, { $module::NQ }>) -> SVector<f64, { $module::$nv }> {
                $module::$ty::gravity(self, q)
            }
            #[inline(always)]
            fn tool_jacobian(
                &self,
                q: &SVector<f64, { $module::NQ }>,
            ) -> SMatrix<f64, 6, { $module::$nv }> {
                $module::$ty::$jacobian(self, q)
            }
            #[inline(always)]
            fn tool_jacobian_dot_qdot(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                v: &SVector<f64, { $module::$nv }>,
            ) -> SVector<f64, 6> {
                $module::$ty::$drift(self, q, v)
            }
            #[inline(always)]
            fn regressor(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                v: &SVector<f64, { $module::$nv }>,
                a: &SVector<f64, { $module::$nv }>,
            ) -> SMatrix<f64, { $module::$nv }, { $module::P }> {
                $module::$ty::regressor(self, q, v, a)
            }
            #[inline(always)]
            fn forward_dynamics(
                &self,
                q: &SVector<f64, { $module::NQ }>,
                v: &SVector<f64, { $module::$nv }>,
                tau: &SVector<f64, { $module::$nv }>,
            ) -> Result<SVector<f64, { $module::$nv }>, DynamicsError> {
                $module::$ty::forward_dynamics(self, q, v, tau)
            }
        }
    };
}

forward_timed!(fixed panda::Panda);
forward_timed!(fixed ur5::Ur5);
forward_timed!(fixed xarm7::Xarm7);
forward_timed!(fixed iiwa::Iiwa);
// Trees: one fingertip frame each (URDF links `link_3.0_tip` and `panda_leftfinger`).
forward_timed!(
    fixed allegro_hand::AllegroHand,
    link_3_0_tip_jacobian,
    link_3_0_tip_jacobian_dot_qdot
);
forward_timed!(
    fixed panda_fingers::PandaFingers,
    panda_leftfinger_jacobian,
    panda_leftfinger_jacobian_dot_qdot
);
// Floating bases: one foot each (URDF links `FL_FOOT` and `left_sole_link`).
forward_timed!(floating solo12::Solo12, fl_foot_jacobian, fl_foot_jacobian_dot_v);
forward_timed!(
    floating talos_reduced::TalosReduced,
    left_sole_link_jacobian,
    left_sole_link_jacobian_dot_v
);
// Random chains of generic geometry (built only under ROBODYN_BENCH_RANDOM_CHAINS=1).
#[cfg(robodyn_random_chains)]
forward_timed!(fixed random_6_1::Random61);
#[cfg(robodyn_random_chains)]
forward_timed!(fixed random_12_1::Random121);
#[cfg(robodyn_random_chains)]
forward_timed!(fixed random_24_1::Random241);

/// Run settings read from the environment.
struct Settings {
    samples: usize,
    warmup: usize,
    generations: usize,
    states_dir: Option<PathBuf>,
    /// The robots to run (`None`: all).
    robots: Option<Vec<String>>,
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
        let robots = std::env::var("ROBODYN_COMPARE_ROBOTS").ok().map(|text| {
            text.split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect()
        });
        Ok(Settings {
            samples: env_count("ROBODYN_COMPARE_SAMPLES", 2000, 1)?,
            warmup: env_count("ROBODYN_COMPARE_WARMUP", 200, 0)?,
            generations: env_count("ROBODYN_COMPARE_GENERATIONS", 3, 1)?,
            states_dir: path("ROBODYN_COMPARE_STATES"),
            robots,
            json_out: path("ROBODYN_COMPARE_JSON"),
            panda_rs_out: path("ROBODYN_COMPARE_PANDA_RS"),
        })
    }

    fn wants(&self, robot: &str) -> bool {
        self.robots
            .as_ref()
            .is_none_or(|r| r.iter().any(|x| x == robot))
    }
}

/// One state: configuration, velocities and accelerations.
struct State<const NQ: usize, const NV: usize> {
    q: SVector<f64, NQ>,
    qd: SVector<f64, NV>,
    qdd: SVector<f64, NV>,
}

/// The tokens of a states file, with errors naming the file.
struct Tokens<'a> {
    path: &'a Path,
    inner: std::str::SplitWhitespace<'a>,
}

impl<'a> Tokens<'a> {
    fn err(&self, what: impl std::fmt::Display) -> String {
        format!("{}: {what}", self.path.display())
    }

    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        let path = self.path;
        self.inner
            .next()
            .ok_or_else(|| format!("{}: missing {what}", path.display()))
    }

    fn keyword(&mut self, word: &str) -> Result<(), String> {
        match self.next(word)? {
            w if w == word => Ok(()),
            w => Err(self.err(format!("expected `{word}`, found `{w}`"))),
        }
    }

    fn count(&mut self, what: &str) -> Result<usize, String> {
        let t = self.next(what)?;
        t.parse().map_err(|_| self.err(format!("bad {what} `{t}`")))
    }

    fn number(&mut self, state: usize) -> Result<f64, String> {
        let t = self.next(&format!("numbers of state {state}"))?;
        t.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| self.err(format!("state {state}: `{t}` is not a finite number")))
    }
}

/// Reads a states file of harness.py: `robot NAME`, `base fixed|floating`, `joints N NAME...`,
/// `states K NQ NV`, then K lines of NQ + 2 NV numbers (q, v, a). The joint names are
/// Pinocchio's (the URDF's, a floating base's root joint not listed); each turned into an
/// identifier as `robodyn import` does (`joint_0.0` → `joint_0_0`) must be the model's joint
/// coordinate (`COORDINATES`, after the six base velocities on a floating base), in order.
fn read_states<const NQ: usize, const NV: usize>(
    path: &Path,
    robot: &str,
    floating: bool,
    joints: &[&str],
) -> Result<Vec<State<NQ, NV>>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut t = Tokens {
        path,
        inner: text.split_whitespace(),
    };
    t.keyword("robot")?;
    let name = t.next("robot name")?;
    if name != robot {
        return Err(t.err(format!("robot is `{name}`, expected `{robot}`")));
    }
    t.keyword("base")?;
    let base = t.next("base kind")?;
    let want = if floating { "floating" } else { "fixed" };
    if base != want {
        return Err(t.err(format!("base `{base}`, the model's is {want}")));
    }
    t.keyword("joints")?;
    let n = t.count("joint count")?;
    if n != joints.len() {
        return Err(t.err(format!("{n} joints, the model has {}", joints.len())));
    }
    for (k, expected) in joints.iter().enumerate() {
        let got = t.next("joint name")?;
        if identifier(got) != *expected {
            return Err(t.err(format!(
                "joint {k} is `{got}` (identifier `{}`), the model's coordinate is `{expected}`",
                identifier(got)
            )));
        }
    }
    t.keyword("states")?;
    let count = t.count("state count")?;
    let (nq, nv) = (t.count("nq")?, t.count("nv")?);
    if (nq, nv) != (NQ, NV) {
        return Err(t.err(format!("nq = {nq}, nv = {nv}; the model's are {NQ}, {NV}")));
    }
    let mut states = Vec::with_capacity(count);
    for s in 0..count {
        let mut q = SVector::<f64, NQ>::zeros();
        let mut va = [SVector::<f64, NV>::zeros(); 2];
        for x in q.iter_mut().chain(va.iter_mut().flat_map(|v| v.iter_mut())) {
            *x = t.number(s)?;
        }
        let [qd, qdd] = va;
        states.push(State { q, qd, qdd });
    }
    if states.is_empty() {
        return Err(t.err("no states"));
    }
    Ok(states)
}

/// Random states for a standalone run: joints in [−π, π], a floating base's position in
/// [−1, 1]³ and a unit quaternion (x y z w); v in [−2, 2], a in [−3, 3].
fn random_states<const NQ: usize, const NV: usize>(
    seed: u64,
    floating: bool,
) -> Vec<State<NQ, NV>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pi = std::f64::consts::PI;
    (0..DEFAULT_STATES)
        .map(|_| {
            let mut q = SVector::<f64, NQ>::from_fn(|_, _| rng.gen_range(-pi..pi));
            if floating {
                for x in q.fixed_rows_mut::<3>(0).iter_mut() {
                    *x = rng.gen_range(-1.0..1.0);
                }
                // Uniform in the unit ball (rejection), then normalized: uniform on S³.
                let quat = loop {
                    let c = SVector::<f64, 4>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
                    if (0.01..1.0).contains(&c.norm_squared()) {
                        break c.normalize();
                    }
                };
                q.fixed_rows_mut::<4>(3).copy_from(&quat);
            }
            State {
                q,
                qd: SVector::from_fn(|_, _| rng.gen_range(-2.0..2.0)),
                qdd: SVector::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
            }
        })
        .collect()
}

/// The states of a robot: its states file when `ROBODYN_COMPARE_STATES` is set, else random.
fn states_of<const NQ: usize, const NV: usize, const P: usize, R: Timed<NQ, NV, P>>(
    name: &str,
    seed: u64,
    settings: &Settings,
) -> Result<Vec<State<NQ, NV>>, String> {
    // A floating base's first six coordinates are the base's, not joints of the states file.
    let joints = &R::COORDINATES[if R::FLOATING { 6 } else { 0 }..];
    match &settings.states_dir {
        Some(dir) => read_states(&dir.join(format!("{name}.txt")), name, R::FLOATING, joints),
        None => Ok(random_states(seed, R::FLOATING)),
    }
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
    /// The values at every state, keyed as the driver's.
    values: Vec<Map<String, Value>>,
    /// max over states of |Y a − τ| / |τ| (robodyn's regressor against its own inverse dynamics).
    regressor_residual: f64,
}

/// Times and evaluates the functions every robot has.
fn bench_common<const NQ: usize, const NV: usize, const P: usize, R: Timed<NQ, NV, P>>(
    name: &'static str,
    robot: &R,
    s: &[State<NQ, NV>],
    settings: &Settings,
) -> RobotReport {
    let n = s.len();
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
        // the forward dynamics' torque is the state's a vector read as torques (as the driver)
        (
            "forward_dynamics",
            time_sweeps(n, settings, |k| {
                let st = black_box(&s[k]);
                let _ = black_box(robot.forward_dynamics(&st.q, &st.qd, &st.qdd));
            }),
        ),
    ];
    let a = robot.coefficients();
    let mut regressor_residual: f64 = 0.0;
    let values = s
        .iter()
        .map(|st| {
            let tau = robot.inverse_dynamics(&st.q, &st.qd, &st.qdd);
            let y_a = robot.regressor(&st.q, &st.qd, &st.qdd) * a;
            regressor_residual =
                regressor_residual.max((y_a - tau).norm() / tau.norm().max(f64::MIN_POSITIVE));
            let v = json!({
                "M": rows(&robot.mass_matrix(&st.q)),
                "tau": entries(&tau),
                "g": entries(&robot.gravity(&st.q)),
                "J": rows(&robot.tool_jacobian(&st.q)),
                "Jdot_qd": entries(&robot.tool_jacobian_dot_qdot(&st.q, &st.qd)),
                "regressor_tau": entries(&y_a),
                "qdd_forward": robot
                    .forward_dynamics(&st.q, &st.qd, &st.qdd)
                    .map(|v| entries(&v))
                    .unwrap_or(Value::Null),
            });
            match v {
                Value::Object(m) => m,
                _ => unreachable!("json! of an object literal"),
            }
        })
        .collect();
    RobotReport {
        name,
        timings,
        values,
        regressor_residual,
    }
}

/// The derivatives and `M⁻¹`: timings, and `dtau_dq`, `dqdd_dq` among the values.
fn bench_derivatives<const NQ: usize, const NV: usize, const P: usize, R>(
    report: &mut RobotReport,
    robot: &R,
    s: &[State<NQ, NV>],
    settings: &Settings,
) where
    R: TimedDerivatives<NQ, NV, P>,
{
    let n = s.len();
    report.timings.extend([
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
        (
            "forward_dynamics_derivatives",
            time_sweeps(n, settings, |k| {
                let st = black_box(&s[k]);
                let _ = black_box(robot.forward_dynamics_derivatives(&st.q, &st.qd, &st.qdd));
            }),
        ),
    ]);
    for (v, st) in report.values.iter_mut().zip(s) {
        let dtau = robot.inverse_dynamics_derivatives(&st.q, &st.qd, &st.qdd);
        v.insert("dtau_dq".into(), rows(&dtau.0));
        let dqdd = robot.forward_dynamics_derivatives(&st.q, &st.qd, &st.qdd);
        v.insert(
            "dqdd_dq".into(),
            dqdd.map(|d| rows(&d.0)).unwrap_or(Value::Null),
        );
    }
}

/// A fixed-base robot: the common functions, the derivatives and `M⁻¹`.
fn bench_fixed<const N: usize, const P: usize, R: TimedDerivatives<N, N, P>>(
    name: &'static str,
    robot: &R,
    seed: u64,
    settings: &Settings,
) -> Result<RobotReport, String> {
    let s = &states_of::<N, N, P, R>(name, seed, settings)?;
    let mut report = bench_common(name, robot, s, settings);
    bench_derivatives(&mut report, robot, s, settings);
    Ok(report)
}

/// A floating-base robot: the common functions, the derivatives and `M⁻¹`, `A_g` and `C(q, v)`.
fn bench_floating<const NQ: usize, const NV: usize, const P: usize, R>(
    name: &'static str,
    robot: &R,
    seed: u64,
    settings: &Settings,
) -> Result<RobotReport, String>
where
    R: TimedFloating<NQ, NV, P>,
{
    let s = &states_of::<NQ, NV, P, R>(name, seed, settings)?;
    let mut report = bench_common(name, robot, s, settings);
    bench_derivatives(&mut report, robot, s, settings);
    report.timings.push((
        "centroidal_map",
        time_sweeps(s.len(), settings, |k| {
            black_box(robot.centroidal_map(black_box(&s[k].q)));
        }),
    ));
    report.timings.push((
        "coriolis_matrix",
        time_sweeps(s.len(), settings, |k| {
            black_box(robot.coriolis_matrix(black_box(&s[k].q), black_box(&s[k].qd)));
        }),
    ));
    for (v, st) in report.values.iter_mut().zip(s) {
        v.insert("Ag".into(), rows(&robot.centroidal_map(&st.q)));
        v.insert("C".into(), rows(&robot.coriolis_matrix(&st.q, &st.qd)));
    }
    Ok(report)
}

/// One robot's bench: its name and how to run it.
type RobotBench = (&'static str, fn(&Settings) -> Result<RobotReport, String>);

/// Every robot, in the harness's order (the seeds are for standalone runs' random states).
fn robots() -> Vec<RobotBench> {
    FIXED_ROBOTS.iter().chain(RANDOM_ROBOTS).copied().collect()
}

/// The random chains, when the tests crate was built with `ROBODYN_BENCH_RANDOM_CHAINS=1`.
#[cfg(robodyn_random_chains)]
const RANDOM_ROBOTS: &[RobotBench] = &[
    ("random_6_1", |s| {
        bench_fixed("random_6_1", &random_6_1::Random61::default(), 19, s)
    }),
    ("random_12_1", |s| {
        bench_fixed("random_12_1", &random_12_1::Random121::default(), 20, s)
    }),
    ("random_24_1", |s| {
        bench_fixed("random_24_1", &random_24_1::Random241::default(), 21, s)
    }),
];
#[cfg(not(robodyn_random_chains))]
const RANDOM_ROBOTS: &[RobotBench] = &[];

/// `ROBODYN_COMPARE_RANDOM_OUT=DIR`: instead of timing, writes for each random chain compiled
/// into this bench `random_N_SEED.urdf` (for Pinocchio), `.toml` (the model file it was
/// generated from) and `.rs` (its module, generated again here and timed), and
/// `random_chains.json` with each one's generation time and source size.
fn write_random_chains(dir: &Path) -> Result<(), String> {
    if !cfg!(robodyn_random_chains) {
        return Err(
            "ROBODYN_COMPARE_RANDOM_OUT: this bench was built without the random chains \
             (build the tests crate with ROBODYN_BENCH_RANDOM_CHAINS=1)"
                .into(),
        );
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut report = Map::new();
    for (joints, seed) in robodyn_tests::random_chain::BENCH {
        let name = format!("random_{joints}_{seed}");
        let write = |ext: &str, text: &str| {
            let path = dir.join(format!("{name}.{ext}"));
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
        };
        let toml = robodyn_tests::random_chain::toml(joints, seed);
        write("urdf", &robodyn_tests::random_chain::urdf(joints, seed))?;
        write("toml", &toml)?;
        let t0 = Instant::now();
        let source = robodyn_codegen::generate_str(&toml, &format!("{name}.toml"), &name)
            .map_err(|e| format!("{name}.toml: {e}"))?;
        let seconds = t0.elapsed().as_secs_f64();
        write("rs", &source)?;
        report.insert(
            name,
            json!({
                "joints": joints,
                "generation_s": seconds,
                "source_bytes": source.len(),
                "source_lines": source.lines().count(),
            }),
        );
    }
    let path = dir.join("random_chains.json");
    let text = serde_json::to_string(&Value::Object(report)).map_err(|e| e.to_string())?;
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The robots always built: the shipped models'.
const FIXED_ROBOTS: [RobotBench; 8] = [
    ("panda", |s| {
        bench_fixed("panda", &panda::Panda::default(), 11, s)
    }),
    ("ur5", |s| bench_fixed("ur5", &ur5::Ur5::default(), 12, s)),
    ("xarm7", |s| {
        bench_fixed("xarm7", &xarm7::Xarm7::default(), 13, s)
    }),
    ("iiwa", |s| {
        bench_fixed("iiwa", &iiwa::Iiwa::default(), 14, s)
    }),
    ("allegro_hand", |s| {
        bench_fixed("allegro_hand", &allegro_hand::AllegroHand::default(), 15, s)
    }),
    ("panda_fingers", |s| {
        bench_fixed(
            "panda_fingers",
            &panda_fingers::PandaFingers::default(),
            16,
            s,
        )
    }),
    ("solo12", |s| {
        bench_floating("solo12", &solo12::Solo12::default(), 17, s)
    }),
    ("talos_reduced", |s| {
        bench_floating(
            "talos_reduced",
            &talos_reduced::TalosReduced::default(),
            18,
            s,
        )
    }),
];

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
    if let Some(dir) = std::env::var_os("ROBODYN_COMPARE_RANDOM_OUT") {
        return write_random_chains(Path::new(&dir));
    }
    let settings = Settings::from_env()?;
    let robots = robots();
    if let Some(wanted) = &settings.robots {
        if let Some(bad) = wanted.iter().find(|w| !robots.iter().any(|(n, _)| n == w)) {
            let known: Vec<&str> = robots.iter().map(|(n, _)| *n).collect();
            let hint = if bad.starts_with("random_") && !cfg!(robodyn_random_chains) {
                "; the random chains need the tests crate built with ROBODYN_BENCH_RANDOM_CHAINS=1"
            } else {
                ""
            };
            return Err(format!(
                "ROBODYN_COMPARE_ROBOTS: unknown robot `{bad}` (known: {}){hint}",
                known.join(", ")
            ));
        }
    }
    let reports = robots
        .iter()
        .filter(|(name, _)| settings.wants(name))
        .map(|(_, bench)| bench(&settings))
        .collect::<Result<Vec<_>, String>>()?;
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
