//! The kinematic tree in "body frames": every joint, whatever its geometry convention (standard
//! DH, modified DH, URDF origin + axis), is rewritten so that it moves about or along the local z
//! axis of its body frame `F_j`:
//!
//! `F_j = F_{λ(j)} · C_j · Motion_z(q_j)`, and the model's link frame is `L_j = F_j · P_j`,
//! where `λ(j)` is the parent of joint `j` (the previous joint in a serial chain; the base,
//! `F = identity`, for a root joint). Parents precede their children, so every pass over the
//! joints in index order sees a body after its parent.
//!
//! `C_j` (fixed) also places the rotor of joint `j` on body `λ(j)` (the rotor spins about the z
//! axis of `F_{λ(j)} · C_j`). With `A_j`, `B_j` the convention's pre/post transforms and `R_a`
//! the rotation taking z to the joint axis: `C_j = P_{λ(j)} A_j R_a`, `P_j = R_aᵀ B_j`.

use super::spatial::{self, Mat3, Transform, Vec3};
use crate::expr::{Arena, Id, Var};
use crate::model::{Geometry, JointKind, Robot, Scalar, scalar::lower};

/// The kinematic tree of a robot in body frames.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Joint kinds.
    pub kinds: Vec<JointKind>,
    /// Parent `λ(j)` of each joint (`None`: the base); always smaller than `j`.
    pub parent: Vec<Option<usize>>,
    /// Fixed transform from body `λ(j)` (or the base) to the joint frame of `j`.
    pub c: Vec<Transform>,
    /// Link frame of `j` in body frame `j`.
    pub post: Vec<Transform>,
    /// `cos q_j`, `sin q_j` of revolute joints (shared by all derivations).
    pub trig: Vec<Option<(Id, Id)>>,
    /// Whether runs of parallel joints are merged
    /// ([`parallel_to_previous`](Self::parallel_to_previous)); on by default, off for the plain
    /// joint-by-joint products the tests compare against.
    pub merge_parallel: bool,
    /// Whether the recursions keep their per-body quantities as shared temporaries
    /// ([`Arena::share`]): the recursive formulation, whose cost is bounded by the numeric
    /// recursion's on any geometry. Off, every quantity is expanded into the next step (cheaper
    /// when the geometry's zeros and ±1 make the expansions collapse, ruinous when they do not).
    pub shared: bool,
}

fn trig_of(a: &mut Arena, s: &Scalar) -> (Id, Id) {
    let c = lower(&Scalar::Cos(Box::new(s.clone())), a);
    let sn = lower(&Scalar::Sin(Box::new(s.clone())), a);
    (c, sn)
}

fn rot_x_s(a: &mut Arena, s: &Scalar) -> Mat3 {
    let (c, sn) = trig_of(a, s);
    spatial::rot_x(a, c, sn)
}

fn rot_z_s(a: &mut Arena, s: &Scalar) -> Mat3 {
    let (c, sn) = trig_of(a, s);
    spatial::rot_z(a, c, sn)
}

fn trans(a: &mut Arena, x: &Scalar, y: &Scalar, z: &Scalar) -> Transform {
    let p = [lower(x, a), lower(y, a), lower(z, a)];
    Transform::translation(a, p)
}

/// A fixed pose from xyz + rpy scalars.
pub fn pose(a: &mut Arena, xyz: &[Scalar; 3], rpy: &[Scalar; 3]) -> Transform {
    let roll = trig_of(a, &rpy[0]);
    let pitch = trig_of(a, &rpy[1]);
    let yaw = trig_of(a, &rpy[2]);
    let r = spatial::rpy(a, roll, pitch, yaw);
    let p = [lower(&xyz[0], a), lower(&xyz[1], a), lower(&xyz[2], a)];
    Transform { r, p }
}

impl Chain {
    /// Builds the chain of `robot`.
    pub fn new(a: &mut Arena, robot: &Robot) -> Self {
        let z = Scalar::zero();
        let mut c = Vec::new();
        let mut post = Vec::new();
        let mut kinds = Vec::new();
        let identity = Transform::identity(a);
        for j in &robot.joints {
            let prev_post: Transform = j.parent.map_or(identity, |p| post[p]);
            let (pre, b, ra): (Transform, Transform, Mat3) = match &j.geometry {
                Geometry::Dh {
                    a: len,
                    alpha,
                    d,
                    theta,
                } => {
                    let rz = rot_z_s(a, theta);
                    let rz = Transform::rotation(a, rz);
                    let tx = trans(a, len, &z, &z);
                    let rx = rot_x_s(a, alpha);
                    let rx = Transform::rotation(a, rx);
                    let tz = trans(a, &z, &z, d);
                    let txrx = tx.then(a, &rx);
                    // the offset d commutes with the joint motion along z: it stays after the motion,
                    // so the rotor of joint j sits at the origin of frame j−1 for both kinds.
                    (rz, tz.then(a, &txrx), spatial::identity(a))
                }
                Geometry::Mdh {
                    a: len,
                    alpha,
                    d,
                    theta,
                } => {
                    let rx = rot_x_s(a, alpha);
                    let rx = Transform::rotation(a, rx);
                    let tx = trans(a, len, &z, &z);
                    let rz = rot_z_s(a, theta);
                    let rz = Transform::rotation(a, rz);
                    let tz = trans(a, &z, &z, d);
                    let base = rx.then(a, &tx).then(a, &rz);
                    // as above: the rotor sits before the offset d, for both kinds.
                    (base, tz, spatial::identity(a))
                }
                Geometry::Origin { xyz, rpy, axis } => {
                    let o = pose(a, xyz, rpy);
                    let ra = spatial::axis_to_z(a, *axis);
                    (o, Transform::identity(a), ra)
                }
            };
            let ra_t = Transform::rotation(a, ra);
            let ra_inv = Transform::rotation(a, spatial::transpose(&ra));
            let cj = prev_post.then(a, &pre).then(a, &ra_t);
            let pj = ra_inv.then(a, &b);
            c.push(cj);
            post.push(pj);
            kinds.push(j.kind);
        }
        let trig = (0..robot.joints.len())
            .map(|i| {
                if kinds[i] == JointKind::Revolute {
                    let q = a.var(Var::Q(i as u32));
                    Some((a.cos(q), a.sin(q)))
                } else {
                    None
                }
            })
            .collect();
        Chain {
            kinds,
            parent: robot.parents(),
            c,
            post,
            trig,
            merge_parallel: true,
            shared: true,
        }
    }

    /// A per-body quantity as the recursion keeps it: shared when [`shared`](Self::shared).
    pub fn keep(&self, a: &mut Arena, x: Id) -> Id {
        if self.shared { a.share(x) } else { x }
    }
    /// [`keep`](Self::keep) of each component.
    pub fn keep3(&self, a: &mut Arena, v: &Vec3) -> Vec3 {
        [self.keep(a, v[0]), self.keep(a, v[1]), self.keep(a, v[2])]
    }
    /// A force/moment pair `(f, n)` of the child frame at `t` in the parent frame:
    /// `(R f, R n + p × R f)`. With `onward` (the pair goes on to further steps, not only to a
    /// projection), `R f` is [kept](Self::keep) before the moment reads it when all three
    /// components of the offset `p` are nonzero numbers: the arena distributes a number over a
    /// sum, so `p × R f` with `R f` expanded takes two of the offset's numbers into each of its
    /// terms (three products per component instead of two, on generic geometry). With a sparse
    /// offset the expanded form folds with the next step and costs less; offsets of symbols are
    /// not distributed and are left alone.
    pub fn force_to_parent(
        &self,
        a: &mut Arena,
        t: &Transform,
        (f, n): (&Vec3, &Vec3),
        onward: bool,
    ) -> (Vec3, Vec3) {
        let rf = spatial::mat_vec(a, &t.r, f);
        let numbers =
            t.p.iter()
                .filter(|&&x| a.as_num(x).is_some_and(|c| !c.is_zero()))
                .count();
        let rf = if onward && numbers == 3 {
            self.keep3(a, &rf)
        } else {
            rf
        };
        let rn = spatial::mat_vec(a, &t.r, n);
        let pf = spatial::cross(a, &t.p, &rf);
        (rf, spatial::add(a, &rn, &pf))
    }
    /// [`keep`](Self::keep) of each entry of a transform.
    pub fn keep_transform(&self, a: &mut Arena, t: &Transform) -> Transform {
        Transform {
            r: [
                self.keep3(a, &t.r[0]),
                self.keep3(a, &t.r[1]),
                self.keep3(a, &t.r[2]),
            ],
            p: self.keep3(a, &t.p),
        }
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }
    /// True for an empty chain.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The joints that move body `j`, from the base outwards (`j` last).
    pub fn path(&self, j: usize) -> Vec<usize> {
        let mut out = vec![j];
        let mut k = self.parent[j];
        while let Some(p) = k {
            out.push(p);
            k = self.parent[p];
        }
        out.reverse();
        out
    }

    /// The transform from body `λ(j)` to body `j` at the current `q_j`: `C_j · Motion_z(q_j)`.
    pub fn step(&self, a: &mut Arena, j: usize) -> Transform {
        let cj = self.c[j];
        match self.kinds[j] {
            JointKind::Revolute => {
                let (c, s) = self.trig[j].unwrap_or_else(|| (a.one(), a.zero()));
                let rz = spatial::rot_z(a, c, s);
                Transform {
                    r: spatial::mat_mul(a, &cj.r, &rz),
                    p: cj.p,
                }
            }
            JointKind::Prismatic => {
                let q = a.var(Var::Q(j as u32));
                let z = spatial::ez(a);
                let dz = spatial::scale(a, q, &z);
                let off = spatial::mat_vec(a, &cj.r, &dz);
                Transform {
                    r: cj.r,
                    p: spatial::add(a, &cj.p, &off),
                }
            }
        }
    }

    /// True when joint `j` turns about an axis parallel to its parent's (both revolute and `C_j`
    /// a rotation about z, `R_z(δ)` exactly) and the chain merges such runs.
    pub fn parallel_to_previous(&self, a: &mut Arena, j: usize) -> bool {
        let Some(p) = self.parent[j] else {
            return false;
        };
        if !self.merge_parallel
            || self.kinds[j] != JointKind::Revolute
            || self.kinds[p] != JointKind::Revolute
        {
            return false;
        }
        let c = &self.c[j].r;
        let (z, one) = (a.zero(), a.one());
        c[2][2] == one && [c[0][2], c[1][2], c[2][0], c[2][1]] == [z; 4]
    }

    /// The rotation across a run of parallel joints `k, …, j` (each after the first
    /// [`parallel_to_previous`](Self::parallel_to_previous)), from the joint frame of `k` to body
    /// `j`: `R_z(q_k) R_z(δ_{k+1}) R_z(q_{k+1}) ⋯ = R_z(q_k + … + q_j) · D`, since rotations about
    /// one axis commute (`D = R_z(δ_{k+1}) ⋯ R_z(δ_j)`, passed as `offset`). One sine and cosine
    /// of the merged angle replace the products of the joints' own.
    pub fn merged_rotation(&self, a: &mut Arena, joints: &[usize], offset: &Mat3) -> Mat3 {
        let angles: Vec<Id> = joints.iter().map(|&i| a.var(Var::Q(i as u32))).collect();
        let theta = a.add(angles);
        let (c, s) = (a.cos(theta), a.sin(theta));
        let rz = spatial::rot_z(a, c, s);
        spatial::mat_mul(a, &rz, offset)
    }

    /// Poses of all body frames in the base frame.
    ///
    /// Along a run of parallel joints the orientation is the rotation before the run times one
    /// [`merged_rotation`](Self::merged_rotation), when the former is sparser in its first two
    /// columns (those a rotation about z mixes) than the previous body's orientation: typically
    /// right after a first, vertical joint.
    pub fn body_poses(&self, a: &mut Arena) -> Vec<Transform> {
        let mut out: Vec<Transform> = Vec::with_capacity(self.len());
        // per body, the run of parallel joints ending at it: orientation before its first
        // joint, its joints, the product of the offsets `C_j` after the first
        let mut runs: Vec<Option<(Mat3, Vec<usize>, Mat3)>> = Vec::with_capacity(self.len());
        let identity = Transform::identity(a);
        for j in 0..self.len() {
            let t = self.parent[j].map_or(identity, |p| out[p]);
            let s = self.step(a, j);
            let mut next = t.then(a, &s);
            let prev = self.parent[j].and_then(|p| runs[p].clone());
            let run = match prev {
                Some((pre, mut joints, offset)) if self.parallel_to_previous(a, j) => {
                    joints.push(j);
                    let offset = spatial::mat_mul(a, &offset, &self.c[j].r);
                    Some((pre, joints, offset))
                }
                _ if self.kinds[j] == JointKind::Revolute => {
                    let pre = spatial::mat_mul(a, &t.r, &self.c[j].r);
                    Some((pre, vec![j], spatial::identity(a)))
                }
                _ => None,
            };
            if let Some((pre, joints, offset)) = &run {
                if joints.len() > 1 && mixed_entries(a, pre) < mixed_entries(a, &t.r) {
                    let rz = self.merged_rotation(a, joints, offset);
                    next.r = spatial::mat_mul(a, pre, &rz);
                }
            }
            runs.push(run);
            out.push(self.keep_transform(a, &next));
        }
        out
    }
}

/// Nonzero entries of the first two columns of `r` (those that a rotation about z mixes).
fn mixed_entries(a: &Arena, r: &Mat3) -> usize {
    r.iter()
        .flat_map(|row| &row[..2])
        .filter(|&&x| !a.is_zero(x))
        .count()
}

/// `R_z(q)`-style unit vector helper: the z axis of a transform, in parent coordinates.
pub fn z_axis(t: &Transform) -> Vec3 {
    [t.r[0][2], t.r[1][2], t.r[2][2]]
}

#[cfg(test)]
mod tests {
    use crate::mechanics::test_support::check_merge;

    /// Body poses through merged angles equal the plain products of the joint steps, and cost
    /// fewer multiplications and fewer additions, for the PUMA 560 (2 ∥ 3) and the UR5 (2 ∥ 3 ∥ 4).
    #[test]
    fn merged_rotations_equal_the_chained_products() {
        for (file, expected) in [("puma560.toml", 1), ("ur5.toml", 2)] {
            check_merge(
                file,
                expected,
                1e-13,
                |m, p| m.mul < p.mul && m.add < p.add,
                |a, _, chain| {
                    let poses = chain.body_poses(a);
                    poses
                        .iter()
                        .flat_map(|t| t.r.concat().into_iter().chain(t.p))
                        .collect()
                },
            );
        }
    }
}
