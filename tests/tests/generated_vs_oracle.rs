//! The generated dynamics of every model against the independent oracle, at seeded random
//! parameter draws and states: `M(q)`, `τ = M q̈ + c + g + τ_j`, `g(q)`, `c(q, q̇)`,
//! `C(q, q̇) q̇ = c`, `τ_j(q, q̇)`, and forward dynamics (backward error of the solve).
//!
//! Both sides are exact formulas evaluated in floating point, so they agree to round-off: the
//! tolerance 1e-10 leaves a margin of about 10³ over the observed differences (≲ 1e-13); each
//! vector is compared in the max norm relative to the size of the terms summed (max norms of
//! `M q̈`, `c`, `g`, `τ_j`), the inertia matrix entry-wise relative to `sqrt(M_ii M_jj)`.

use nalgebra::DVector;
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{assert_inertia_close, assert_vector_close, dmat, dvec, svec};
use robodyn_tests::oracle::{Oracle, load_robot};
use robodyn_tests::sampling::{draw_parameters, draw_state, rng, seed_for};

const TOL: f64 = 1e-10;
const TRIALS: usize = 12;

fn check<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(seed_for(R::NAME, 0x5eed));
    for trial in 0..TRIALS {
        let values = draw_parameters(&robot, &mut rng);
        let oracle = Oracle::new(&robot, &values);
        let generated = R::from_values(&values);
        let s = draw_state(&robot, &mut rng);
        let (q, qd, qdd) = (svec::<N>(&s.q), svec::<N>(&s.qd), svec::<N>(&s.qdd));
        let ctx = format!(
            "model {}, trial {trial}\n  params = {values:?}\n  q = {:?}\n  qd = {:?}\n  qdd = {:?}",
            R::NAME,
            s.q,
            s.qd,
            s.qdd
        );

        let m = oracle.mass_matrix(&s.q);
        assert_inertia_close("M", &dmat(&generated.mass_matrix(&q)), &m, TOL, &ctx);

        let g = oracle.gravity(&s.q);
        let c = oracle.coriolis(&s.q, &s.qd);
        let jf = oracle.joint_forces(&s.q, &s.qd);
        let mq = &m * DVector::from_column_slice(&s.qdd);
        let scale = mq.amax() + c.amax() + g.amax() + jf.amax() + f64::MIN_POSITIVE;
        let tau = oracle.inverse_dynamics(&s.q, &s.qd, &s.qdd);
        assert_vector_close(
            "tau",
            &dvec(&generated.inverse_dynamics(&q, &qd, &qdd)),
            &tau,
            scale,
            TOL,
            &ctx,
        );
        assert_vector_close("g", &dvec(&generated.gravity(&q)), &g, scale, TOL, &ctx);
        assert_vector_close(
            "c",
            &dvec(&generated.coriolis(&q, &qd)),
            &c,
            scale,
            TOL,
            &ctx,
        );
        let cq = generated.coriolis_matrix(&q, &qd) * qd;
        assert_vector_close("C(q, qd) qd", &dvec(&cq), &c, scale, TOL, &ctx);
        assert_vector_close(
            "joint forces",
            &dvec(&generated.joint_forces(&q, &qd)),
            &jf,
            scale,
            TOL,
            &ctx,
        );

        // forward dynamics with the oracle's τ: backward error M (q̈_fd − q̈) at round-off
        let tau_s = svec::<N>(tau.as_slice());
        match generated.forward_dynamics(&q, &qd, &tau_s) {
            Ok(a) => {
                let residual = &m * (dvec(&a) - DVector::from_column_slice(&s.qdd));
                assert_vector_close(
                    "M (forward(tau) - qdd)",
                    &residual,
                    &DVector::zeros(N),
                    scale,
                    TOL,
                    &ctx,
                );
            }
            Err(e) => panic!("forward dynamics failed: {e}\n  {ctx}"),
        }
    }
    // non-finite input is an error naming the component, not a NaN result
    let generated = R::from_values(&draw_parameters(&robot, &mut rng));
    let mut q = nalgebra::SVector::<f64, N>::zeros();
    q[N - 1] = f64::NAN;
    let z = nalgebra::SVector::<f64, N>::zeros();
    match generated.forward_dynamics(&q, &z, &z) {
        Err(robodyn::model::DynamicsError::NonFinite {
            input: "q", index, ..
        }) => assert_eq!(index, N - 1),
        other => panic!("{}: forward dynamics with NaN q gave {other:?}", R::NAME),
    }
}

macro_rules! instantiate {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                robodyn_tests::known::run_check(stringify!($name), "generated_vs_oracle", check::<$ty, $n, $p, $pm>);
            }
        )*
    };
}

robodyn_tests::for_each_model!(instantiate);
