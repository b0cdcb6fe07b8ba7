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
//! model (rotor–link coupling in `M`) puts the rates and accelerations of the motors carried
//! further out into the link equations; solving them outermost first still gives `θ` in closed
//! form, as a function of a longer link jet (the seed's 2R needs `q⁽⁶⁾`; see
//! [`ElasticInverse::order`]).
//!
//! Extra inputs are [`Var::Input`]: `q⁽ᵏ⁾_i = Input((k − 3) n + i)` for `k ≥ 3`, with `n` the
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
/// exactly. Inputs: link coordinates only (`Q`, `Qd`, `Qdd` below `links`, and
/// `q⁽ᵏ⁾ = Input((k − 3) L..(k − 2) L)` for `3 ≤ k ≤ order`).
#[derive(Debug, Clone)]
pub struct ElasticInverse {
    /// Number of link coordinates `L`.
    pub links: usize,
    /// The highest derivative of the link trajectory the function takes (4 for the reduced
    /// rotor model; more under the complete one, whose motor accelerations enter the link
    /// equations).
    pub order: usize,
    /// Whether the link equations involve no motor coordinate (the reduced rotor model's
    /// structure, which the feedback linearization relies on).
    pub decoupled: bool,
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
    /// Floating bases: the wrench on the base (base frame, force then torque) that the motion
    /// needs, which the environment (contacts) must supply; empty for a fixed base.
    pub base_wrench: Vec<Id>,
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
    /// joint each), then `u` (one per joint), then a floating base's wrench (6).
    pub fn outputs(&self) -> Vec<Id> {
        [
            &self.theta,
            &self.theta_dot,
            &self.theta_ddot,
            &self.u,
            &self.base_wrench,
        ]
        .into_iter()
        .flatten()
        .copied()
        .collect()
    }
}

/// The total time derivative along the jet of the first `n` coordinates up to `q⁽ᵒʳᵈᵉʳ⁾`: the
/// seeds `q → q̇ → q̈ → q⁽³⁾ → …`, with `q⁽ᵏ⁾_i = Input((k − 3) chunk + i)`. One differentiator
/// applied repeatedly gives every higher derivative, each step reusing the memo of the last.
pub fn total_derivative(a: &mut Arena, n: usize, chunk: usize, order: usize) -> Differentiator {
    let input = |k: usize, i: usize| Var::Input(((k - 3) * chunk + i) as u32);
    let mut seeds = Vec::new();
    for i in 0..n {
        seeds.push((Var::Q(i as u32), a.var(Var::Qd(i as u32))));
        seeds.push((Var::Qd(i as u32), a.var(Var::Qdd(i as u32))));
        if order >= 3 {
            seeds.push((Var::Qdd(i as u32), a.var(input(3, i))));
        }
        for k in 3..order {
            seeds.push((input(k, i), a.var(input(k + 1, i))));
        }
    }
    Differentiator::along(seeds)
}

/// `(d/dt x, d²/dt² x)` of each expression with the time derivative `dt` (see
/// [`total_derivative`]).
pub(crate) fn first_two(
    a: &mut Arena,
    dt: &mut Differentiator,
    exprs: &[Id],
) -> (Vec<Id>, Vec<Id>) {
    let dot: Vec<Id> = exprs.iter().map(|&x| dt.diff(a, x)).collect();
    let ddot = dot.iter().map(|&x| dt.diff(a, x)).collect();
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
    let mut dt = total_derivative(a, nq, nq, 4);
    let rigid = rigid(a, &mut dt, src.mass_matrix, src.gravity, src.tau_rigid);
    let elastic = (!robot.elastic().is_empty()).then(|| {
        let mut time_derivative = |a: &mut Arena, order: usize| {
            let links = robot.joints.len();
            total_derivative(a, links, links, order)
        };
        elastic(
            a,
            robot,
            src,
            Layout {
                base: 0,
                time_derivative: &mut time_derivative,
            },
        )
    });
    Jets { elastic, ..rigid }
}

/// `Ṁ`, `M̈`, `ġ`, `g̈` and the jet of `τ_r` with the time derivative `dt` (a fixed base's
/// [`total_derivative`] or a floating base's), without the elastic inverse dynamics.
pub(crate) fn rigid(
    a: &mut Arena,
    dt: &mut Differentiator,
    mass_matrix: &[Vec<Id>],
    gravity: &[Id],
    tau_rigid: &[Id],
) -> Jets {
    let n = mass_matrix.len();
    let (md, mdd) = first_two(a, dt, &mass_matrix.concat());
    let (gd, gdd) = first_two(a, dt, gravity);
    let (td, tdd) = first_two(a, dt, tau_rigid);
    Jets {
        mass_matrix_dot: crate::derivation::rows(&md, n),
        mass_matrix_ddot: crate::derivation::rows(&mdd, n),
        gravity_dot: gd,
        gravity_ddot: gdd,
        tau: tau_rigid.to_vec(),
        tau_dot: td,
        tau_ddot: tdd,
        elastic: None,
    }
}

/// The highest derivative of the link trajectory the generator derives an elastic inverse
/// dynamics for; a model that needs more (a long chain under the complete rotor model) gets no
/// `elastic_inverse_dynamics`, with a message naming the order.
pub const MAX_ELASTIC_ORDER: usize = 10;

/// Nodes the elastic inverse dynamics may add to the arena before its derivation stops (a
/// generated function of that size would not be worth compiling).
const NODE_BUDGET: usize = 600_000;

/// `(motor index, level)` for each motor coordinate in `x`: level 2 if its acceleration occurs,
/// 1 its rate, 0 its angle only.
fn motor_levels(a: &Arena, x: Id, links: usize) -> Vec<(usize, usize)> {
    let mut levels: Vec<(usize, usize)> = Vec::new();
    for id in a.reachable(&[x]) {
        let crate::expr::Node::Var(v) = a.node(id) else {
            continue;
        };
        let (i, level) = match *v {
            Var::Q(i) => (i as usize, 0),
            Var::Qd(i) => (i as usize, 1),
            Var::Qdd(i) => (i as usize, 2),
            _ => continue,
        };
        let Some(m) = i.checked_sub(links) else {
            continue;
        };
        match levels.iter_mut().find(|(k, _)| *k == m) {
            Some(e) => e.1 = e.1.max(level),
            None => levels.push((m, level)),
        }
    }
    levels.sort_unstable();
    levels
}

/// `⁽ᵏ⁾` for the `k`-th derivative.
pub fn superscript(k: usize) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits: String = k
        .to_string()
        .bytes()
        .map(|b| DIGITS[(b - b'0') as usize])
        .collect();
    format!("⁽{digits}⁾")
}

/// `1st`, `2nd`, `3rd`, `4th`, ...
fn ordinal(k: usize) -> String {
    let suffix = match (k % 10, k % 100) {
        (1, n) if n != 11 => "st",
        (2, n) if n != 12 => "nd",
        (3, n) if n != 13 => "rd",
        _ => "th",
    };
    format!("{k}{suffix}")
}

/// Where the rows of a model's `τ` are and how time is differentiated along a link trajectory.
pub(crate) struct Layout<'l> {
    /// Rows before the joints' in `τ`: 6 for a floating base (its wrench), 0 for a fixed one.
    pub base: usize,
    /// The total time derivative along the link-side motion, up to the given derivative of the
    /// link trajectory (for a fixed base [`total_derivative`] over the link coordinates; a
    /// floating base's moves its configuration along the base velocity).
    pub time_derivative: &'l mut dyn FnMut(&mut Arena, usize) -> Differentiator,
}

/// The elastic inverse dynamics. The link equation of elastic joint `j` is
/// `τ_L,j + K_j (q_j − θ_j) = 0`, where `τ_L,j` (links and rotors, no springs) involves the link
/// jet and, under the complete rotor model, the rates and accelerations of the motors carried
/// further out along the chain. Solving each equation for `θ_j` once the motors it involves are
/// known (outermost first) gives `θ_j = q_j + K_j⁻¹ τ_L,j` as a function of the link jet, whose
/// order grows by two with each motor acceleration it goes through; `θ̇_j` and `θ̈_j` are its
/// total time derivatives, and `u` is the inverse dynamics at the resulting state (a floating
/// base's rows of it the wrench the motion needs).
pub(crate) fn elastic(
    a: &mut Arena,
    robot: &Robot,
    src: &Sources<'_>,
    layout: Layout<'_>,
) -> ElasticInverse {
    let base = layout.base;
    let links = robot.joints.len();
    let elastic = robot.elastic();
    let ne = elastic.len();
    let mut stiffness = Vec::new();
    for &j in &elastic {
        // K_j = ∂τ_j/∂q_j of the elastic force k_j (q_j − θ_j) on the link row
        let mut d = Differentiator::new(Var::Q(j as u32));
        stiffness.push(d.diff(a, src.joint_forces[base + j]));
    }
    let empty = |why: String, order: usize| ElasticInverse {
        links,
        order,
        decoupled: false,
        theta: Vec::new(),
        theta_dot: Vec::new(),
        theta_ddot: Vec::new(),
        u: Vec::new(),
        stiffness: stiffness.clone(),
        base_wrench: Vec::new(),
        unsupported: Some(why),
    };
    let name = |k: usize| robot.joints[elastic[k]].name.clone();
    let link_rows: Vec<Id> = elastic.iter().map(|&j| src.tau_rigid[base + j]).collect();
    let deps: Vec<Vec<(usize, usize)>> = link_rows
        .iter()
        .map(|&x| motor_levels(a, x, links))
        .collect();
    // order[k]: the highest derivative of q in θ_k; solved outermost first
    let mut order: Vec<Option<usize>> = vec![None; ne];
    let mut sequence = Vec::new();
    while sequence.len() < ne {
        let ready = (0..ne).find(|&k| {
            order[k].is_none() && deps[k].iter().all(|&(m, _)| m != k && order[m].is_some())
        });
        let Some(k) = ready else {
            let stuck: Vec<String> = (0..ne)
                .filter(|&k| order[k].is_none())
                .map(|k| format!("`{}`", name(k)))
                .collect();
            return empty(
                format!(
                    "the link equations of joints {} involve their own motors' motion (a loop), so they cannot be solved for the motor angles",
                    stuck.join(", ")
                ),
                0,
            );
        };
        let o = deps[k]
            .iter()
            .map(|&(m, level)| order[m].unwrap_or(0) + level)
            .fold(2, usize::max);
        order[k] = Some(o);
        sequence.push(k);
    }
    let order: Vec<usize> = order.into_iter().map(|o| o.unwrap_or(0)).collect();
    // the base's rows, then per joint its motor's row (elastic) or its own
    let rows: Vec<Id> = (0..base)
        .map(|r| src.tau[r])
        .chain(
            (0..links).map(|j| match elastic.iter().position(|&e| e == j) {
                Some(k) => src.tau[base + links + k],
                None => src.tau[base + j],
            }),
        )
        .collect();
    let needed = rows
        .iter()
        .flat_map(|&x| motor_levels(a, x, links))
        .map(|(m, level)| order[m] + level)
        .chain(order.iter().map(|&o| o + 2))
        .fold(4, usize::max);
    let too_high = |what: &str| {
        format!(
            "it needs the link trajectory up to its {} derivative (q{}: each motor acceleration in a link equation adds two orders under the complete rotor model) and {what}; set `simplified_rotors = true` for the reduced model, which needs the 4th",
            ordinal(needed),
            superscript(needed)
        )
    };
    if needed > MAX_ELASTIC_ORDER {
        return empty(
            too_high(&format!(
                "the generator derives at most the {}",
                ordinal(MAX_ELASTIC_ORDER)
            )),
            needed,
        );
    }
    // the total time derivative along the link jet
    let mut dt = (layout.time_derivative)(a, needed);
    let start = a.len();
    let mut motion: Vec<Option<[Id; 3]>> = vec![None; ne];
    for &k in &sequence {
        let Some(inv) = a.recip(stiffness[k]) else {
            return empty(format!("joint `{}` has zero stiffness", name(k)), needed);
        };
        let tl = substitute_motors(a, &[link_rows[k]], links, &motion)[0];
        let j = Var::Q(elastic[k] as u32);
        let b = a.var(j);
        let p = a.mul2(inv, tl);
        let s = a.add2(b, p);
        let theta = a.share(s);
        let theta_dot = dt.diff(a, theta);
        let theta_ddot = dt.diff(a, theta_dot);
        motion[k] = Some([theta, theta_dot, theta_ddot]);
        if a.len() - start > NODE_BUDGET {
            return empty(
                too_high("its expressions outgrow the generator's size budget"),
                needed,
            );
        }
    }
    // one substitution for every row: the rows share the recursion's program
    let mut u = substitute_motors(a, &rows, links, &motion);
    let u_joints = u.split_off(base);
    let pick = |w: usize| -> Vec<Id> { motion.iter().flatten().map(|m| m[w]).collect() };
    ElasticInverse {
        links,
        order: needed,
        decoupled: deps.iter().all(Vec::is_empty),
        theta: pick(0),
        theta_dot: pick(1),
        theta_ddot: pick(2),
        u: u_joints,
        stiffness,
        base_wrench: u,
        unsupported: None,
    }
}

/// `xs` with the motor coordinates (`Q`, `Qd`, `Qdd` from `links` on) replaced by the motor
/// motion found so far (`[θ, θ̇, θ̈]` per elastic joint).
fn substitute_motors(
    a: &mut Arena,
    xs: &[Id],
    links: usize,
    motion: &[Option<[Id; 3]>],
) -> Vec<Id> {
    let map = |_: &mut Arena, v: Var| -> Option<Id> {
        let (i, which) = match v {
            Var::Q(i) => (i as usize, 0),
            Var::Qd(i) => (i as usize, 1),
            Var::Qdd(i) => (i as usize, 2),
            _ => return None,
        };
        let k = i.checked_sub(links)?;
        motion.get(k).copied().flatten().map(|m| m[which])
    };
    let mut s = Substitution::new(&map);
    xs.iter().map(|&x| s.apply(a, x)).collect()
}
