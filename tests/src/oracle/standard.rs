//! The standard-parameter regressor of the oracle: `τ = Y_std(q, q̇, q̈) π_std`, one column per
//! standard parameter, each obtained by evaluating the projected Newton–Euler forces of one body
//! with a unit parameter vector.
//!
//! Columns: ten per link body ([`STANDARD_NAMES`], about the link-frame origin, link axes), one
//! axial inertia per rotor, then stiffness, viscous and Coulomb coefficients where the model
//! declares them. A rotor's mass and (complete model) transverse inertia move rigidly with its
//! carrier, so their values are merged into the carrier link's ten parameters (the transverse
//! part `It (1 − a aᵀ)` does not see the spin: its kinetic energy equals that of a
//! carrier-fixed body); rotors carried by the base contribute nothing. A link carries the rotors
//! of its child joints (those whose `parent` it is), however many.

use super::dynamics::{Oracle, body_force, sign};
use super::kinematics::tree_motion;
use super::multibody::{STANDARD_NAMES, SpatialInertia};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// What a standard column is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// Component `component` ([`STANDARD_NAMES`]) of link `joint`.
    Link {
        /// Joint index.
        joint: usize,
        /// Standard component index.
        component: usize,
    },
    /// Axial inertia of the rotor of a joint.
    RotorAxial(usize),
    /// Stiffness of a joint.
    Stiffness(usize),
    /// Viscous friction of a joint.
    Viscous(usize),
    /// Coulomb friction of a joint.
    Coulomb(usize),
}

impl ColumnKind {
    /// True for the columns of the inertial term (links and rotor inertias).
    pub fn is_inertial(&self) -> bool {
        matches!(self, ColumnKind::Link { .. } | ColumnKind::RotorAxial(_))
    }
}

/// A standard column with a readable label (`mx3`, `Ia2`, `k1`, `fv4`, `fc4`; 1-based joints).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// Label.
    pub label: String,
    /// Meaning.
    pub kind: ColumnKind,
}

impl Oracle {
    /// The standard columns of this model.
    pub fn standard_columns(&self) -> Vec<Column> {
        let mut out = Vec::new();
        for j in 0..self.model.joints.len() {
            for (component, name) in STANDARD_NAMES.iter().enumerate() {
                out.push(Column {
                    label: format!("{name}{}", j + 1),
                    kind: ColumnKind::Link {
                        joint: j,
                        component,
                    },
                });
            }
        }
        for (j, jm) in self.model.joints.iter().enumerate() {
            if jm.motor.is_some() {
                out.push(Column {
                    label: format!("Ia{}", j + 1),
                    kind: ColumnKind::RotorAxial(j),
                });
            }
        }
        for (j, jm) in self.model.joints.iter().enumerate() {
            if jm.stiffness.is_some() {
                out.push(Column {
                    label: format!("k{}", j + 1),
                    kind: ColumnKind::Stiffness(j),
                });
            }
            if jm.viscous.is_some() {
                out.push(Column {
                    label: format!("fv{}", j + 1),
                    kind: ColumnKind::Viscous(j),
                });
            }
            if jm.coulomb.is_some() {
                out.push(Column {
                    label: format!("fc{}", j + 1),
                    kind: ColumnKind::Coulomb(j),
                });
            }
        }
        out
    }

    /// Link `j`'s mass properties with the rotors it carries merged in (link-frame origin and
    /// axes): for every child joint `c` of `j` (parent `j`) with a motor, its rotor at the origin
    /// of `c`'s joint frame, its mass and, for the complete rotor model, its transverse inertia
    /// `R (It (1 − a aᵀ)) Rᵀ`.
    pub fn link_with_carried_rotors(&self, j: usize) -> SpatialInertia {
        let mut body = self.model.joints[j].link;
        for c in self.model.children(Some(j)) {
            let child = &self.model.joints[c];
            let Some(m) = child.motor else {
                continue;
            };
            let p = child.before.p;
            let a = child.axis;
            let transverse = if self.model.simplified_rotors {
                Matrix3::zeros()
            } else {
                let r = child.before.r;
                r * ((Matrix3::identity() - a * a.transpose()) * m.transverse) * r.transpose()
            };
            body = body.plus(&SpatialInertia::from_com(m.mass, p, transverse));
        }
        body
    }

    /// The values of the standard parameters, column by column.
    pub fn standard_values(&self) -> DVector<f64> {
        let cols = self.standard_columns();
        let links: Vec<[f64; 10]> = (0..self.model.joints.len())
            .map(|j| self.link_with_carried_rotors(j).standard())
            .collect();
        DVector::from_iterator(
            cols.len(),
            cols.iter().map(|c| {
                let jm = |j: usize| &self.model.joints[j];
                match c.kind {
                    ColumnKind::Link { joint, component } => links[joint][component],
                    ColumnKind::RotorAxial(j) => jm(j).motor.map_or(0.0, |m| m.axial),
                    ColumnKind::Stiffness(j) => jm(j).stiffness.unwrap_or(0.0),
                    ColumnKind::Viscous(j) => jm(j).viscous.unwrap_or(0.0),
                    ColumnKind::Coulomb(j) => jm(j).coulomb.unwrap_or(0.0),
                }
            }),
        )
    }

    /// `Y_std(q, q̇, q̈)` (dof × columns). Without gravity when `with_gravity` is false.
    pub fn standard_regressor(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        with_gravity: bool,
    ) -> DMatrix<f64> {
        let n = self.dof();
        let cols = self.standard_columns();
        let motion = tree_motion(&self.model, q, qd, qdd);
        let jac = self.jacobians(q);
        let g = if with_gravity {
            self.model.gravity
        } else {
            Vector3::zeros()
        };
        let mut y = DMatrix::zeros(n, cols.len());
        for (c, col) in cols.iter().enumerate() {
            let v: DVector<f64> = match col.kind {
                ColumnKind::Link { joint, component } => {
                    let mut unit = [0.0; 10];
                    unit[component] = 1.0;
                    let l = &motion.links[joint];
                    let body = SpatialInertia::from_standard(&unit).rotated(&l.r);
                    body_force(&body, &l.a, &l.w, &l.dw, &g, &jac.links[joint])
                }
                ColumnKind::RotorAxial(j) => {
                    let jm = &self.model.joints[j];
                    let s = jm.actuated_coordinate(j);
                    match (jm.motor, motion.rotors[j], jac.rotors[j].as_ref()) {
                        (Some(m), _, _) if self.model.simplified_rotors => {
                            let mut v = DVector::zeros(n);
                            v[s] = m.ratio * m.ratio * qdd[s];
                            v
                        }
                        (Some(_), Some(r), Some(rj)) => {
                            let a = r.axis;
                            let body = SpatialInertia {
                                mass: 0.0,
                                h: Vector3::zeros(),
                                inertia: a * a.transpose(),
                            };
                            body_force(&body, &r.frame.a, &r.w(), &r.dw(), &g, rj)
                        }
                        _ => DVector::zeros(n),
                    }
                }
                ColumnKind::Stiffness(j) => {
                    let mut v = DVector::zeros(n);
                    if let Some(m) = self.model.joints[j].motor_coordinate {
                        v[j] = q[j] - q[m];
                        v[m] = q[m] - q[j];
                    }
                    v
                }
                ColumnKind::Viscous(j) => {
                    let s = self.model.joints[j].actuated_coordinate(j);
                    let mut v = DVector::zeros(n);
                    v[s] = qd[s];
                    v
                }
                ColumnKind::Coulomb(j) => {
                    let s = self.model.joints[j].actuated_coordinate(j);
                    let mut v = DVector::zeros(n);
                    v[s] = sign(qd[s]);
                    v
                }
            };
            y.set_column(c, &v);
        }
        y
    }
}
