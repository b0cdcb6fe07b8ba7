//! Inverse dynamics by the recursive Newton–Euler algorithm, symbolically, in body frames:
//! velocities and accelerations outwards (gravity as a base acceleration `−g`), body wrenches in
//! standard parameters, forces inwards, projected on the joint axes; rotors add their spin
//! reaction on the carrier and their own equation; elastic joints and friction add their
//! generalized forces.
//!
//! The rotor of joint `j` with spin coordinate `θ` (ratio `r`, spin `s = rθ`, axial inertia `Ia`),
//! carried by body `j−1` whose angular velocity in the rotor frame is `ω`:
//! generalized force on `θ`: `r·Ia·(ω̇_z + s̈)`; couple on the carrier: `Ia·(s̈ e_z + ω × ṡ e_z)`.
//! With the simplified model the force on `θ` is `r²·Ia·θ̈` and there is no couple.

use super::bodies::Dynamics;
use super::chain::Chain;
use super::spatial::{self, Transform, Vec3};
use crate::expr::{Arena, Id};
use crate::model::JointKind;

/// Which terms to include.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terms {
    /// Gravity.
    pub gravity: bool,
    /// Elastic coupling of elastic joints.
    pub elastic: bool,
    /// Friction.
    pub friction: bool,
}

impl Terms {
    /// Everything.
    pub const ALL: Terms = Terms {
        gravity: true,
        elastic: true,
        friction: true,
    };
    /// Only the rigid-body terms (inertia, Coriolis/centrifugal, gravity).
    pub const RIGID: Terms = Terms {
        gravity: true,
        elastic: false,
        friction: false,
    };
    /// Only inertia and velocity terms.
    pub const INERTIAL: Terms = Terms {
        gravity: false,
        elastic: false,
        friction: false,
    };
}

/// Generalized forces `τ(q, q̇, q̈)` for the given velocity and acceleration expressions
/// (`qd`, `qdd` of length `nq`; positions are the `Var::Q` of the chain).
pub fn inverse_dynamics(
    a: &mut Arena,
    chain: &Chain,
    d: &Dynamics,
    qd: &[Id],
    qdd: &[Id],
    terms: Terms,
) -> Vec<Id> {
    let n = chain.len();
    let z = a.zero();
    let mut tau = vec![z; d.nq];
    let steps: Vec<Transform> = (0..n).map(|j| chain.step(a, j)).collect();
    let ez = spatial::ez(a);
    let mut w = spatial::zero3(a);
    let mut dw = spatial::zero3(a);
    let mut acc = if terms.gravity {
        let g = d.gravity;
        [a.neg(g[0]), a.neg(g[1]), a.neg(g[2])]
    } else {
        spatial::zero3(a)
    };
    let mut ws = Vec::with_capacity(n);
    let mut dws = Vec::with_capacity(n);
    let mut accs = Vec::with_capacity(n);
    let mut u = [[z; 3]; 3];
    for j in 0..n {
        let t = &steps[j];
        // origin acceleration of frame j expressed in the parent: acc + U p, where
        // U p = dw × p + w × (w × p) and U is shared with the parent's wrench
        let up = spatial::mat_vec(a, &u, &t.p);
        let ap = spatial::add(a, &acc, &up);
        let w_in = spatial::mat_t_vec(a, &t.r, &w);
        let dw_in = spatial::mat_t_vec(a, &t.r, &dw);
        let mut acc_j = spatial::mat_t_vec(a, &t.r, &ap);
        let (w_j, dw_j) = match chain.kinds[j] {
            JointKind::Revolute => {
                let wz = spatial::scale(a, qd[j], &ez);
                let w_j = spatial::add(a, &w_in, &wz);
                let az = spatial::scale(a, qdd[j], &ez);
                let cor = spatial::cross(a, &w_in, &wz);
                let dw_j = spatial::add(a, &dw_in, &az);
                (w_j, spatial::add(a, &dw_j, &cor))
            }
            JointKind::Prismatic => {
                let vz = spatial::scale(a, qd[j], &ez);
                let az = spatial::scale(a, qdd[j], &ez);
                let cor = spatial::cross(a, &w_in, &vz);
                let two = a.int(2);
                let cor2 = spatial::scale(a, two, &cor);
                acc_j = spatial::add(a, &acc_j, &az);
                acc_j = spatial::add(a, &acc_j, &cor2);
                (w_in, dw_in)
            }
        };
        u = spatial::u_matrix(a, &w_j, &dw_j);
        ws.push(w_j);
        dws.push(dw_j);
        accs.push(acc_j);
        w = w_j;
        dw = dw_j;
        acc = acc_j;
    }
    // body wrenches
    let mut f: Vec<Vec3> = Vec::with_capacity(n);
    let mut nn: Vec<Vec3> = Vec::with_capacity(n);
    for j in 0..n {
        let (fj, nj) = d.bodies[j].wrench(a, &ws[j], &dws[j], &accs[j]);
        f.push(fj);
        nn.push(nj);
    }
    // rotors: own equation and couple on the carrier
    for j in 0..n {
        let Some(rot) = d.rotors[j] else { continue };
        let s = d.spin_coord(j);
        let rs_dd = a.mul2(rot.ratio, qdd[s]);
        if d.simplified || j == 0 {
            let v = a.mul([rot.ratio, rot.spin, rs_dd]);
            tau[s] = a.add2(tau[s], v);
            continue;
        }
        let c = &chain.c[j];
        let w_r = spatial::mat_t_vec(a, &c.r, &ws[j - 1]);
        let dw_r = spatial::mat_t_vec(a, &c.r, &dws[j - 1]);
        let sum = a.add2(dw_r[2], rs_dd);
        let v = a.mul([rot.ratio, rot.spin, sum]);
        tau[s] = a.add2(tau[s], v);
        let rs_d = a.mul2(rot.ratio, qd[s]);
        let spin = spatial::scale(a, rs_d, &ez);
        let gyro = spatial::cross(a, &w_r, &spin);
        let acc_s = spatial::scale(a, rs_dd, &ez);
        let couple_r = spatial::add(a, &acc_s, &gyro);
        let couple_r = spatial::scale(a, rot.spin, &couple_r);
        let couple = spatial::mat_vec(a, &c.r, &couple_r);
        nn[j - 1] = spatial::add(a, &nn[j - 1], &couple);
    }
    // backward pass
    for j in (0..n).rev() {
        tau[j] = match chain.kinds[j] {
            JointKind::Revolute => a.add2(tau[j], nn[j][2]),
            JointKind::Prismatic => a.add2(tau[j], f[j][2]),
        };
        if j > 0 {
            let t = &steps[j];
            let rf = spatial::mat_vec(a, &t.r, &f[j]);
            let rn = spatial::mat_vec(a, &t.r, &nn[j]);
            let pf = spatial::cross(a, &t.p, &rf);
            let np = spatial::add(a, &rn, &pf);
            f[j - 1] = spatial::add(a, &f[j - 1], &rf);
            nn[j - 1] = spatial::add(a, &nn[j - 1], &np);
        }
    }
    extra_forces(a, d, qd, terms, &mut tau);
    tau
}

/// Elastic and friction generalized forces, added to `tau`.
pub fn extra_forces(a: &mut Arena, d: &Dynamics, qd: &[Id], terms: Terms, tau: &mut [Id]) {
    let n = d.bodies.len();
    for j in 0..n {
        if terms.elastic {
            if let (Some(k), Some(m)) = (d.stiffness[j], d.motor_coord[j]) {
                let q = a.var(crate::expr::Var::Q(j as u32));
                let th = a.var(crate::expr::Var::Q(m as u32));
                let defl = a.sub(q, th);
                let fk = a.mul2(k, defl);
                tau[j] = a.add2(tau[j], fk);
                tau[m] = a.sub(tau[m], fk);
            }
        }
        if terms.friction {
            let c = d.actuated_coord(j);
            if let Some(fv) = d.viscous[j] {
                let v = a.mul2(fv, qd[c]);
                tau[c] = a.add2(tau[c], v);
            }
            if let Some(fc) = d.coulomb[j] {
                let sg = a.sign(qd[c]);
                let v = a.mul2(fc, sg);
                tau[c] = a.add2(tau[c], v);
            }
        }
    }
}
