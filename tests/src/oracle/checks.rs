//! Checks of the oracle against itself by routes that share no formula, so that agreement of the
//! generated code with the oracle means something: the projected Newton–Euler forces against
//! Lagrange's equations built from finite differences of the oracle's kinetic and potential
//! energies, the inertia matrix from the energy Hessian against Newton–Euler at rest, and the
//! standard regressor times the standard parameter values against the body-by-body forces. Used
//! on every model file (`tests/oracle_self_check.rs`) and on kinematic trees
//! (`tests/oracle_trees.rs`).
//!
//! Tolerances: the exact routes (energy Hessian, Newton–Euler, regressor) agree to round-off
//! (1e-12 of the size of the terms); the finite-difference routes use fourth-order central
//! differences with h = 1e-3 (truncation ~ h⁴ |f⁽⁵⁾| / 30 ≈ 1e-13 relative, round-off ~ ε/h ≈ 1e-13,
//! both amplified by the sums over coordinates), checked at 1e-8.

use super::Oracle;
use crate::compare::{assert_inertia_close, assert_vector_close};
use crate::finite_difference::derivative;
use crate::sampling::State;
use nalgebra::{DMatrix, DVector};

/// Step of the finite differences.
const H: f64 = 1e-3;

/// The relative errors measured by [`self_check`] (each below its tolerance, or it panics).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SelfCheckErrors {
    /// `M` (energy Hessian) vs Newton–Euler at rest, relative to `sqrt(M_ii M_jj)`.
    pub mass_matrix: f64,
    /// `g` vs the gradient of `U_g` (finite differences), relative to `max |g|`.
    pub gravity: f64,
    /// Newton–Euler vs Lagrange (finite differences), relative to `|M q̈| + |c|`.
    pub lagrange: f64,
    /// `Y_std π_std` vs `τ`, relative to the summed terms.
    pub regressor: f64,
    /// The inertial columns at rest vs `M q̈`, relative to the summed terms.
    pub inertial_regressor: f64,
}

impl SelfCheckErrors {
    /// The worst of each error over two checks.
    pub fn max(self, o: SelfCheckErrors) -> SelfCheckErrors {
        SelfCheckErrors {
            mass_matrix: self.mass_matrix.max(o.mass_matrix),
            gravity: self.gravity.max(o.gravity),
            lagrange: self.lagrange.max(o.lagrange),
            regressor: self.regressor.max(o.regressor),
            inertial_regressor: self.inertial_regressor.max(o.inertial_regressor),
        }
    }
}

fn add(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + t * y).collect()
}

fn inertia_error(got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    let n = want.nrows();
    let mut worst: f64 = 0.0;
    for i in 0..n {
        for j in 0..n {
            let scale = (want[(i, i)].abs() * want[(j, j)].abs())
                .sqrt()
                .max(f64::MIN_POSITIVE);
            worst = worst.max((got[(i, j)] - want[(i, j)]).abs() / scale);
        }
    }
    worst
}

/// Runs every self-check of `oracle` at the state `s` (panics with `context` on a failure) and
/// returns the errors measured.
pub fn self_check(oracle: &Oracle, s: &State, context: &str) -> SelfCheckErrors {
    let n = oracle.dof();
    let ctx = format!(
        "{context}, q = {:?}, qd = {:?}, qdd = {:?}",
        s.q, s.qd, s.qdd
    );
    let zeros = vec![0.0; n];
    let unit = |k: usize| {
        let mut e = zeros.clone();
        e[k] = 1.0;
        e
    };

    // M from the energy Hessian vs Newton–Euler at rest without gravity, column by column
    let m = oracle.mass_matrix(&s.q);
    let mut m_ne = DMatrix::zeros(n, n);
    for k in 0..n {
        m_ne.set_column(k, &oracle.body_forces(&s.q, &zeros, &unit(k), false));
    }
    assert_inertia_close("M (energy) vs Newton-Euler", &m, &m_ne, 1e-12, &ctx);

    // g = ∂U_g/∂q by finite differences
    let g = oracle.gravity(&s.q);
    let grad = DVector::from_iterator(
        n,
        (0..n).map(|k| derivative(|t| oracle.gravity_potential(&add(&s.q, &unit(k), t)), H)),
    );
    let u_scale = g.amax().max(1e-3);
    assert_vector_close("g vs grad U", &g, &grad, u_scale, 1e-8, &ctx);

    // Lagrange: d/dt (M q̇) − ∂T/∂q along q(t) = q + t q̇ + t²/2 q̈, q̇(t) = q̇ + t q̈
    let p_dot = derivative(
        |t| {
            let qt: Vec<f64> = (0..n)
                .map(|i| s.q[i] + t * s.qd[i] + 0.5 * t * t * s.qdd[i])
                .collect();
            let vt = add(&s.qd, &s.qdd, t);
            oracle.mass_matrix(&qt) * DVector::from_column_slice(&vt)
        },
        H,
    );
    let dt_dq = DVector::from_iterator(
        n,
        (0..n).map(|k| derivative(|t| oracle.kinetic_energy(&add(&s.q, &unit(k), t), &s.qd), H)),
    );
    let lagrange = p_dot - dt_dq;
    let ne = oracle.body_forces(&s.q, &s.qd, &s.qdd, false);
    let scale =
        (&m * DVector::from_column_slice(&s.qdd)).amax() + oracle.coriolis(&s.q, &s.qd).amax();
    assert_vector_close(
        "Newton-Euler vs Lagrange",
        &ne,
        &lagrange,
        scale,
        1e-8,
        &ctx,
    );

    // standard regressor · standard values = τ (full) and = M q̈ (inertial columns, at rest)
    let y = oracle.standard_regressor(&s.q, &s.qd, &s.qdd, true);
    let pi = oracle.standard_values();
    let tau = oracle.inverse_dynamics(&s.q, &s.qd, &s.qdd);
    let terms = y
        .component_mul(&DMatrix::from_fn(n, pi.len(), |_, c| pi[c]))
        .abs()
        .column_sum()
        .amax();
    let y_pi = &y * &pi;
    assert_vector_close("Y_std pi_std vs tau", &y_pi, &tau, terms, 1e-12, &ctx);
    let cols = oracle.standard_columns();
    let ym = oracle.standard_regressor(&s.q, &zeros, &s.qdd, false);
    let mut inertial = DVector::zeros(n);
    for (c, col) in cols.iter().enumerate() {
        if col.kind.is_inertial() {
            inertial += ym.column(c) * pi[c];
        }
    }
    let mq = &m * DVector::from_column_slice(&s.qdd);
    let mq_scale = terms.max(mq.amax());
    assert_vector_close("Y_std,M pi vs M qdd", &inertial, &mq, mq_scale, 1e-12, &ctx);
    SelfCheckErrors {
        mass_matrix: inertia_error(&m, &m_ne),
        gravity: (&g - &grad).amax() / u_scale,
        lagrange: (&ne - &lagrange).amax() / scale,
        regressor: (&y_pi - &tau).amax() / terms,
        inertial_regressor: (&inertial - &mq).amax() / mq_scale,
    }
}
