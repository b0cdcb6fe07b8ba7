//! Kinematics of the named frames: pose in the base frame, geometric Jacobian and the drift term
//! `J̇(q, q̇) q̇`, symbolically.
//!
//! Conventions (Pinocchio's LOCAL_WORLD_ALIGNED): rows 0–2 are the linear velocity of the frame
//! origin, rows 3–5 the angular velocity, both in base-frame coordinates. Column of a revolute joint
//! `i` on the frame's path: `[z_i × (p − p_i); z_i]`; prismatic: `[z_i; 0]`; other columns (other
//! branches, motor coordinates) are zero. `J̇q̇` is the derivative of `J(q) q̇` at `q̈ = 0`: the
//! classical acceleration of the frame origin and the angular acceleration, computed by an outward
//! recursion over the bodies of the frame's path.

use super::chain::{self, Chain};
use super::spatial::{self, Transform};
use crate::expr::{Arena, Id, Var};
use crate::model::{JointKind, Robot};

/// Kinematics of one named frame.
#[derive(Debug, Clone)]
pub struct FrameKinematics {
    /// Frame name.
    pub name: String,
    /// Joint whose link carries it (`None`: the base).
    pub parent: Option<usize>,
    /// Origin in the base frame.
    pub position: [Id; 3],
    /// Orientation (columns: frame axes in base coordinates).
    pub rotation: [[Id; 3]; 3],
    /// Geometric Jacobian, 6 × nq.
    pub jacobian: Vec<Vec<Id>>,
    /// `J̇ q̇` (6).
    pub jdot_qd: Vec<Id>,
    /// True when every joint on the path moves in the base x–y plane (axes along base z, constant).
    pub planar: bool,
}

/// Derives the kinematics of every frame of `robot`.
pub fn frames(a: &mut Arena, robot: &Robot, ch: &Chain) -> Vec<FrameKinematics> {
    let nq = robot.dof();
    let bodies = ch.body_poses(a);
    let z = a.zero();
    let mut out = Vec::new();
    for f in &robot.frames {
        let local = chain::pose(a, &f.xyz, &f.rpy);
        let t: Transform = match f.parent {
            Some(j) => {
                let link = bodies[j].then(a, &ch.post[j]);
                link.then(a, &local)
            }
            None => local,
        };
        let mut jac = vec![vec![z; nq]; 6];
        let mut planar = true;
        // the joints that move the frame, from the base outwards
        let path = f.parent.map_or_else(Vec::new, |j| ch.path(j));
        for &i in &path {
            let zi = chain::z_axis(&bodies[i]);
            let is_z = a.is_zero(zi[0])
                && a.is_zero(zi[1])
                && a.as_num(zi[2])
                    .is_some_and(|n| n.is_one() || n.is_minus_one());
            planar &= is_z;
            let col: [Id; 6] = match ch.kinds[i] {
                JointKind::Revolute => {
                    let r = spatial::sub(a, &t.p, &bodies[i].p);
                    let v = spatial::cross(a, &zi, &r);
                    [v[0], v[1], v[2], zi[0], zi[1], zi[2]]
                }
                JointKind::Prismatic => [zi[0], zi[1], zi[2], z, z, z],
            };
            for r in 0..6 {
                jac[r][i] = col[r];
            }
        }
        // J̇q̇ by an outward recursion at q̈ = 0, in base coordinates: angular velocity ω and
        // acceleration α of each body, classical acceleration of each body-frame origin, then of the
        // frame origin (O(n), instead of differentiating J q̇).
        let jdot = match f.parent {
            None => vec![z; 6],
            Some(_) => {
                let mut w = spatial::zero3(a);
                let mut al = spatial::zero3(a);
                let mut acc = spatial::zero3(a);
                let mut prev = spatial::zero3(a);
                for &i in &path {
                    let zi = chain::z_axis(&bodies[i]);
                    let qd = a.var(Var::Qd(i as u32));
                    let r = spatial::sub(a, &bodies[i].p, &prev);
                    let ar = spatial::cross(a, &al, &r);
                    let wr = spatial::cross(a, &w, &r);
                    let wwr = spatial::cross(a, &w, &wr);
                    acc = spatial::add(a, &acc, &ar);
                    acc = spatial::add(a, &acc, &wwr);
                    let rate = spatial::scale(a, qd, &zi);
                    match ch.kinds[i] {
                        JointKind::Revolute => {
                            let gyro = spatial::cross(a, &w, &rate);
                            al = spatial::add(a, &al, &gyro);
                            w = spatial::add(a, &w, &rate);
                        }
                        JointKind::Prismatic => {
                            let cor = spatial::cross(a, &w, &rate);
                            let two = a.int(2);
                            let cor2 = spatial::scale(a, two, &cor);
                            acc = spatial::add(a, &acc, &cor2);
                        }
                    }
                    w = ch.keep3(a, &w);
                    al = ch.keep3(a, &al);
                    acc = ch.keep3(a, &acc);
                    prev = bodies[i].p;
                }
                let r = spatial::sub(a, &t.p, &prev);
                let ar = spatial::cross(a, &al, &r);
                let wr = spatial::cross(a, &w, &r);
                let wwr = spatial::cross(a, &w, &wr);
                let acc = spatial::add(a, &acc, &ar);
                let acc = spatial::add(a, &acc, &wwr);
                vec![acc[0], acc[1], acc[2], al[0], al[1], al[2]]
            }
        };
        out.push(FrameKinematics {
            name: f.name.clone(),
            parent: f.parent,
            position: t.p,
            rotation: t.r,
            jacobian: jac,
            jdot_qd: jdot,
            planar: planar && f.parent.is_some(),
        });
    }
    out
}
