//! Time derivatives of the dynamics along a trajectory, and the exact inverse dynamics of robots
//! with elastic joints that they make possible.
//!
//! A trajectory is given by its jet `(q, q̇, q̈, q⁽³⁾, q⁽⁴⁾)`. The total time derivative of an
//! expression is its directional derivative with `q̇` as the seed of `q`, `q̈` of `q̇`, `q⁽³⁾` of
//! `q̈` and `q⁽⁴⁾` of `q⁽³⁾` ([`Differentiator::along`]): Taylor mode through the shared program
//! of the recursion, so `τ`, `τ̇` and `τ̈` share every subexpression, and the second derivative
//! is the first one differentiated again, not a separate expansion.
//!
//! Elastic joints, reduced model (`simplified_rotors = true`, Spong): the link equations
//! `τ_L(q, q̇, q̈) + K (q − θ) = 0` do not involve the motor coordinates `θ` (motor angles
//! reflected through the gear), so a link trajectory fixes `θ = q + K⁻¹ τ_L`, its derivatives
//! `θ̇ = q̇ + K⁻¹ τ̇_L`, `θ̈ = q̈ + K⁻¹ τ̈_L`, and the motor torques `u` are the motor rows of the
//! full inverse dynamics at that state (`B θ̈ + K (θ − q)` plus motor friction). The complete
//! model (rotor–link coupling in `M`) couples `θ̈` into the link equations and needs higher
//! derivatives of `q`; it is not generated (see [`ElasticInverse::unsupported`]).
//!
//! Extra inputs are [`Var::Input`]: `q⁽³⁾_i = Input(i)`, `q⁽⁴⁾_i = Input(n + i)`, with `n` the
//! number of coordinates the function takes.

use crate::derivatives::Matrix;
use crate::expr::transform::{Differentiator, Substitution};
use crate::expr::{Arena, Id, Var};
use crate::model::Robot;

/// Time derivatives of `M`, `g` and the rigid-body `τ`.
#[derive(Debug, Clone)]
pub struct Jets {
    /// `Ṁ(q, q̇)` (inertial coefficients).
    pub mass_matrix_dot: Matrix,
    /// `M̈(q, q̇, q̈)` (inertial coefficients).
    pub mass_matrix_ddot: Matrix,
    /// `ġ(q, q̇)` (dynamic coefficients).
    pub gravity_dot: Vec<Id>,
    /// `g̈(q, q̇, q̈)`.
    pub gravity_ddot: Vec<Id>,
    /// `τ_r = M q̈ + c + g` (links and rotors; no springs, no friction).
    pub tau: Vec<Id>,
    /// `τ̇_r` (`q⁽³⁾ = Input(0..NQ)`).
    pub tau_dot: Vec<Id>,
    /// `τ̈_r` (`q⁽³⁾ = Input(0..NQ)`, `q⁽⁴⁾ = Input(NQ..2 NQ)`).
    pub tau_ddot: Vec<Id>,
    /// The elastic inverse dynamics, for models with elastic joints.
    pub elastic: Option<ElasticInverse>,
}

/// Motor trajectory and torques that make the links of an elastic robot follow a trajectory
/// exactly. Inputs: link coordinates only (`Q`, `Qd`, `Qdd` below `links`, `q⁽³⁾ = Input(0..L)`,
/// `q⁽⁴⁾ = Input(L..2L)`).
#[derive(Debug, Clone)]
pub struct ElasticInverse {
    /// Number of link coordinates `L`.
    pub links: usize,
    /// `θ` (one per elastic joint, in joint order).
    pub theta: Vec<Id>,
    /// `θ̇`.
    pub theta_dot: Vec<Id>,
    /// `θ̈`.
    pub theta_ddot: Vec<Id>,
    /// Actuator torques, one per joint: the motor torque of an elastic joint, the joint torque of
    /// a rigid one.
    pub u: Vec<Id>,
    /// The stiffness `K` of each elastic joint (dynamic coefficients), for every elastic model.
    pub stiffness: Vec<Id>,
    /// Why the function is not generated for this model (`Some`: the expressions above are
    /// empty).
    pub unsupported: Option<String>,
}

impl Jets {
    /// The outputs of the generated `inverse_dynamics_jet`: `τ_r`, `τ̇_r`, `τ̈_r`.
    pub fn jet_outputs(&self) -> Vec<Id> {
        [&self.tau, &self.tau_dot, &self.tau_ddot]
            .into_iter()
            .flatten()
            .copied()
            .collect()
    }
}

impl ElasticInverse {
    /// The outputs of the generated `elastic_inverse_dynamics`: `θ`, `θ̇`, `θ̈` (one per elastic
    /// joint each), then `u` (one per joint).
    pub fn outputs(&self) -> Vec<Id> {
        [&self.theta, &self.theta_dot, &self.theta_ddot, &self.u]
            .into_iter()
            .flatten()
            .copied()
            .collect()
    }
}

/// `(d/dt x, d²/dt² x)` of each expression along the jet of the first `n` coordinates, with
/// `q⁽³⁾_i = Input(i)` and `q⁽⁴⁾_i = Input(chunk + i)`.
pub fn time_derivatives(a: &mut Arena, exprs: &[Id], n: usize, chunk: usize) -> (Vec<Id>, Vec<Id>) {
    let mut first = Vec::new();
    for i in 0..n as u32 {
        first.push((Var::Q(i), a.var(Var::Qd(i))));
        first.push((Var::Qd(i), a.var(Var::Qdd(i))));
        first.push((Var::Qdd(i), a.var(Var::Input(i))));
    }
    let mut second = first.clone();
    for i in 0..n as u32 {
        second.push((Var::Input(i), a.var(Var::Input(chunk as u32 + i))));
    }
    let mut d1 = Differentiator::along(first);
    let dot: Vec<Id> = exprs.iter().map(|&x| d1.diff(a, x)).collect();
    let mut d2 = Differentiator::along(second);
    let ddot = dot.iter().map(|&x| d2.diff(a, x)).collect();
    (dot, ddot)
}

/// The expressions the jets are taken of.
pub struct Sources<'s> {
    /// `M(q)` (inertial coefficients).
    pub mass_matrix: &'s [Vec<Id>],
    /// `g(q)` (dynamic coefficients).
    pub gravity: &'s [Id],
    /// `τ_r(q, q̇, q̈)` without springs and friction (dynamic coefficients).
    pub tau_rigid: &'s [Id],
    /// The full `τ` (dynamic coefficients).
    pub tau: &'s [Id],
    /// `τ_j(q, q̇)`: elastic and friction forces (dynamic coefficients).
    pub joint_forces: &'s [Id],
}

/// Builds [`Jets`] for `robot`.
pub fn derive(a: &mut Arena, robot: &Robot, src: &Sources<'_>) -> Jets {
    let nq = robot.dof();
    let flat = src.mass_matrix.concat();
    let (md, mdd) = time_derivatives(a, &flat, nq, nq);
    let rows = |v: Vec<Id>| -> Matrix {
        if nq == 0 {
            return Vec::new();
        }
        v.chunks(nq).map(|c| c.to_vec()).collect()
    };
    let (gd, gdd) = time_derivatives(a, src.gravity, nq, nq);
    let (td, tdd) = time_derivatives(a, src.tau_rigid, nq, nq);
    let elastic = (!robot.elastic().is_empty()).then(|| elastic(a, robot, src));
    Jets {
        mass_matrix_dot: rows(md),
        mass_matrix_ddot: rows(mdd),
        gravity_dot: gd,
        gravity_ddot: gdd,
        tau: src.tau_rigid.to_vec(),
        tau_dot: td,
        tau_ddot: tdd,
        elastic,
    }
}

fn elastic(a: &mut Arena, robot: &Robot, src: &Sources<'_>) -> ElasticInverse {
    let links = robot.joints.len();
    let elastic = robot.elastic();
    let mut stiffness = Vec::new();
    for &j in &elastic {
        // K_j = ∂τ_j/∂q_j of the elastic force k_j (q_j − θ_j) on the link row
        let mut d = Differentiator::new(Var::Q(j as u32));
        stiffness.push(d.diff(a, src.joint_forces[j]));
    }
    let motor = |v: Var| matches!(v, Var::Q(i) | Var::Qd(i) | Var::Qdd(i) if i as usize >= links);
    let empty = |why: String| ElasticInverse {
        links,
        theta: Vec::new(),
        theta_dot: Vec::new(),
        theta_ddot: Vec::new(),
        u: Vec::new(),
        stiffness: stiffness.clone(),
        unsupported: Some(why),
    };
    // the link rows of the elastic joints must not involve the motors (reduced model)
    for &j in &elastic {
        if a.depends_on(src.tau_rigid[j], motor) {
            return empty(format!(
                "the link equation of joint `{}` involves the motor coordinates (complete rotor model: the inverse dynamics needs derivatives of q beyond the fourth); set `simplified_rotors = true` for the reduced model",
                robot.joints[j].name
            ));
        }
    }
    let link_rows: Vec<Id> = elastic.iter().map(|&j| src.tau_rigid[j]).collect();
    let (d1, d2) = time_derivatives(a, &link_rows, links, links);
    let mut theta = Vec::new();
    let mut theta_dot = Vec::new();
    let mut theta_ddot = Vec::new();
    for (k, &j) in elastic.iter().enumerate() {
        let Some(inv) = a.recip(stiffness[k]) else {
            return empty(format!(
                "joint `{}` has zero stiffness",
                robot.joints[j].name
            ));
        };
        for (out, base, tl) in [
            (&mut theta, Var::Q(j as u32), link_rows[k]),
            (&mut theta_dot, Var::Qd(j as u32), d1[k]),
            (&mut theta_ddot, Var::Qdd(j as u32), d2[k]),
        ] {
            let b = a.var(base);
            let p = a.mul2(inv, tl);
            let s = a.add2(b, p);
            out.push(a.share(s));
        }
    }
    let map = |_: &mut Arena, v: Var| -> Option<Id> {
        let (i, which) = match v {
            Var::Q(i) => (i as usize, 0),
            Var::Qd(i) => (i as usize, 1),
            Var::Qdd(i) => (i as usize, 2),
            _ => return None,
        };
        let k = i.checked_sub(links)?;
        Some([&theta, &theta_dot, &theta_ddot][which][k])
    };
    let mut s = Substitution::new(&map);
    let u = (0..links)
        .map(|j| match elastic.iter().position(|&e| e == j) {
            Some(k) => s.apply(a, src.tau[links + k]),
            None => s.apply(a, src.tau[j]),
        })
        .collect();
    ElasticInverse {
        links,
        theta,
        theta_dot,
        theta_ddot,
        u,
        stiffness,
        unsupported: None,
    }
}
