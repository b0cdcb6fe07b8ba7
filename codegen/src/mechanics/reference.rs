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

/// A model whose every number is an opaque input (see the module documentation).
struct Opaque {
    a: Arena,
    chain: Chain,
    d: Dynamics,
    /// The inertial parameters' inputs (the regressor's columns).
    params: Vec<Var>,
}

/// The operation counts of the numeric recursions of `robot`.
pub fn counts(robot: &Robot) -> Reference {
    let Opaque {
        a,
        chain,
        d,
        params,
    } = opaque(robot);
    counts_of(robot, a, chain, d, params)
}

fn opaque(robot: &Robot) -> Opaque {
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
    // a floating base's ten parameters: regressor columns too
    let first_base = inputs.0;
    let base = phys
        .base
        .map(|_| Std::from_array(std::array::from_fn(|_| inputs.next(&mut a))));
    let params: Vec<Var> = params
        .into_iter()
        .chain((first_base..inputs.0).map(Var::Input))
        .collect();
    let d = Dynamics {
        bodies: generic_bodies,
        rotors,
        stiffness,
        viscous,
        coulomb,
        gravity,
        base,
        ..phys
    };
    Opaque {
        a,
        chain,
        d,
        params,
    }
}

/// [`counts`], continued.
fn counts_of(
    robot: &Robot,
    mut a: Arena,
    chain: Chain,
    d: Dynamics,
    params: Vec<Var>,
) -> Reference {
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

/// The floating-base counterpart of [`side_by_side`]: every generated function of `d` with its
/// count and that of the same recursions run numerically (the base's state, its ten parameters
/// and gravity opaque inputs; the orientation computed from the quaternion as the generated
/// code does). `M` is counted over its upper triangle.
pub fn floating_side_by_side(
    d: &crate::floating::FloatingDerivation,
) -> Vec<(String, OpCount, OpCount)> {
    use crate::floating as fl;
    let Opaque {
        mut a,
        chain,
        d: dy,
        params,
    } = opaque(&d.robot);
    let nq = dy.nq;
    let nv = nq + 6;
    let qd: Vec<Id> = (0..nq).map(|i| a.var(Var::Qd(i as u32))).collect();
    let qdd: Vec<Id> = (0..nq).map(|i| a.var(Var::Qdd(i as u32))).collect();
    let zeros = vec![a.zero(); nq];
    let r = fl::rotation(&mut a);
    let g = dy.gravity;
    let full = fl::base_motion(&mut a, &r, &g, true, true);
    let still = fl::base_motion(&mut a, &r, &g, false, false);
    let moving = fl::base_motion(&mut a, &r, &g, true, false);
    let accel = fl::base_motion(&mut a, &r, &g, false, true);
    let m = super::crba::mass_matrix_floating(&mut a, &chain, &dy);
    let upper: Vec<Id> = (0..nv).flat_map(|i| m[i][i..].to_vec()).collect();
    let id = |a: &mut Arena, b: &rnea::BaseMotion, v: &[Id], w: &[Id], t: Terms| {
        rnea::inverse_dynamics_floating(a, &chain, &dy, b, v, w, t)
    };
    let tau = id(&mut a, &full, &qd, &qdd, Terms::ALL);
    let grav = id(&mut a, &still, &zeros, &zeros, Terms::RIGID);
    let cor = id(&mut a, &moving, &qd, &zeros, Terms::INERTIAL);
    let tau_m = id(&mut a, &accel, &zeros, &qdd, Terms::INERTIAL);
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
    let p_b = [0u32, 1, 2].map(|k| a.var(Var::Base(k)));
    let v_b = [7u32, 8, 9].map(|k| a.var(Var::Base(k)));
    let w_b = [10u32, 11, 12].map(|k| a.var(Var::Base(k)));
    let frames: Vec<(OpCount, OpCount)> = kinematics::frames(&mut a, &d.robot, &chain)
        .iter()
        .map(|f| {
            let w = fl::world_frame(&mut a, f, &r, &p_b, &v_b, &w_b, &qd);
            (
                stats::count(&a, &w.jacobian.concat()),
                stats::count(&a, &w.jdot_v),
            )
        })
        .collect();
    let (c_l, _) = fl::com_local(&mut a, &m);
    let ag = fl::centroidal(&mut a, &r, &c_l, &m[..6]);
    let drift_rows: Vec<Vec<Id>> = cor[..6].iter().map(|&x| vec![x]).collect();
    let ag_dot = fl::centroidal(&mut a, &r, &c_l, &drift_rows);
    let tau_in: Vec<Id> = (0..nv)
        .map(|k| a.var(Var::Input(1_000_000 + k as u32)))
        .collect();
    let rhs: Vec<Id> = (0..nv)
        .map(|k| {
            let h = a.add2(cor[k], grav[k]);
            let h = a.share(h);
            a.sub(tau_in[k], h)
        })
        .collect();
    let fd = crate::factor::ltdl(&mut a, &m).solve(&mut a, &rhs);
    // the derivatives: forward mode through the numeric recursion
    let dtau = {
        let dq = fl::tangent_jacobian(&mut a, &tau, &r, nq);
        let dv = fl::velocity_jacobian(&mut a, &tau, nq);
        [dq.concat(), dv.concat()].concat()
    };
    let dg = fl::tangent_jacobian(&mut a, &grav, &r, nq).concat();
    let minv = crate::factor::ltdl(&mut a, &m).inverse(&mut a).concat();
    let jvp = {
        let dir: Vec<Id> = (0..3 * nv)
            .map(|k| a.var(Var::Input(2_000_000 + k as u32)))
            .collect();
        let (dq, rest) = dir.split_at(nv);
        fl::jvp(&mut a, &r, &tau, (dq, &rest[..nv], &rest[nv..]))
    };
    // the time derivatives: Taylor mode through the numeric recursion
    let tau_r = id(&mut a, &full, &qd, &qdd, Terms::RIGID);
    let elastic = {
        let mut jf = vec![a.zero(); nq];
        rnea::extra_forces(&mut a, &dy, &qd, Terms::ALL, &mut jf);
        let joint_forces: Vec<Id> = vec![a.zero(); 6].into_iter().chain(jf).collect();
        fl::elastic_inverse(
            &mut a,
            &r,
            &d.robot,
            &crate::jets::Sources {
                mass_matrix: &m,
                gravity: &grav,
                tau_rigid: &tau_r,
                tau: &tau,
                joint_forces: &joint_forces,
            },
        )
    };
    let jets = fl::jets(&mut a, &r, nq, &m, &grav, tau_r);
    let rec: Vec<(String, Vec<Id>, OpCount)> = vec![
        (
            "mass_matrix".into(),
            d.upper_mass_matrix(),
            stats::count(&a, &upper),
        ),
        (
            "inverse_dynamics".into(),
            d.inverse_dynamics.clone(),
            stats::count(&a, &tau),
        ),
        ("gravity".into(), d.gravity.clone(), stats::count(&a, &grav)),
        (
            "coriolis".into(),
            d.coriolis.clone(),
            stats::count(&a, &cor),
        ),
        (
            "inertial_regressor".into(),
            d.inertial_regressor.concat(),
            stats::count(&a, &ym),
        ),
        (
            "regressor".into(),
            d.regressor.concat(),
            stats::count(&a, &y),
        ),
        (
            "forward_dynamics".into(),
            d.forward_dynamics.clone(),
            stats::count(&a, &fd),
        ),
        (
            "inverse_dynamics_derivatives".into(),
            [d.dtau_dq.concat(), d.dtau_dv.concat()].concat(),
            stats::count(&a, &dtau),
        ),
        (
            "gravity_derivative".into(),
            d.dg_dq.concat(),
            stats::count(&a, &dg),
        ),
        (
            "mass_matrix_inverse".into(),
            d.mass_matrix_inverse.concat(),
            stats::count(&a, &minv),
        ),
        (
            "inverse_dynamics_jvp".into(),
            d.inverse_dynamics_jvp.clone(),
            stats::count(&a, &jvp),
        ),
        (
            "mass_matrix_dot".into(),
            d.jets.mass_matrix_dot.concat(),
            stats::count(&a, &jets.mass_matrix_dot.concat()),
        ),
        (
            "mass_matrix_ddot".into(),
            d.jets.mass_matrix_ddot.concat(),
            stats::count(&a, &jets.mass_matrix_ddot.concat()),
        ),
        (
            "gravity_dot".into(),
            d.jets.gravity_dot.clone(),
            stats::count(&a, &jets.gravity_dot),
        ),
        (
            "gravity_ddot".into(),
            d.jets.gravity_ddot.clone(),
            stats::count(&a, &jets.gravity_ddot),
        ),
        (
            "inverse_dynamics_jet".into(),
            d.jets.jet_outputs(),
            stats::count(&a, &jets.jet_outputs()),
        ),
        (
            "centroidal_map".into(),
            d.centroidal_map.concat(),
            stats::count(&a, &ag.concat()),
        ),
        (
            "centroidal_map_dot_v".into(),
            d.centroidal_drift.clone(),
            stats::count(&a, &ag_dot.concat()),
        ),
    ];
    let mut out: Vec<(String, OpCount, OpCount)> = rec
        .into_iter()
        .map(|(name, outs, r)| (name, stats::count(&d.arena, &outs), r))
        .collect();
    let supported = |e: &Option<crate::jets::ElasticInverse>| {
        e.as_ref()
            .filter(|e| e.unsupported.is_none())
            .map(|e| e.outputs())
    };
    if let (Some(generated), Some(rec)) = (supported(&d.jets.elastic), supported(&elastic)) {
        out.push((
            "elastic_inverse_dynamics".into(),
            stats::count(&d.arena, &generated),
            stats::count(&a, &rec),
        ));
    }
    for (f, (j, jd)) in d.frames.iter().zip(frames) {
        out.push((
            format!("{}_jacobian", f.name),
            stats::count(&d.arena, &f.jacobian.concat()),
            j,
        ));
        out.push((
            format!("{}_jacobian_dot_v", f.name),
            stats::count(&d.arena, &f.jdot_v),
            jd,
        ));
    }
    out
}
