//! The oracle's dynamics on the kinematic tree: inertia matrix from the kinetic energy,
//! generalized forces by projected Newton–Euler (Kane/Jourdain: each body's inertial wrench
//! projected on the velocity Jacobians of its reference point and of its angular velocity),
//! potential energy, joint forces, and the pose, Jacobian and drift of the named frames.
//!
//! Nothing here walks the joints as a chain: every body's motion comes from [`tree_motion`],
//! which follows the parent links, and every sum runs over bodies. The Jacobian columns of the coordinates that do not move a body are
//! therefore exactly zero, and so is `M_ij` when no body moves with both coordinates (joints on
//! different branches; see [`MultibodyModel::may_couple`]): the polarization below is done body
//! by body, so a body that does not move with both contributes an exact zero.
//!
//! Per body, with mass `m`, first moment `h = m·c` and inertia `I_O` about the reference point O
//! (world axes), reference-point acceleration `a`, angular velocity `ω`, gravity `g`:
//! `f = m (a − g) + ω̇ × h + ω × (ω × h)`, `n_O = I_O ω̇ + ω × (I_O ω) + h × (a − g)`, and the
//! generalized force is `Q = J_vᵀ f + J_ωᵀ n_O`. Kinetic energy of the same body:
//! `T = ½ m |v|² + v · (ω × h) + ½ ωᵀ I_O ω`; `M` is its Hessian in `q̇`, obtained exactly by
//! polarization (`T` is quadratic in `q̇`): `M_ii = 2 T(e_i)`, `M_ij = T(e_i + e_j) − T(e_i) − T(e_j)`,
//! summed over the bodies' own energies.

use super::kinematics::{FrameMotion, TreeMotion, frame_motion, tree_motion};
use super::multibody::{MotorModel, MultibodyModel, SpatialInertia};
use super::pose::Pose;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use robodyn_codegen::model::Robot;

/// Velocity Jacobians (3 × dof) of a body: reference-point velocity and angular velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyJacobian {
    /// `∂v/∂q̇`.
    pub v: DMatrix<f64>,
    /// `∂ω/∂q̇`.
    pub w: DMatrix<f64>,
}

/// Jacobians of every body.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeJacobians {
    /// Links (reference point: link-frame origin).
    pub links: Vec<BodyJacobian>,
    /// Rotors (reference point: rotor centre; angular velocity of the spinning rotor).
    pub rotors: Vec<Option<BodyJacobian>>,
}

/// Inertial wrench of a body projected on the generalized coordinates:
/// `Q = J_vᵀ f + J_ωᵀ n_O` (see the module documentation).
pub fn body_force(
    body: &SpatialInertia,
    a: &Vector3<f64>,
    w: &Vector3<f64>,
    dw: &Vector3<f64>,
    g: &Vector3<f64>,
    jac: &BodyJacobian,
) -> DVector<f64> {
    let ag = a - g;
    let f = ag * body.mass + dw.cross(&body.h) + w.cross(&w.cross(&body.h));
    let n = body.inertia * dw + w.cross(&(body.inertia * w)) + body.h.cross(&ag);
    jac.v.transpose() * DVector::from_column_slice(f.as_slice())
        + jac.w.transpose() * DVector::from_column_slice(n.as_slice())
}

/// Kinetic energy of a body: `½ m |v|² + v · (ω × h) + ½ ωᵀ I_O ω`.
pub fn body_kinetic_energy(body: &SpatialInertia, v: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    0.5 * body.mass * v.norm_squared() + v.dot(&w.cross(&body.h)) + 0.5 * w.dot(&(body.inertia * w))
}

/// Mass properties of a (balanced) rotor about its centre, in joint-frame axes:
/// `It (1 − a aᵀ) + Ia a aᵀ`, with the spin axis `a`.
pub fn rotor_inertia(m: &MotorModel, axis: &Vector3<f64>) -> SpatialInertia {
    let aa = axis * axis.transpose();
    SpatialInertia {
        mass: m.mass,
        h: Vector3::zeros(),
        inertia: (Matrix3::identity() - aa) * m.transverse + aa * m.axial,
    }
}

/// The numeric reference model of one robot at one parameter draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Oracle {
    /// The numbers.
    pub model: MultibodyModel,
}

impl Oracle {
    /// The oracle of `robot` with symbolic parameters `values` (file order).
    pub fn new(robot: &Robot, values: &[f64]) -> Self {
        Oracle {
            model: MultibodyModel::new(robot, values),
        }
    }

    /// Number of generalized coordinates.
    pub fn dof(&self) -> usize {
        self.model.dof
    }

    /// Velocity Jacobians of every body at `q` (the velocity recursion at `q̇ = e_k`, `q̈ = 0`).
    pub fn jacobians(&self, q: &[f64]) -> TreeJacobians {
        let n = self.dof();
        let zeros = vec![0.0; n];
        let nj = self.model.joints.len();
        let mut links: Vec<BodyJacobian> = (0..nj)
            .map(|_| BodyJacobian {
                v: DMatrix::zeros(3, n),
                w: DMatrix::zeros(3, n),
            })
            .collect();
        let mut rotors: Vec<Option<BodyJacobian>> = self
            .model
            .joints
            .iter()
            .map(|j| {
                j.motor.map(|_| BodyJacobian {
                    v: DMatrix::zeros(3, n),
                    w: DMatrix::zeros(3, n),
                })
            })
            .collect();
        for k in 0..n {
            let mut e = zeros.clone();
            e[k] = 1.0;
            let m = tree_motion(&self.model, q, &e, &zeros);
            for (j, l) in m.links.iter().enumerate() {
                links[j].v.set_column(k, &l.v);
                links[j].w.set_column(k, &l.w);
            }
            for (j, r) in m.rotors.iter().enumerate() {
                if let (Some(r), Some(jac)) = (r, rotors[j].as_mut()) {
                    jac.v.set_column(k, &r.frame.v);
                    jac.w.set_column(k, &r.w());
                }
            }
        }
        TreeJacobians { links, rotors }
    }

    /// The link of joint `j` in world axes at the given motion (reference: link-frame origin).
    fn link_world(&self, j: usize, frame: &FrameMotion) -> SpatialInertia {
        self.model.joints[j].link.rotated(&frame.r)
    }

    /// Generalized forces of the bodies alone (no elastic or friction forces):
    /// `M(q) q̈ + c(q, q̇) + g(q)`, or without the gravity term when `with_gravity` is false.
    pub fn body_forces(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        with_gravity: bool,
    ) -> DVector<f64> {
        let motion = tree_motion(&self.model, q, qd, qdd);
        let jac = self.jacobians(q);
        self.body_forces_with(&motion, &jac, qdd, with_gravity)
    }

    /// [`Oracle::body_forces`] from precomputed kinematics.
    pub fn body_forces_with(
        &self,
        motion: &TreeMotion,
        jac: &TreeJacobians,
        qdd: &[f64],
        with_gravity: bool,
    ) -> DVector<f64> {
        let g = if with_gravity {
            self.model.gravity
        } else {
            Vector3::zeros()
        };
        let mut tau = DVector::zeros(self.dof());
        for (j, l) in motion.links.iter().enumerate() {
            tau += body_force(&self.link_world(j, l), &l.a, &l.w, &l.dw, &g, &jac.links[j]);
        }
        for (j, jm) in self.model.joints.iter().enumerate() {
            let (Some(m), Some(r), Some(rj)) = (jm.motor, motion.rotors[j], jac.rotors[j].as_ref())
            else {
                continue;
            };
            if self.model.simplified_rotors {
                // the rotor mass moves with its carrier; the rotational energy is ½ Ia (r θ̇)²
                let point = SpatialInertia {
                    mass: m.mass,
                    ..SpatialInertia::zero()
                };
                tau += body_force(&point, &r.frame.a, &r.frame.w, &r.frame.dw, &g, rj);
                let s = jm.actuated_coordinate(j);
                tau[s] += m.axial * m.ratio * m.ratio * qdd[s];
            } else {
                let body = rotor_inertia(&m, &jm.axis).rotated(&r.frame.r);
                tau += body_force(&body, &r.frame.a, &r.w(), &r.dw(), &g, rj);
            }
        }
        tau
    }

    /// Kinetic energy of every body at `(q, q̇)`: the links in joint order, then the rotors in
    /// joint order, one entry per joint that has a motor, or two with `simplified_rotors` (the
    /// rotor mass moving with its carrier, then the spin `½ Ia (r θ̇)²`), as in
    /// [`MultibodyModel::body_coordinates`].
    pub fn body_kinetic_energies(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let zeros = vec![0.0; self.dof()];
        let motion = tree_motion(&self.model, q, qd, &zeros);
        let mut t = Vec::with_capacity(2 * self.model.joints.len());
        for (j, l) in motion.links.iter().enumerate() {
            t.push(body_kinetic_energy(&self.link_world(j, l), &l.v, &l.w));
        }
        for (j, jm) in self.model.joints.iter().enumerate() {
            let (Some(m), Some(r)) = (jm.motor, motion.rotors[j]) else {
                continue;
            };
            if self.model.simplified_rotors {
                t.push(0.5 * m.mass * r.frame.v.norm_squared());
                t.push(0.5 * m.axial * r.rate * r.rate);
            } else {
                let body = rotor_inertia(&m, &jm.axis).rotated(&r.frame.r);
                t.push(body_kinetic_energy(&body, &r.frame.v, &r.w()));
            }
        }
        t
    }

    /// Kinetic energy of links and rotors at `(q, q̇)`.
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        self.body_kinetic_energies(q, qd)
            .iter()
            .fold(0.0, |t, b| t + b)
    }

    /// `M(q)`, the Hessian of the kinetic energy in `q̇`, by polarization (exact for a quadratic),
    /// body by body: `M_ij = Σ_b T_b(e_i + e_j) − T_b(e_i) − T_b(e_j)`. A body that does not move
    /// with `q̇_j` has `T_b(e_i + e_j) = T_b(e_i)` bitwise and `T_b(e_j) = 0`, so the entries of
    /// coordinates on different branches are exact zeros.
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.dof();
        let unit = |i: usize| {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            e
        };
        let diag: Vec<Vec<f64>> = (0..n)
            .map(|i| self.body_kinetic_energies(q, &unit(i)))
            .collect();
        let mut m = DMatrix::zeros(n, n);
        for i in 0..n {
            m[(i, i)] = 2.0 * diag[i].iter().fold(0.0, |t, b| t + b);
            for j in 0..i {
                let mut e = unit(i);
                e[j] = 1.0;
                let both = self.body_kinetic_energies(q, &e);
                let v = (0..both.len()).fold(0.0, |t, b| t + (both[b] - diag[i][b] - diag[j][b]));
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
        }
        m
    }

    /// Motion of the named frame `f` ([`MultibodyModel::frames`] order) at `(q, q̇, q̈)`.
    pub fn frame_motion(&self, f: usize, q: &[f64], qd: &[f64], qdd: &[f64]) -> FrameMotion {
        frame_motion(&self.model, &tree_motion(&self.model, q, qd, qdd), f)
    }

    /// Pose of the named frame `f` in the base frame (`x_base = r x_frame + p`).
    pub fn frame_pose(&self, f: usize, q: &[f64]) -> Pose {
        let zeros = vec![0.0; self.dof()];
        let m = self.frame_motion(f, q, &zeros, &zeros);
        Pose { r: m.r, p: m.o }
    }

    /// Geometric Jacobian (6 × dof) of the named frame `f`, the generated code's convention: rows
    /// 0–2 the velocity of the frame origin, rows 3–5 the angular velocity, both in base
    /// coordinates; the columns of the joints that do not support the frame's link (and of every
    /// motor coordinate) are exactly zero.
    pub fn frame_jacobian(&self, f: usize, q: &[f64]) -> DMatrix<f64> {
        let n = self.dof();
        let zeros = vec![0.0; n];
        let mut jac = DMatrix::zeros(6, n);
        for k in 0..n {
            let mut e = zeros.clone();
            e[k] = 1.0;
            let m = self.frame_motion(f, q, &e, &zeros);
            jac.fixed_view_mut::<3, 1>(0, k).copy_from(&m.v);
            jac.fixed_view_mut::<3, 1>(3, k).copy_from(&m.w);
        }
        jac
    }

    /// Drift `J̇ q̇` (6) of the named frame `f`: acceleration of its origin and angular
    /// acceleration at `q̈ = 0` ([`Oracle::frame_jacobian`]'s rows).
    pub fn frame_jacobian_dot_qdot(&self, f: usize, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let zeros = vec![0.0; self.dof()];
        let m = self.frame_motion(f, q, qd, &zeros);
        DVector::from_iterator(6, m.a.iter().chain(m.dw.iter()).copied())
    }

    /// Gravitational potential `U_g = −Σ m gᵀ p_c` over links and rotors.
    pub fn gravity_potential(&self, q: &[f64]) -> f64 {
        let zeros = vec![0.0; self.dof()];
        let motion = tree_motion(&self.model, q, &zeros, &zeros);
        let g = self.model.gravity;
        let mut u = 0.0;
        for (j, l) in motion.links.iter().enumerate() {
            let b = self.link_world(j, l);
            u -= g.dot(&(l.o * b.mass + b.h));
        }
        for (j, jm) in self.model.joints.iter().enumerate() {
            if let (Some(m), Some(r)) = (jm.motor, motion.rotors[j]) {
                u -= m.mass * g.dot(&r.frame.o);
            }
        }
        u
    }

    /// Elastic potential `½ Σ k (q_j − θm_j)²`.
    pub fn elastic_potential(&self, q: &[f64]) -> f64 {
        self.model
            .joints
            .iter()
            .enumerate()
            .filter_map(|(j, jm)| {
                let (k, m) = (jm.stiffness?, jm.motor_coordinate?);
                Some(0.5 * k * (q[j] - q[m]).powi(2))
            })
            .sum()
    }

    /// Total potential energy (gravity and springs).
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        self.gravity_potential(q) + self.elastic_potential(q)
    }

    /// Elastic and friction forces: `k (q_j − θm)` on row j and `k (θm − q_j)` on the motor row;
    /// `fv·rate + fc·sign(rate)` on the actuated coordinate (`sign(0) = 0`).
    pub fn joint_forces(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let mut f = DVector::zeros(self.dof());
        for (j, jm) in self.model.joints.iter().enumerate() {
            if let (Some(k), Some(m)) = (jm.stiffness, jm.motor_coordinate) {
                f[j] += k * (q[j] - q[m]);
                f[m] += k * (q[m] - q[j]);
            }
            let s = jm.actuated_coordinate(j);
            if let Some(fv) = jm.viscous {
                f[s] += fv * qd[s];
            }
            if let Some(fc) = jm.coulomb {
                f[s] += fc * sign(qd[s]);
            }
        }
        f
    }

    /// `τ = M q̈ + c + g + τ_j`.
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
        self.body_forces(q, qd, qdd, true) + self.joint_forces(q, qd)
    }

    /// `g(q)`: body forces at rest with gravity.
    pub fn gravity(&self, q: &[f64]) -> DVector<f64> {
        let zeros = vec![0.0; self.dof()];
        self.body_forces(q, &zeros, &zeros, true)
    }

    /// `c(q, q̇)`: body forces at `q̈ = 0` without gravity.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let zeros = vec![0.0; self.dof()];
        self.body_forces(q, qd, &zeros, false)
    }
}

/// `sign(x)` with `sign(0) = 0`.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
