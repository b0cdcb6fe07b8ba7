//! Checks of the oracle against itself by routes that share no formula, so that agreement of the
//! generated code with the oracle means something: the projected Newton–Euler forces against
//! Lagrange's equations built from finite differences of the oracle's kinetic and potential
//! energies, the inertia matrix from the energy Hessian against Newton–Euler at rest, and the
//! standard regressor times the standard parameter values against the body-by-body forces.
//!
//! Tolerances: the exact routes (energy Hessian, Newton–Euler, regressor) agree to round-off
//! (1e-12 of the size of the terms); the finite-difference routes use fourth-order central
//! differences with h = 1e-3 (truncation ~ h⁴ |f⁽⁵⁾| / 30 ≈ 1e-13 relative, round-off ~ ε/h ≈ 1e-13,
//! both amplified by the sums over coordinates), checked at 1e-8.

use nalgebra::{DMatrix, DVector};
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{assert_inertia_close, assert_vector_close};
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::oracle::{Oracle, load_robot};
use robodyn_tests::sampling::{draw_parameters, draw_state, rng};

const H: f64 = 1e-3;

fn add(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + t * y).collect()
}

fn self_check(file: &str, seed: u64) {
    let robot = load_robot(file);
    let mut rng = rng(seed);
    for trial in 0..6 {
        let values = draw_parameters(&robot, &mut rng);
        let oracle = Oracle::new(&robot, &values);
        let s = draw_state(&robot, &mut rng);
        let n = oracle.dof();
        let ctx = format!(
            "model {}, trial {trial}, q = {:?}, qd = {:?}, qdd = {:?}",
            robot.name, s.q, s.qd, s.qdd
        );
        let zeros = vec![0.0; n];

        // M from the energy Hessian vs Newton–Euler at rest without gravity, column by column
        let m = oracle.mass_matrix(&s.q);
        let mut m_ne = DMatrix::zeros(n, n);
        for k in 0..n {
            let mut e = zeros.clone();
            e[k] = 1.0;
            m_ne.set_column(k, &oracle.body_forces(&s.q, &zeros, &e, false));
        }
        assert_inertia_close("M (energy) vs Newton-Euler", &m, &m_ne, 1e-12, &ctx);

        // g = ∂U_g/∂q by finite differences
        let g = oracle.gravity(&s.q);
        let grad = DVector::from_iterator(
            n,
            (0..n).map(|k| {
                let mut e = zeros.clone();
                e[k] = 1.0;
                derivative(|t| oracle.gravity_potential(&add(&s.q, &e, t)), H)
            }),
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
            (0..n).map(|k| {
                let mut e = zeros.clone();
                e[k] = 1.0;
                derivative(|t| oracle.kinetic_energy(&add(&s.q, &e, t), &s.qd), H)
            }),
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
        assert_vector_close("Y_std pi_std vs tau", &(&y * &pi), &tau, terms, 1e-12, &ctx);
        let cols = oracle.standard_columns();
        let ym = oracle.standard_regressor(&s.q, &zeros, &s.qdd, false);
        let mut inertial = DVector::zeros(n);
        for (c, col) in cols.iter().enumerate() {
            if col.kind.is_inertial() {
                inertial += ym.column(c) * pi[c];
            }
        }
        let mq = &m * DVector::from_column_slice(&s.qdd);
        assert_vector_close(
            "Y_std,M pi vs M qdd",
            &inertial,
            &mq,
            terms.max(mq.amax()),
            1e-12,
            &ctx,
        );
    }
}

macro_rules! self_checks {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                let seed = stringify!($name).bytes().map(u64::from).sum::<u64>();
                self_check(<$ty as GeneratedModel<$n, $p, $pm>>::MODEL_FILE, seed);
            }
        )*
    };
}

robodyn_tests::for_each_model!(self_checks);
