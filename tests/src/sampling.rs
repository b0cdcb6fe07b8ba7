//! Seeded sampling of symbolic parameter values and of states `(q, q̇, q̈)`.
//!
//! Parameters: a symbol with a non-zero nominal value is drawn uniformly within ±25 % of it; a
//! symbol whose nominal value is zero (or missing nominal) gets a small value of either sign
//! (±1e-3, in the unit of the parameter) so that it is generic, not zero. Draws that are not
//! physical (negative mass, rotor inertia or friction, inertia tensor about the centre of mass not
//! positive semi-definite, zero gear ratio, non-positive stiffness) are rejected and redrawn with
//! the small values halved every ten attempts.

use nalgebra::{Matrix3, SymmetricEigen};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use robodyn_codegen::model::{Geometry, JointKind, Robot, Scalar};

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A seed for one test of one model: FNV-1a of the model name, mixed with `salt`.
pub fn seed_for(model: &str, salt: u64) -> u64 {
    model.bytes().fold(0xcbf2_9ce4_8422_2325 ^ salt, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A state of a model with `q`, `q̇`, `q̈` as plain vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Coordinates.
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
}

fn eval(s: &Scalar, values: &[f64]) -> f64 {
    s.eval(&|i| values[i])
}

/// Why `values` are not physical for `robot`, if they are not.
pub fn physical_problem(robot: &Robot, values: &[f64]) -> Option<String> {
    for j in &robot.joints {
        let l = &j.link;
        let m = eval(&l.mass, values);
        if m < 0.0 {
            return Some(format!("link {}: mass {m}", j.name));
        }
        let v: Vec<f64> = l.inertia.iter().map(|s| eval(s, values)).collect();
        let i = Matrix3::new(v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2]);
        let scale = i.abs().max().max(1e-300);
        let min = SymmetricEigen::new(i).eigenvalues.min();
        if min < -1e-12 * scale {
            return Some(format!("link {}: inertia eigenvalue {min}", j.name));
        }
        if let Some(mo) = &j.motor {
            for (what, s) in [
                ("rotor mass", &mo.mass),
                ("rotor inertia", &mo.inertia),
                ("transverse inertia", &mo.transverse),
            ] {
                let x = eval(s, values);
                if x < 0.0 {
                    return Some(format!("joint {}: {what} {x}", j.name));
                }
            }
            if eval(&mo.ratio, values) == 0.0 {
                return Some(format!("joint {}: zero gear ratio", j.name));
            }
        }
        if j.stiffness.as_ref().is_some_and(|k| eval(k, values) <= 0.0) {
            return Some(format!("joint {}: stiffness", j.name));
        }
        for s in [&j.friction.viscous, &j.friction.coulomb]
            .into_iter()
            .flatten()
        {
            if eval(s, values) < 0.0 {
                return Some(format!("joint {}: negative friction", j.name));
            }
        }
    }
    None
}

/// A physical random draw of all symbolic parameters; symbols marked in `keep` keep the value
/// given in `base` (pass `None` to draw everything).
pub fn draw_parameters_keeping(
    robot: &Robot,
    rng: &mut impl Rng,
    keep: Option<(&[bool], &[f64])>,
) -> Vec<f64> {
    for attempt in 0..1000 {
        let small = 1e-3 * 0.5f64.powi(attempt / 10);
        let values: Vec<f64> = robot
            .symbols
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let u: f64 = rng.gen_range(-1.0..1.0);
                match keep {
                    Some((mask, base)) if mask[i] => base[i],
                    _ => match s.nominal {
                        Some(n) if n != 0.0 => n * (1.0 + 0.25 * u),
                        _ => small * u,
                    },
                }
            })
            .collect();
        if physical_problem(robot, &values).is_none() {
            return values;
        }
    }
    panic!("model `{}`: no physical parameter draw found", robot.name)
}

/// A physical random draw of all symbolic parameters.
pub fn draw_parameters(robot: &Robot, rng: &mut impl Rng) -> Vec<f64> {
    draw_parameters_keeping(robot, rng, None)
}

/// The nominal values (1 for a symbol without one).
pub fn nominal_parameters(robot: &Robot) -> Vec<f64> {
    robot
        .symbols
        .iter()
        .map(|s| s.nominal.unwrap_or(1.0))
        .collect()
}

fn mark_params(s: &Scalar, out: &mut [bool]) {
    match s {
        Scalar::Num(_) | Scalar::Pi => {}
        Scalar::Param(i) => out[*i] = true,
        Scalar::Neg(a) | Scalar::Pow(a, _) | Scalar::Sin(a) | Scalar::Cos(a) | Scalar::Sqrt(a) => {
            mark_params(a, out)
        }
        Scalar::Add(a, b) | Scalar::Sub(a, b) | Scalar::Mul(a, b) | Scalar::Div(a, b) => {
            mark_params(a, out);
            mark_params(b, out);
        }
    }
}

/// Symbols that a regressor may legitimately depend on: those in the joint geometry, the
/// gravity vector and the gear ratios (everything else is a dynamic parameter).
pub fn kinematic_symbols(robot: &Robot) -> Vec<bool> {
    let mut out = vec![false; robot.symbols.len()];
    for s in &robot.gravity {
        mark_params(s, &mut out);
    }
    for j in &robot.joints {
        match &j.geometry {
            Geometry::Dh { a, alpha, d, theta } | Geometry::Mdh { a, alpha, d, theta } => {
                for s in [a, alpha, d, theta] {
                    mark_params(s, &mut out);
                }
            }
            Geometry::Origin { xyz, rpy, .. } => {
                for s in xyz.iter().chain(rpy.iter()) {
                    mark_params(s, &mut out);
                }
            }
        }
        if let Some(m) = &j.motor {
            mark_params(&m.ratio, &mut out);
        }
    }
    out
}

/// Symbols that appear in friction coefficients (set them to zero for a conservative model).
pub fn friction_symbols(robot: &Robot) -> Vec<bool> {
    let mut out = vec![false; robot.symbols.len()];
    for j in &robot.joints {
        for s in [&j.friction.viscous, &j.friction.coulomb]
            .into_iter()
            .flatten()
        {
            mark_params(s, &mut out);
        }
    }
    out
}

/// A random state: revolute angles in [−π, π], prismatic displacements in [−0.3, 0.3] m
/// (motor coordinates like their joints), rates in [−2, 2] (prismatic [−0.5, 0.5]),
/// accelerations in [−3, 3].
pub fn draw_state(robot: &Robot, rng: &mut impl Rng) -> State {
    let kinds: Vec<JointKind> = robot
        .joints
        .iter()
        .map(|j| j.kind)
        .chain(robot.elastic().into_iter().map(|j| robot.joints[j].kind))
        .collect();
    let mut state = State {
        q: Vec::new(),
        qd: Vec::new(),
        qdd: Vec::new(),
    };
    for k in kinds {
        let (qr, vr) = match k {
            JointKind::Revolute => (std::f64::consts::PI, 2.0),
            JointKind::Prismatic => (0.3, 0.5),
        };
        state.q.push(rng.gen_range(-qr..qr));
        state.qd.push(rng.gen_range(-vr..vr));
        state.qdd.push(rng.gen_range(-3.0..3.0));
    }
    state
}
