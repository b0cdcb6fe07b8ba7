//! Inverse dynamics by the recursive Newton–Euler algorithm, symbolically, in body frames:
//! velocities and accelerations outwards (gravity as a base acceleration `−g`), body wrenches in
//! standard parameters, forces inwards, projected on the joint axes; rotors add their spin
//! reaction on the carrier and their own equation; elastic joints and friction add their
//! generalized forces.
//!
//! The rotor of joint `j` with spin coordinate `θ` (ratio `r`, spin `s = rθ`, axial inertia `Ia`),
//! carried by body `λ(j)` (its parent's) whose angular velocity in the rotor frame is `ω`:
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

/// The motion of a floating base, in the base frame: the linear velocity of its origin and its
/// angular velocity (`v`), their time derivatives (`a`: Pinocchio's free-flyer acceleration,
/// the spatial acceleration in body coordinates), and gravity in base coordinates.
#[derive(Debug, Clone, Copy)]
pub struct BaseMotion {
    /// Linear, then angular velocity.
    pub v: [Id; 6],
    /// Linear, then angular acceleration (derivatives of `v`).
    pub a: [Id; 6],
    /// Gravity in base coordinates (`Rᵀ g`).
    pub gravity: [Id; 3],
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
    recursion(a, chain, d, None, qd, qdd, terms).0
}

/// The generalized forces of a floating-base model (`d.base` set): the wrench on the base in
/// base coordinates (force, then torque about its origin), then the `nq` joint and motor
/// forces, for base motion `base` and joint rates `qd`, `qdd`.
pub fn inverse_dynamics_floating(
    a: &mut Arena,
    chain: &Chain,
    d: &Dynamics,
    base: &BaseMotion,
    qd: &[Id],
    qdd: &[Id],
    terms: Terms,
) -> Vec<Id> {
    let (tau, wrench) = recursion(a, chain, d, Some(base), qd, qdd, terms);
    let z = a.zero();
    wrench.unwrap_or([z; 6]).into_iter().chain(tau).collect()
}

/// Newton–Euler over the tree; with a floating base also the base's wrench.
fn recursion(
    a: &mut Arena,
    chain: &Chain,
    d: &Dynamics,
    base: Option<&BaseMotion>,
    qd: &[Id],
    qdd: &[Id],
    terms: Terms,
) -> (Vec<Id>, Option<[Id; 6]>) {
    let n = chain.len();
    let z = a.zero();
    let mut tau = vec![z; d.nq];
    let steps: Vec<Transform> = (0..n).map(|j| chain.step(a, j)).collect();
    let ez = spatial::ez(a);
    let gravity = base.map_or(d.gravity, |b| b.gravity);
    let g_acc = if terms.gravity {
        [a.neg(gravity[0]), a.neg(gravity[1]), a.neg(gravity[2])]
    } else {
        spatial::zero3(a)
    };
    let zero3 = spatial::zero3(a);
    // the base's motion: at rest and accelerating by −g, or the floating base's own (origin
    // acceleration a + ω × v − g)
    let root = match base {
        None => (zero3, zero3, g_acc, [[z; 3]; 3]),
        Some(b) => {
            let v = [b.v[0], b.v[1], b.v[2]];
            let w = [b.v[3], b.v[4], b.v[5]];
            let dv = [b.a[0], b.a[1], b.a[2]];
            let dw = [b.a[3], b.a[4], b.a[5]];
            let wv = spatial::cross(a, &w, &v);
            let acc = spatial::add(a, &dv, &wv);
            let acc = spatial::add(a, &acc, &g_acc);
            let acc = chain.keep3(a, &acc);
            let um = spatial::u_matrix(a, &w, &dw);
            let u = [
                chain.keep3(a, &um[0]),
                chain.keep3(a, &um[1]),
                chain.keep3(a, &um[2]),
            ];
            (w, dw, acc, u)
        }
    };
    let mut ws: Vec<Vec3> = Vec::with_capacity(n);
    let mut dws: Vec<Vec3> = Vec::with_capacity(n);
    let mut accs: Vec<Vec3> = Vec::with_capacity(n);
    let mut us: Vec<spatial::Mat3> = Vec::with_capacity(n);
    let mut runs: Vec<Option<ParallelRun>> = Vec::with_capacity(n);
    for j in 0..n {
        // the parent's motion (the base: at rest, accelerating by −g)
        let (w, dw, acc, u) = match chain.parent[j] {
            Some(p) => (ws[p], dws[p], accs[p], us[p]),
            None => root,
        };
        let t = &steps[j];
        // origin acceleration of frame j expressed in the parent: acc + U p, where
        // U p = dw × p + w × (w × p) and U is shared with the parent's wrench
        let up = spatial::mat_vec(a, &u, &t.p);
        let ap = spatial::add(a, &acc, &up);
        let w_in = spatial::mat_t_vec(a, &t.r, &w);
        let dw_in = spatial::mat_t_vec(a, &t.r, &dw);
        let mut acc_j = spatial::mat_t_vec(a, &t.r, &ap);
        let prev = chain.parent[j].and_then(|p| runs[p].clone());
        let run = ParallelRun::extend(a, chain, prev, j, &w, &dw);
        let merged = match &run {
            Some(r) if r.joints.len() > 1 => Some(r.composite(a, chain, qd, qdd)),
            _ => None,
        };
        runs.push(run);
        let (w_j, dw_j) = match (chain.kinds[j], merged) {
            (JointKind::Revolute, Some(motion)) => motion,
            (JointKind::Revolute, None) => {
                let wz = spatial::scale(a, qd[j], &ez);
                let w_j = spatial::add(a, &w_in, &wz);
                let az = spatial::scale(a, qdd[j], &ez);
                let cor = spatial::cross(a, &w_in, &wz);
                let dw_j = spatial::add(a, &dw_in, &az);
                (w_j, spatial::add(a, &dw_j, &cor))
            }
            (JointKind::Prismatic, _) => {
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
        let (w_j, dw_j) = (chain.keep3(a, &w_j), chain.keep3(a, &dw_j));
        let acc_j = chain.keep3(a, &acc_j);
        let um = spatial::u_matrix(a, &w_j, &dw_j);
        us.push([
            chain.keep3(a, &um[0]),
            chain.keep3(a, &um[1]),
            chain.keep3(a, &um[2]),
        ]);
        ws.push(w_j);
        dws.push(dw_j);
        accs.push(acc_j);
    }
    // body wrenches
    let mut f: Vec<Vec3> = Vec::with_capacity(n);
    let mut nn: Vec<Vec3> = Vec::with_capacity(n);
    for j in 0..n {
        let (fj, nj) = d.bodies[j].wrench(a, &ws[j], &dws[j], &accs[j]);
        f.push(chain.keep3(a, &fj));
        nn.push(chain.keep3(a, &nj));
    }
    // the floating base's own wrench
    let mut base_wrench: Option<(Vec3, Vec3)> = match (base, &d.base) {
        (Some(_), Some(body)) => {
            let (f0, n0) = body.wrench(a, &root.0, &root.1, &root.2);
            Some((chain.keep3(a, &f0), chain.keep3(a, &n0)))
        }
        (Some(_), None) => Some((zero3, zero3)),
        (None, _) => None,
    };
    // rotors: own equation and couple on the carrier (a link, or the floating base)
    for j in 0..n {
        let Some(rot) = d.rotors[j] else { continue };
        let s = d.spin_coord(j);
        let rs_dd = a.mul2(rot.ratio, qdd[s]);
        let carrier = match chain.parent[j] {
            Some(p) if !d.simplified => Some(p),
            None if !d.simplified && base_wrench.is_some() => None,
            _ => {
                let v = a.mul([rot.ratio, rot.spin, rs_dd]);
                tau[s] = a.add2(tau[s], v);
                continue;
            }
        };
        let (w_c, dw_c) = match carrier {
            Some(p) => (ws[p], dws[p]),
            None => (root.0, root.1),
        };
        let c = &chain.c[j];
        let w_r = spatial::mat_t_vec(a, &c.r, &w_c);
        let dw_r = spatial::mat_t_vec(a, &c.r, &dw_c);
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
        match (carrier, &mut base_wrench) {
            (Some(p), _) => nn[p] = spatial::add(a, &nn[p], &couple),
            (None, Some(bw)) => bw.1 = spatial::add(a, &bw.1, &couple),
            (None, None) => {}
        }
    }
    // backward pass
    for j in (0..n).rev() {
        tau[j] = match chain.kinds[j] {
            JointKind::Revolute => a.add2(tau[j], nn[j][2]),
            JointKind::Prismatic => a.add2(tau[j], f[j][2]),
        };
        let parent = chain.parent[j];
        if parent.is_none() && base_wrench.is_none() {
            continue;
        }
        let onward = base_wrench.is_some() || parent.and_then(|p| chain.parent[p]).is_some();
        let (rf, np) = chain.force_to_parent(a, &steps[j], (&f[j], &nn[j]), onward);
        let (fp, np_) = match (parent, &base_wrench) {
            (Some(p), _) => (f[p], nn[p]),
            (None, Some(bw)) => *bw,
            (None, None) => continue,
        };
        let fs = spatial::add(a, &fp, &rf);
        let ns = spatial::add(a, &np_, &np);
        let (fs, ns) = (chain.keep3(a, &fs), chain.keep3(a, &ns));
        match (parent, &mut base_wrench) {
            (Some(p), _) => {
                f[p] = fs;
                nn[p] = ns;
            }
            (None, Some(bw)) => *bw = (fs, ns),
            (None, None) => {}
        }
    }
    extra_forces(a, d, qd, terms, &mut tau);
    let wrench = base_wrench.map(|(f0, n0)| [f0[0], f0[1], f0[2], n0[0], n0[1], n0[2]]);
    (tau, wrench)
}

/// A run of consecutive revolute joints with parallel axes (`C_j` a rotation about z, the
/// composite `D` of those offsets kept aside), started at joint `k` whose parent's angular
/// velocity `ω'` and acceleration `ω̇'`, in the joint frame of `k`, have at most one nonzero
/// component in the xy plane (typically: the run follows a first, vertical joint).
///
/// Rotations about z commute, so body `j` of the run sees the parent's motion through one
/// rotation by `Θ = q_k + … + q_j` (the trigonometric merging of `cos(q_k + q_j)`):
/// `ω_j = Dᵀ R_z(Θ)ᵀ ω' + Q̇ e_z` and `ω̇_j = Dᵀ R_z(Θ)ᵀ ω̇' + Q̈ e_z + (Dᵀ R_z(Θ)ᵀ ω') × Q̇ e_z`,
/// with `Q̇ = q̇_k + … + q̇_j` (induction on `j`: a z rotation keeps `e_z` and cross products).
/// With a sparse `ω'` this costs two products per component instead of a dense rotation.
#[derive(Clone)]
struct ParallelRun {
    joints: Vec<usize>,
    offset: spatial::Mat3,
    w0: Vec3,
    dw0: Vec3,
}

impl ParallelRun {
    /// The run that joint `j` belongs to, given the previous one and the parent's `ω`, `ω̇` (in
    /// the parent's frame): continued when `C_j` is a rotation about z, else started afresh
    /// (or none, when the parent's motion is not sparse enough to pay for the merged angle).
    fn extend(
        a: &mut Arena,
        chain: &Chain,
        prev: Option<ParallelRun>,
        j: usize,
        w: &Vec3,
        dw: &Vec3,
    ) -> Option<ParallelRun> {
        if chain.kinds[j] != JointKind::Revolute {
            return None;
        }
        let c = &chain.c[j].r;
        if let Some(mut r) = prev {
            if chain.parallel_to_previous(a, j) {
                r.offset = spatial::mat_mul(a, &r.offset, c);
                r.joints.push(j);
                return Some(r);
            }
        }
        let w0 = spatial::mat_t_vec(a, c, w);
        let dw0 = spatial::mat_t_vec(a, c, dw);
        let planar = |v: &Vec3| v[..2].iter().filter(|&&x| !a.is_zero(x)).count();
        if planar(&w0) > 1 || planar(&dw0) > 1 {
            return None;
        }
        Some(ParallelRun {
            joints: vec![j],
            offset: spatial::identity(a),
            w0,
            dw0,
        })
    }

    /// `ω_j` and `ω̇_j` of the run's last joint.
    fn composite(&self, a: &mut Arena, chain: &Chain, qd: &[Id], qdd: &[Id]) -> (Vec3, Vec3) {
        let r = chain.merged_rotation(a, &self.joints, &self.offset);
        let w_in = spatial::mat_t_vec(a, &r, &self.w0);
        let dw_in = spatial::mat_t_vec(a, &r, &self.dw0);
        let qd_sum = a.add(self.joints.iter().map(|&i| qd[i]).collect::<Vec<_>>());
        let qdd_sum = a.add(self.joints.iter().map(|&i| qdd[i]).collect::<Vec<_>>());
        let ez = spatial::ez(a);
        let wz = spatial::scale(a, qd_sum, &ez);
        let az = spatial::scale(a, qdd_sum, &ez);
        let cor = spatial::cross(a, &w_in, &wz);
        let w = spatial::add(a, &w_in, &wz);
        let dw = spatial::add(a, &dw_in, &az);
        (w, spatial::add(a, &dw, &cor))
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::Var;
    use crate::mechanics::bodies;
    use crate::mechanics::test_support::check_merge;

    /// The merged angles give the same τ as the plain recursion, with fewer additions and fewer
    /// operations in all, for the PUMA 560 (joints 2 ∥ 3 after a vertical joint 1) and the UR5
    /// (2 ∥ 3 ∥ 4).
    #[test]
    fn merged_parallel_axes_agree_with_the_plain_recursion() {
        for (file, expected) in [("puma560.toml", 1), ("ur5.toml", 2)] {
            check_merge(
                file,
                expected,
                1e-12,
                |m, p| m.add < p.add && m.mul + m.add < p.mul + p.add,
                |a, robot, chain| {
                    let d = bodies::physical(a, robot, chain);
                    let n = chain.len();
                    let qd: Vec<Id> = (0..n).map(|i| a.var(Var::Qd(i as u32))).collect();
                    let qdd: Vec<Id> = (0..n).map(|i| a.var(Var::Qdd(i as u32))).collect();
                    inverse_dynamics(a, chain, &d, &qd, &qdd, Terms::ALL)
                },
            );
        }
    }
}
