//! The seed's Exercise 2 end to end: the generated kinematics of `models/planar_4r.toml` at rest in
//! q = (0, π/2, 0, π/2) give J; SNS with a = (5, 0) and |q̈| ≤ (9, 6, 4, 2) gives
//! q̈ = (−9, −5, 3, 2) (norm 10.9087), the scaled pseudoinverse (−4, −2, 0, 2) with s = 0.48.
//! The optimality of (−9, −5, 3, 2) is checked independently by the seed's own parametrization
//! of the feasible set, q̈(α) = (−9, −7 + α, 7 − 2α, α), α ∈ [1.5, 2], minimized on a fine grid.

use nalgebra::{DMatrix, DVector, SVector};
use robodyn::sns::{Bounds, Method, Problem};
use robodyn_tests::planar_4r;

fn problem() -> Problem {
    let robot = planar_4r::Planar4r::default();
    let h = std::f64::consts::FRAC_PI_2;
    let q = SVector::<f64, 4>::new(0.0, h, 0.0, h);
    let qd = SVector::<f64, 4>::zeros();
    let j6 = robot.tool_jacobian(&q);
    let drift = robot.tool_jacobian_dot_qdot(&q, &qd);
    assert_eq!(drift.amax(), 0.0, "at rest the drift vanishes");
    let j = DMatrix::from_fn(2, 4, |r, c| j6[(r, c)]);
    let bounds = Bounds::symmetric(&[9.0, 6.0, 4.0, 2.0]).expect("valid bounds");
    Problem::new(j, DVector::from_vec(vec![5.0, 0.0]), bounds).expect("valid problem")
}

fn close(u: &DVector<f64>, v: &[f64]) -> bool {
    u.iter().zip(v).all(|(a, b)| (a - b).abs() < 1e-9)
}

#[test]
fn sns_reproduces_the_seed_solution() {
    let p = problem();
    for method in [Method::Basic, Method::Optimal] {
        let s = p.solve(method).expect("feasible");
        assert!(close(&s.u, &[-9.0, -5.0, 3.0, 2.0]), "{method:?}: {}", s.u);
        assert!((s.scale - 1.0).abs() < 1e-12);
        assert!((s.norm - 10.9087).abs() < 1e-4);
        assert_eq!(s.saturated_joints(), vec![0, 3]);
    }
    let scaled = p.solve(Method::ScaledPseudoinverse).expect("admissible");
    assert!(close(&scaled.u, &[-4.0, -2.0, 0.0, 2.0]), "{}", scaled.u);
    assert!((scaled.scale - 0.48).abs() < 1e-12);
}

#[test]
fn seed_solution_is_the_minimum_norm_feasible_one() {
    // the seed's family of feasible solutions with q̈1 = −9
    let mut best = f64::INFINITY;
    let mut best_alpha = 0.0;
    for k in 0..=50_000 {
        let alpha = 1.5 + 0.5 * k as f64 / 50_000.0;
        let u = [-9.0, -7.0 + alpha, 7.0 - 2.0 * alpha, alpha];
        let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n < best {
            best = n;
            best_alpha = alpha;
        }
    }
    assert_eq!(best_alpha, 2.0);
    let s = problem().solve(Method::Optimal).expect("feasible");
    assert!((s.norm - best).abs() < 1e-9);
}
