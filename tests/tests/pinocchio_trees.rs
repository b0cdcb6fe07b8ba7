//! The generated dynamics and kinematics of kinematic trees against Pinocchio 4.1 (fixtures in
//! `tests/fixtures/pinocchio/trees/`, written by `make_tree_fixtures.py`): the Allegro hand (four
//! fingers on a fixed palm) and the Panda with both fingers free (a chain ending in a branch),
//! both imported from the same URDFs with `robodyn import` (whole tree, no `--tip`).
//!
//! At every recorded state: `M` (crba), `τ` (rnea), `g`, `c` (non-linear effects minus gravity), `C` (computeCoriolisMatrix),
//! the forward dynamics of a random torque (aba), at the first five states the partial
//! derivatives (computeRNEADerivatives, computeABADerivatives with its `M⁻¹`), and for every frame of the fixture (the moving
//! leaf links) its pose, Jacobian (LOCAL_WORLD_ALIGNED) and classical drift `J̇ q̇`, each to 1e-9
//! relative to the norm of Pinocchio's value. Coordinates and frames are matched by name (URDF
//! names turned into identifiers as the importer does), never by position, and the coordinate
//! order is checked to be Pinocchio's. The oracle's standard-regressor rank equals Pinocchio's.
//! Also: `M_ij` is exactly zero whenever neither joint is an ancestor of the other.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use robodyn::model::{DynamicsDerivatives, Kinematics, MassMatrix};
use robodyn_codegen::model::urdf::names::identifier;
use robodyn_tests::compare::{dmat, dvec};
use robodyn_tests::oracle::{Oracle, load_robot};
use robodyn_tests::rank::{numerical_rank, stack};
use robodyn_tests::sampling::{draw_state, rng};

mod common;
use common::{joint_identifiers, matrix, pinocchio_fixture, vector};

const TOL: f64 = 1e-9;

fn rel(got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    (got - want).norm() / want.norm().max(1e-300)
}

fn col(v: DVector<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(v.len(), 1, v.as_slice())
}

/// Compares a generated tree with its fixture; `frame` maps a fixture frame name to the
/// generated frame (None: not generated, which fails the test).
fn check<R, const N: usize>(
    model: &R,
    model_file: &str,
    key: &str,
    frame: impl Fn(&str) -> Option<R::Frame>,
) where
    R: DynamicsDerivatives<N> + Kinematics<N>,
{
    let fx = pinocchio_fixture(&format!("trees/{key}"));
    let names = joint_identifiers(&fx);
    assert_eq!(
        <R as MassMatrix<N>>::COORDINATES.to_vec(),
        names,
        "{key}: coordinates in Pinocchio's order"
    );
    let robot = load_robot(model_file);
    let states = fx["states"].as_array().expect("states");
    assert!(states.len() >= 10);
    let frames: Vec<&str> = fx["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| f["name"].as_str().expect("frame name"))
        .collect();
    let mut worst = std::collections::BTreeMap::<String, f64>::new();
    let mut note = |what: String, e: f64, ctx: &str| {
        assert!(
            e <= TOL,
            "{key} {what}: relative error {e:.3e} > {TOL:.0e} at {ctx}"
        );
        let w = worst.entry(what).or_insert(0.0);
        *w = w.max(e);
    };
    for (k, st) in states.iter().enumerate() {
        let q = SVector::<f64, N>::from_column_slice(vector(&st["q"]).as_slice());
        let v = SVector::<f64, N>::from_column_slice(vector(&st["v"]).as_slice());
        let a = SVector::<f64, N>::from_column_slice(vector(&st["a"]).as_slice());
        let tau_r = SVector::<f64, N>::from_column_slice(vector(&st["tau_random"]).as_slice());
        let ctx = format!("state {k}");
        let m = model.mass_matrix(&q);
        note("M".into(), rel(&dmat(&m), &matrix(&st["M"])), &ctx);
        let tau = model.inverse_dynamics(&q, &v, &a);
        note(
            "tau".into(),
            rel(&col(dvec(&tau)), &col(vector(&st["tau"]))),
            &ctx,
        );
        note(
            "g".into(),
            rel(&col(dvec(&model.gravity(&q))), &col(vector(&st["g"]))),
            &ctx,
        );
        note(
            "c".into(),
            rel(&col(dvec(&model.coriolis(&q, &v))), &col(vector(&st["c"]))),
            &ctx,
        );
        note(
            "C".into(),
            rel(&dmat(&model.coriolis_matrix(&q, &v)), &matrix(&st["C"])),
            &ctx,
        );
        let qdd = model
            .forward_dynamics(&q, &v, &tau_r)
            .expect("M positive definite");
        note(
            "forward dynamics".into(),
            rel(&col(dvec(&qdd)), &col(vector(&st["qdd_forward"]))),
            &ctx,
        );
        if let Some(dx) = st.get("derivatives") {
            let (dq, dv) = model.inverse_dynamics_derivatives(&q, &v, &a);
            note(
                "dtau_dq".into(),
                rel(&dmat(&dq), &matrix(&dx["dtau_dq"])),
                &ctx,
            );
            note(
                "dtau_dv".into(),
                rel(&dmat(&dv), &matrix(&dx["dtau_dv"])),
                &ctx,
            );
            let (aq, av, minv) = model
                .forward_dynamics_derivatives(&q, &v, &tau_r)
                .expect("M positive definite");
            note(
                "ddq_dq".into(),
                rel(&dmat(&aq), &matrix(&dx["ddq_dq"])),
                &ctx,
            );
            note(
                "ddq_dv".into(),
                rel(&dmat(&av), &matrix(&dx["ddq_dv"])),
                &ctx,
            );
            note(
                "ddq_dtau".into(),
                rel(&dmat(&minv), &matrix(&dx["Minv"])),
                &ctx,
            );
            note(
                "Minv".into(),
                rel(&dmat(&model.mass_matrix_inverse(&q)), &matrix(&dx["Minv"])),
                &ctx,
            );
        }
        // structural zeros: neither joint an ancestor of the other
        for i in 0..N {
            for j in 0..N {
                if !robot.supports(i, j) && !robot.supports(j, i) {
                    assert_eq!(m[(i, j)], 0.0, "{key}: M[{i}][{j}] on two branches");
                }
            }
        }
        for name in &frames {
            let f = frame(name).unwrap_or_else(|| panic!("{key}: no generated frame for {name}"));
            let want = &st["frames"][*name];
            let pose = model.pose(f, &q);
            let p = DMatrix::from_column_slice(3, 1, pose.position.as_slice());
            note(
                format!("{name} position"),
                rel(&p, &col(vector(&want["position"]))),
                &ctx,
            );
            let r = DMatrix::from_column_slice(3, 3, pose.rotation.as_slice());
            note(
                format!("{name} rotation"),
                rel(&r, &matrix(&want["rotation"])),
                &ctx,
            );
            let jac: SMatrix<f64, 6, N> = model.jacobian(f, &q);
            note(
                format!("{name} J"),
                rel(&dmat(&jac), &matrix(&want["J"])),
                &ctx,
            );
            let jd = model.jacobian_dot_qdot(f, &q, &v);
            note(
                format!("{name} Jdot v"),
                rel(&col(dvec(&jd)), &col(vector(&want["Jdot_v"]))),
                &ctx,
            );
        }
    }
    eprintln!("{key}: worst relative errors against Pinocchio: {worst:?}");
    for what in ["dtau_dq", "dtau_dv", "ddq_dq", "ddq_dv", "ddq_dtau", "Minv"] {
        assert!(worst.contains_key(what), "{key}: {what} checked");
    }

    // the oracle's standard-regressor rank (10 columns per body) equals Pinocchio's
    let oracle = Oracle::new(&robot, &[]);
    let rr = &fx["regressor_rank"];
    let mut r = rng(0x7ee);
    for (which, gravity) in [("gravity_on", true), ("gravity_off", false)] {
        let blocks: Vec<DMatrix<f64>> = (0..80)
            .map(|_| {
                let s = draw_state(&robot, &mut r);
                oracle.standard_regressor(&s.q, &s.qd, &s.qdd, gravity)
            })
            .collect();
        let report = numerical_rank(&stack(&blocks), 1e-9, 1e-4);
        let want = rr[which]["rank"].as_u64().expect("rank") as usize;
        assert_eq!(report.rank, want, "{key} {which}: standard-regressor rank");
    }
}

/// The fixture frame `name` among the generated frames (by identifier).
fn find<F: Copy>(all: &[F], name_of: impl Fn(F) -> &'static str, name: &str) -> Option<F> {
    let id = identifier(name);
    all.iter().copied().find(|&f| name_of(f) == id)
}

#[test]
fn allegro_hand_matches_pinocchio() {
    use robodyn_tests::allegro_hand as m;
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/allegro_hand.toml");
    check::<_, 16>(&m::AllegroHand::default(), file, "allegro_hand", |n| {
        find(&m::Frame::ALL, m::Frame::name, n)
    });
}

#[test]
fn panda_with_free_fingers_matches_pinocchio() {
    use robodyn_tests::panda_fingers as m;
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/models/panda_fingers.toml");
    check::<_, 9>(&m::PandaFingers::default(), file, "panda_fingers", |n| {
        find(&m::Frame::ALL, m::Frame::name, n)
    });
}
