//! The oracle's numeric multibody model: the numbers of a model file (every `Scalar` evaluated at
//! given values of the symbolic parameters) arranged as a kinematic tree of link bodies and rotor
//! bodies, with each joint split as `before · Motion(axis, q) · after`, plus the named frames.
//!
//! The tree follows [`Joint::parent`](robodyn_codegen::model::Joint::parent): joint j's
//! transform starts from the link frame of its parent p(j) (the base frame for a joint on the
//! base); a parent always has a smaller index, so a pass in index order visits every parent
//! before its children. A serial chain is the tree with p(j) = j − 1.
//!
//! Joint conventions (the frame of link j is the frame after its joint transform):
//! - standard DH `Rz(θ0 + q) Tz(d) Tx(a) Rx(α)`: before = identity, axis z,
//!   after = `Rz(θ0) Tz(d) Tx(a) Rx(α)` (prismatic: `d0 + q`, the same split since `Tz(q)`
//!   commutes with `Rz(θ0)`);
//! - modified DH `Rx(α) Tx(a) Rz(θ0 + q) Tz(d)`: before = `Rx(α) Tx(a)`, axis z,
//!   after = `Rz(θ0) Tz(d)`;
//! - URDF `Trans(xyz) R(rpy) Motion(axis, q)`: before = `Trans(xyz) R(rpy)`, after = identity.
//!
//! The rotor of joint j sits at the origin of the frame `before` (on the joint axis, before the
//! joint motion) and is carried by the parent link p(j) (or the base): the rotors a link carries
//! are those of its child joints.
//!
//! A named frame is a fixed pose in the frame of the link that carries it (or of the base).

use super::pose::{Pose, rot_x, rot_z, rpy};
use nalgebra::{Matrix3, Vector3};
use robodyn_codegen::model::{Geometry, JointKind, Robot, Scalar};

/// Mass properties of a body about a reference point: mass `m`, first moment `h = m·c` and the
/// inertia tensor `I_O = I_c + m (|c|² 1 − c cᵀ)` about the reference point, in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia {
    /// Mass.
    pub mass: f64,
    /// First moment `m·c`.
    pub h: Vector3<f64>,
    /// Inertia about the reference point.
    pub inertia: Matrix3<f64>,
}

/// Names of the ten standard parameters in the order used throughout the oracle (Pinocchio's):
/// `m, mx, my, mz, ixx, ixy, iyy, ixz, iyz, izz` (first moments and inertia about the link-frame
/// origin, link axes).
pub const STANDARD_NAMES: [&str; 10] = [
    "m", "mx", "my", "mz", "ixx", "ixy", "iyy", "ixz", "iyz", "izz",
];

impl SpatialInertia {
    /// Zero mass properties.
    pub fn zero() -> Self {
        SpatialInertia {
            mass: 0.0,
            h: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }
    /// From mass, centre of mass `c` and inertia `i_c` about the centre of mass.
    pub fn from_com(mass: f64, c: Vector3<f64>, i_c: Matrix3<f64>) -> Self {
        SpatialInertia {
            mass,
            h: c * mass,
            inertia: i_c + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * mass,
        }
    }
    /// From the ten standard parameters ([`STANDARD_NAMES`] order).
    pub fn from_standard(p: &[f64; 10]) -> Self {
        SpatialInertia {
            mass: p[0],
            h: Vector3::new(p[1], p[2], p[3]),
            inertia: Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]),
        }
    }
    /// The ten standard parameters ([`STANDARD_NAMES`] order).
    pub fn standard(&self) -> [f64; 10] {
        let i = &self.inertia;
        [
            self.mass,
            self.h.x,
            self.h.y,
            self.h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }
    /// The same body with its axes rotated by `r` (reference point unchanged):
    /// `h' = r h`, `I' = r I rᵀ`.
    pub fn rotated(&self, r: &Matrix3<f64>) -> Self {
        SpatialInertia {
            mass: self.mass,
            h: r * self.h,
            inertia: r * self.inertia * r.transpose(),
        }
    }
    /// Sum of two bodies described about the same point in the same axes.
    pub fn plus(&self, other: &SpatialInertia) -> Self {
        SpatialInertia {
            mass: self.mass + other.mass,
            h: self.h + other.h,
            inertia: self.inertia + other.inertia,
        }
    }
}

/// A motor: balanced rotor on the joint axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorModel {
    /// Rotor mass.
    pub mass: f64,
    /// Axial inertia `Ia`.
    pub axial: f64,
    /// Transverse inertia `It` (about any axis through the centre normal to the spin axis).
    pub transverse: f64,
    /// Gear ratio `r` (rotor angle relative to the carrier = r × joint-side coordinate).
    pub ratio: f64,
}

/// One joint with the link it moves and the motor that drives it, all numeric.
#[derive(Debug, Clone, PartialEq)]
pub struct JointModel {
    /// Coordinate name.
    pub name: String,
    /// The joint whose link carries this joint (and this joint's rotor); `None`: the base.
    /// Always smaller than this joint's own index.
    pub parent: Option<usize>,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Fixed transform from the parent link frame to the joint frame (the joint axis is fixed in
    /// it; the rotor sits at its origin).
    pub before: Pose,
    /// Unit joint axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Fixed transform from the moved joint frame to the link frame.
    pub after: Pose,
    /// The link's mass properties about the link-frame origin, link axes.
    pub link: SpatialInertia,
    /// The motor.
    pub motor: Option<MotorModel>,
    /// Stiffness (elastic joint).
    pub stiffness: Option<f64>,
    /// Viscous friction on the actuated coordinate.
    pub viscous: Option<f64>,
    /// Coulomb friction on the actuated coordinate.
    pub coulomb: Option<f64>,
    /// Index of the motor coordinate θm in `q` (elastic joints only).
    pub motor_coordinate: Option<usize>,
}

/// A named frame, rigidly attached to a link or to the base.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameModel {
    /// Name.
    pub name: String,
    /// The joint whose link carries the frame; `None`: the base.
    pub parent: Option<usize>,
    /// The frame in the carrying link frame (or the base frame): `Trans(xyz) R(rpy)`.
    pub pose: Pose,
}

/// The whole numeric model.
#[derive(Debug, Clone, PartialEq)]
pub struct MultibodyModel {
    /// The joints in model order (every parent before its children).
    pub joints: Vec<JointModel>,
    /// The named frames, in model order.
    pub frames: Vec<FrameModel>,
    /// Gravity acceleration in the base frame.
    pub gravity: Vector3<f64>,
    /// Rotor kinetic energy is only `½ Ia (r·rate)²` (and the rotor mass moving with its carrier).
    pub simplified_rotors: bool,
    /// Number of generalized coordinates (links, then motors of elastic joints).
    pub dof: usize,
}

impl JointModel {
    /// Index in `q` of the coordinate the motor drives: θm for an elastic joint, else the joint.
    pub fn actuated_coordinate(&self, joint_index: usize) -> usize {
        self.motor_coordinate.unwrap_or(joint_index)
    }
}

fn eval(s: &Scalar, values: &[f64]) -> f64 {
    s.eval(&|i| values[i])
}

fn eval3(s: &[Scalar; 3], values: &[f64]) -> Vector3<f64> {
    Vector3::new(
        eval(&s[0], values),
        eval(&s[1], values),
        eval(&s[2], values),
    )
}

impl MultibodyModel {
    /// The parent of joint `j` ([`JointModel::parent`]).
    pub fn parent(&self, j: usize) -> Option<usize> {
        self.joints[j].parent
    }

    /// The joints whose parent is joint `j` (`None`: the joints on the base), in index order.
    pub fn children(&self, j: Option<usize>) -> Vec<usize> {
        (0..self.joints.len())
            .filter(|&c| self.joints[c].parent == j)
            .collect()
    }

    /// True when joint `i` is `j` or one of its ancestors (the motion of `i` moves link `j`).
    pub fn supports(&self, i: usize, j: usize) -> bool {
        let mut k = Some(j);
        while let Some(x) = k {
            if x == i {
                return true;
            }
            k = self.joints[x].parent;
        }
        false
    }

    /// The joints from the base to `j`, `j` included, base first.
    pub fn path(&self, j: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut k = Some(j);
        while let Some(x) = k {
            out.push(x);
            k = self.joints[x].parent;
        }
        out.reverse();
        out
    }

    /// The generalized coordinates that move each body, from the parent links alone (not from
    /// the kinematics): the links in joint order, then the rotors in joint order (the order of
    /// [`Oracle::body_kinetic_energies`](super::Oracle::body_kinetic_energies)). Link j moves
    /// with the joints from the base to j; the rotor of joint c moves with the joints from the
    /// base to c's parent (its carrier) and spins with c's actuated coordinate
    /// (`q_c`, or `θm_c` for an elastic joint). With `simplified_rotors` the spin energy
    /// `½ Ia (r θ̇)²` does not see the carrier, so a rotor counts as two bodies there: its mass
    /// (moved by the carrier's joints) and its spin (the actuated coordinate alone), in that
    /// order.
    pub fn body_coordinates(&self) -> Vec<Vec<usize>> {
        let mut out: Vec<Vec<usize>> = (0..self.joints.len()).map(|j| self.path(j)).collect();
        for (c, jm) in self.joints.iter().enumerate() {
            if jm.motor.is_none() {
                continue;
            }
            let mut carrier = jm.parent.map_or_else(Vec::new, |p| self.path(p));
            let spin = jm.actuated_coordinate(c);
            if self.simplified_rotors {
                out.push(carrier);
                out.push(vec![spin]);
            } else {
                carrier.push(spin);
                out.push(carrier);
            }
        }
        out
    }

    /// True when `M_ab` may be non-zero: some body moves with both generalized coordinates `a`
    /// and `b` ([`MultibodyModel::body_coordinates`]). When false, the oracle's `M_ab` is an
    /// exact zero.
    pub fn may_couple(&self, a: usize, b: usize) -> bool {
        self.body_coordinates()
            .iter()
            .any(|c| c.contains(&a) && c.contains(&b))
    }

    /// Index of the named frame `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Evaluates every number of `robot` with the symbolic parameters set to `values` (in
    /// `robot.symbols` order).
    pub fn new(robot: &Robot, values: &[f64]) -> Self {
        assert_eq!(
            values.len(),
            robot.symbols.len(),
            "model `{}` has {} symbolic parameters",
            robot.name,
            robot.symbols.len()
        );
        let n = robot.joints.len();
        let mut next_motor = n;
        let mut joints = Vec::with_capacity(n);
        for (index, j) in robot.joints.iter().enumerate() {
            assert!(
                j.parent.is_none_or(|p| p < index),
                "model `{}`: joint `{}` has parent {:?}, not an earlier joint",
                robot.name,
                j.name,
                j.parent
            );
            let (before, axis, after) = match &j.geometry {
                Geometry::Dh { a, alpha, d, theta } => {
                    let (a, alpha, d, theta) = (
                        eval(a, values),
                        eval(alpha, values),
                        eval(d, values),
                        eval(theta, values),
                    );
                    // Rz(θ0) Tz(d) Tx(a) Rx(α)
                    let after = Pose::rotation(rot_z(theta))
                        .then(&Pose::translation(Vector3::new(0.0, 0.0, d)))
                        .then(&Pose::translation(Vector3::new(a, 0.0, 0.0)))
                        .then(&Pose::rotation(rot_x(alpha)));
                    (Pose::identity(), Vector3::z(), after)
                }
                Geometry::Mdh { a, alpha, d, theta } => {
                    let (a, alpha, d, theta) = (
                        eval(a, values),
                        eval(alpha, values),
                        eval(d, values),
                        eval(theta, values),
                    );
                    let before = Pose::rotation(rot_x(alpha))
                        .then(&Pose::translation(Vector3::new(a, 0.0, 0.0)));
                    let after = Pose::rotation(rot_z(theta))
                        .then(&Pose::translation(Vector3::new(0.0, 0.0, d)));
                    (before, Vector3::z(), after)
                }
                Geometry::Origin {
                    xyz,
                    rpy: angles,
                    axis,
                } => {
                    let p = eval3(xyz, values);
                    let a = eval3(angles, values);
                    let before = Pose::translation(p).then(&Pose::rotation(rpy(a.x, a.y, a.z)));
                    let u = Vector3::new(axis[0], axis[1], axis[2]);
                    (before, u / u.norm(), Pose::identity())
                }
            };
            let l = &j.link;
            let ic = {
                let v: Vec<f64> = l.inertia.iter().map(|s| eval(s, values)).collect();
                // [xx, yy, zz, xy, xz, yz]
                Matrix3::new(v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2])
            };
            let link = SpatialInertia::from_com(eval(&l.mass, values), eval3(&l.com, values), ic);
            let motor = j.motor.as_ref().map(|m| MotorModel {
                mass: eval(&m.mass, values),
                axial: eval(&m.inertia, values),
                transverse: eval(&m.transverse, values),
                ratio: eval(&m.ratio, values),
            });
            let stiffness = j.stiffness.as_ref().map(|k| eval(k, values));
            let motor_coordinate = stiffness.map(|_| {
                next_motor += 1;
                next_motor - 1
            });
            joints.push(JointModel {
                name: j.name.clone(),
                parent: j.parent,
                kind: j.kind,
                before,
                axis,
                after,
                link,
                motor,
                stiffness,
                viscous: j.friction.viscous.as_ref().map(|s| eval(s, values)),
                coulomb: j.friction.coulomb.as_ref().map(|s| eval(s, values)),
                motor_coordinate,
            });
        }
        let frames = robot
            .frames
            .iter()
            .map(|f| {
                let a = eval3(&f.rpy, values);
                FrameModel {
                    name: f.name.clone(),
                    parent: f.parent,
                    pose: Pose::translation(eval3(&f.xyz, values))
                        .then(&Pose::rotation(rpy(a.x, a.y, a.z))),
                }
            })
            .collect();
        MultibodyModel {
            joints,
            frames,
            gravity: eval3(&robot.gravity, values),
            simplified_rotors: robot.simplified_rotors,
            dof: next_motor,
        }
    }
}
