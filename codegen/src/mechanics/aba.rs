//! Forward dynamics by the articulated-body algorithm (Featherstone), symbolically, in body
//! frames: spatial velocities and velocity-product accelerations outwards, articulated inertias
//! and bias forces inwards, accelerations outwards again. The generator builds it beside the
//! `Lᵀ D L` factorization of `M` ([`crate::factor`]) and keeps whichever program is cheaper.
//!
//! Spatial vectors are pairs of 3-vectors in the body frame, angular part first: motion
//! `(ω, v)` with `v` the velocity of the body point at the frame origin, force `(n, f)` with the
//! moment about the origin. An inertia is the symmetric `6 × 6` matrix `[[A, B], [Bᵀ, C]]`
//! (`(n, f) = (A ω + B v, Bᵀ ω + C v)`; a rigid body has `A = I_O`, `B = [h]×`, `C = m 1`).
//!
//! Scope: chains without elastic joints whose rotors follow the simplified model (or sit on the
//! base): a rotor then adds its mass to the carrying link and `r² I_a` to the joint's articulated
//! pivot. A rotor coupled with its carrier (complete model) or an elastic joint's motor is not
//! a body of the tree; [`forward_dynamics`] returns `None` and the factorization is used.

use super::bodies::Dynamics;
use super::chain::Chain;
use super::inertia::Std;
use super::rnea::{Terms, extra_forces};
use super::spatial::{self, Mat3, Transform, Vec3};
use crate::expr::{Arena, Id, Var};
use crate::model::JointKind;

/// A symmetric spatial inertia `[[A, B], [Bᵀ, C]]` (`A`, `C` symmetric).
#[derive(Debug, Clone, Copy)]
struct Inertia {
    a: Mat3,
    b: Mat3,
    c: Mat3,
}

/// A spatial vector, angular part first.
type Spatial = (Vec3, Vec3);

/// `[p]×`.
fn skew(a: &mut Arena, p: &Vec3) -> Mat3 {
    let z = a.zero();
    let (mx, my, mz) = (a.neg(p[0]), a.neg(p[1]), a.neg(p[2]));
    [[z, mz, p[1]], [p[2], z, mx], [my, p[0], z]]
}

fn mat_add(a: &mut Arena, x: &Mat3, y: &Mat3) -> Mat3 {
    let mut out = *x;
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a.add2(x[i][j], y[i][j]);
        }
    }
    out
}

/// `R X Rᵀ`.
fn conjugate(a: &mut Arena, r: &Mat3, x: &Mat3) -> Mat3 {
    let rx = spatial::mat_mul(a, r, x);
    spatial::mat_mul(a, &rx, &spatial::transpose(r))
}

/// `R X Rᵀ` for a symmetric `X`: the upper triangle computed, the lower mirrored.
fn conjugate_sym(a: &mut Arena, r: &Mat3, x: &Mat3) -> Mat3 {
    let rx = spatial::mat_mul(a, r, x);
    let mut out = *x;
    for i in 0..3 {
        for j in i..3 {
            out[i][j] = spatial::dot(a, &rx[i], &r[j]);
            out[j][i] = out[i][j];
        }
    }
    out
}

/// `X + Xᵀ`.
fn sym_part(a: &mut Arena, x: &Mat3) -> Mat3 {
    let mut out = *x;
    for i in 0..3 {
        for j in i..3 {
            out[i][j] = a.add2(x[i][j], x[j][i]);
            out[j][i] = out[i][j];
        }
    }
    out
}

impl Inertia {
    fn rigid(a: &mut Arena, s: &Std) -> Self {
        let z = a.zero();
        let m = s.m;
        Inertia {
            a: s.tensor(),
            b: skew(a, &s.h),
            c: [[m, z, z], [z, m, z], [z, z, m]],
        }
    }

    /// `I (ω, v)`.
    fn apply(&self, a: &mut Arena, m: &Spatial) -> Spatial {
        let aw = spatial::mat_vec(a, &self.a, &m.0);
        let bv = spatial::mat_vec(a, &self.b, &m.1);
        let btw = spatial::mat_t_vec(a, &self.b, &m.0);
        let cv = spatial::mat_vec(a, &self.c, &m.1);
        (spatial::add(a, &aw, &bv), spatial::add(a, &btw, &cv))
    }

    fn plus(&self, a: &mut Arena, o: &Inertia) -> Inertia {
        Inertia {
            a: mat_add(a, &self.a, &o.a),
            b: mat_add(a, &self.b, &o.b),
            c: mat_add(a, &self.c, &o.c),
        }
    }

    /// The same inertia in the parent's axes and about the parent's origin, for a child frame
    /// at `t` (`x_parent = R x_child + p`).
    fn moved_to_parent(&self, a: &mut Arena, t: &Transform) -> Inertia {
        let ar = conjugate_sym(a, &t.r, &self.a);
        let br = conjugate(a, &t.r, &self.b);
        let cr = conjugate_sym(a, &t.r, &self.c);
        // about the parent's origin: A + B Pᵀ + P Bᵀ + P C Pᵀ, B + P C, C (P = [p]×)
        let p = skew(a, &t.p);
        let pc = spatial::mat_mul(a, &p, &cr);
        let b_new = mat_add(a, &br, &pc);
        // B Pᵀ + P Bᵀ = P Bᵀ + (P Bᵀ)ᵀ
        let pbt = spatial::mat_mul(a, &p, &spatial::transpose(&br));
        let pcpt = spatial::mat_mul(a, &pc, &spatial::transpose(&p));
        let s = sym_part(a, &pbt);
        let mut a_new = mat_add(a, &ar, &s);
        for i in 0..3 {
            for j in i..3 {
                a_new[i][j] = a.add2(a_new[i][j], pcpt[i][j]);
                a_new[j][i] = a_new[i][j];
            }
        }
        Inertia {
            a: a_new,
            b: b_new,
            c: cr,
        }
    }

    fn keep(&self, a: &mut Arena, chain: &Chain) -> Inertia {
        let k = |a: &mut Arena, m: &Mat3, symmetric: bool| {
            let mut out = *m;
            for i in 0..3 {
                for j in 0..3 {
                    if symmetric && j < i {
                        out[i][j] = out[j][i];
                    } else {
                        out[i][j] = chain.keep(a, m[i][j]);
                    }
                }
            }
            out
        };
        Inertia {
            a: k(a, &self.a, true),
            b: k(a, &self.b, false),
            c: k(a, &self.c, true),
        }
    }
}

/// The step from body `λ(j)` to body `j` as a product of transforms, the child's side first:
/// `[R_z(q_j), C_j]` for a revolute joint, the combined step for a prismatic one.
fn factors(a: &mut Arena, chain: &Chain, j: usize) -> Vec<Transform> {
    match (chain.kinds[j], chain.trig[j]) {
        (JointKind::Revolute, Some((c, s))) => {
            let rz = spatial::rot_z(a, c, s);
            vec![Transform::rotation(a, rz), chain.c[j]]
        }
        _ => vec![chain.step(a, j)],
    }
}

/// [`motion_to_child`] through the factors of a step (parent side first).
fn motion_down(a: &mut Arena, parts: &[Transform], m: &Spatial) -> Spatial {
    parts
        .iter()
        .rev()
        .fold(*m, |m, t| motion_to_child(a, t, &m))
}

/// [`force_to_parent`] through the factors of a step (child side first).
fn force_up(a: &mut Arena, parts: &[Transform], f: &Spatial) -> Spatial {
    parts.iter().fold(*f, |f, t| force_to_parent(a, t, &f))
}

/// Motion vector from the parent to a child frame at `t`: `(Rᵀ ω, Rᵀ (v + ω × p))`.
fn motion_to_child(a: &mut Arena, t: &Transform, m: &Spatial) -> Spatial {
    let wp = spatial::cross(a, &m.0, &t.p);
    let v = spatial::add(a, &m.1, &wp);
    (
        spatial::mat_t_vec(a, &t.r, &m.0),
        spatial::mat_t_vec(a, &t.r, &v),
    )
}

/// Force vector from a child frame at `t` to the parent: `(R n + p × R f, R f)`.
fn force_to_parent(a: &mut Arena, t: &Transform, f: &Spatial) -> Spatial {
    let rn = spatial::mat_vec(a, &t.r, &f.0);
    let rf = spatial::mat_vec(a, &t.r, &f.1);
    let pf = spatial::cross(a, &t.p, &rf);
    (spatial::add(a, &rn, &pf), rf)
}

fn add6(a: &mut Arena, x: &Spatial, y: &Spatial) -> Spatial {
    (spatial::add(a, &x.0, &y.0), spatial::add(a, &x.1, &y.1))
}

fn keep6(a: &mut Arena, chain: &Chain, x: &Spatial) -> Spatial {
    (chain.keep3(a, &x.0), chain.keep3(a, &x.1))
}

/// Whether the model is within the algorithm's scope (see the module doc).
pub fn applies(chain: &Chain, d: &Dynamics) -> bool {
    d.nq == chain.len()
        && d.stiffness.iter().all(Option::is_none)
        && (d.simplified
            || (0..chain.len()).all(|j| d.rotors[j].is_none() || chain.parent[j].is_none()))
}

/// The forward dynamics `q̈(q, q̇, τ)` with `τ_i = Input(i)`, and the articulated pivots
/// `D_j = Sᵀ I^A_j S` (+ rotor inertia), which are the pivots of `M`'s factorization from the
/// last joint: all positive exactly when `M` is positive definite. `None` when the model is
/// outside the algorithm's scope (see the module doc).
pub fn forward_dynamics(a: &mut Arena, chain: &Chain, d: &Dynamics) -> Option<(Vec<Id>, Vec<Id>)> {
    let n = chain.len();
    if !applies(chain, d) {
        return None;
    }
    let z = a.zero();
    // each step as its factors, child side first: the joint's own rotation (cheap: about z)
    // then the fixed placement `C_j`, whose zeros and ones fold
    let steps: Vec<Vec<Transform>> = (0..n).map(|j| factors(a, chain, j)).collect();
    let qd: Vec<Id> = (0..n).map(|i| a.var(Var::Qd(i as u32))).collect();
    let ez = spatial::ez(a);
    let zero3 = spatial::zero3(a);

    // outwards: velocities, velocity-product accelerations, rigid inertias and bias forces
    let mut vels: Vec<Spatial> = Vec::with_capacity(n);
    let mut bias_acc = Vec::with_capacity(n);
    let mut inertia = Vec::with_capacity(n);
    let mut bias = Vec::with_capacity(n);
    for j in 0..n {
        let vel = chain.parent[j].map_or((zero3, zero3), |p| vels[p]);
        let (w_in, v_in) = motion_down(a, &steps[j], &vel);
        let sq = spatial::scale(a, qd[j], &ez);
        let (w, v, c) = match chain.kinds[j] {
            JointKind::Revolute => {
                let w = spatial::add(a, &w_in, &sq);
                // c = v ×_m (S q̇) = (ω × q̇ e_z, v × q̇ e_z), with v = v_in
                let cw = spatial::cross(a, &w, &sq);
                let cv = spatial::cross(a, &v_in, &sq);
                (w, v_in, (cw, cv))
            }
            JointKind::Prismatic => {
                let v = spatial::add(a, &v_in, &sq);
                let cv = spatial::cross(a, &w_in, &sq);
                (w_in, v, (zero3, cv))
            }
        };
        let m = keep6(a, chain, &(w, v));
        let c = keep6(a, chain, &c);
        let rigid = Inertia::rigid(a, &d.bodies[j]);
        // p = v ×* (I v) = (ω × k + v × l, ω × l) with (k, l) = I v
        let (k, l) = rigid.apply(a, &m);
        let wk = spatial::cross(a, &m.0, &k);
        let vl = spatial::cross(a, &m.1, &l);
        let wl = spatial::cross(a, &m.0, &l);
        let p = (spatial::add(a, &wk, &vl), wl);
        vels.push(m);
        bias_acc.push(c);
        inertia.push(rigid);
        bias.push(keep6(a, chain, &p));
    }

    // joint-side forces that are not inertial (friction) move to the right-hand side
    let mut jf = vec![z; n];
    extra_forces(a, d, &qd, Terms::ALL, &mut jf);

    // inwards: articulated inertias and bias forces
    let mut u_vec: Vec<Spatial> = vec![(zero3, zero3); n];
    let mut pivots = vec![z; n];
    let mut inv = vec![z; n];
    let mut u_scalar = vec![z; n];
    for j in (0..n).rev() {
        let ia = inertia[j].keep(a, chain);
        let pa = bias[j];
        let (u, dj, sp) = match chain.kinds[j] {
            JointKind::Revolute => (
                ([ia.a[0][2], ia.a[1][2], ia.a[2][2]], ia.b[2]),
                ia.a[2][2],
                pa.0[2],
            ),
            JointKind::Prismatic => (
                (
                    [ia.b[0][2], ia.b[1][2], ia.b[2][2]],
                    [ia.c[0][2], ia.c[1][2], ia.c[2][2]],
                ),
                ia.c[2][2],
                pa.1[2],
            ),
        };
        let dj = match d.rotors[j] {
            // simplified rotor (or one on the base): r² I_a on the joint's own coordinate
            Some(rot) => {
                let arm = a.mul([rot.ratio, rot.ratio, rot.spin]);
                a.add2(dj, arm)
            }
            None => dj,
        };
        let dj = chain.keep(a, dj);
        let t = a.var(Var::Input(j as u32));
        let t = a.sub(t, jf[j]);
        let uj = a.sub(t, sp);
        let uj = chain.keep(a, uj);
        let r = a.recip(dj)?;
        let r = chain.keep(a, r);
        pivots[j] = dj;
        inv[j] = r;
        u_vec[j] = u;
        u_scalar[j] = uj;
        let Some(parent) = chain.parent[j] else {
            continue;
        };
        // I^a = I^A − U Uᵀ / D (its row and column along S vanish), p^a = p^A + I^a c + U u / D
        let ud = (spatial::scale(a, r, &u.0), spatial::scale(a, r, &u.1));
        let ud = keep6(a, chain, &ud);
        let outer = |a: &mut Arena, x: &Vec3, y: &Vec3, m: &Mat3| -> Mat3 {
            let mut out = *m;
            for i in 0..3 {
                for k in 0..3 {
                    let p = a.mul2(x[i], y[k]);
                    out[i][k] = a.sub(m[i][k], p);
                }
            }
            out
        };
        let mut art = Inertia {
            a: outer(a, &ud.0, &u.0, &ia.a),
            b: outer(a, &ud.0, &u.1, &ia.b),
            c: outer(a, &ud.1, &u.1, &ia.c),
        };
        // without a rotor's inertia in D the articulated inertia has no stiffness along S
        match (chain.kinds[j], d.rotors[j]) {
            (_, Some(_)) => {}
            (JointKind::Revolute, None) => {
                for i in 0..3 {
                    art.a[i][2] = z;
                    art.a[2][i] = z;
                    art.b[2][i] = z;
                }
            }
            (JointKind::Prismatic, None) => {
                for i in 0..3 {
                    art.b[i][2] = z;
                    art.c[i][2] = z;
                    art.c[2][i] = z;
                }
            }
        }
        for i in 0..3 {
            for k in 0..i {
                art.a[i][k] = art.a[k][i];
                art.c[i][k] = art.c[k][i];
            }
        }
        let art = art.keep(a, chain);
        let ic = art.apply(a, &bias_acc[j]);
        let uu = (spatial::scale(a, uj, &ud.0), spatial::scale(a, uj, &ud.1));
        let pa = add6(a, &pa, &ic);
        let pa = add6(a, &pa, &uu);
        let pa = keep6(a, chain, &pa);
        let to_parent = steps[j].iter().fold(art, |i, t| i.moved_to_parent(a, t));
        inertia[parent] = inertia[parent].plus(a, &to_parent);
        let fp = force_up(a, &steps[j], &pa);
        bias[parent] = add6(a, &bias[parent], &fp);
    }

    // outwards: accelerations (gravity as the base's acceleration −g)
    let g = d.gravity;
    let base_acc: Spatial = (zero3, [a.neg(g[0]), a.neg(g[1]), a.neg(g[2])]);
    let mut accs: Vec<Spatial> = Vec::with_capacity(n);
    let mut qdd = vec![z; n];
    for j in 0..n {
        let acc = chain.parent[j].map_or(base_acc, |p| accs[p]);
        let ap = motion_down(a, &steps[j], &acc);
        let ap = add6(a, &ap, &bias_acc[j]);
        let ap = keep6(a, chain, &ap);
        let ua = {
            let x = spatial::dot(a, &u_vec[j].0, &ap.0);
            let y = spatial::dot(a, &u_vec[j].1, &ap.1);
            a.add2(x, y)
        };
        let num = a.sub(u_scalar[j], ua);
        let x = a.mul2(inv[j], num);
        let x = chain.keep(a, x);
        qdd[j] = x;
        let sq = spatial::scale(a, x, &ez);
        accs.push(match chain.kinds[j] {
            JointKind::Revolute => (spatial::add(a, &ap.0, &sq), ap.1),
            JointKind::Prismatic => (ap.0, spatial::add(a, &ap.1, &sq)),
        });
    }
    Some((qdd, pivots))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::eval::Program;
    use crate::mechanics::{bodies, crba, rnea};
    use crate::model::resolve::load;
    use crate::regressor::base::SplitMix;

    /// Determinant by Gaussian elimination with partial pivoting.
    fn det(mut m: Vec<Vec<f64>>) -> f64 {
        let n = m.len();
        let mut d = 1.0;
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| m[i][k].abs().total_cmp(&m[j][k].abs()))
                .unwrap_or(k);
            if p != k {
                m.swap(p, k);
                d = -d;
            }
            d *= m[k][k];
            for i in k + 1..n {
                let f = m[i][k] / m[k][k];
                for j in k..n {
                    m[i][j] -= f * m[k][j];
                }
            }
        }
        d
    }

    /// On every bundled model without elastic joints (rotors under the simplified model), prismatic
    /// and revolute joints: the recursive Newton–Euler τ at the algorithm's
    /// `q̈(q, q̇, τ)` gives back `τ` (with friction and rotors), and the product of the
    /// articulated pivots is `det M` of the composite-rigid-body inertia matrix.
    #[test]
    fn inverse_dynamics_at_the_forward_dynamics_returns_the_torques() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut files: Vec<_> = ["models", "tests/models"]
            .iter()
            .flat_map(|d| std::fs::read_dir(root.join(d)).expect("model dir"))
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        let mut checked = 0;
        let mut prismatic = false;
        for file in files {
            let mut robot = load(&file).expect("model loads");
            // models with complete-model rotors are checked under the simplified model, which
            // the recursion covers (this brings in the prismatic joints of the test models)
            robot.simplified_rotors = true;
            let mut a = Arena::new();
            let chain = Chain::new(&mut a, &robot);
            let d = bodies::physical(&mut a, &robot, &chain);
            let Some((qdd, pivots)) = forward_dynamics(&mut a, &chain, &d) else {
                continue;
            };
            checked += 1;
            prismatic |= chain.kinds.contains(&JointKind::Prismatic);
            let n = chain.len();
            let qd: Vec<Id> = (0..n).map(|i| a.var(Var::Qd(i as u32))).collect();
            let qdd_v: Vec<Id> = (0..n).map(|i| a.var(Var::Qdd(i as u32))).collect();
            let tau = rnea::inverse_dynamics(&mut a, &chain, &d, &qd, &qdd_v, Terms::ALL);
            let m = crba::mass_matrix(&mut a, &chain, &d).concat();
            let fd = Program::new(&a, &[qdd, pivots].concat());
            let id = Program::new(&a, &[tau, m].concat());
            let params: Vec<f64> = robot
                .symbols
                .iter()
                .map(|s| s.nominal.unwrap_or(1.0))
                .collect();
            let mut rng = SplitMix(11);
            for _ in 0..20 {
                let x: Vec<f64> = (0..3 * n).map(|_| rng.uniform(-2.0, 2.0)).collect();
                let fv = fd.eval(&|v| match v {
                    Var::Param(i) => params[i as usize],
                    Var::Q(i) => x[i as usize],
                    Var::Qd(i) => x[n + i as usize],
                    Var::Input(i) => 10.0 * x[2 * n + i as usize],
                    _ => 0.0,
                });
                let iv = id.eval(&|v| match v {
                    Var::Param(i) => params[i as usize],
                    Var::Q(i) => x[i as usize],
                    Var::Qd(i) => x[n + i as usize],
                    Var::Qdd(i) => fv[i as usize],
                    _ => 0.0,
                });
                let name = file.display();
                for i in 0..n {
                    let want = 10.0 * x[2 * n + i];
                    assert!(
                        (iv[i] - want).abs() <= 1e-9 * (1.0 + want.abs()),
                        "{name}: tau_{i} {} vs {want}",
                        iv[i]
                    );
                }
                let mm: Vec<Vec<f64>> = (0..n)
                    .map(|i| iv[n + i * n..n + (i + 1) * n].to_vec())
                    .collect();
                let dm = det(mm);
                let prod: f64 = fv[n..].iter().product();
                assert!(
                    (prod - dm).abs() <= 1e-9 * dm.abs(),
                    "{name}: product of pivots {prod} vs det M {dm}"
                );
                assert!(
                    fv[n..].iter().all(|&p| p > 0.0),
                    "{name}: pivots {:?}",
                    &fv[n..]
                );
            }
        }
        assert!(checked >= 12, "only {checked} models within scope");
        assert!(prismatic, "no prismatic joint checked");
    }
}
