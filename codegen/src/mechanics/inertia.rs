//! Standard inertial parameters of a body about its frame origin — mass `m`, first moment
//! `h = m·c`, inertia tensor `I_O` — and the linear operations on them: building them from a
//! link's centre-of-mass description, moving them to another frame, adding bodies, and the
//! spatial momentum/force of a body, all as expressions.

use super::spatial::{self, Transform, Vec3};
use crate::expr::{Arena, Id};

/// Index order of the ten standard parameters (also Pinocchio's order).
pub const STD_NAMES: [&str; 10] = ["M", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ"];

/// Standard parameters: `m`, `h = (hx, hy, hz)`, `I_O = [xx, yy, zz, xy, xz, yz]` (tensor entries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Std {
    /// Mass.
    pub m: Id,
    /// First moment about the origin.
    pub h: Vec3,
    /// Inertia about the origin: xx, yy, zz, xy, xz, yz.
    pub i: [Id; 6],
}

impl Std {
    /// All zero.
    pub fn zero(a: &mut Arena) -> Self {
        let z = a.zero();
        Std {
            m: z,
            h: [z; 3],
            i: [z; 6],
        }
    }

    /// The ten values in [`STD_NAMES`] order.
    pub fn to_array(&self) -> [Id; 10] {
        [
            self.m, self.h[0], self.h[1], self.h[2], self.i[0], self.i[3], self.i[1], self.i[4],
            self.i[5], self.i[2],
        ]
    }
    /// From the ten values in [`STD_NAMES`] order.
    pub fn from_array(v: [Id; 10]) -> Self {
        Std {
            m: v[0],
            h: [v[1], v[2], v[3]],
            i: [v[4], v[6], v[9], v[5], v[7], v[8]],
        }
    }

    /// A body of mass `m` with centre `c` and inertia `ic` about the centre (same axes).
    pub fn from_com(a: &mut Arena, m: Id, c: Vec3, ic: [Id; 6]) -> Self {
        let h = spatial::scale(a, m, &c);
        // I_O = I_c + m (|c|² I − c cᵀ)
        let c2 = [a.mul2(c[0], c[0]), a.mul2(c[1], c[1]), a.mul2(c[2], c[2])];
        let d = |a: &mut Arena, j: usize, k: usize| {
            let s = a.add2(c2[j], c2[k]);
            a.mul2(m, s)
        };
        let o = |a: &mut Arena, j: usize, k: usize| {
            let p = a.mul([m, c[j], c[k]]);
            a.neg(p)
        };
        let xx = d(a, 1, 2);
        let yy = d(a, 0, 2);
        let zz = d(a, 0, 1);
        let xy = o(a, 0, 1);
        let xz = o(a, 0, 2);
        let yz = o(a, 1, 2);
        let i = [
            a.add2(ic[0], xx),
            a.add2(ic[1], yy),
            a.add2(ic[2], zz),
            a.add2(ic[3], xy),
            a.add2(ic[4], xz),
            a.add2(ic[5], yz),
        ];
        Std { m, h, i }
    }

    /// The inertia tensor as a full matrix.
    pub fn tensor(&self) -> [[Id; 3]; 3] {
        let i = self.i;
        [[i[0], i[3], i[4]], [i[3], i[1], i[5]], [i[4], i[5], i[2]]]
    }

    /// Sum of two bodies' parameters (same frame).
    pub fn plus(&self, a: &mut Arena, o: &Std) -> Std {
        let m = a.add2(self.m, o.m);
        let h = spatial::add(a, &self.h, &o.h);
        let mut i = self.i;
        for k in 0..6 {
            i[k] = a.add2(self.i[k], o.i[k]);
        }
        Std { m, h, i }
    }

    /// The same body expressed in the parent frame of `t` (`x_parent = R x + p`):
    /// `m' = m`, `h' = R h + m p`, `I' = R I Rᵀ + 2 (p·w) 1 − (p wᵀ + w pᵀ) + m (|p|² 1 − p pᵀ)` with `w = R h`.
    pub fn moved(&self, a: &mut Arena, t: &Transform) -> Std {
        let r = &t.r;
        let p = t.p;
        let w = spatial::mat_vec(a, r, &self.h);
        let mp = spatial::scale(a, self.m, &p);
        let h = spatial::add(a, &w, &mp);
        // R I Rᵀ
        let it = self.tensor();
        let ri = spatial::mat_mul(a, r, &it);
        let rt = spatial::transpose(r);
        let rir = spatial::mat_mul(a, &ri, &rt);
        let pw = spatial::dot(a, &p, &w);
        let pp = spatial::dot(a, &p, &p);
        let two_pw = {
            let two = a.int(2);
            a.mul2(two, pw)
        };
        let entry = |a: &mut Arena, j: usize, k: usize| {
            let mut terms = vec![rir[j][k]];
            let pwk = a.mul2(p[j], w[k]);
            let wpk = a.mul2(w[j], p[k]);
            terms.push(a.neg(pwk));
            terms.push(a.neg(wpk));
            let ppjk = a.mul([self.m, p[j], p[k]]);
            terms.push(a.neg(ppjk));
            if j == k {
                terms.push(two_pw);
                terms.push(a.mul2(self.m, pp));
            }
            a.add(terms)
        };
        let i = [
            entry(a, 0, 0),
            entry(a, 1, 1),
            entry(a, 2, 2),
            entry(a, 0, 1),
            entry(a, 0, 2),
            entry(a, 1, 2),
        ];
        Std { m: self.m, h, i }
    }

    /// The same body expressed through a rotation about the common z axis,
    /// `x_parent = Rz(q) x`, from `c = cos q`, `s = sin q`: `h' = Rz h`; with
    /// `u = c·xx − s·xy` and `v = c·xy − s·yy` (the rows of `Rz I`), `xx' = c·u − s·v`,
    /// `xy' = s·u + c·v`, `yy' = xx + yy − xx'` (the trace is invariant); `xz' = c·xz − s·yz`,
    /// `yz' = s·xz + c·yz`, `zz' = zz`. Eight products for the tensor instead of the general
    /// `R I Rᵀ`.
    pub fn rotated_z(&self, a: &mut Arena, c: Id, s: Id) -> Std {
        // c·x − s·y
        let first = |a: &mut Arena, x: Id, y: Id| {
            let (cx, sy) = (a.mul2(c, x), a.mul2(s, y));
            a.sub(cx, sy)
        };
        let rot = |a: &mut Arena, x: Id, y: Id| {
            let (sx, cy) = (a.mul2(s, x), a.mul2(c, y));
            (first(a, x, y), a.add2(sx, cy))
        };
        let [hx, hy, hz] = self.h;
        let (hx2, hy2) = rot(a, hx, hy);
        let [xx, yy, zz, xy, xz, yz] = self.i;
        let (xz2, yz2) = rot(a, xz, yz);
        // the 2×2 block: rows rotated (u, v), then columns (xx', xy')
        let u = first(a, xx, xy);
        let v = first(a, xy, yy);
        let (xx2, xy2) = rot(a, u, v);
        let yy2 = {
            let t = a.add2(xx, yy);
            a.sub(t, xx2)
        };
        Std {
            m: self.m,
            h: [hx2, hy2, hz],
            i: [xx2, yy2, zz, xy2, xz2, yz2],
        }
    }

    /// `I_O v`.
    pub fn inertia_times(&self, a: &mut Arena, v: &Vec3) -> Vec3 {
        let t = self.tensor();
        spatial::mat_vec(a, &t, v)
    }

    /// Force and moment (about the origin) needed to give the body angular velocity `w`,
    /// angular acceleration `dw` and origin acceleration `acc` (Newton–Euler in standard parameters):
    /// `f = m acc + dw × h + w × (w × h)`, `n = I dw + w × (I w) + h × acc`.
    ///
    /// `dw × h + w × (w × h) = U h` with `U` = [`spatial::u_matrix`]; the arena hands back the
    /// same entries that the Newton–Euler forward pass built for the origin accelerations.
    pub fn wrench(&self, a: &mut Arena, w: &Vec3, dw: &Vec3, acc: &Vec3) -> (Vec3, Vec3) {
        let ma = spatial::scale(a, self.m, acc);
        let u = spatial::u_matrix(a, w, dw);
        let uh = spatial::mat_vec(a, &u, &self.h);
        let f = spatial::add(a, &ma, &uh);
        let idw = self.inertia_times(a, dw);
        let iw = self.inertia_times(a, w);
        let wiw = spatial::cross(a, w, &iw);
        let ha = spatial::cross(a, &self.h, acc);
        let n1 = spatial::add(a, &idw, &wiw);
        let n = spatial::add(a, &n1, &ha);
        (f, n)
    }
}
