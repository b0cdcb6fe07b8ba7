//! Every symbolic output of a floating-base model (`[base] type = "floating"`), in Pinocchio's
//! free-flyer convention so that results compare entry by entry:
//!
//! - configuration `q = (p, x, y, z, w, q_joints)`: the base origin in the world, the unit
//!   quaternion of its orientation `R` (normalized here, so any nonzero multiple gives the
//!   same result), then the joint and motor coordinates;
//! - velocity `v = (v_b, ω_b, q̇_joints)`: the linear velocity of the base origin and the
//!   angular velocity, both in base coordinates; `a = v̇` likewise (the base's spatial
//!   acceleration in body coordinates);
//! - generalized forces: the wrench on the base in base coordinates (force, then torque about the
//!   base origin), then the joint forces; gravity `g` is given in world coordinates and enters
//!   the recursion as `Rᵀ g`.
//!
//! The recursions are the fixed-base ones with the base as a moving root body
//! ([`rnea::inverse_dynamics_floating`], [`crba::mass_matrix_floating`]); the base pose enters
//! only through gravity and the world-frame kinematics. Derived from them:
//! - frames: `p = p_b + R p_l`, `R R_l`, the LOCAL_WORLD_ALIGNED Jacobian `[R, −R[p_l]×, R J_l;
//!   0, R, R J_ω]` and the classical drift `J̇ v` (the derivative of `J v` at `a = 0`);
//! - the centroidal momentum matrix `A_g = [R·M_b,lin; R·(M_b,ang − [c]× M_b,lin)]` (the base
//!   rows of `M` are the system's momentum about the base origin per unit velocity; `c` the
//!   centre of mass in base coordinates, read from the base block of `M`) and its drift `Ȧ_g v`:
//!   at `a = 0` the momentum changes only by the base wrench `c(q, v)` of the velocity terms,
//!   moved to the centre of mass the same way;
//! - the centre of mass and its Jacobian (`A_g`'s linear rows over the total mass);
//! - forward dynamics `M⁻¹ (τ − c − g − τ_j)` through `LᵀDL` of `M` (no fill-in: the base
//!   block is the tree's root), `τ_j` the elastic and friction forces;
//! - partial derivatives on the configuration's tangent space (Pinocchio's
//!   `computeRNEADerivatives`): `∂τ/∂q`, `∂τ/∂v`, `∂g/∂q` and the directional derivative of
//!   `τ`, each by forward-mode differentiation of the shared program along `q ⊕ δ`
//!   ([`tangent_seeds`]), and `M⁻¹` from the factorization. The generated forward-dynamics
//!   derivatives combine them at run time (`−M⁻¹ ∂τ/∂(q, v)` at `a = FD(q, v, τ)`, as
//!   Pinocchio's `computeABADerivatives` does): differentiating the solve symbolically made
//!   TALOS's module 7.6 MB larger;
//! - time derivatives along a motion ([`total_derivative`]): `Ṁ`, `M̈`, `ġ`, `g̈` and the jet of
//!   the rigid-body `τ`.
//!
//! Variables: `Var::Base(0..7)` the base's configuration entries, `Var::Base(7..13)` its
//! velocity, `Var::Base(13..19)` its acceleration, `Var::Q/Qd/Qdd(i)` the joint coordinates
//! (entries `7 + i` of `q`, `6 + i` of `v` and `a`), `Var::Input(k)` the forces of
//! [`FloatingDerivation::forward_dynamics`].

use crate::derivation::{self, CoefficientSet, Coefs, DerivationError, Sets, cheaper, rows, vars};
use crate::expr::transform::Differentiator;
use crate::expr::{Arena, Id, Number, Var, eval::Program};
use crate::factor;
use crate::mechanics::chain::Chain;
use crate::mechanics::kinematics::FrameKinematics;
use crate::mechanics::rnea::{self, BaseMotion, Terms};
use crate::mechanics::spatial::{self, Mat3, Vec3};
use crate::mechanics::{bodies, crba};
use crate::model::Robot;
use crate::progress::Stage;
use crate::regressor::grouping::{self, Grouped};

/// Kinematics of one named frame of a floating-base model, in world coordinates.
#[derive(Debug, Clone)]
pub struct FloatingFrame {
    /// Frame name.
    pub name: String,
    /// Origin in the world.
    pub position: [Id; 3],
    /// Orientation (columns: frame axes in world coordinates).
    pub rotation: [[Id; 3]; 3],
    /// LOCAL_WORLD_ALIGNED Jacobian, `6 × nv`.
    pub jacobian: Vec<Vec<Id>>,
    /// `J̇ v` (6): the classical acceleration of the origin and the angular acceleration at
    /// `a = 0`.
    pub jdot_v: Vec<Id>,
}

/// Every symbolic output of a floating-base model.
#[derive(Debug, Clone)]
pub struct FloatingDerivation {
    /// The model.
    pub robot: Robot,
    /// The arena holding every expression below.
    pub arena: Arena,
    /// The tree in body frames.
    pub chain: Chain,
    /// Grouped parameters (the base's ten, `M0` … `ZZ0`, among them).
    pub grouped: Grouped,
    /// Coefficients of `M(q)` (and `Y_M`).
    pub inertial: CoefficientSet,
    /// Coefficients of the full model (and `Y`, the centroidal quantities, the forward dynamics).
    pub dynamic: CoefficientSet,
    /// `M(q)`, `nv × nv`, inertial coefficients.
    pub mass_matrix: Vec<Vec<Id>>,
    /// `Y_M(q, a)`, `nv × p_M`.
    pub inertial_regressor: Vec<Vec<Id>>,
    /// `τ(q, v, a)` (nv).
    pub inverse_dynamics: Vec<Id>,
    /// `g(q)` (nv).
    pub gravity: Vec<Id>,
    /// `c(q, v)` (nv).
    pub coriolis: Vec<Id>,
    /// `C(q, v)`, `nv × nv`, inertial coefficients: `C v = c`, `Ṁ = C + Cᵀ`, Pinocchio's
    /// `computeCoriolisMatrix` (see [`coriolis_matrix`]).
    pub coriolis_matrix: Vec<Vec<Id>>,
    /// Elastic and friction forces `τ_j(q, v)` (nv; zero on the base rows).
    pub joint_forces: Vec<Id>,
    /// `Y(q, v, a)`, `nv × p`.
    pub regressor: Vec<Vec<Id>>,
    /// Kinematics of the named frames.
    pub frames: Vec<FloatingFrame>,
    /// `A_g(q)`, `6 × nv`.
    pub centroidal_map: Vec<Vec<Id>>,
    /// `Ȧ_g(q, v) v` (6).
    pub centroidal_drift: Vec<Id>,
    /// Centre of mass in the world (3).
    pub com: Vec<Id>,
    /// Jacobian of the centre of mass, `3 × nv`.
    pub com_jacobian: Vec<Vec<Id>>,
    /// Total mass.
    pub total_mass: Id,
    /// `a = M⁻¹ (τ − c − g − τ_j)` with `τ = Var::Input(0..nv)` (nv).
    pub forward_dynamics: Vec<Id>,
    /// The pivots of `M`'s `LᵀDL` factorization in the forward dynamics (all positive exactly
    /// when `M` is positive definite).
    pub forward_pivots: Vec<Id>,
    /// `∂τ/∂q` on the configuration's tangent space (`nv × nv`, see [`tangent_jacobian`]),
    /// Pinocchio's `computeRNEADerivatives` convention; dynamic coefficients.
    pub dtau_dq: Vec<Vec<Id>>,
    /// `∂τ/∂v` (`nv × nv`).
    pub dtau_dv: Vec<Vec<Id>>,
    /// `∂g/∂q` on the tangent space (`nv × nv`).
    pub dg_dq: Vec<Vec<Id>>,
    /// `M(q)⁻¹` (inertial coefficients).
    pub mass_matrix_inverse: Vec<Vec<Id>>,
    /// `∂τ/∂q dq + ∂τ/∂v dv + M da` with the tangent direction `dq = Input(0..nv)`,
    /// `dv = Input(nv..2nv)`, `da = Input(2nv..3nv)`.
    pub inverse_dynamics_jvp: Vec<Id>,
    /// Time derivatives along a motion (see [`total_derivative`]): `Ṁ(q, v)`, `M̈(q, v, a)`
    /// (inertial coefficients), `ġ`, `g̈`, and the rigid-body `τ_r` (links and rotors, no springs
    /// or friction) with `τ̇_r`, `τ̈_r` (`ȧ = Input(0..nv)`, `ä = Input(nv..2nv)`).
    pub jets: crate::jets::Jets,
}

/// Velocity coordinate `k` as a variable: the base's six (`Var::Base(7..13)`), then the joint
/// rates.
fn velocity_var(k: usize) -> Var {
    if k < 6 {
        Var::Base(7 + k as u32)
    } else {
        Var::Qd((k - 6) as u32)
    }
}

/// Acceleration coordinate `k` as a variable: the base's six (`Var::Base(13..19)`), then the
/// joints' `q̈`.
fn acceleration_var(k: usize) -> Var {
    if k < 6 {
        Var::Base(13 + k as u32)
    } else {
        Var::Qdd((k - 6) as u32)
    }
}

/// The directional derivative of `outs` along the tangent direction `dq` of the configuration
/// and `dv`, `da` of the velocity and acceleration (each `nv` expressions).
pub(crate) fn jvp(
    a: &mut Arena,
    r: &Mat3,
    outs: &[Id],
    (dq, dv, da): (&[Id], &[Id], &[Id]),
) -> Vec<Id> {
    let mut seeds = tangent_seeds(a, r, dq);
    for k in 0..dq.len() {
        seeds.push((velocity_var(k), dv[k]));
        seeds.push((acceleration_var(k), da[k]));
    }
    let mut d = Differentiator::along(seeds);
    outs.iter().map(|&t| d.diff(a, t)).collect()
}

/// `Ṁ`, `M̈`, `ġ`, `g̈` and the jet of `τ_r` along a motion ([`total_derivative`]); no elastic
/// inverse dynamics (see [`elastic_inverse`]).
pub(crate) fn jets(
    a: &mut Arena,
    r: &Mat3,
    nj: usize,
    mass_matrix: &[Vec<Id>],
    gravity: &[Id],
    tau_rigid: Vec<Id>,
) -> crate::jets::Jets {
    let mut dt = total_derivative(a, r, nj, nj + 6, 4);
    crate::jets::rigid(a, &mut dt, mass_matrix, gravity, &tau_rigid)
}

/// For models with elastic joints, the exact elastic inverse dynamics along a link-side motion
/// (base and links, [`crate::jets::elastic`]) with the base wrench it needs; the link jet's
/// `a⁽ᵐ⁾` are `Input((m − 1) (6 + L)..)` with `L` link coordinates.
pub(crate) fn elastic_inverse(
    a: &mut Arena,
    r: &Mat3,
    robot: &Robot,
    src: &crate::jets::Sources<'_>,
) -> Option<crate::jets::ElasticInverse> {
    if robot.elastic().is_empty() {
        return None;
    }
    let links = robot.joints.len();
    let mut time_derivative =
        |a: &mut Arena, order: usize| total_derivative(a, r, links, links + 6, order);
    Some(crate::jets::elastic(
        a,
        robot,
        src,
        crate::jets::Layout {
            base: 6,
            time_derivative: &mut time_derivative,
        },
    ))
}

/// The total time derivative along a motion of a floating-base model with velocity `v`,
/// acceleration `a = v̇` and its derivatives `a⁽ᵐ⁾ = Input((m − 1) chunk..(m − 1) chunk + nv)`
/// up to `a⁽ᵒʳᵈᵉʳ⁻²⁾` (order 4: `ȧ = Input(0..nv)`, `ä = Input(chunk..chunk + nv)`), with
/// `nv = 6 + nj`: the configuration moves along its tangent direction `v` ([`tangent_seeds`]:
/// `ṗ = R v_lin`, `quat' = ½ quat ⊗ (ω, 0)`, `q̇_j`), `v → a → ȧ → ä → …`. One differentiator
/// applied repeatedly gives the higher derivatives (the seeds are themselves differentiated:
/// `quat'' = ½ quat' ⊗ ω + ½ quat ⊗ ω̇`).
pub(crate) fn total_derivative(
    a: &mut Arena,
    r: &Mat3,
    nj: usize,
    chunk: usize,
    order: usize,
) -> Differentiator {
    let nv = nj + 6;
    let input = |m: usize, k: usize| Var::Input(((m - 1) * chunk + k) as u32);
    let vel: Vec<Id> = (0..nv).map(|k| a.var(velocity_var(k))).collect();
    let mut seeds = tangent_seeds(a, r, &vel);
    for k in 0..nv {
        let acc = acceleration_var(k);
        seeds.push((velocity_var(k), a.var(acc)));
        if order >= 3 {
            seeds.push((acc, a.var(input(1, k))));
        }
        for m in 1..order.saturating_sub(2) {
            seeds.push((input(m, k), a.var(input(m + 1, k))));
        }
    }
    Differentiator::along(seeds)
}

/// The seeds of the configuration variables for a tangent direction `δ = (δp, δω, δq)` of
/// `q` (each entry an expression): Pinocchio's `integrate` to first order, `p ⊕ δ = p + R δp`
/// (the linear part in base coordinates), `quat ⊕ δ = quat ⊗ exp(δω / 2)`, so
/// `d quat = ½ quat ⊗ (δω, 0)`, and `q_j + δq_j` for the joints.
pub(crate) fn tangent_seeds(a: &mut Arena, r: &Mat3, delta: &[Id]) -> Vec<(Var, Id)> {
    let mut seeds = Vec::with_capacity(delta.len() + 1);
    for (i, row) in r.iter().enumerate() {
        let terms: Vec<Id> = (0..3).map(|k| a.mul2(row[k], delta[k])).collect();
        seeds.push((Var::Base(i as u32), a.add(terms)));
    }
    let [x, y, z, w] = [3u32, 4, 5, 6].map(|k| a.var(Var::Base(k)));
    let (u0, u1, u2) = (delta[3], delta[4], delta[5]);
    // quat ⊗ (u, 0) = (w u + v × u, −v·u) with v = (x, y, z)
    let half = a.num(Number::ratio(1, 2));
    let lin = |a: &mut Arena, t: &[(Id, Id, i64)]| {
        let terms: Vec<Id> = t
            .iter()
            .map(|&(c, u, s)| {
                let p = a.mul2(c, u);
                if s < 0 { a.neg(p) } else { p }
            })
            .collect();
        let sum = a.add(terms);
        a.mul2(half, sum)
    };
    let dx = lin(a, &[(w, u0, 1), (y, u2, 1), (z, u1, -1)]);
    let dy = lin(a, &[(w, u1, 1), (z, u0, 1), (x, u2, -1)]);
    let dz = lin(a, &[(w, u2, 1), (x, u1, 1), (y, u0, -1)]);
    let dw = lin(a, &[(x, u0, -1), (y, u1, -1), (z, u2, -1)]);
    for (k, d) in [dx, dy, dz, dw].into_iter().enumerate() {
        seeds.push((Var::Base(3 + k as u32), d));
    }
    for (j, &d) in delta[6..].iter().enumerate() {
        seeds.push((Var::Q(j as u32), d));
    }
    seeds
}

/// `∂outs/∂q` on the configuration's tangent space, `outs.len() × nv`: column `k` is the
/// derivative of `outs(q ⊕ t e_k)` at `t = 0` ([`tangent_seeds`]; base columns: the linear
/// displacement in base coordinates, then the rotation about the base axes; then the joints),
/// which is what Pinocchio's derivative functions return for a free flyer.
pub(crate) fn tangent_jacobian(a: &mut Arena, outs: &[Id], r: &Mat3, nj: usize) -> Vec<Vec<Id>> {
    let nv = nj + 6;
    let (zero, one) = (a.zero(), a.one());
    let mut m = vec![vec![zero; nv]; outs.len()];
    for c in 0..nv {
        let mut d = if c < 6 {
            let mut delta = vec![zero; nv];
            delta[c] = one;
            let seeds = tangent_seeds(a, r, &delta);
            Differentiator::along(seeds)
        } else {
            Differentiator::new(Var::Q((c - 6) as u32))
        };
        for (row, &o) in outs.iter().enumerate() {
            m[row][c] = d.diff(a, o);
        }
    }
    m
}

/// `∂outs/∂v`, `outs.len() × nv` (the base's velocity entries, then the joint rates).
pub(crate) fn velocity_jacobian(a: &mut Arena, outs: &[Id], nj: usize) -> Vec<Vec<Id>> {
    let nv = nj + 6;
    let zero = a.zero();
    let mut m = vec![vec![zero; nv]; outs.len()];
    for c in 0..nv {
        let mut d = Differentiator::new(velocity_var(c));
        for (row, &o) in outs.iter().enumerate() {
            m[row][c] = d.diff(a, o);
        }
    }
    m
}

/// `1/x` as a shared temporary (`1/0`, infinite, for a constant zero: a massless robot's centre
/// of mass is then non-finite, not silently wrong).
fn recip(a: &mut Arena, x: Id) -> Id {
    match a.recip(x) {
        Some(r) => a.share(r),
        None => a.recip_of_zero(),
    }
}

/// Entries of `v` and `a` of the base as variables.
pub(crate) fn base_motion(
    a: &mut Arena,
    r: &Mat3,
    g: &[Id; 3],
    with_v: bool,
    with_a: bool,
) -> BaseMotion {
    let z = a.zero();
    let v = std::array::from_fn(|k| {
        if with_v {
            a.var(Var::Base(7 + k as u32))
        } else {
            z
        }
    });
    let acc = std::array::from_fn(|k| {
        if with_a {
            a.var(Var::Base(13 + k as u32))
        } else {
            z
        }
    });
    let gravity = spatial::mat_t_vec(a, r, g);
    BaseMotion { v, a: acc, gravity }
}

/// The base orientation from the (normalized) quaternion `x y z w` of `q[3..7]`.
pub(crate) fn rotation(a: &mut Arena) -> Mat3 {
    let [x, y, z, w] = [3u32, 4, 5, 6].map(|k| a.var(Var::Base(k)));
    let sq = |a: &mut Arena, u: Id| a.mul2(u, u);
    let (xx, yy, zz, ww) = (sq(a, x), sq(a, y), sq(a, z), sq(a, w));
    let norm = a.add([xx, yy, zz, ww]);
    let inv = recip(a, norm);
    let two = a.int(2);
    let s = a.mul2(two, inv);
    let s = a.share(s);
    let one = a.one();
    let p = |a: &mut Arena, u: Id, v: Id| a.mul2(u, v);
    let (xy, xz, yz, xw, yw, zw) = (
        p(a, x, y),
        p(a, x, z),
        p(a, y, z),
        p(a, x, w),
        p(a, y, w),
        p(a, z, w),
    );
    let diag = |a: &mut Arena, u: Id, v: Id| {
        let t = a.add2(u, v);
        let t = a.mul2(s, t);
        a.sub(one, t)
    };
    let off = |a: &mut Arena, u: Id, v: Id, plus: bool| {
        let t = if plus { a.add2(u, v) } else { a.sub(u, v) };
        let t = a.mul2(s, t);
        a.share(t)
    };
    let r00 = diag(a, yy, zz);
    let r11 = diag(a, xx, zz);
    let r22 = diag(a, xx, yy);
    let r01 = off(a, xy, zw, false);
    let r10 = off(a, xy, zw, true);
    let r02 = off(a, xz, yw, true);
    let r20 = off(a, xz, yw, false);
    let r12 = off(a, yz, xw, false);
    let r21 = off(a, yz, xw, true);
    let r = [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]];
    r.map(|row| row.map(|e| a.share(e)))
}

/// `[p]×` applied to the columns of `m` (3 × n): `p × m_col` for each column.
fn cross_columns(a: &mut Arena, p: &Vec3, m: &[Vec<Id>]) -> Vec<Vec<Id>> {
    let n = m.first().map_or(0, Vec::len);
    let mut out = vec![vec![a.zero(); n]; 3];
    for c in 0..n {
        let col = [m[0][c], m[1][c], m[2][c]];
        let x = spatial::cross(a, p, &col);
        for k in 0..3 {
            out[k][c] = x[k];
        }
    }
    out
}

/// `r · m` for a 3 × n block `m`.
fn rotate_columns(a: &mut Arena, r: &Mat3, m: &[Vec<Id>]) -> Vec<Vec<Id>> {
    let n = m.first().map_or(0, Vec::len);
    let mut out = vec![vec![a.zero(); n]; 3];
    for c in 0..n {
        let col = [m[0][c], m[1][c], m[2][c]];
        let x = spatial::mat_vec(a, r, &col);
        for k in 0..3 {
            out[k][c] = x[k];
        }
    }
    out
}

/// The centre of mass in base coordinates and the total mass, from the base block of `m`
/// (`m[0][0]` the mass, the first moment `h` in `−[h]×` at rows 0–2, columns 3–5).
pub(crate) fn com_local(a: &mut Arena, m: &[Vec<Id>]) -> (Vec3, Id) {
    let mass = m[0][0];
    let inv = recip(a, mass);
    let h = [m[1][5], a.neg(m[0][5]), m[0][4]];
    let c = h.map(|x| {
        let y = a.mul2(x, inv);
        a.share(y)
    });
    (c, mass)
}

/// `A_g` (6 × nv) from the base rows of `m`, and the centre of mass `c` in base coordinates.
pub(crate) fn centroidal(a: &mut Arena, r: &Mat3, c: &Vec3, base_rows: &[Vec<Id>]) -> Vec<Vec<Id>> {
    let lin = &base_rows[..3];
    let ang = &base_rows[3..6];
    let cx = cross_columns(a, c, lin);
    let nv = lin[0].len();
    let mut about_c = vec![vec![a.zero(); nv]; 3];
    for k in 0..3 {
        for j in 0..nv {
            about_c[k][j] = a.sub(ang[k][j], cx[k][j]);
        }
    }
    let top = rotate_columns(a, r, lin);
    let bottom = rotate_columns(a, r, &about_c);
    top.into_iter().chain(bottom).collect()
}

/// `ν ×* f`: the spatial force cross product with the base twist `ν = (v, ω)` (Pinocchio's
/// `cross` of a motion and a force), `f = (f_lin, f_ang)`: `(ω × f_lin, v × f_lin + ω × f_ang)`.
fn cross_force(a: &mut Arena, v: &Vec3, w: &Vec3, f: &[Id]) -> [Id; 6] {
    let (fl, fa) = ([f[0], f[1], f[2]], [f[3], f[4], f[5]]);
    let top = spatial::cross(a, w, &fl);
    let vf = spatial::cross(a, v, &fl);
    let wf = spatial::cross(a, w, &fa);
    let bottom = spatial::add(a, &vf, &wf);
    [top[0], top[1], top[2], bottom[0], bottom[1], bottom[2]]
}

/// `ν × m`: the spatial motion cross product, `m = (m_v, m_ω)`: `(ω × m_v + v × m_ω, ω × m_ω)`.
fn cross_motion(a: &mut Arena, v: &Vec3, w: &Vec3, m: &[Id]) -> [Id; 6] {
    let (mv, mw) = ([m[0], m[1], m[2]], [m[3], m[4], m[5]]);
    let wv = spatial::cross(a, w, &mv);
    let vw = spatial::cross(a, v, &mw);
    let top = spatial::add(a, &wv, &vw);
    let bottom = spatial::cross(a, w, &mw);
    [top[0], top[1], top[2], bottom[0], bottom[1], bottom[2]]
}

/// The Coriolis matrix `C(q, v)` of a floating-base model, equal to Pinocchio's
/// `computeCoriolisMatrix` (`Σ_i J_iᵀ (Y_i J̇_i + B_i J_i)` over the bodies, with
/// `B_i = ½ (v_i ×* Y_i − Y_i v_i× + (Y_i v_i) ×̄*)`), in closed form from `M`'s base rows
/// `M_b` (6 × nv) and `c`:
///
/// - joint rows and columns: `½ ∂c/∂q̇` (the Christoffel symbols of `M`, as for a fixed base;
///   `c_half` is `½ c`);
/// - base rows, joint column `k`: `½ (Ṁ_b,k + ν ×* M_b,k + W_k)`, and the joint row `k`, base
///   columns: `½ (Ṁ_b,k − ν ×* M_b,k − W_k)ᵀ`, where `W_k = ∂(M_b v)/∂q_k` (the change of the
///   momentum `h = M_b v` when joint `k` moves: `Y_sub (v_λ × S_k) + S_k ×* h_sub` of the
///   subtree it carries);
/// - base block: `½ (Ṁ_bb + ν ×* M_bb + M_bb ν× + h ×̄*)`, with `(h ×̄*) m = m ×* h`.
///
/// `ν` is the base twist (base coordinates) and `Ṁ = Σ_k ∂M/∂q_k q̇_k` (M depends on the
/// joints only). Then `C v = c` and `C + Cᵀ = Ṁ` (checked in the tests, with the body sum
/// against Pinocchio).
pub(crate) fn coriolis_matrix(
    a: &mut Arena,
    m: &[Vec<Id>],
    c_half: &[Id],
    nq: usize,
) -> Vec<Vec<Id>> {
    let nv = nq + 6;
    let z = a.zero();
    let half = Number::ratio(1, 2);
    let mut vel: Vec<Id> = (0..6u32).map(|k| a.var(Var::Base(7 + k))).collect();
    vel.extend((0..nq as u32).map(|k| a.var(Var::Qd(k))));
    let (nu_v, nu_w): (Vec3, Vec3) = ([vel[0], vel[1], vel[2]], [vel[3], vel[4], vel[5]]);
    let mut c = vec![vec![z; nv]; nv];
    for j in 0..nq {
        let mut d = Differentiator::new(Var::Qd(j as u32));
        for i in 0..nq {
            c[6 + i][6 + j] = d.diff(a, c_half[6 + i]);
        }
    }
    // Ṁ_b (6 × nv) and W (6 × nq)
    let mut mdot = vec![vec![z; nv]; 6];
    let mut w = vec![vec![z; nq]; 6];
    for k in 0..nq {
        let mut d = Differentiator::new(Var::Q(k as u32));
        for r in 0..6 {
            let dm: Vec<Id> = m[r].iter().map(|&x| d.diff(a, x)).collect();
            for col in 0..nv {
                let t = a.mul2(dm[col], vel[6 + k]);
                mdot[r][col] = a.add2(mdot[r][col], t);
            }
            let terms: Vec<Id> = (0..nv).map(|col| a.mul2(dm[col], vel[col])).collect();
            w[r][k] = a.add(terms);
        }
    }
    let mdot: Vec<Vec<Id>> = mdot
        .into_iter()
        .map(|row| row.into_iter().map(|x| a.share(x)).collect())
        .collect();
    let column = |m: &[Vec<Id>], col: usize| -> Vec<Id> { (0..6).map(|r| m[r][col]).collect() };
    for k in 0..nq {
        let col = 6 + k;
        let nf = cross_force(a, &nu_v, &nu_w, &column(m, col));
        for r in 0..6 {
            let plus = a.add([mdot[r][col], nf[r], w[r][k]]);
            c[r][col] = a.scale(half, plus);
            let wn = a.add2(nf[r], w[r][k]);
            let minus = a.sub(mdot[r][col], wn);
            c[col][r] = a.scale(half, minus);
        }
    }
    // base block
    let h: Vec<Id> = (0..6)
        .map(|r| {
            let terms: Vec<Id> = (0..nv).map(|col| a.mul2(m[r][col], vel[col])).collect();
            let s = a.add(terms);
            a.share(s)
        })
        .collect();
    for mcol in 0..6 {
        let mut e = vec![z; 6];
        e[mcol] = a.one();
        // ν ×* M_bb e_m, M_bb (ν × e_m), e_m ×* h
        let nf = cross_force(a, &nu_v, &nu_w, &column(m, mcol));
        let nm = cross_motion(a, &nu_v, &nu_w, &e);
        let (ev, ew): (Vec3, Vec3) = ([e[0], e[1], e[2]], [e[3], e[4], e[5]]);
        let eh = cross_force(a, &ev, &ew, &h);
        for r in 0..6 {
            let mn: Vec<Id> = (0..6).map(|l| a.mul2(m[r][l], nm[l])).collect();
            let mn = a.add(mn);
            let s = a.add([mdot[r][mcol], nf[r], mn, eh[r]]);
            c[r][mcol] = a.scale(half, s);
        }
    }
    c
}

impl FloatingDerivation {
    /// Derives everything for the floating-base `robot`.
    pub fn new(robot: &Robot) -> Result<Self, DerivationError> {
        Self::with_progress(robot, &mut |_| {})
    }

    /// [`FloatingDerivation::new`], calling `progress` as each [`Stage`] starts.
    pub fn with_progress(
        robot: &Robot,
        progress: &mut dyn FnMut(Stage),
    ) -> Result<Self, DerivationError> {
        progress(Stage::Mechanics);
        let mut a = Arena::new();
        let chain = Chain::new(&mut a, robot);
        let phys = bodies::physical(&mut a, robot, &chain);
        let grouped = grouping::group(&mut a, robot, &chain, &phys);
        let nq = robot.dof();
        let nv = nq + 6;
        let qd = vars(&mut a, nq, Var::Qd);
        let qdd = vars(&mut a, nq, Var::Qdd);
        let zeros = vec![a.zero(); nq];
        let r = rotation(&mut a);
        let g_world = phys.gravity;
        let full = base_motion(&mut a, &r, &g_world, true, true);
        let sym = &grouped.symbolic;
        let tau_sym =
            rnea::inverse_dynamics_floating(&mut a, &chain, sym, &full, &qd, &qdd, Terms::ALL);
        let m_sym = crba::mass_matrix_floating(&mut a, &chain, sym);

        progress(Stage::Coefficients);
        let (inertial, dynamic) = derivation::coefficient_sets(
            &mut a, robot, &chain, &phys, &grouped, &tau_sym, &m_sym, true,
        )?;

        progress(Stage::Dynamics);
        let sets = Sets {
            inertial: &inertial,
            dynamic: &dynamic,
            grouped: &grouped,
        };
        let plain = Chain {
            shared: false,
            ..chain.clone()
        };
        let gravity_only = base_motion(&mut a, &r, &g_world, false, false);
        let velocity_only = base_motion(&mut a, &r, &g_world, true, false);
        let accel_only = base_motion(&mut a, &r, &g_world, false, true);
        let mass_matrix = cheaper(&mut a, &chain, &plain, |a, ch| {
            let m = crba::mass_matrix_floating(a, ch, sym);
            sets.restrict(a, Coefs::Inertial, &m.concat(), true)
        });
        let mass_matrix = rows(&mass_matrix, nv);
        let inverse_dynamics = cheaper(&mut a, &chain, &plain, |a, ch| {
            let t = rnea::inverse_dynamics_floating(a, ch, sym, &full, &qd, &qdd, Terms::ALL);
            sets.restrict(a, Coefs::Dynamic, &t, true)
        });
        let gravity = cheaper(&mut a, &chain, &plain, |a, ch| {
            let t = rnea::inverse_dynamics_floating(
                a,
                ch,
                sym,
                &gravity_only,
                &zeros,
                &zeros,
                Terms::RIGID,
            );
            sets.restrict(a, Coefs::Dynamic, &t, true)
        });
        // the velocity terms before restriction to a coefficient set
        let velocity_terms = |a: &mut Arena, ch: &Chain| {
            rnea::inverse_dynamics_floating(
                a,
                ch,
                sym,
                &velocity_only,
                &qd,
                &zeros,
                Terms::INERTIAL,
            )
        };
        let coriolis = cheaper(&mut a, &chain, &plain, |a, ch| {
            let t = velocity_terms(a, ch);
            sets.restrict(a, Coefs::Dynamic, &t, true)
        });
        let coriolis_matrix = {
            let c_half = cheaper(&mut a, &chain, &plain, |a, ch| {
                let t = velocity_terms(a, ch);
                sets.restrict_scaled(a, Coefs::Inertial, &t, true, Number::ratio(1, 2))
            });
            coriolis_matrix(&mut a, &mass_matrix, &c_half, nq)
        };
        // elastic and friction forces (on the joint and motor rows)
        let mut jf = vec![a.zero(); nq];
        rnea::extra_forces(&mut a, sym, &qd, Terms::ALL, &mut jf);
        let jf = sets.restrict(&mut a, Coefs::Dynamic, &jf, true);
        let joint_forces: Vec<Id> = vec![a.zero(); 6].into_iter().chain(jf).collect();
        let regressor = cheaper(&mut a, &chain, &plain, |a, ch| {
            let t = rnea::inverse_dynamics_floating(a, ch, sym, &full, &qd, &qdd, Terms::ALL);
            sets.columns(a, Coefs::Dynamic, &t)
        });
        let regressor = rows(&regressor, dynamic.len());
        let inertial_regressor = cheaper(&mut a, &chain, &plain, |a, ch| {
            let t = rnea::inverse_dynamics_floating(
                a,
                ch,
                sym,
                &accel_only,
                &zeros,
                &qdd,
                Terms::INERTIAL,
            );
            sets.columns(a, Coefs::Inertial, &t)
        });
        let inertial_regressor = rows(&inertial_regressor, inertial.len());

        progress(Stage::Kinematics);
        let p_b: Vec3 = [0u32, 1, 2].map(|k| a.var(Var::Base(k)));
        let w_b: Vec3 = [10u32, 11, 12].map(|k| a.var(Var::Base(k)));
        let v_b: Vec3 = [7u32, 8, 9].map(|k| a.var(Var::Base(k)));
        let local = derivation::frames(&mut a, robot, &chain, &plain);
        let frames = local
            .iter()
            .map(|f| world_frame(&mut a, f, &r, &p_b, &v_b, &w_b, &qd))
            .collect();

        // centroidal quantities, all in the dynamic set (M's entries are exact in it)
        let m_dyn = cheaper(&mut a, &chain, &plain, |a, ch| {
            let m = crba::mass_matrix_floating(a, ch, sym);
            sets.restrict(a, Coefs::Dynamic, &m.concat(), true)
        });
        let m_dyn = rows(&m_dyn, nv);
        let (c_l, total_mass) = com_local(&mut a, &m_dyn);
        let centroidal_map = centroidal(&mut a, &r, &c_l, &m_dyn[..6]);
        let drift_rows: Vec<Vec<Id>> = coriolis[..6].iter().map(|&x| vec![x]).collect();
        let centroidal_drift: Vec<Id> = centroidal(&mut a, &r, &c_l, &drift_rows)
            .into_iter()
            .map(|row| row[0])
            .collect();
        let rc = spatial::mat_vec(&mut a, &r, &c_l);
        let com = spatial::add(&mut a, &p_b, &rc).to_vec();
        let inv_m = recip(&mut a, total_mass);
        let com_jacobian = centroidal_map[..3]
            .iter()
            .map(|row| row.iter().map(|&x| a.mul2(x, inv_m)).collect())
            .collect();

        progress(Stage::Derivatives);
        let tau_in: Vec<Id> = (0..nv).map(|k| a.var(Var::Input(k as u32))).collect();
        let h: Vec<Id> = (0..nv)
            .map(|k| {
                let t = a.add2(coriolis[k], gravity[k]);
                let t = if k >= 6 {
                    a.add2(t, joint_forces[k])
                } else {
                    t
                };
                a.share(t)
            })
            .collect();
        let rhs: Vec<Id> = (0..nv).map(|k| a.sub(tau_in[k], h[k])).collect();
        let factors = factor::ltdl(&mut a, &m_dyn);
        let forward_dynamics = factors.solve(&mut a, &rhs);
        let forward_pivots = factors.pivots.clone();

        // partial derivatives on the tangent space, value and derivative in one program
        let tau_jacobians = cheaper(&mut a, &chain, &plain, |a, ch| {
            let t = rnea::inverse_dynamics_floating(a, ch, sym, &full, &qd, &qdd, Terms::ALL);
            let t = sets.restrict(a, Coefs::Dynamic, &t, true);
            let dq = tangent_jacobian(a, &t, &r, nq);
            let dv = velocity_jacobian(a, &t, nq);
            [dq.concat(), dv.concat()].concat()
        });
        let (dq, dv) = tau_jacobians.split_at(nv * nv);
        let (dtau_dq, dtau_dv) = (rows(dq, nv), rows(dv, nv));
        let dg_dq = tangent_jacobian(&mut a, &gravity, &r, nq);
        let mass_matrix_inverse = factor::ltdl(&mut a, &mass_matrix).inverse(&mut a);
        let inverse_dynamics_jvp = {
            let dir: Vec<Id> = (0..3 * nv).map(|k| a.var(Var::Input(k as u32))).collect();
            let (dq, rest) = dir.split_at(nv);
            jvp(
                &mut a,
                &r,
                &inverse_dynamics,
                (dq, &rest[..nv], &rest[nv..]),
            )
        };
        let tau_rigid = cheaper(&mut a, &chain, &plain, |a, ch| {
            let t = rnea::inverse_dynamics_floating(a, ch, sym, &full, &qd, &qdd, Terms::RIGID);
            sets.restrict(a, Coefs::Dynamic, &t, true)
        });
        let elastic = elastic_inverse(
            &mut a,
            &r,
            robot,
            &crate::jets::Sources {
                mass_matrix: &mass_matrix,
                gravity: &gravity,
                tau_rigid: &tau_rigid,
                tau: &inverse_dynamics,
                joint_forces: &joint_forces,
            },
        );
        let jets = crate::jets::Jets {
            elastic,
            ..jets(&mut a, &r, nq, &mass_matrix, &gravity, tau_rigid)
        };

        Ok(FloatingDerivation {
            robot: robot.clone(),
            arena: a,
            chain,
            grouped,
            inertial,
            dynamic,
            mass_matrix,
            inertial_regressor,
            inverse_dynamics,
            gravity,
            coriolis,
            coriolis_matrix,
            joint_forces,
            regressor,
            frames,
            centroidal_map,
            centroidal_drift,
            com,
            com_jacobian,
            total_mass,
            forward_dynamics,
            forward_pivots,
            dtau_dq,
            dtau_dv,
            dg_dq,
            mass_matrix_inverse,
            inverse_dynamics_jvp,
            jets,
        })
    }

    /// The upper triangle of `M`, row by row (what the recursion computes).
    pub fn upper_mass_matrix(&self) -> Vec<Id> {
        let n = self.mass_matrix.len();
        (0..n)
            .flat_map(|i| self.mass_matrix[i][i..].to_vec())
            .collect()
    }

    /// Numerical values of a coefficient set for parameter values `params`.
    pub fn coefficient_values(&self, set: &CoefficientSet, params: &[f64]) -> Vec<f64> {
        let prog = Program::new(&self.arena, &set.values);
        prog.eval(&|v| match v {
            Var::Param(i) => params[i as usize],
            _ => f64::NAN,
        })
    }
}

/// A frame's world kinematics from its kinematics relative to the base (`f`: pose, Jacobian
/// and drift in base coordinates, joint columns only), the base orientation `r`, position
/// `p_b`, linear and angular velocity `v_b`, `w_b` (base coordinates) and the joint rates `qd`.
pub(crate) fn world_frame(
    a: &mut Arena,
    f: &FrameKinematics,
    r: &Mat3,
    p_b: &Vec3,
    v_b: &Vec3,
    w_b: &Vec3,
    qd: &[Id],
) -> FloatingFrame {
    let nq = qd.len();
    let p_l = f.position;
    let rp = spatial::mat_vec(a, r, &p_l);
    let position = spatial::add(a, p_b, &rp);
    let rotation = spatial::mat_mul(a, r, &f.rotation);
    let z = a.zero();
    let mut jac = vec![vec![z; nq + 6]; 6];
    // base columns: [R, −R [p_l]×; 0, R]
    let skew_t = {
        // −[p_l]× column k = e_k × p_l
        let one = a.one();
        let cols: Vec<Vec3> = (0..3)
            .map(|k| {
                let mut ek = [z; 3];
                ek[k] = one;
                spatial::cross(a, &ek, &p_l)
            })
            .collect();
        [
            [cols[0][0], cols[1][0], cols[2][0]],
            [cols[0][1], cols[1][1], cols[2][1]],
            [cols[0][2], cols[1][2], cols[2][2]],
        ]
    };
    let r_skew = spatial::mat_mul(a, r, &skew_t);
    for i in 0..3 {
        for k in 0..3 {
            jac[i][k] = r[i][k];
            jac[i][3 + k] = r_skew[i][k];
            jac[3 + i][3 + k] = r[i][k];
        }
    }
    let lin = rotate_columns(a, r, &f.jacobian[..3]);
    let ang = rotate_columns(a, r, &f.jacobian[3..]);
    for i in 0..3 {
        for j in 0..nq {
            jac[i][6 + j] = lin[i][j];
            jac[3 + i][6 + j] = ang[i][j];
        }
    }
    // relative velocities in base coordinates
    let mut v_l = [z; 3];
    let mut w_l = [z; 3];
    for i in 0..3 {
        let terms: Vec<Id> = (0..nq).map(|j| a.mul2(f.jacobian[i][j], qd[j])).collect();
        v_l[i] = a.add(terms);
        let terms: Vec<Id> = (0..nq)
            .map(|j| a.mul2(f.jacobian[3 + i][j], qd[j]))
            .collect();
        w_l[i] = a.add(terms);
    }
    let v_l = v_l.map(|x| a.share(x));
    let w_l = w_l.map(|x| a.share(x));
    // classical drift: R (ω × v_b + ω × (ω × p_l) + 2 ω × v_l + J̇_l q̇) and R (ω × ω_l + J̇_ω q̇)
    let wv = spatial::cross(a, w_b, v_b);
    let wp = spatial::cross(a, w_b, &p_l);
    let wwp = spatial::cross(a, w_b, &wp);
    let wvl = spatial::cross(a, w_b, &v_l);
    let two = a.int(2);
    let wvl2 = spatial::scale(a, two, &wvl);
    let jl = [f.jdot_qd[0], f.jdot_qd[1], f.jdot_qd[2]];
    let jw = [f.jdot_qd[3], f.jdot_qd[4], f.jdot_qd[5]];
    let s1 = spatial::add(a, &wv, &wwp);
    let s2 = spatial::add(a, &wvl2, &jl);
    let lin_d = spatial::add(a, &s1, &s2);
    let wwl = spatial::cross(a, w_b, &w_l);
    let ang_d = spatial::add(a, &wwl, &jw);
    let lin_w = spatial::mat_vec(a, r, &lin_d);
    let ang_w = spatial::mat_vec(a, r, &ang_d);
    FloatingFrame {
        name: f.name.clone(),
        position,
        rotation,
        jacobian: jac,
        jdot_v: lin_w.into_iter().chain(ang_w).collect(),
    }
}
