//! What the numeric recursions cost on a model: the operation counts that the generated
//! functions are measured against (`robodyn show --stats`).
//!
//! The same recursive algorithms as the generated code (composite rigid bodies for `M`,
//! Newton–Euler for `τ`, `g`, `c`, its velocity derivative for `C`, the derivatives of the
//! Newton–Euler recursion with respect to every standard parameter for the regressors, the
//! frame recursions for `J` and `J̇q̇`) are run on a copy of the model in which every number a
//! numeric implementation would read from memory is an opaque input: each fixed joint transform
//! a dense rotation and translation, each body's ten standard parameters, the rotors', springs'
//! and friction constants, gravity. Nothing folds then, as nothing folds in a numeric recursion,
//! except what every joint model exploits (a joint turns about or slides along its local z axis).
//! Per-body quantities are shared temporaries and no parallel axes are merged. The program is
//! counted by the emitter's own counter, so both sides are counted the same way.

use super::bodies::{self, Dynamics, Rotor};
use super::chain::Chain;
use super::inertia::Std;
use super::kinematics;
use super::rnea::{self, Terms};
use super::spatial::Transform;
use crate::derivation::Derivation;
use crate::emit::stats::{self, OpCount};
use crate::expr::transform::Differentiator;
use crate::expr::{Arena, Id, Number, Var};
use crate::model::Robot;

/// Operation counts of the numeric recursions of one model (see the module documentation).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reference {
    /// `M(q)`, composite rigid bodies.
    pub mass_matrix: OpCount,
    /// `τ(q, q̇, q̈)`, Newton–Euler.
    pub inverse_dynamics: OpCount,
    /// `g(q)`.
    pub gravity: OpCount,
    /// `c(q, q̇)`.
    pub coriolis: OpCount,
    /// `C(q, q̇) = ½ ∂c/∂q̇`.
    pub coriolis_matrix: OpCount,
    /// `Y_M(q, q̈)` of all standard parameters.
    pub inertial_regressor: OpCount,
    /// `Y(q, q̇, q̈)` of all standard parameters.
    pub regressor: OpCount,
    /// Per named frame: its name, `J` and `J̇q̇`.
    pub frames: Vec<(String, OpCount, OpCount)>,
}

/// Hands out fresh opaque inputs.
struct Inputs(u32);

impl Inputs {
    fn next(&mut self, a: &mut Arena) -> Id {
        self.0 += 1;
        a.var(Var::Input(self.0 - 1))
    }
    fn vec3(&mut self, a: &mut Arena) -> [Id; 3] {
        [self.next(a), self.next(a), self.next(a)]
    }
    fn transform(&mut self, a: &mut Arena) -> Transform {
        Transform {
            r: [self.vec3(a), self.vec3(a), self.vec3(a)],
            p: self.vec3(a),
        }
    }
    fn like(&mut self, a: &mut Arena, x: Option<Id>) -> Option<Id> {
        x.map(|_| self.next(a))
    }
}

/// The operation counts of the numeric recursions of `robot`.
pub fn counts(robot: &Robot) -> Reference {
    let mut a = Arena::new();
    let mut inputs = Inputs(0);
    let model = Chain::new(&mut a, robot);
    let chain = Chain {
        c: (0..model.len()).map(|_| inputs.transform(&mut a)).collect(),
        post: (0..model.len()).map(|_| inputs.transform(&mut a)).collect(),
        merge_parallel: false,
        shared: true,
        ..model.clone()
    };
    let phys = bodies::physical(&mut a, robot, &model);
    // the inertial parameters, each an opaque input: the regressor's columns
    let first_param = inputs.0;
    let generic_bodies: Vec<Std> = phys
        .bodies
        .iter()
        .map(|_| Std::from_array(std::array::from_fn(|_| inputs.next(&mut a))))
        .collect();
    let rotors: Vec<Option<Rotor>> = phys
        .rotors
        .iter()
        .map(|r| {
            r.map(|_| Rotor {
                spin: inputs.next(&mut a),
                ratio: inputs.next(&mut a),
            })
        })
        .collect();
    let params: Vec<Var> = (first_param..inputs.0).map(Var::Input).collect();
    let stiffness: Vec<Option<Id>> = phys
        .stiffness
        .iter()
        .map(|&x| inputs.like(&mut a, x))
        .collect();
    let viscous: Vec<Option<Id>> = phys
        .viscous
        .iter()
        .map(|&x| inputs.like(&mut a, x))
        .collect();
    let coulomb: Vec<Option<Id>> = phys
        .coulomb
        .iter()
        .map(|&x| inputs.like(&mut a, x))
        .collect();
    let gravity = inputs.vec3(&mut a);
    let d = Dynamics {
        bodies: generic_bodies,
        rotors,
        stiffness,
        viscous,
        coulomb,
        gravity,
        ..phys
    };
    let nq = d.nq;
    let vars = |a: &mut Arena, f: fn(u32) -> Var| -> Vec<Id> {
        (0..nq).map(|i| a.var(f(i as u32))).collect()
    };
    let qd = vars(&mut a, Var::Qd);
    let qdd = vars(&mut a, Var::Qdd);
    let zeros = vec![a.zero(); nq];

    let m = super::crba::mass_matrix(&mut a, &chain, &d);
    let upper: Vec<Id> = (0..nq).flat_map(|i| m[i][i..].to_vec()).collect();
    let tau = rnea::inverse_dynamics(&mut a, &chain, &d, &qd, &qdd, Terms::ALL);
    let g = rnea::inverse_dynamics(&mut a, &chain, &d, &zeros, &zeros, Terms::RIGID);
    let c = rnea::inverse_dynamics(&mut a, &chain, &d, &qd, &zeros, Terms::INERTIAL);
    let half = a.num(Number::ratio(1, 2));
    let mut cm = Vec::with_capacity(nq * nq);
    for j in 0..nq {
        let mut diff = Differentiator::new(Var::Qd(j as u32));
        for &ci in &c {
            let dc = diff.diff(&mut a, ci);
            cm.push(a.mul2(half, dc));
        }
    }
    let tau_m = rnea::inverse_dynamics(&mut a, &chain, &d, &zeros, &qdd, Terms::INERTIAL);
    let columns = |a: &mut Arena, t: &[Id]| -> Vec<Id> {
        let mut out = Vec::new();
        for &p in &params {
            let mut diff = Differentiator::new(p);
            out.extend(t.iter().map(|&x| diff.diff(a, x)));
        }
        out
    };
    let y = columns(&mut a, &tau);
    let ym = columns(&mut a, &tau_m);
    let frames = kinematics::frames(&mut a, robot, &chain)
        .into_iter()
        .map(|f| {
            (
                f.name.clone(),
                stats::count(&a, &f.jacobian.concat()),
                stats::count(&a, &f.jdot_qd),
            )
        })
        .collect();
    Reference {
        mass_matrix: stats::count(&a, &upper),
        inverse_dynamics: stats::count(&a, &tau),
        gravity: stats::count(&a, &g),
        coriolis: stats::count(&a, &c),
        coriolis_matrix: stats::count(&a, &cm),
        inertial_regressor: stats::count(&a, &ym),
        regressor: stats::count(&a, &y),
        frames,
    }
}

/// Every generated function of `d` with its operation count and the numeric recursion's
/// (`(name, generated, recursion)`), in the order `robodyn show --stats` prints them. `M` is
/// counted over its upper triangle, as the recursion computes it.
pub fn side_by_side(d: &Derivation) -> Vec<(String, OpCount, OpCount)> {
    let r = counts(&d.robot);
    let upper: Vec<Id> = (0..d.mass_matrix.len())
        .flat_map(|i| d.mass_matrix[i][i..].to_vec())
        .collect();
    let mut fns: Vec<(String, Vec<Id>, OpCount)> = vec![
        ("mass_matrix".into(), upper, r.mass_matrix),
        (
            "inverse_dynamics".into(),
            d.inverse_dynamics.clone(),
            r.inverse_dynamics,
        ),
        ("gravity".into(), d.gravity.clone(), r.gravity),
        ("coriolis".into(), d.coriolis.clone(), r.coriolis),
        (
            "coriolis_matrix".into(),
            d.coriolis_matrix.concat(),
            r.coriolis_matrix,
        ),
        (
            "inertial_regressor".into(),
            d.inertial_regressor.concat(),
            r.inertial_regressor,
        ),
        ("regressor".into(), d.regressor.concat(), r.regressor),
    ];
    for (f, (_, j, jd)) in d.frames.iter().zip(&r.frames) {
        fns.push((format!("{}_jacobian", f.name), f.jacobian.concat(), *j));
        fns.push((
            format!("{}_jacobian_dot_qdot", f.name),
            f.jdot_qd.clone(),
            *jd,
        ));
    }
    fns.into_iter()
        .map(|(name, outs, rec)| (name, stats::count(&d.arena, &outs), rec))
        .collect()
}
