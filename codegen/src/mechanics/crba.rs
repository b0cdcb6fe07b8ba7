//! The joint-space inertia matrix by the composite-rigid-body recursion, symbolically: composite
//! standard parameters accumulated from the leaves, the momentum of a unit joint rate propagated to
//! the ancestors, and the rotors' spin momentum entering the same way. Only `i ≤ j` is computed;
//! the result is mirrored.
//!
//! Rotor of joint `j` (spin coordinate `s`, ratio `r`, axial inertia `Ia`): a unit rate of `s`
//! gives the rotor an angular momentum `r·Ia` about its axis; projected on the axes of the joints
//! that move its carrier it gives the couplings `M(i, s)`, and `M(s, s) += r²·Ia`. With the
//! simplified model only the diagonal term remains.

use super::bodies::Dynamics;
use super::chain::Chain;
use super::inertia::Std;
use super::spatial::{self, Transform, Vec3};
use crate::expr::{Arena, Id};
use crate::model::JointKind;

/// `M(q)` as an `nq × nq` matrix of expressions (row-major, symmetric).
pub fn mass_matrix(a: &mut Arena, chain: &Chain, d: &Dynamics) -> Vec<Vec<Id>> {
    let n = chain.len();
    let z = a.zero();
    let mut m = vec![vec![z; d.nq]; d.nq];
    let steps: Vec<Transform> = (0..n).map(|j| chain.step(a, j)).collect();
    // composite inertias, tip to base
    let mut comp: Vec<Std> = d.bodies.clone();
    for j in (0..n).rev() {
        let Some(p) = chain.parent[j] else { continue };
        // a revolute step is Rz(q) then the fixed transform: rotate about z first (cheaply)
        let moved = match (chain.kinds[j], chain.trig[j]) {
            (JointKind::Revolute, Some((c, s))) => {
                let turned = comp[j].rotated_z(a, c, s);
                turned.moved(a, &chain.c[j])
            }
            _ => comp[j].moved(a, &steps[j]),
        };
        let sum = comp[p].plus(a, &moved);
        comp[p] = Std::from_array(sum.to_array().map(|x| chain.keep(a, x)));
    }
    let add = |a: &mut Arena, m: &mut Vec<Vec<Id>>, i: usize, j: usize, v: Id| {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        m[i][j] = a.add2(m[i][j], v);
    };
    for j in 0..n {
        let c = &comp[j];
        let (f, nn): (Vec3, Vec3) = match chain.kinds[j] {
            JointKind::Revolute => {
                let hx = c.h[0];
                let mhy = a.neg(c.h[1]);
                ([mhy, hx, z], [c.i[4], c.i[5], c.i[2]])
            }
            JointKind::Prismatic => {
                let mhx = a.neg(c.h[0]);
                ([z, z, c.m], [c.h[1], mhx, z])
            }
        };
        let diag = project(chain.kinds[j], &f, &nn);
        add(a, &mut m, j, j, diag);
        propagate(a, chain, &steps, j, f, nn, &mut |a, i, v| {
            add(a, &mut m, i, j, v)
        });
    }
    // rotors
    for j in 0..n {
        let Some(rot) = d.rotors[j] else { continue };
        let s = d.spin_coord(j);
        let r2 = a.mul([rot.ratio, rot.ratio, rot.spin]);
        add(a, &mut m, s, s, r2);
        let Some(k) = chain.parent[j].filter(|_| !d.simplified) else {
            continue;
        };
        // spin momentum r·Ia·z of the rotor frame, in the carrier's (body λ(j)) coordinates
        let ria = a.mul2(rot.ratio, rot.spin);
        let axis = [chain.c[j].r[0][2], chain.c[j].r[1][2], chain.c[j].r[2][2]];
        let nn = spatial::scale(a, ria, &axis);
        let f = spatial::zero3(a);
        let v = project(chain.kinds[k], &f, &nn);
        add(a, &mut m, k, s, v);
        propagate(a, chain, &steps, k, f, nn, &mut |a, i, v| {
            add(a, &mut m, i, s, v)
        });
    }
    for i in 0..d.nq {
        for j in 0..i {
            m[i][j] = m[j][i];
        }
    }
    m
}

fn project(kind: JointKind, f: &Vec3, n: &Vec3) -> Id {
    match kind {
        JointKind::Revolute => n[2],
        JointKind::Prismatic => f[2],
    }
}

/// Carries a force/moment pair from body `from` down to the base, calling `sink(i, projection)`
/// for every ancestor joint `i` of `from` (the other entries of the column stay structural
/// zeros: a joint off the path to the base does not see the body).
fn propagate(
    a: &mut Arena,
    chain: &Chain,
    steps: &[Transform],
    from: usize,
    mut f: Vec3,
    mut n: Vec3,
    sink: &mut dyn FnMut(&mut Arena, usize, Id),
) {
    let mut k = from;
    while let Some(p) = chain.parent[k] {
        let t = &steps[k];
        let rf = spatial::mat_vec(a, &t.r, &f);
        let rn = spatial::mat_vec(a, &t.r, &n);
        let pf = spatial::cross(a, &t.p, &rf);
        let ns = spatial::add(a, &rn, &pf);
        n = chain.keep3(a, &ns);
        f = chain.keep3(a, &rf);
        let v = project(chain.kinds[p], &f, &n);
        sink(a, p, v);
        k = p;
    }
}
