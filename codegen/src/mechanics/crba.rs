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
    composite(a, chain, d, false)
}

/// `M(q)` of a floating-base model (`d.base` set), `(6 + nq) × (6 + nq)`: the base's linear and
/// angular velocity coordinates (base frame) first, then the `nq` joint and motor coordinates.
/// The base block is the spatial inertia of the whole robot about the base origin; the base row
/// of a joint is its unit-rate momentum (force, then moment) in base coordinates.
pub fn mass_matrix_floating(a: &mut Arena, chain: &Chain, d: &Dynamics) -> Vec<Vec<Id>> {
    composite(a, chain, d, true)
}

fn composite(a: &mut Arena, chain: &Chain, d: &Dynamics, floating: bool) -> Vec<Vec<Id>> {
    let n = chain.len();
    let z = a.zero();
    // coordinate offset of the joints: the base's six come first
    let o = if floating { 6 } else { 0 };
    let nv = d.nq + o;
    let mut m = vec![vec![z; nv]; nv];
    let steps: Vec<Transform> = (0..n).map(|j| chain.step(a, j)).collect();
    // composite inertias, tip to base
    let mut comp: Vec<Std> = d.bodies.clone();
    let mut comp_base = match (floating, d.base) {
        (true, Some(b)) => Some(b),
        (true, None) => Some(Std::zero(a)),
        (false, _) => None,
    };
    for j in (0..n).rev() {
        let parent = chain.parent[j];
        if parent.is_none() && comp_base.is_none() {
            continue;
        }
        // a revolute step is Rz(q) then the fixed transform: rotate about z first (cheaply)
        let moved = match (chain.kinds[j], chain.trig[j]) {
            (JointKind::Revolute, Some((c, s))) => {
                let turned = comp[j].rotated_z(a, c, s);
                turned.moved(a, &chain.c[j])
            }
            _ => comp[j].moved(a, &steps[j]),
        };
        let into = match parent {
            Some(p) => &mut comp[p],
            None => comp_base.as_mut().expect("checked above"),
        };
        let sum = into.plus(a, &moved);
        *into = Std::from_array(sum.to_array().map(|x| chain.keep(a, x)));
    }
    // `i`, `j`: coordinates of the joints' numbering (the base's rows are written directly)
    let add = |a: &mut Arena, m: &mut Vec<Vec<Id>>, i: usize, j: usize, v: Id| {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        m[i + o][j + o] = a.add2(m[i + o][j + o], v);
    };
    // the base block: [[m·1, −[h]×], [[h]×, I_O]] of the whole robot about the base origin
    if let Some(c) = &comp_base {
        let h = c.h;
        let t = c.tensor();
        for k in 0..3 {
            m[k][k] = c.m;
            for l in 0..3 {
                m[3 + k][3 + l] = t[k][l];
            }
        }
        // [h]× = [[0, −hz, hy], [hz, 0, −hx], [−hy, hx, 0]]; the upper block −[h]×
        let (nx, ny, nz) = (a.neg(h[0]), a.neg(h[1]), a.neg(h[2]));
        let upper = [[z, h[2], ny], [nz, z, h[0]], [h[1], nx, z]];
        for k in 0..3 {
            for l in 0..3 {
                m[k][3 + l] = upper[k][l];
            }
        }
    }
    // the base rows of a momentum `(f, n)` of body `j`'s frame that reached the root
    let base_rows = |a: &mut Arena, m: &mut Vec<Vec<Id>>, col: usize, f: Vec3, n: Vec3| {
        for k in 0..3 {
            m[k][col] = a.add2(m[k][col], f[k]);
            m[3 + k][col] = a.add2(m[3 + k][col], n[k]);
        }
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
        let root = propagate(a, chain, &steps, floating, j, f, nn, &mut |a, i, v| {
            add(a, &mut m, i, j, v)
        });
        if floating {
            let (f0, n0) = to_base(a, chain, &steps, root);
            base_rows(a, &mut m, j + o, f0, n0);
        }
    }
    // rotors
    for j in 0..n {
        let Some(rot) = d.rotors[j] else { continue };
        let s = d.spin_coord(j);
        let r2 = a.mul([rot.ratio, rot.ratio, rot.spin]);
        add(a, &mut m, s, s, r2);
        if d.simplified || (chain.parent[j].is_none() && !floating) {
            continue;
        }
        // spin momentum r·Ia·z of the rotor frame, in the carrier's (body λ(j), or the
        // floating base) coordinates
        let ria = a.mul2(rot.ratio, rot.spin);
        let axis = [chain.c[j].r[0][2], chain.c[j].r[1][2], chain.c[j].r[2][2]];
        let nn = spatial::scale(a, ria, &axis);
        let f = spatial::zero3(a);
        let Some(k) = chain.parent[j] else {
            base_rows(a, &mut m, s + o, f, nn);
            continue;
        };
        let v = project(chain.kinds[k], &f, &nn);
        add(a, &mut m, k, s, v);
        let root = propagate(a, chain, &steps, floating, k, f, nn, &mut |a, i, v| {
            add(a, &mut m, i, s, v)
        });
        if floating {
            let (f0, n0) = to_base(a, chain, &steps, root);
            base_rows(a, &mut m, s + o, f0, n0);
        }
    }
    for i in 0..nv {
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

/// A force/moment pair in the frame of root body `k` (the last of [`propagate`]), in base
/// coordinates about the base origin.
fn to_base(
    a: &mut Arena,
    chain: &Chain,
    steps: &[Transform],
    (k, f, n): (usize, Vec3, Vec3),
) -> (Vec3, Vec3) {
    let (rf, ns) = chain.force_to_parent(a, &steps[k], (&f, &n), true);
    (chain.keep3(a, &rf), chain.keep3(a, &ns))
}

/// Carries a force/moment pair from body `from` down to the base, calling `sink(i, projection)`
/// for every ancestor joint `i` of `from` (the other entries of the column stay structural
/// zeros: a joint off the path to the base does not see the body); returns the root body
/// reached and the pair in its frame.
#[allow(clippy::too_many_arguments)]
fn propagate(
    a: &mut Arena,
    chain: &Chain,
    steps: &[Transform],
    floating: bool,
    from: usize,
    mut f: Vec3,
    mut n: Vec3,
    sink: &mut dyn FnMut(&mut Arena, usize, Id),
) -> (usize, Vec3, Vec3) {
    let mut k = from;
    while let Some(p) = chain.parent[k] {
        let onward = floating || chain.parent[p].is_some();
        let (rf, ns) = chain.force_to_parent(a, &steps[k], (&f, &n), onward);
        n = chain.keep3(a, &ns);
        f = chain.keep3(a, &rf);
        let v = project(chain.kinds[p], &f, &n);
        sink(a, p, v);
        k = p;
    }
    (k, f, n)
}
