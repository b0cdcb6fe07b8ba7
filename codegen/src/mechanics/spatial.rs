//! Small symbolic 3-D algebra over expression ids: vectors, rotation matrices and rigid
//! transforms, with the elementary rotations used by DH and URDF geometry. Everything folds
//! through the arena, so zeros and ones of the geometry cost nothing.

use crate::expr::{Arena, Id};

/// A 3-vector of expressions.
pub type Vec3 = [Id; 3];
/// A 3×3 matrix of expressions, row-major.
pub type Mat3 = [[Id; 3]; 3];

/// The zero vector.
pub fn zero3(a: &mut Arena) -> Vec3 {
    let z = a.zero();
    [z, z, z]
}

/// Unit vector along z.
pub fn ez(a: &mut Arena) -> Vec3 {
    let (z, o) = (a.zero(), a.one());
    [z, z, o]
}

/// The identity matrix.
pub fn identity(a: &mut Arena) -> Mat3 {
    let (z, o) = (a.zero(), a.one());
    [[o, z, z], [z, o, z], [z, z, o]]
}

/// `u + v`.
pub fn add(a: &mut Arena, u: &Vec3, v: &Vec3) -> Vec3 {
    [a.add2(u[0], v[0]), a.add2(u[1], v[1]), a.add2(u[2], v[2])]
}

/// `u - v`.
pub fn sub(a: &mut Arena, u: &Vec3, v: &Vec3) -> Vec3 {
    [a.sub(u[0], v[0]), a.sub(u[1], v[1]), a.sub(u[2], v[2])]
}

/// `s · v`.
pub fn scale(a: &mut Arena, s: Id, v: &Vec3) -> Vec3 {
    [a.mul2(s, v[0]), a.mul2(s, v[1]), a.mul2(s, v[2])]
}

/// `u · v`.
pub fn dot(a: &mut Arena, u: &Vec3, v: &Vec3) -> Id {
    let t = [a.mul2(u[0], v[0]), a.mul2(u[1], v[1]), a.mul2(u[2], v[2])];
    a.add(t)
}

/// `u × v`.
pub fn cross(a: &mut Arena, u: &Vec3, v: &Vec3) -> Vec3 {
    let c = |a: &mut Arena, i: usize, j: usize| {
        let p = a.mul2(u[i], v[j]);
        let q = a.mul2(u[j], v[i]);
        a.sub(p, q)
    };
    [c(a, 1, 2), c(a, 2, 0), c(a, 0, 1)]
}

/// `U = [ω̇]× + [ω]×[ω]×`, so that `U p = ω̇ × p + ω × (ω × p)` for any `p` (the acceleration of
/// a point fixed in a body, relative to its origin). Built from the six products `ωᵢωⱼ`, which
/// every use shares: `[ω]×² = ω ωᵀ − |ω|² 1`.
pub fn u_matrix(a: &mut Arena, w: &Vec3, dw: &Vec3) -> Mat3 {
    let ww = |a: &mut Arena, i: usize, j: usize| a.mul2(w[i], w[j]);
    let (w00, w11, w22) = (ww(a, 0, 0), ww(a, 1, 1), ww(a, 2, 2));
    let (w01, w02, w12) = (ww(a, 0, 1), ww(a, 0, 2), ww(a, 1, 2));
    let diag = |a: &mut Arena, x: Id, y: Id| {
        let s = a.add2(x, y);
        a.neg(s)
    };
    [
        [diag(a, w11, w22), a.sub(w01, dw[2]), a.add2(w02, dw[1])],
        [a.add2(w01, dw[2]), diag(a, w00, w22), a.sub(w12, dw[0])],
        [a.sub(w02, dw[1]), a.add2(w12, dw[0]), diag(a, w00, w11)],
    ]
}

/// `R v`.
pub fn mat_vec(a: &mut Arena, r: &Mat3, v: &Vec3) -> Vec3 {
    let row = |a: &mut Arena, i: usize| dot(a, &r[i], v);
    [row(a, 0), row(a, 1), row(a, 2)]
}

/// `Rᵀ v`.
pub fn mat_t_vec(a: &mut Arena, r: &Mat3, v: &Vec3) -> Vec3 {
    let col = |a: &mut Arena, j: usize| {
        let c = [r[0][j], r[1][j], r[2][j]];
        dot(a, &c, v)
    };
    [col(a, 0), col(a, 1), col(a, 2)]
}

/// `A B`.
pub fn mat_mul(a: &mut Arena, x: &Mat3, y: &Mat3) -> Mat3 {
    let mut out = identity(a);
    for i in 0..3 {
        for j in 0..3 {
            let col = [y[0][j], y[1][j], y[2][j]];
            out[i][j] = dot(a, &x[i], &col);
        }
    }
    out
}

/// `Aᵀ`.
pub fn transpose(m: &Mat3) -> Mat3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

/// Rotation about x by an angle with the given cosine and sine.
pub fn rot_x(a: &mut Arena, c: Id, s: Id) -> Mat3 {
    let (z, o) = (a.zero(), a.one());
    let ms = a.neg(s);
    [[o, z, z], [z, c, ms], [z, s, c]]
}

/// Rotation about y.
pub fn rot_y(a: &mut Arena, c: Id, s: Id) -> Mat3 {
    let (z, o) = (a.zero(), a.one());
    let ms = a.neg(s);
    [[c, z, s], [z, o, z], [ms, z, c]]
}

/// Rotation about z.
pub fn rot_z(a: &mut Arena, c: Id, s: Id) -> Mat3 {
    let (z, o) = (a.zero(), a.one());
    let ms = a.neg(s);
    [[c, ms, z], [s, c, z], [z, z, o]]
}

/// A rigid transform `x_parent = r · x_child + p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation (child axes in parent coordinates, as columns).
    pub r: Mat3,
    /// Origin of the child in parent coordinates.
    pub p: Vec3,
}

impl Transform {
    /// The identity.
    pub fn identity(a: &mut Arena) -> Self {
        Transform {
            r: identity(a),
            p: zero3(a),
        }
    }
    /// A pure rotation.
    pub fn rotation(a: &mut Arena, r: Mat3) -> Self {
        Transform { r, p: zero3(a) }
    }
    /// A pure translation.
    pub fn translation(a: &mut Arena, p: Vec3) -> Self {
        Transform { r: identity(a), p }
    }
    /// `self · other`.
    pub fn then(&self, a: &mut Arena, other: &Transform) -> Transform {
        let r = mat_mul(a, &self.r, &other.r);
        let rp = mat_vec(a, &self.r, &other.p);
        let p = add(a, &self.p, &rp);
        Transform { r, p }
    }
    /// Maps a point of the child frame to the parent frame.
    pub fn point(&self, a: &mut Arena, x: &Vec3) -> Vec3 {
        let rx = mat_vec(a, &self.r, x);
        add(a, &rx, &self.p)
    }
}

/// The URDF roll-pitch-yaw rotation `Rz(yaw) Ry(pitch) Rx(roll)` from cos/sin pairs.
pub fn rpy(a: &mut Arena, roll: (Id, Id), pitch: (Id, Id), yaw: (Id, Id)) -> Mat3 {
    let rz = rot_z(a, yaw.0, yaw.1);
    let ry = rot_y(a, pitch.0, pitch.1);
    let rx = rot_x(a, roll.0, roll.1);
    let zy = mat_mul(a, &rz, &ry);
    mat_mul(a, &zy, &rx)
}

/// A rotation whose third column is the unit vector `axis` (numeric), so that the joint moves
/// about the local z axis of the rotated frame. Exact signed permutations for ±x, ±y, ±z.
pub fn axis_to_z(a: &mut Arena, axis: [f64; 3]) -> Mat3 {
    let exact = axis.iter().filter(|x| x.abs() == 1.0).count() == 1
        && axis.iter().filter(|x| **x == 0.0).count() == 2;
    let (u, v) = if exact {
        let k = axis.iter().position(|x| x.abs() == 1.0).unwrap_or(2);
        // u = next axis, v = axis × u
        let mut u = [0.0; 3];
        u[(k + 1) % 3] = 1.0;
        (u, cross_f(axis, u))
    } else {
        let k = (0..3)
            .min_by(|&i, &j| axis[i].abs().total_cmp(&axis[j].abs()))
            .unwrap_or(0);
        let mut e = [0.0; 3];
        e[k] = 1.0;
        let w = cross_f(e, axis);
        let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        let u = [w[0] / n, w[1] / n, w[2] / n];
        (u, cross_f(axis, u))
    };
    let mut m = identity(a);
    for i in 0..3 {
        m[i][0] = a.float(u[i]);
        m[i][1] = a.float(v[i]);
        m[i][2] = a.float(axis[i]);
    }
    m
}

fn cross_f(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}
