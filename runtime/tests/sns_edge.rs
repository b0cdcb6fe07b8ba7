//! Edge cases, including the ones the C++ sns_ik gets wrong: zero task, zero Jacobian column,
//! square Jacobian, tiny and huge magnitudes, few joints, singular configurations, bounds that
//! exclude zero, locked joints, iteration caps, invalid input. Expected values are closed forms
//! worked out by hand in each test.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test code: unwraps of known-good values, index loops over parallel arrays

use robodyn::nalgebra::{DMatrix, DVector};
use robodyn::sns::{Bound, Bounds, Method, Options, Problem, SnsError, Solution, TraceStep, solve};

const ALL: [Method; 3] = [Method::Basic, Method::Optimal, Method::ScaledPseudoinverse];
const SNS: [Method; 2] = [Method::Basic, Method::Optimal];

fn problem(rows: usize, cols: usize, j: &[f64], x: &[f64], lo: &[f64], hi: &[f64]) -> Problem {
    let bounds = Bounds::new(
        DVector::from_column_slice(lo),
        DVector::from_column_slice(hi),
    )
    .unwrap();
    Problem::new(
        DMatrix::from_row_slice(rows, cols, j),
        DVector::from_column_slice(x),
        bounds,
    )
    .unwrap()
}

fn close(sol: &Solution, u: &[f64], s: f64, tol: f64) {
    assert!((sol.scale - s).abs() <= tol, "scale {} vs {s}", sol.scale);
    for (a, e) in sol.u.iter().zip(u) {
        assert!((a - e).abs() <= tol, "u = {} vs {u:?}", sol.u);
    }
    assert!(sol.u.iter().all(|v| v.is_finite()) && sol.scale.is_finite() && sol.norm.is_finite());
}

fn seed(scale_task: f64, scale_bounds: f64) -> Problem {
    let hi: Vec<f64> = [9.0, 6.0, 4.0, 2.0]
        .iter()
        .map(|v| v * scale_bounds)
        .collect();
    let lo: Vec<f64> = hi.iter().map(|v| -v).collect();
    problem(
        2,
        4,
        &[-0.4, -0.4, -0.2, 0.0, 0.0, -0.2, -0.2, -0.2],
        &[5.0 * scale_task, 0.0],
        &lo,
        &hi,
    )
}

#[test]
fn zero_task_is_executed_with_zero_command() {
    let p = seed(0.0, 1.0);
    for method in ALL {
        let sol = solve(&p, method, &Options::default()).unwrap();
        close(&sol, &[0.0; 4], 1.0, 0.0);
        assert!(sol.saturated.is_empty());
        assert_eq!(sol.task_residual, 0.0);
    }
}

#[test]
fn zero_task_with_a_joint_bounded_away_from_zero_uses_the_null_space() {
    // J = [1 1], x = 0, u1 ∈ [0.5, 2]: J u = 0 needs u2 = −u1; minimum norm at u1 = 0.5.
    let p = problem(1, 2, &[1.0, 1.0], &[0.0], &[0.5, -1.0], &[2.0, 1.0]);
    for method in SNS {
        let sol = solve(&p, method, &Options::default()).unwrap();
        close(&sol, &[0.5, -0.5], 1.0, 1e-15);
    }
}

#[test]
fn joint_with_zero_jacobian_column_does_not_block_the_task() {
    // J = [1 0 1], x = 0.5, |u| ≤ 1: minimum norm (0.25, 0, 0.25), s = 1 (sns_ik reports s = 0).
    let p = problem(1, 3, &[1.0, 0.0, 1.0], &[0.5], &[-1.0; 3], &[1.0; 3]);
    for method in ALL {
        let sol = solve(&p, method, &Options::default()).unwrap();
        close(&sol, &[0.25, 0.0, 0.25], 1.0, 1e-15);
    }
    // Infeasible magnitude: x = 4, the two useful joints saturate at 1: s = 2/4.
    let p = problem(1, 3, &[1.0, 0.0, 1.0], &[4.0], &[-1.0; 3], &[1.0; 3]);
    for method in ALL {
        let sol = solve(&p, method, &Options::default()).unwrap();
        close(&sol, &[1.0, 0.0, 1.0], 0.5, 1e-15);
    }
    // A zero column with bounds that exclude zero must be saturated, not ignored.
    let p = problem(1, 2, &[1.0, 0.0], &[0.5], &[-1.0, 0.2], &[1.0, 1.0]);
    for method in SNS {
        let sol = solve(&p, method, &Options::default()).unwrap();
        close(&sol, &[0.5, 0.2], 1.0, 1e-15);
        assert_eq!(sol.saturated_joints(), vec![1]);
    }
}

#[test]
fn square_jacobian_has_no_redundancy_to_saturate_into() {
    // J = diag(2, 1): u = J⁻¹ x.
    let p = problem(
        2,
        2,
        &[2.0, 0.0, 0.0, 1.0],
        &[1.0, 1.0],
        &[-1.0; 2],
        &[1.0; 2],
    );
    for method in ALL {
        close(
            &solve(&p, method, &Options::default()).unwrap(),
            &[0.5, 1.0],
            1.0,
            1e-15,
        );
    }
    // x = (4, 1): J⁻¹x = (2, 1), joint 1 limits s to 0.5 for every method.
    let p = problem(
        2,
        2,
        &[2.0, 0.0, 0.0, 1.0],
        &[4.0, 1.0],
        &[-1.0; 2],
        &[1.0; 2],
    );
    for method in ALL {
        close(
            &solve(&p, method, &Options::default()).unwrap(),
            &[1.0, 0.5],
            0.5,
            1e-15,
        );
    }
    // A coupled square case: J = [[1, 1], [0, 1]], x = (3, 2) → J⁻¹x = (1, 2); |u| ≤ 1.5 → s = 0.75.
    let p = problem(
        2,
        2,
        &[1.0, 1.0, 0.0, 1.0],
        &[3.0, 2.0],
        &[-1.5; 2],
        &[1.5; 2],
    );
    for method in ALL {
        close(
            &solve(&p, method, &Options::default()).unwrap(),
            &[0.75, 1.5],
            0.75,
            1e-15,
        );
    }
}

#[test]
fn tiny_and_huge_magnitudes_scale_exactly() {
    // The seed exercise with task and bounds scaled together: the solution scales the same way.
    for k in [1e-10, 1e-6, 1e8] {
        for method in SNS {
            let sol = solve(&seed(k, k), method, &Options::default()).unwrap();
            let expected: Vec<f64> = [-9.0, -5.0, 3.0, 2.0].iter().map(|v| v * k).collect();
            close(&sol, &expected, 1.0, 1e-12 * k);
            assert_eq!(sol.saturated_joints(), vec![0, 3]);
        }
        let sol = solve(
            &seed(k, k),
            Method::ScaledPseudoinverse,
            &Options::default(),
        )
        .unwrap();
        assert!((sol.scale - 0.48).abs() < 1e-14);
    }
    // A tiny task within ordinary bounds is executed unscaled with the pseudoinverse solution
    // J⁺x = (−8.3333, −4.1667, 0, 4.1667) · 1e-10.
    for method in ALL {
        let sol = solve(&seed(1e-10, 1.0), method, &Options::default()).unwrap();
        let expected: Vec<f64> = [-25.0 / 3.0, -25.0 / 6.0, 0.0, 25.0 / 6.0]
            .iter()
            .map(|v| v * 1e-10)
            .collect();
        close(&sol, &expected, 1.0, 1e-24);
    }
}

#[test]
fn single_joint_and_small_robots() {
    // n = m = 1: J = 2, x = 1, |u| ≤ 0.3 → s = 0.6.
    let p = problem(1, 1, &[2.0], &[1.0], &[-0.3], &[0.3]);
    for method in ALL {
        let sol = solve(&p, method, &Options::default()).unwrap();
        close(&sol, &[0.3], 0.6, 1e-15);
        assert_eq!(sol.saturated[0].bound, Bound::Upper);
    }
    // n = 2, m = 1: J = [1 1], x = 1.5, |u_i| ≤ (0.5, 2): SNS saturates joint 1 and gives
    // (0.5, 1.0) at s = 1; the scaled pseudoinverse shrinks (0.75, 0.75) to s = 2/3.
    let p = problem(1, 2, &[1.0, 1.0], &[1.5], &[-0.5, -2.0], &[0.5, 2.0]);
    for method in SNS {
        close(
            &solve(&p, method, &Options::default()).unwrap(),
            &[0.5, 1.0],
            1.0,
            1e-15,
        );
    }
    close(
        &solve(&p, Method::ScaledPseudoinverse, &Options::default()).unwrap(),
        &[0.5, 0.5],
        2.0 / 3.0,
        1e-15,
    );
    // n = 3, m = 2.
    let p = problem(
        2,
        3,
        &[1.0, 0.0, 1.0, 0.0, 1.0, 1.0],
        &[2.0, 0.0],
        &[-1.0; 3],
        &[1.0; 3],
    );
    // Minimum norm without bounds: J⁺x = (4/3, −2/3, 2/3); SNS saturates joint 1 at 1:
    // then u3 = 1, u2 = −1 (two equations, two free joints) — within bounds.
    for method in SNS {
        close(
            &solve(&p, method, &Options::default()).unwrap(),
            &[1.0, -1.0, 1.0],
            1.0,
            1e-14,
        );
    }
}

#[test]
fn singular_jacobian_executes_the_achievable_part() {
    // J = [[1, 1, 0], [2, 2, 0]] has rank 1, range spanned by (1, 2).
    let j = [1.0, 1.0, 0.0, 2.0, 2.0, 0.0];
    // x = (1, 2) is in the range: executed exactly with the minimum norm (0.5, 0.5, 0).
    let p = problem(2, 3, &j, &[1.0, 2.0], &[-1.0; 3], &[1.0; 3]);
    for method in ALL {
        let sol = solve(&p, method, &Options::traced()).unwrap();
        close(&sol, &[0.5, 0.5, 0.0], 1.0, 1e-14);
        assert_eq!(sol.rank, 1);
        assert!(sol.task_residual < 1e-14);
        let trace = sol.trace.unwrap();
        assert!(matches!(
            trace.steps[0],
            TraceStep::Compressed { rows: 2, rank: 1 }
        ));
        assert!(trace.to_string().contains("numerical rank 1 < 2"));
    }
    // x = (1, 0) is not: the achievable part is its projection (0.2, 0.4), executed with
    // u = (0.1, 0.1, 0); the residual is ‖(0.8, −0.4)‖ = √0.8.
    let p = problem(2, 3, &j, &[1.0, 0.0], &[-1.0; 3], &[1.0; 3]);
    for method in ALL {
        let sol = solve(&p, method, &Options::default()).unwrap();
        close(&sol, &[0.1, 0.1, 0.0], 1.0, 1e-14);
        assert!((sol.task_residual - 0.8f64.sqrt()).abs() < 1e-14);
    }
    // Projection (2, 4) needs u1 + u2 = 2 with |u| ≤ 0.5: s = 0.5 on the achievable part.
    let p = problem(2, 3, &j, &[2.0, 4.0], &[-0.5; 3], &[0.5; 3]);
    for method in ALL {
        close(
            &solve(&p, method, &Options::default()).unwrap(),
            &[0.5, 0.5, 0.0],
            0.5,
            1e-14,
        );
    }
    // A zero Jacobian: nothing is achievable; u = 0, residual ‖x‖.
    let p = problem(2, 3, &[0.0; 6], &[3.0, 4.0], &[-1.0; 3], &[1.0; 3]);
    for method in ALL {
        let sol = solve(&p, method, &Options::default()).unwrap();
        close(&sol, &[0.0; 3], 1.0, 0.0);
        assert_eq!(sol.rank, 0);
        assert!((sol.task_residual - 5.0).abs() < 1e-15);
    }
    // Nearly singular (second row off by 1e-14 relative): treated as rank 1, never NaN.
    let p = problem(
        2,
        3,
        &[1.0, 1.0, 0.0, 2.0, 2.0 + 1e-14, 0.0],
        &[1.0, 0.0],
        &[-1.0; 3],
        &[1.0; 3],
    );
    for method in ALL {
        let sol = solve(&p, method, &Options::default()).unwrap();
        assert_eq!(sol.rank, 1);
        assert!(sol.u.iter().all(|v| v.is_finite() && v.abs() <= 1.0));
    }
}

#[test]
fn bounds_excluding_zero() {
    // J = [1 1], x = 8, u_i ∈ [0.25, 2]: J u ∈ [0.5, 4] so s ∈ [1/16, 1/2]; maximum 0.5 at (2, 2).
    let p = problem(1, 2, &[1.0, 1.0], &[8.0], &[0.25, 0.25], &[2.0, 2.0]);
    close(
        &solve(&p, Method::Optimal, &Options::default()).unwrap(),
        &[2.0, 2.0],
        0.5,
        1e-15,
    );
    // x = 1: s = 1 is admissible, minimum norm (0.5, 0.5).
    let p = problem(1, 2, &[1.0, 1.0], &[1.0], &[0.25, 0.25], &[2.0, 2.0]);
    close(
        &solve(&p, Method::Optimal, &Options::default()).unwrap(),
        &[0.5, 0.5],
        1.0,
        1e-15,
    );
    // u_i ∈ [1, 2]: J u ≥ 2 > s x for every s ≤ 1: infeasible, reported as such.
    let p = problem(1, 2, &[1.0, 1.0], &[1.0], &[1.0, 1.0], &[2.0, 2.0]);
    assert_eq!(
        solve(&p, Method::Optimal, &Options::default()),
        Err(SnsError::Infeasible)
    );
    assert!(matches!(
        solve(&p, Method::Basic, &Options::default()),
        Err(SnsError::NoAdmissibleScale { .. })
    ));
    assert!(matches!(
        solve(&p, Method::ScaledPseudoinverse, &Options::default()),
        Err(SnsError::NoAdmissibleScale { .. })
    ));
    let message = SnsError::Infeasible.to_string();
    assert!(message.contains("no task scaling"), "{message}");
}

#[test]
fn locked_joint_stays_at_its_value() {
    // J = [1 1 1], x = 1, joint 2 locked at 0.3: the others share 0.7 equally.
    let p = problem(
        1,
        3,
        &[1.0, 1.0, 1.0],
        &[1.0],
        &[-1.0, 0.3, -1.0],
        &[1.0, 0.3, 1.0],
    );
    for method in SNS {
        close(
            &solve(&p, method, &Options::default()).unwrap(),
            &[0.35, 0.3, 0.35],
            1.0,
            1e-15,
        );
    }
}

#[test]
fn drift_enters_the_executed_task_unscaled() {
    // Acceleration level, J q̈ + J̇q̇ = s ẍ with J = [1 1], J̇q̇ = 1, ẍ = 3, |q̈| ≤ 0.5:
    // J q̈ = 3s − 1 ≤ 1 → s = 2/3, q̈ = (0.5, 0.5).
    let bounds = Bounds::symmetric(&[0.5, 0.5]).unwrap();
    let p = Problem::new(
        DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        DVector::from_vec(vec![3.0]),
        bounds,
    )
    .unwrap()
    .with_drift(DVector::from_vec(vec![1.0]))
    .unwrap();
    for method in ALL {
        close(
            &solve(&p, method, &Options::default()).unwrap(),
            &[0.5, 0.5],
            2.0 / 3.0,
            1e-15,
        );
    }
}

#[test]
fn basic_stops_within_n_plus_one_iterations_and_never_claims_success_wrongly() {
    // A problem where basic SNS ends by rank loss with a scaled solution: J = [[1, 1, 1]],
    // x = 10, |u| ≤ 1: each saturation lowers the candidate; s = 0.3 after all three.
    let p = problem(1, 3, &[1.0, 1.0, 1.0], &[10.0], &[-1.0; 3], &[1.0; 3]);
    let sol = solve(&p, Method::Basic, &Options::traced()).unwrap();
    close(&sol, &[1.0, 1.0, 1.0], 0.3, 1e-15);
    let trace = sol.trace.unwrap();
    let iterations = trace
        .steps
        .iter()
        .filter(|s| matches!(s, TraceStep::Iteration { .. }))
        .count();
    let saturations = trace
        .steps
        .iter()
        .filter(|s| matches!(s, TraceStep::Saturate { .. }))
        .count();
    assert!(iterations <= 4 && saturations <= 3, "{trace}");
    assert!(
        !trace
            .steps
            .iter()
            .any(|s| matches!(s, TraceStep::WithinBounds))
    );
    assert!(
        trace
            .steps
            .iter()
            .any(|s| matches!(s, TraceStep::RankLoss { best: Some(_), .. }))
    );
}

#[test]
fn invalid_input_is_rejected_with_the_offending_value() {
    let j = DMatrix::from_row_slice(1, 2, &[1.0, f64::NAN]);
    let b = Bounds::symmetric(&[1.0, 1.0]).unwrap();
    let err = Problem::new(j, DVector::from_vec(vec![1.0]), b.clone()).unwrap_err();
    assert!(
        matches!(
            err,
            SnsError::NonFinite {
                what: "jacobian",
                index: 1,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("NaN"));
    let err = Bounds::new(
        DVector::from_vec(vec![0.0, 2.0]),
        DVector::from_vec(vec![1.0, 1.0]),
    )
    .unwrap_err();
    assert_eq!(
        err,
        SnsError::InvertedBounds {
            joint: 1,
            lower: 2.0,
            upper: 1.0
        }
    );
    assert!(matches!(
        Bounds::symmetric(&[1.0, -1.0]),
        Err(SnsError::NegativeLimit { joint: 1, .. })
    ));
    let square = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    assert!(matches!(
        Problem::new(square.clone(), DVector::from_vec(vec![1.0, 2.0]), b.clone()),
        Err(SnsError::DimensionMismatch {
            what: "task",
            expected: 1,
            found: 2
        })
    ));
    assert!(matches!(
        Problem::new(DMatrix::zeros(3, 2), DVector::zeros(3), b.clone()),
        Err(SnsError::MoreRowsThanJoints { rows: 3, joints: 2 })
    ));
    assert_eq!(
        Problem::new(DMatrix::zeros(0, 2), DVector::zeros(0), b.clone()),
        Err(SnsError::EmptyTask)
    );
    let p = Problem::new(square, DVector::from_vec(vec![1.0]), b).unwrap();
    assert!(matches!(
        p.clone().with_drift(DVector::from_vec(vec![f64::INFINITY])),
        Err(SnsError::NonFinite { .. })
    ));
    let bad = Options {
        rank_tolerance: -1.0,
        ..Options::default()
    };
    assert!(matches!(
        solve(&p, Method::Basic, &bad),
        Err(SnsError::InvalidParameter { .. })
    ));
}
