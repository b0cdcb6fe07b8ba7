//! Recursive kinematics of the oracle's tree, in base (world) coordinates: pose, velocity and
//! acceleration of every link frame, every rotor and every named frame, propagated from the base
//! outwards along the parent links (joint j starts from the link frame of its parent, or the
//! base; its rotor moves with that same carrier).
//!
//! For a frame rigidly attached to a body at offset `r` (world vector from the body's reference
//! point): `v' = v + ω × r`, `a' = a + ω̇ × r + ω × (ω × r)`. Across joint j with world axis `z`:
//! revolute `ω_j = ω + z q̇`, `ω̇_j = ω̇ + z q̈ + ω × z q̇` (the joint-frame origin is on the axis,
//! a point of both bodies); prismatic, displacement `d = z q`:
//! `v_j = v + ω × d + z q̇`, `a_j = a + ω̇ × d + ω × (ω × d) + 2 ω × z q̇ + z q̈`.
//! A rotor spins relative to its carrier at rate `s = r·θ̇` about `z`:
//! `ω_r = ω_c + z s`, `ω̇_r = ω̇_c + z ṡ + ω_c × z s`.

use super::multibody::MultibodyModel;
use super::pose::{Pose, rot_axis};
use nalgebra::{Matrix3, Vector3};
use robodyn_codegen::model::JointKind;

/// Pose and motion of a frame, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMotion {
    /// Orientation (frame axes in world coordinates).
    pub r: Matrix3<f64>,
    /// Origin.
    pub o: Vector3<f64>,
    /// Origin velocity.
    pub v: Vector3<f64>,
    /// Origin acceleration.
    pub a: Vector3<f64>,
    /// Angular velocity of the body carrying the frame.
    pub w: Vector3<f64>,
    /// Angular acceleration.
    pub dw: Vector3<f64>,
}

impl FrameMotion {
    /// The fixed base.
    pub fn base() -> Self {
        FrameMotion {
            r: Matrix3::identity(),
            o: Vector3::zeros(),
            v: Vector3::zeros(),
            a: Vector3::zeros(),
            w: Vector3::zeros(),
            dw: Vector3::zeros(),
        }
    }
    /// A frame rigidly attached to the same body at `pose` (relative to this frame).
    pub fn carry(&self, pose: &Pose) -> Self {
        let r = self.r * pose.p;
        FrameMotion {
            r: self.r * pose.r,
            o: self.o + r,
            v: self.v + self.w.cross(&r),
            a: self.a + self.dw.cross(&r) + self.w.cross(&self.w.cross(&r)),
            w: self.w,
            dw: self.dw,
        }
    }
}

/// A rotor: the carrier-fixed joint frame (origin at the rotor centre) and the spin about the
/// joint axis relative to the carrier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorMotion {
    /// The joint frame, moving with the carrier.
    pub frame: FrameMotion,
    /// Spin axis in world coordinates.
    pub axis: Vector3<f64>,
    /// Spin rate relative to the carrier, `r·θ̇`.
    pub rate: f64,
    /// Spin acceleration relative to the carrier, `r·θ̈`.
    pub accel: f64,
}

impl RotorMotion {
    /// Angular velocity of the rotor, `ω_c + z s`.
    pub fn w(&self) -> Vector3<f64> {
        self.frame.w + self.axis * self.rate
    }
    /// Angular acceleration of the rotor, `ω̇_c + z ṡ + ω_c × z s`.
    pub fn dw(&self) -> Vector3<f64> {
        self.frame.dw + self.axis * self.accel + self.frame.w.cross(&self.axis) * self.rate
    }
}

/// Motion of the whole tree.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeMotion {
    /// Link frames, one per joint.
    pub links: Vec<FrameMotion>,
    /// Rotors, one per joint that has a motor.
    pub rotors: Vec<Option<RotorMotion>>,
}

impl TreeMotion {
    /// The motion of the link frame of `parent` (`None`: the base).
    pub fn carrier(&self, parent: Option<usize>) -> FrameMotion {
        parent.map_or_else(FrameMotion::base, |p| self.links[p])
    }
}

/// Kinematics of every body at `(q, q̇, q̈)` (slices of length `model.dof`).
pub fn tree_motion(model: &MultibodyModel, q: &[f64], qd: &[f64], qdd: &[f64]) -> TreeMotion {
    assert!(q.len() == model.dof && qd.len() == model.dof && qdd.len() == model.dof);
    let mut motion = TreeMotion {
        links: Vec::with_capacity(model.joints.len()),
        rotors: Vec::with_capacity(model.joints.len()),
    };
    for (j, jm) in model.joints.iter().enumerate() {
        // the parent precedes j (MultibodyModel::new checks it), so its motion is known
        let jf = motion.carrier(jm.parent).carry(&jm.before);
        let z = jf.r * jm.axis;
        motion.rotors.push(jm.motor.map(|m| {
            let s = jm.actuated_coordinate(j);
            RotorMotion {
                frame: jf,
                axis: z,
                rate: m.ratio * qd[s],
                accel: m.ratio * qdd[s],
            }
        }));
        let moved = match jm.kind {
            JointKind::Revolute => FrameMotion {
                r: jf.r * rot_axis(&jm.axis, q[j]),
                o: jf.o,
                v: jf.v,
                a: jf.a,
                w: jf.w + z * qd[j],
                dw: jf.dw + z * qdd[j] + jf.w.cross(&z) * qd[j],
            },
            JointKind::Prismatic => {
                let d = z * q[j];
                FrameMotion {
                    r: jf.r,
                    o: jf.o + d,
                    v: jf.v + jf.w.cross(&d) + z * qd[j],
                    a: jf.a
                        + jf.dw.cross(&d)
                        + jf.w.cross(&jf.w.cross(&d))
                        + jf.w.cross(&z) * (2.0 * qd[j])
                        + z * qdd[j],
                    w: jf.w,
                    dw: jf.dw,
                }
            }
        };
        motion.links.push(moved.carry(&jm.after));
    }
    motion
}

/// Motion of the named frame `f` of `model` from the motion of the tree.
pub fn frame_motion(model: &MultibodyModel, motion: &TreeMotion, f: usize) -> FrameMotion {
    let frame = &model.frames[f];
    motion.carrier(frame.parent).carry(&frame.pose)
}
