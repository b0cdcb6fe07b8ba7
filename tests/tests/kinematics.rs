//! Kinematics of the generated code against independent references: central finite differences
//! of the forward kinematics (Jacobians) and of `J(q + t q̇) q̇` (drift), the seed's printed 4R
//! Jacobian at one configuration, and Pinocchio fixtures for the real arms.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::prelude::*;
use robodyn_tests::*;

/// Angular velocity from a rotation derivative: ω× = Ṙ Rᵀ.
fn vee(w: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (w[(2, 1)] - w[(1, 2)]),
        0.5 * (w[(0, 2)] - w[(2, 0)]),
        0.5 * (w[(1, 0)] - w[(0, 1)]),
    )
}

/// Checks J and J̇q̇ of every frame of a model against finite differences at random states.
fn check_frames<const N: usize, R: Kinematics<N>>(
    robot: &R,
    frames: &[R::Frame],
    seed: u64,
) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..25 {
        let q = SVector::<f64, N>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
        let qd = SVector::<f64, N>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        for &f in frames {
            let j = robot.jacobian(f, &q);
            let h = 1e-6;
            // position and rotation derivatives along each coordinate
            for k in 0..N {
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let (pp, pm) = (robot.pose(f, &qp), robot.pose(f, &qm));
                let dp = (pp.position - pm.position) / (2.0 * h);
                let dr = (pp.rotation - pm.rotation) / (2.0 * h);
                let w = vee(&(dr * robot.pose(f, &q).rotation.transpose()));
                for r in 0..3 {
                    worst = worst.max((j[(r, k)] - dp[r]).abs());
                    worst = worst.max((j[(r + 3, k)] - w[r]).abs());
                }
            }
            // J̇q̇ = d/dt (J q̇) at q̈ = 0 = directional derivative of J(q) q̇ along q̇
            let t = 1e-6;
            let jp = robot.jacobian(f, &(q + qd * t)) * qd;
            let jm = robot.jacobian(f, &(q - qd * t)) * qd;
            let fd = (jp - jm) / (2.0 * t);
            let jd = robot.jacobian_dot_qdot(f, &q, &qd);
            worst = worst.max((jd - fd).amax());
        }
    }
    worst
}

// Central differences with h = 1e-6 on O(1) quantities: truncation ~h² and round-off ~1e-16/h,
// so agreement to 1e-8 is expected; 1e-7 leaves room for lever arms of a few units.
const FD_TOL: f64 = 1e-7;

#[test]
fn jacobians_match_finite_differences_for_every_model() {
    let worst = [
        check_frames(
            &planar_2r_elastic::Planar2rElastic::default(),
            &planar_2r_elastic::Frame::ALL,
            1,
        ),
        check_frames(&planar_4r::Planar4r::default(), &planar_4r::Frame::ALL, 2),
        check_frames(&panda::Panda::default(), &panda::Frame::ALL, 3),
        check_frames(&ur5::Ur5::default(), &ur5::Frame::ALL, 4),
        check_frames(&xarm7::Xarm7::default(), &xarm7::Frame::ALL, 5),
        check_frames(
            &kinova_j2s6s200::KinovaJ2s6s200::default(),
            &kinova_j2s6s200::Frame::ALL,
            6,
        ),
    ];
    for (k, w) in worst.iter().enumerate() {
        assert!(*w < FD_TOL, "model #{k}: worst deviation {w:e}");
    }
}

#[test]
fn elastic_models_have_zero_motor_columns() {
    let r = planar_2r_elastic::Planar2rElastic::default();
    let q = SVector::<f64, 4>::new(0.3, -0.7, 1.1, 0.2);
    let j = r.tip_jacobian(&q);
    for k in 2..4 {
        assert_eq!(j.column(k).amax(), 0.0);
    }
    // and the pose does not depend on the motor angles
    let q2 = SVector::<f64, 4>::new(0.3, -0.7, -2.0, 3.0);
    assert_eq!(r.tip_pose(&q).position, r.tip_pose(&q2).position);
}

#[test]
fn seed_exercise_2_jacobian() {
    let r = planar_4r::Planar4r::default();
    let h = std::f64::consts::FRAC_PI_2;
    let q = SVector::<f64, 4>::new(0.0, h, 0.0, h);
    let j = r.tool_planar_jacobian(&q);
    let expected =
        SMatrix::<f64, 2, 4>::from_row_slice(&[-0.4, -0.4, -0.2, 0.0, 0.0, -0.2, -0.2, -0.2]);
    assert!((j.fixed_rows::<2>(0) - expected).amax() < 1e-15, "{j}");
    // orientation row: the tool angle is the sum of the joint angles
    assert_eq!(j.row(2).iter().copied().collect::<Vec<_>>(), vec![1.0; 4]);
    // the full Jacobian agrees with the planar one
    let full = r.tool_jacobian(&q);
    assert_eq!(full.row(0), j.row(0));
    assert_eq!(full.row(5), j.row(2));
}

#[derive(serde::Deserialize)]
struct Fixture {
    states: Vec<State>,
}

#[derive(serde::Deserialize)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    tool_position: Vec<f64>,
    tool_rotation: Vec<Vec<f64>>,
    #[serde(rename = "J")]
    j: Vec<Vec<f64>>,
    #[serde(rename = "Jdot_qd")]
    jdot_qd: Vec<f64>,
}

fn load(name: &str) -> Fixture {
    let path = format!(
        "{}/fixtures/pinocchio/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn rel(a: f64, scale: f64) -> f64 {
    a / scale.max(1e-300)
}

fn compare_fixture<const N: usize, R: Kinematics<N>>(robot: &R, tool: R::Frame, name: &str) {
    let fx = load(name);
    assert_eq!(fx.states.len(), 20);
    for (k, s) in fx.states.iter().enumerate() {
        let q = SVector::<f64, N>::from_column_slice(&s.q);
        let qd = SVector::<f64, N>::from_column_slice(&s.qd);
        let pose = robot.pose(tool, &q);
        let p_ref = Vector3::from_column_slice(&s.tool_position);
        let r_ref = Matrix3::from_fn(|i, j| s.tool_rotation[i][j]);
        let j_ref = SMatrix::<f64, 6, N>::from_fn(|i, j| s.j[i][j]);
        let jd_ref = SVector::<f64, 6>::from_column_slice(&s.jdot_qd);
        let e = [
            rel((pose.position - p_ref).norm(), p_ref.norm()),
            rel((pose.rotation - r_ref).norm(), r_ref.norm()),
            rel((robot.jacobian(tool, &q) - j_ref).norm(), j_ref.norm()),
            rel(
                (robot.jacobian_dot_qdot(tool, &q, &qd) - jd_ref).norm(),
                jd_ref.norm(),
            ),
        ];
        for (what, err) in ["position", "rotation", "J", "Jdot_qd"].iter().zip(e) {
            assert!(
                err < 1e-9,
                "{name} state {k}: {what} relative error {err:e}"
            );
        }
    }
}

#[test]
fn tool_kinematics_match_pinocchio() {
    compare_fixture(&panda::Panda::default(), panda::Frame::Tool, "panda");
    compare_fixture(&ur5::Ur5::default(), ur5::Frame::Tool, "ur5");
    compare_fixture(&xarm7::Xarm7::default(), xarm7::Frame::Tool, "xarm7");
    compare_fixture(
        &kinova_j2s6s200::KinovaJ2s6s200::default(),
        kinova_j2s6s200::Frame::Tool,
        "kinova_j2s6s200",
    );
}
