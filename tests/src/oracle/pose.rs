//! Rigid transforms of the oracle: a rotation and a translation, `x_parent = R x_child + p`, with
//! the elementary transforms of the joint conventions (DH, modified DH, URDF roll-pitch-yaw and
//! axis-angle motion).

use nalgebra::{Matrix3, Vector3};

/// A rigid transform from a child frame to its parent: `x_parent = r · x_child + p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation (columns: child axes in parent coordinates).
    pub r: Matrix3<f64>,
    /// Translation (child origin in parent coordinates).
    pub p: Vector3<f64>,
}

impl Pose {
    /// The identity.
    pub fn identity() -> Self {
        Pose {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }
    /// Pure rotation.
    pub fn rotation(r: Matrix3<f64>) -> Self {
        Pose {
            r,
            p: Vector3::zeros(),
        }
    }
    /// Pure translation.
    pub fn translation(p: Vector3<f64>) -> Self {
        Pose {
            r: Matrix3::identity(),
            p,
        }
    }
    /// `self · other`: first `self`, then `other` expressed in `self`'s child frame.
    pub fn then(&self, other: &Pose) -> Pose {
        Pose {
            r: self.r * other.r,
            p: self.r * other.p + self.p,
        }
    }
}

/// Rotation about x by `a`.
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `a`.
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `a`.
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// URDF roll-pitch-yaw: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    rot_z(yaw) * rot_y(pitch) * rot_x(roll)
}

/// Rotation by `angle` about the unit vector `u` (Rodrigues:
/// `R = I + sin θ [u]× + (1 − cos θ) [u]×²`).
pub fn rot_axis(u: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let k = skew(u);
    let (s, c) = angle.sin_cos();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The cross-product matrix: `skew(a) · b = a × b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}
