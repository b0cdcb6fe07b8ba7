//! The generated derivatives of every model against independent routes, at random physical
//! parameters and states (rates kept at least 0.1 away from zero, so that Coulomb friction's
//! sign does not switch inside a difference stencil):
//! - `∂τ/∂q`, `∂τ/∂q̇`, `∂g/∂q`, `J̇`, the frame-acceleration derivatives and `∂q̈/∂(q, q̇)` against
//!   fourth-order central differences of the generated values (h = 1e-4 relative to the
//!   coordinate's range: truncation ≈ h⁴, round-off ≈ ε/h ≈ 1e-12), at 1e-7 of the scale;
//! - `M⁻¹ M = I`; the generated forward dynamics against the generic Cholesky solve of the same
//!   equations and against the inverse dynamics (`τ(q, q̇, FD(q, q̇, τ)) = τ`);
//! - the identity `∂q̈/∂(q, q̇) = −M⁻¹ ∂τ/∂(q, q̇)` at `q̈ = FD`, `∂q̈/∂τ = M⁻¹`;
//! - the JVP against `∂τ/∂q dq + ∂τ/∂q̇ dq̇ + M dq̈` (the Jacobians of the generated code) and
//!   against a difference along the direction;
//! - `J̇ q̇` against the generated drift `J̇q̇` (an O(n) recursion derived separately);
//! - non-finite inputs and an indefinite inertia matrix give errors.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use robodyn::model::DynamicsError;
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{assert_components_close, assert_entries_close, dmat, dvec, svec};
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::oracle::load_robot;
use robodyn_tests::sampling::{State, draw_parameters, draw_state, rng, seed_for};

const H: f64 = 1e-4;

/// Jacobian of `f` at `x` by columns of central differences.
fn fd_jacobian<const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> DVector<f64>,
    x: &SVector<f64, N>,
) -> DMatrix<f64> {
    let cols: Vec<DVector<f64>> = (0..N)
        .map(|j| {
            let mut e = SVector::<f64, N>::zeros();
            e[j] = 1.0;
            derivative(|t| f(&(x + e * t)), H)
        })
        .collect();
    DMatrix::from_columns(&cols)
}

fn state<const N: usize>(s: &State) -> [SVector<f64, N>; 3] {
    let mut qd = svec::<N>(&s.qd);
    for v in qd.iter_mut() {
        if v.abs() < 0.1 {
            *v = if *v < 0.0 { -0.1 } else { 0.1 };
        }
    }
    [svec::<N>(&s.q), qd, svec::<N>(&s.qdd)]
}

fn check<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(seed_for(R::NAME, 0xd1f));
    for trial in 0..4 {
        let r = R::from_values(&draw_parameters(&robot, &mut rng));
        let [q, qd, qdd] = state::<N>(&draw_state(&robot, &mut rng));
        let at = format!("{} trial {trial}, q = {q:?}, qd = {qd:?}", R::NAME);

        // ∂τ/∂q, ∂τ/∂q̇, ∂g/∂q
        let (dq, dqd) = r.inverse_dynamics_derivatives(&q, &qd, &qdd);
        let tau_q = fd_jacobian(|x| dvec(&r.inverse_dynamics(x, &qd, &qdd)), &q);
        let tau_qd = fd_jacobian(|x| dvec(&r.inverse_dynamics(&q, x, &qdd)), &qd);
        assert_entries_close(&dmat(&dq), &tau_q, 1e-7, &format!("dtau/dq, {at}"));
        assert_entries_close(&dmat(&dqd), &tau_qd, 1e-7, &format!("dtau/dqd, {at}"));
        let g_q = fd_jacobian(|x| dvec(&r.gravity(x)), &q);
        assert_entries_close(
            &dmat(&r.gravity_derivative(&q)),
            &g_q,
            1e-7,
            &format!("dg/dq, {at}"),
        );

        // M⁻¹
        let m = r.mass_matrix(&q);
        let minv = r.mass_matrix_inverse(&q);
        let cond = m.amax() * minv.amax() * N as f64;
        let id = m * minv - SMatrix::<f64, N, N>::identity();
        assert!(
            id.amax() <= 1e-13 * cond,
            "M Minv - I = {:e}, {at}",
            id.amax()
        );

        // forward dynamics
        let tau = r.inverse_dynamics(&q, &qd, &qdd);
        let fd = r
            .forward_dynamics(&q, &qd, &tau)
            .expect("positive definite");
        let rhs = tau - r.coriolis(&q, &qd) - r.gravity(&q) - r.joint_forces(&q, &qd);
        let generic = robodyn::model::solve_forward(m, rhs).expect("positive definite");
        assert_components_close(
            &dvec(&fd),
            &dvec(&generic),
            1e-11 * cond,
            &format!("FD vs Cholesky, {at}"),
        );
        assert_components_close(
            &dvec(&fd),
            &dvec(&qdd),
            1e-11 * cond,
            &format!("FD(ID(qdd)), {at}"),
        );

        // forward dynamics derivatives
        let (aq, aqd, atau) = r
            .forward_dynamics_derivatives(&q, &qd, &tau)
            .expect("positive definite");
        let fwd = |x: &SVector<f64, N>, v: &SVector<f64, N>| {
            dvec(&r.forward_dynamics(x, v, &tau).expect("positive definite"))
        };
        assert_entries_close(
            &dmat(&aq),
            &fd_jacobian(|x| fwd(x, &qd), &q),
            1e-7,
            &format!("dqdd/dq, {at}"),
        );
        assert_entries_close(
            &dmat(&aqd),
            &fd_jacobian(|v| fwd(&q, v), &qd),
            1e-7,
            &format!("dqdd/dqd, {at}"),
        );
        assert_entries_close(
            &dmat(&atau),
            &dmat(&minv),
            1e-12 * cond,
            &format!("dqdd/dtau, {at}"),
        );
        let (dq_fd, dqd_fd) = r.inverse_dynamics_derivatives(&q, &qd, &fd);
        assert_entries_close(
            &dmat(&aq),
            &dmat(&(-minv * dq_fd)),
            1e-11 * cond,
            &format!("-Minv dtau/dq, {at}"),
        );
        assert_entries_close(
            &dmat(&aqd),
            &dmat(&(-minv * dqd_fd)),
            1e-11 * cond,
            &format!("-Minv dtau/dqd, {at}"),
        );

        // JVP
        let [d1, d2, d3] = state::<N>(&draw_state(&robot, &mut rng));
        let jvp = r.inverse_dynamics_jvp(&q, &qd, &qdd, &d1, &d2, &d3);
        let lin = dq * d1 + dqd * d2 + m * d3;
        assert_components_close(
            &dvec(&jvp),
            &dvec(&lin),
            1e-12,
            &format!("jvp vs Jacobians, {at}"),
        );
        let along = derivative(
            |t| dvec(&r.inverse_dynamics(&(q + d1 * t), &(qd + d2 * t), &(qdd + d3 * t))),
            H,
        );
        assert_components_close(
            &dvec(&jvp),
            &along,
            1e-7,
            &format!("jvp vs differences, {at}"),
        );

        // frames
        for &f in R::FRAMES {
            let jd = r.jacobian_dot(f, &q, &qd);
            let j_t = derivative(|t| dmat(&r.jacobian(f, &(q + qd * t))), H);
            assert_entries_close(&dmat(&jd), &j_t, 1e-7, &format!("Jdot, {at}"));
            let drift = r.jacobian_dot_qdot(f, &q, &qd);
            assert_components_close(
                &dvec(&(jd * qd)),
                &dvec(&drift),
                1e-12,
                &format!("Jdot qd, {at}"),
            );
            let acc = |x: &SVector<f64, N>, v: &SVector<f64, N>, w: &SVector<f64, N>| {
                dvec(&(r.jacobian(f, x) * w + r.jacobian_dot_qdot(f, x, v)))
            };
            let (a_q, a_qd, a_qdd) = r.acceleration_derivatives(f, &q, &qd, &qdd);
            assert_entries_close(
                &dmat(&a_q),
                &fd_jacobian(|x| acc(x, &qd, &qdd), &q),
                1e-7,
                &format!("da/dq, {at}"),
            );
            assert_entries_close(
                &dmat(&a_qd),
                &fd_jacobian(|v| acc(&q, v, &qdd), &qd),
                1e-7,
                &format!("da/dqd, {at}"),
            );
            assert_entries_close(
                &dmat(&a_qdd),
                &dmat(&r.jacobian(f, &q)),
                0.0,
                &format!("da/dqdd, {at}"),
            );
        }
    }

    // errors
    let r = R::from_values(&draw_parameters(&robot, &mut rng));
    let [q, qd, _] = state::<N>(&draw_state(&robot, &mut rng));
    let mut bad = qd;
    bad[N - 1] = f64::NAN;
    match r.forward_dynamics_derivatives(&q, &bad, &SVector::zeros()) {
        Err(DynamicsError::NonFinite {
            input: "qd", index, ..
        }) => assert_eq!(index, N - 1),
        other => panic!("{}: NaN velocity gave {other:?}", R::NAME),
    }
    match r.forward_dynamics(&q, &qd, &bad) {
        Err(DynamicsError::NonFinite { input: "tau", .. }) => {}
        other => panic!("{}: NaN torque gave {other:?}", R::NAME),
    }
}

/// Negative link masses and inertias make `M` indefinite: the generated forward dynamics refuses
/// (a pivot of its factorization is not positive) instead of returning numbers.
#[test]
fn an_indefinite_inertia_matrix_is_refused() {
    use robodyn_tests::planar_4r::{Params, Planar4r};
    let mut p = Params::default();
    p.m1 = -p.m1.abs() - 50.0;
    p.m2 = -p.m2.abs() - 50.0;
    p.I1 = -10.0;
    p.I2 = -10.0;
    let r = Planar4r::new(p);
    let q = SVector::<f64, 4>::new(0.1, 0.2, 0.3, 0.4);
    let z = SVector::<f64, 4>::zeros();
    assert!(
        r.mass_matrix(&q).cholesky().is_none(),
        "the test needs an indefinite M"
    );
    assert_eq!(
        r.forward_dynamics(&q, &z, &z),
        Err(DynamicsError::NotPositiveDefinite)
    );
    assert!(matches!(
        r.forward_dynamics_derivatives(&q, &z, &z),
        Err(DynamicsError::NotPositiveDefinite)
    ));
}

macro_rules! instantiate {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        mod derivatives {
            use super::*;
            $( #[test] fn $name() { check::<$ty, $n, $p, $pm>(); } )*
        }
    };
}

robodyn_tests::for_each_model!(instantiate);
