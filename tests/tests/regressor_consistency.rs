//! The generated linear parametrizations against the generated dynamics and the oracle:
//! `Y(q, q̇, q̈) a = τ`, `Y_M(q, q̈) a_M = M(q) q̈`, and that `Y` and `Y_M` depend on the
//! kinematics only: with the regressor of one parameter draw and the coefficients of another
//! draw that shares the kinematic symbols (geometry, gravity, gear ratios) but redraws every
//! dynamic parameter, the product is the oracle's τ (respectively `M q̈`) of the second draw.
//!
//! Tolerance 1e-10 of the size of the summed terms `max_i Σ_j |Y_ij a_j|` (exact formulas on
//! both sides; observed differences are round-off, ≲ 1e-13).

use nalgebra::DVector;
use robodyn::model::{InertialRegressor, MassMatrix, Regressor};
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{assert_vector_close, dmat, dvec, svec};
use robodyn_tests::oracle::{Oracle, load_robot};
use robodyn_tests::sampling::{
    draw_parameters, draw_parameters_keeping, draw_state, kinematic_symbols, rng, seed_for,
};

const TOL: f64 = 1e-10;

fn term_scale(y: &nalgebra::DMatrix<f64>, a: &DVector<f64>) -> f64 {
    let mut s: f64 = 0.0;
    for i in 0..y.nrows() {
        s = s.max((0..y.ncols()).map(|j| (y[(i, j)] * a[j]).abs()).sum());
    }
    s + f64::MIN_POSITIVE
}

fn check<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let robot = load_robot(R::MODEL_FILE);
    let kinematic = kinematic_symbols(&robot);
    let mut rng = rng(seed_for(R::NAME, 0xa11ce));
    for trial in 0..10 {
        let v1 = draw_parameters(&robot, &mut rng);
        let v2 = draw_parameters_keeping(&robot, &mut rng, Some((&kinematic, &v1)));
        let (r1, r2) = (R::from_values(&v1), R::from_values(&v2));
        let s = draw_state(&robot, &mut rng);
        let (q, qd, qdd) = (svec::<N>(&s.q), svec::<N>(&s.qd), svec::<N>(&s.qdd));
        let ctx = format!(
            "model {}, trial {trial}, q = {:?}, qd = {:?}, qdd = {:?}",
            R::NAME,
            s.q,
            s.qd,
            s.qdd
        );

        // Y a = τ with the generated τ of the same robot
        let y = dmat(&r1.regressor(&q, &qd, &qdd));
        let a1 = dvec(&r1.coefficients());
        let tau1 = dvec(&r1.inverse_dynamics(&q, &qd, &qdd));
        assert_vector_close(
            "Y a vs tau",
            &(&y * &a1),
            &tau1,
            term_scale(&y, &a1),
            TOL,
            &ctx,
        );

        // Y_M a_M = M q̈
        let ym = dmat(&r1.inertial_regressor(&q, &qdd));
        let am1 = dvec(&r1.inertial_coefficients());
        let mq1 = dmat(&r1.mass_matrix(&q)) * DVector::from_column_slice(&s.qdd);
        assert_vector_close(
            "Y_M a_M vs M qdd",
            &(&ym * &am1),
            &mq1,
            term_scale(&ym, &am1),
            TOL,
            &ctx,
        );

        // the regressors do not depend on the dynamic parameters: Y(draw 1) a(draw 2) = τ(draw 2)
        let o2 = Oracle::new(&robot, &v2);
        let a2 = dvec(&r2.coefficients());
        let tau2 = o2.inverse_dynamics(&s.q, &s.qd, &s.qdd);
        let ctx2 = format!("{ctx}\n  draw 1 = {v1:?}\n  draw 2 = {v2:?}");
        assert_vector_close(
            "Y(draw 1) a(draw 2) vs oracle tau(draw 2)",
            &(&y * &a2),
            &tau2,
            term_scale(&y, &a2),
            TOL,
            &ctx2,
        );
        let am2 = dvec(&r2.inertial_coefficients());
        let mq2 = o2.mass_matrix(&s.q) * DVector::from_column_slice(&s.qdd);
        assert_vector_close(
            "Y_M(draw 1) a_M(draw 2) vs oracle M qdd(draw 2)",
            &(&ym * &am2),
            &mq2,
            term_scale(&ym, &am2),
            TOL,
            &ctx2,
        );
    }
    // names match the sizes
    assert_eq!(<R as Regressor<N, P>>::COEFFICIENTS.len(), P);
    assert_eq!(
        <R as InertialRegressor<N, PM>>::INERTIAL_COEFFICIENTS.len(),
        PM
    );
    assert_eq!(
        <R as MassMatrix<N>>::COORDINATES.to_vec(),
        robot.coordinate_names()
    );
}

macro_rules! instantiate {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                robodyn_tests::known::run_check(stringify!($name), "regressor_consistency", check::<$ty, $n, $p, $pm>);
            }
        )*
    };
}

robodyn_tests::for_each_model!(instantiate);
