//! The generated dynamics of the URDF-imported arms against Pinocchio 4.1 (fixtures in
//! `tests/fixtures/pinocchio/`, see the README there): at the 20 recorded states, `M` (crba),
//! `τ` (rnea) and `g` (generalized gravity) agree to 1e-9 relative to the Frobenius/Euclidean
//! norm of Pinocchio's value. The same comparison is made for the oracle, and the oracle's
//! standard-regressor rank over all 10 parameters per body is compared with Pinocchio's rank
//! (same definition: 80 states, columns below 1e-9 of the largest dropped, 1e-4 relative).
//!
//! Frame quantities (`J`, `J̇ q̇`, tool pose) are not checked here yet.

use nalgebra::{DMatrix, DVector};
use robodyn::model::MassMatrix;
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{dmat, dvec, svec};
use robodyn_tests::oracle::{Oracle, load_robot};
use robodyn_tests::rank::{numerical_rank, stack};
use robodyn_tests::sampling::{draw_state, rng};
mod common;

use common::{matrix, pinocchio_fixture, vector};

const TOL: f64 = 1e-9;

fn rel(got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    (got - want).norm() / want.norm()
}

fn check<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let fx = pinocchio_fixture(R::NAME);
    let robot = load_robot(R::MODEL_FILE);
    assert!(
        robot.symbols.is_empty(),
        "{}: fixture models are numeric",
        R::NAME
    );
    let names: Vec<String> = fx["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|v| v.as_str().expect("name").to_string())
        .collect();
    assert_eq!(
        <R as MassMatrix<N>>::COORDINATES.to_vec(),
        names,
        "{}: coordinate order",
        R::NAME
    );
    let gravity = vector(&fx["gravity"]);
    let oracle = Oracle::new(&robot, &[]);
    assert!(
        (DVector::from_column_slice(oracle.model.gravity.as_slice()) - &gravity).amax() < 1e-12
    );
    let generated = R::from_values(&[]);
    let states = fx["states"].as_array().expect("states");
    assert_eq!(states.len(), 20);
    let mut worst = [0.0f64; 6];
    for (k, st) in states.iter().enumerate() {
        let (q, qd, qdd) = (vector(&st["q"]), vector(&st["qd"]), vector(&st["qdd"]));
        let (m_pin, tau_pin, g_pin) = (matrix(&st["M"]), vector(&st["tau"]), vector(&st["g"]));
        let (qs, qds, qdds) = (
            svec::<N>(q.as_slice()),
            svec::<N>(qd.as_slice()),
            svec::<N>(qdd.as_slice()),
        );
        let ctx = format!("{} state {k}: q = {}", R::NAME, q.transpose());
        let col = |v: DVector<f64>| DMatrix::from_column_slice(v.len(), 1, v.as_slice());
        let errs = [
            rel(&dmat(&generated.mass_matrix(&qs)), &m_pin),
            rel(
                &col(dvec(&generated.inverse_dynamics(&qs, &qds, &qdds))),
                &col(tau_pin.clone()),
            ),
            rel(&col(dvec(&generated.gravity(&qs))), &col(g_pin.clone())),
            rel(&oracle.mass_matrix(q.as_slice()), &m_pin),
            rel(
                &col(oracle.inverse_dynamics(q.as_slice(), qd.as_slice(), qdd.as_slice())),
                &col(tau_pin),
            ),
            rel(&col(oracle.gravity(q.as_slice())), &col(g_pin)),
        ];
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
        let labels = [
            "generated M",
            "generated tau",
            "generated g",
            "oracle M",
            "oracle tau",
            "oracle g",
        ];
        for (l, e) in labels.iter().zip(errs) {
            assert!(
                e <= TOL,
                "{l} vs Pinocchio: relative error {e:.3e} > {TOL:.0e}\n  {ctx}"
            );
        }
    }
    eprintln!(
        "{}: worst relative error vs Pinocchio: generated M {:.1e} tau {:.1e} g {:.1e}; oracle M {:.1e} tau {:.1e} g {:.1e}",
        R::NAME,
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4],
        worst[5]
    );

    // the oracle's standard-regressor rank (all 10 columns per body) equals Pinocchio's
    let rr = &fx["regressor_rank"];
    let mut rng = rng(0x919);
    for (key, with_gravity) in [("gravity_on", true), ("gravity_off", false)] {
        let blocks: Vec<DMatrix<f64>> = (0..80)
            .map(|_| {
                let s = draw_state(&robot, &mut rng);
                oracle.standard_regressor(&s.q, &s.qd, &s.qdd, with_gravity)
            })
            .collect();
        let report = numerical_rank(&stack(&blocks), 1e-9, 1e-4);
        let want = rr[key]["rank"].as_u64().expect("rank") as usize;
        let nonzero = rr[key]["nonzero_columns"].as_u64().expect("nonzero") as usize;
        eprintln!(
            "{} {key}: oracle rank {} ({} non-zero columns, smallest counted {:.2e}, largest dropped {:.2e}); Pinocchio {want} ({nonzero})",
            R::NAME,
            report.rank,
            report.kept_columns.len(),
            report.smallest_counted(),
            report.largest_dropped()
        );
        assert_eq!(
            report.rank,
            want,
            "{} {key}: standard-regressor rank",
            R::NAME
        );
        assert_eq!(
            report.kept_columns.len(),
            nonzero,
            "{} {key}: non-zero columns",
            R::NAME
        );
    }
}

#[test]
fn panda() {
    check::<
        robodyn_tests::panda::Panda,
        7,
        { robodyn_tests::panda::P },
        { robodyn_tests::panda::P_INERTIAL },
    >();
}

#[test]
fn ur5() {
    check::<
        robodyn_tests::ur5::Ur5,
        6,
        { robodyn_tests::ur5::P },
        { robodyn_tests::ur5::P_INERTIAL },
    >();
}

#[test]
fn xarm7() {
    check::<
        robodyn_tests::xarm7::Xarm7,
        7,
        { robodyn_tests::xarm7::P },
        { robodyn_tests::xarm7::P_INERTIAL },
    >();
}

#[test]
fn kinova_j2s6s200() {
    use robodyn_tests::kinova_j2s6s200 as k;
    check::<k::KinovaJ2s6s200, 6, { k::P }, { k::P_INERTIAL }>();
}
