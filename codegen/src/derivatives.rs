//! First-order derivatives of the dynamics and the generated forward dynamics, built on the
//! expressions the derivation chose for `τ`, `g` and the frames (so value and derivative share
//! every subexpression in one straight-line program):
//!
//! - `∂τ/∂q`, `∂τ/∂q̇`, `∂g/∂q`: forward-mode differentiation of the shared program, one
//!   memoized pass per coordinate (a derivative of a shared temporary is itself shared, so the
//!   result stays a recursion, not an expansion);
//! - the directional derivative of `τ` (JVP) in one pass along a direction;
//! - `M⁻¹`, forward dynamics and its derivatives from the symbolic `Lᵀ D L` factorization
//!   ([`crate::factor`]) specialized to the model's zeros: `q̈ = M⁻¹ (τ − h(q, q̇))`,
//!   `∂q̈/∂(q, q̇) = −M⁻¹ ∂τ/∂(q, q̇)` evaluated at that `q̈`, `∂q̈/∂τ = M⁻¹`;
//! - per frame `J̇(q, q̇)` and the derivatives of the frame's classical acceleration
//!   `a = J q̈ + J̇ q̇` with respect to `q`, `q̇` and `q̈`.
//!
//! Extra inputs are [`Var::Input`]: `τ` as `Input(0..n)` in the forward dynamics, the direction
//! `(dq, dq̇, dq̈)` as `Input(0..3n)` in the JVP.

use crate::expr::transform::{Differentiator, Substitution};
use crate::expr::{Arena, Id, Var};
use crate::factor;
use crate::mechanics::kinematics::FrameKinematics;

/// Derivatives and forward dynamics of one model (row-major matrices, `n × n`).
#[derive(Debug, Clone)]
pub struct Derivatives {
    /// `∂τ/∂q` (dynamic coefficients).
    pub dtau_dq: Vec<Vec<Id>>,
    /// `∂τ/∂q̇` (dynamic coefficients).
    pub dtau_dqd: Vec<Vec<Id>>,
    /// `∂g/∂q` (dynamic coefficients).
    pub dg_dq: Vec<Vec<Id>>,
    /// `M(q)⁻¹` (inertial coefficients).
    pub mass_matrix_inverse: Vec<Vec<Id>>,
    /// `q̈(q, q̇, τ)` with `τ_i = Input(i)` (dynamic coefficients).
    pub forward_dynamics: Vec<Id>,
    /// The pivots that the generated forward dynamics checks (of the factorization, or the
    /// articulated-body recursion's `D_j`, which are the same numbers in another order): all
    /// positive exactly when `M(q)` is positive definite.
    pub forward_pivots: Vec<Id>,
    /// How the generated forward dynamics computes `q̈`.
    pub forward_method: ForwardMethod,
    /// The operation count of the formulation that was not kept, when there was a choice.
    pub forward_alternative: Option<(ForwardMethod, crate::emit::stats::OpCount)>,
    /// The pivots of the factorization that the forward-dynamics derivatives use.
    pub pivots: Vec<Id>,
    /// Whether the generated `forward_dynamics_derivatives` composes `forward_dynamics`,
    /// `inverse_dynamics_derivatives` and `mass_matrix_inverse` at run time instead of running
    /// the one program of [`Self::forward_derivative_outputs`] (see [`COMPOSE_ABOVE`]).
    pub forward_derivatives_composed: bool,
    /// `∂q̈/∂q` of the forward dynamics (`τ_i = Input(i)`).
    pub dqdd_dq: Vec<Vec<Id>>,
    /// `∂q̈/∂q̇`.
    pub dqdd_dqd: Vec<Vec<Id>>,
    /// `∂q̈/∂τ = M⁻¹` (dynamic coefficients, from the same factorization).
    pub dqdd_dtau: Vec<Vec<Id>>,
    /// `∂τ/∂q dq + ∂τ/∂q̇ dq̇ + M dq̈` with `dq_i = Input(i)`, `dq̇_i = Input(n + i)`,
    /// `dq̈_i = Input(2n + i)`.
    pub inverse_dynamics_jvp: Vec<Id>,
    /// Per frame, in model order.
    pub frames: Vec<FrameDerivatives>,
}

/// The two formulations of the generated forward dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForwardMethod {
    /// `q̈ = M⁻¹ (τ − h)` through the symbolic `Lᵀ D L` factorization of `M`.
    Factorization,
    /// The articulated-body algorithm ([`crate::mechanics::aba`]).
    ArticulatedBody,
}

impl ForwardMethod {
    /// `LTDL` or `ABA` (for `--stats`).
    pub fn short(self) -> &'static str {
        match self {
            ForwardMethod::Factorization => "LTDL",
            ForwardMethod::ArticulatedBody => "ABA",
        }
    }
}

impl Derivatives {
    /// The outputs of the generated `forward_dynamics`: `q̈`, then the pivots it checks.
    pub fn forward_outputs(&self) -> Vec<Id> {
        [&self.forward_dynamics, &self.forward_pivots]
            .into_iter()
            .flatten()
            .copied()
            .collect()
    }
    /// The outputs of the generated `forward_dynamics_derivatives`: the pivots, then
    /// `∂q̈/∂q`, `∂q̈/∂q̇`, `∂q̈/∂τ` (row-major).
    pub fn forward_derivative_outputs(&self) -> Vec<Id> {
        let mut v = self.pivots.clone();
        for m in [&self.dqdd_dq, &self.dqdd_dqd, &self.dqdd_dtau] {
            v.extend(m.concat());
        }
        v
    }
}

/// Derivatives of one frame's kinematics (base-frame coordinates, rows linear then angular).
#[derive(Debug, Clone)]
pub struct FrameDerivatives {
    /// `J̇(q, q̇) = Σ_k ∂J/∂q_k q̇_k`, 6 × n.
    pub jacobian_dot: Vec<Vec<Id>>,
    /// `∂a/∂q` of the classical acceleration `a = J q̈ + J̇ q̇` (origin, then angular), 6 × n.
    pub da_dq: Vec<Vec<Id>>,
    /// `∂a/∂q̇`, 6 × n.
    pub da_dqd: Vec<Vec<Id>>,
    /// `∂a/∂q̈ = J`, 6 × n.
    pub da_dqdd: Vec<Vec<Id>>,
}

/// A row-major matrix of expressions.
pub type Matrix = Vec<Vec<Id>>;

/// Under `forward_dynamics_derivatives = "auto"`, the size (expression nodes read, before
/// optimization) above which the forward-dynamics derivatives are composed at run time rather
/// than generated as one program. Past it the program saves few operations over the
/// composition, since a generic chain's factorization has no zeros to fold (a random 12-joint
/// chain: 27.8 k multiplications against 30.8 k, and the same time per call), while it is the
/// module's largest function: a third of the source, and LLVM's register allocation, which
/// dominates release builds of such bodies, grows faster than their length. Every bundled arm
/// is far below it.
pub const COMPOSE_ABOVE: usize = 30_000;

/// The expressions the derivatives are taken of.
pub struct Sources<'s> {
    /// Number of coordinates.
    pub nq: usize,
    /// `τ(q, q̇, q̈)` (dynamic coefficients, everything included).
    pub tau: &'s [Id],
    /// `(∂τ/∂q, ∂τ/∂q̇)` (row-major, each `n × n`), built in the cheaper of the two
    /// formulations (see [`jacobian`]).
    pub tau_jacobians: (Matrix, Matrix),
    /// `g(q)` (dynamic coefficients).
    pub gravity: &'s [Id],
    /// `M(q)` in the inertial coefficients (for `M⁻¹`).
    pub mass_matrix: &'s [Vec<Id>],
    /// `M(q)` in the dynamic coefficients (for the forward dynamics, which also reads `τ`).
    pub mass_matrix_dynamic: &'s [Vec<Id>],
    /// The articulated-body forward dynamics `[q̈, D]` (dynamic coefficients, `τ_i =
    /// Input(i)`), when the model is within its scope.
    pub articulated: Option<Vec<Id>>,
    /// The model's choice between the two (`[model] forward_dynamics`).
    pub choice: crate::model::robot::ForwardDynamics,
    /// The model's choice for the forward-dynamics derivatives
    /// (`[model] forward_dynamics_derivatives`).
    pub derivatives_choice: crate::model::robot::ForwardDerivatives,
    /// The frames' kinematics.
    pub frames: &'s [FrameKinematics],
}

/// `∂outs_r/∂var(c)` for `c < n`, row-major `outs.len() × n`.
pub fn jacobian(a: &mut Arena, outs: &[Id], var: fn(u32) -> Var, n: usize) -> Vec<Vec<Id>> {
    let zero = a.zero();
    let mut m = vec![vec![zero; n]; outs.len()];
    for c in 0..n {
        let mut d = Differentiator::new(var(c as u32));
        for (r, &o) in outs.iter().enumerate() {
            m[r][c] = d.diff(a, o);
        }
    }
    m
}

/// Builds every derivative of [`Derivatives`] from `src`.
pub fn derive(a: &mut Arena, src: &Sources<'_>) -> Derivatives {
    let n = src.nq;
    let (dtau_dq, dtau_dqd) = src.tau_jacobians.clone();
    let dg_dq = jacobian(a, src.gravity, Var::Q, n);
    let mass_matrix_inverse = factor::ltdl(a, src.mass_matrix).inverse(a);

    // forward dynamics: q̈ = M⁻¹ (τ − h), h = τ(q, q̇, 0)
    let f = factor::ltdl(a, src.mass_matrix_dynamic);
    let zero_qdd = |a: &mut Arena, v: Var| matches!(v, Var::Qdd(_)).then(|| a.zero());
    let mut s = Substitution::new(&zero_qdd);
    let h: Vec<Id> = src.tau.iter().map(|&t| s.apply(a, t)).collect();
    let rhs: Vec<Id> = h
        .iter()
        .enumerate()
        .map(|(i, &hi)| {
            let t = a.var(Var::Input(i as u32));
            a.sub(t, hi)
        })
        .collect();
    // each entry of a solve is already a shared temporary
    let qdd = f.solve(a, &rhs);

    // ∂q̈/∂(q, q̇) = −M⁻¹ ∂τ/∂(q, q̇) at q̈ = FD(q, q̇, τ)
    let at_qdd = |_: &mut Arena, v: Var| match v {
        Var::Qdd(i) => Some(qdd[i as usize]),
        _ => None,
    };
    let mut s = Substitution::new(&at_qdd);
    let mut solved = |a: &mut Arena, d: &[Vec<Id>]| -> Vec<Vec<Id>> {
        let zero = a.zero();
        let mut out = vec![vec![zero; n]; n];
        for j in 0..n {
            let col: Vec<Id> = (0..n)
                .map(|i| {
                    let x = s.apply(a, d[i][j]);
                    a.neg(x)
                })
                .collect();
            let x = f.solve(a, &col);
            for i in 0..n {
                out[i][j] = x[i];
            }
        }
        out
    };
    let dqdd_dq = solved(a, &dtau_dq);
    let dqdd_dqd = solved(a, &dtau_dqd);
    let dqdd_dtau = f.inverse(a);

    let seeds: Vec<(Var, Id)> = (0..n as u32)
        .flat_map(|i| {
            [
                (Var::Q(i), Var::Input(i)),
                (Var::Qd(i), Var::Input(n as u32 + i)),
                (Var::Qdd(i), Var::Input(2 * n as u32 + i)),
            ]
        })
        .map(|(v, d)| (v, a.var(d)))
        .collect();
    let mut jvp = Differentiator::along(seeds);
    let inverse_dynamics_jvp = src.tau.iter().map(|&t| jvp.diff(a, t)).collect();

    // the generated forward dynamics: the cheaper of the factorization and the recursion
    let ltdl: Vec<Id> = qdd.iter().chain(&f.pivots).copied().collect();
    let (forward, forward_method, forward_alternative) = match &src.articulated {
        Some(aba) => {
            let (cf, ca) = (
                crate::emit::stats::count(a, &ltdl),
                crate::emit::stats::count(a, aba),
            );
            use crate::model::robot::ForwardDynamics as Choice;
            let articulated = match src.choice {
                Choice::Auto => ca.cost() < cf.cost(),
                Choice::ArticulatedBody => true,
                Choice::Factorization => false,
            };
            if articulated {
                (
                    aba.clone(),
                    ForwardMethod::ArticulatedBody,
                    Some((ForwardMethod::Factorization, cf)),
                )
            } else {
                (
                    ltdl,
                    ForwardMethod::Factorization,
                    Some((ForwardMethod::ArticulatedBody, ca)),
                )
            }
        }
        None => (ltdl, ForwardMethod::Factorization, None),
    };
    let (forward_dynamics, forward_pivots) = (forward[..n].to_vec(), forward[n..].to_vec());

    let frames = src.frames.iter().map(|f| frame(a, f, n)).collect();
    let mut d = Derivatives {
        dtau_dq,
        dtau_dqd,
        dg_dq,
        mass_matrix_inverse,
        forward_dynamics,
        forward_pivots,
        forward_method,
        forward_alternative,
        pivots: f.pivots.clone(),
        forward_derivatives_composed: false,
        dqdd_dq,
        dqdd_dqd,
        dqdd_dtau,
        inverse_dynamics_jvp,
        frames,
    };
    use crate::model::robot::ForwardDerivatives as How;
    d.forward_derivatives_composed = match src.derivatives_choice {
        How::Program => false,
        How::Composed => true,
        How::Auto => {
            crate::emit::prefetch::reach(a, &d.forward_derivative_outputs()) > COMPOSE_ABOVE
        }
    };
    d
}

/// `J̇` and the acceleration derivatives of one frame.
fn frame(a: &mut Arena, f: &FrameKinematics, n: usize) -> FrameDerivatives {
    let seeds: Vec<(Var, Id)> = (0..n as u32)
        .map(|i| (Var::Q(i), a.var(Var::Qd(i))))
        .collect();
    let mut along = Differentiator::along(seeds);
    let jacobian_dot: Vec<Vec<Id>> = f
        .jacobian
        .iter()
        .map(|row| row.iter().map(|&e| along.diff(a, e)).collect())
        .collect();
    // a = J q̈ + J̇ q̇ (the drift as the derivation wrote it)
    let acc: Vec<Id> = (0..6)
        .map(|r| {
            let mut terms = vec![f.jdot_qd[r]];
            for c in 0..n {
                let x = a.var(Var::Qdd(c as u32));
                terms.push(a.mul2(f.jacobian[r][c], x));
            }
            a.add(terms)
        })
        .collect();
    FrameDerivatives {
        jacobian_dot,
        da_dq: jacobian(a, &acc, Var::Q, n),
        da_dqd: jacobian(a, &acc, Var::Qd, n),
        da_dqdd: f.jacobian.clone(),
    }
}

/// Operation counts of the generated derivative functions, in the order `robodyn show --stats`
/// prints them (no numeric recursion to set beside them: Pinocchio's timings are in the README).
pub fn counts(d: &crate::derivation::Derivation) -> Vec<(String, crate::emit::stats::OpCount)> {
    use crate::emit::stats::count;
    let x = &d.derivatives;
    let a = &d.arena;
    let cat = |ms: &[&Vec<Vec<Id>>]| -> Vec<Id> { ms.iter().flat_map(|m| m.concat()).collect() };
    let idd = count(a, &cat(&[&x.dtau_dq, &x.dtau_dqd]));
    let minv = count(a, &x.mass_matrix_inverse.concat());
    let fd = count(a, &x.forward_outputs());
    let fdd = if x.forward_derivatives_composed {
        // the three functions it calls, and two dense n × n products
        let n = d.robot.dof();
        let products = crate::emit::stats::OpCount {
            mul: 2 * n * n * n,
            add: 2 * n * n * n.saturating_sub(1),
            trig: 0,
            sqrt: 0,
        };
        (
            "forward_dynamics_derivatives [composed]".to_string(),
            idd + minv + fd + products,
        )
    } else {
        (
            "forward_dynamics_derivatives".to_string(),
            count(a, &x.forward_derivative_outputs()),
        )
    };
    let mut out = vec![
        ("inverse_dynamics_derivatives".to_string(), idd),
        ("gravity_derivative".into(), count(a, &x.dg_dq.concat())),
        ("mass_matrix_inverse".into(), minv),
        (
            format!("forward_dynamics [{}]", x.forward_method.short()),
            fd,
        ),
        fdd,
        (
            "inverse_dynamics_jvp".into(),
            count(a, &x.inverse_dynamics_jvp),
        ),
    ];
    if let Some((m, c)) = x.forward_alternative {
        // the formulation measured and not kept
        out.insert(4, (format!("  not kept: [{}]", m.short()), c));
    }
    let j = &d.jets;
    out.push((
        "mass_matrix_dot".into(),
        count(a, &j.mass_matrix_dot.concat()),
    ));
    out.push((
        "mass_matrix_ddot".into(),
        count(a, &j.mass_matrix_ddot.concat()),
    ));
    out.push(("gravity_dot".into(), count(a, &j.gravity_dot)));
    out.push(("gravity_ddot".into(), count(a, &j.gravity_ddot)));
    out.push(("inverse_dynamics_jet".into(), count(a, &j.jet_outputs())));
    if let Some(e) = j.elastic.as_ref().filter(|e| e.unsupported.is_none()) {
        out.push(("elastic_inverse_dynamics".into(), count(a, &e.outputs())));
    }
    for (f, fd) in d.frames.iter().zip(&x.frames) {
        out.push((
            format!("{}_jacobian_dot", f.name),
            count(a, &fd.jacobian_dot.concat()),
        ));
        out.push((
            format!("{}_acceleration_derivatives", f.name),
            count(a, &cat(&[&fd.da_dq, &fd.da_dqd, &fd.da_dqdd])),
        ));
    }
    out
}
