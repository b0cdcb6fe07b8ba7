//! The worked exercise (Robotics II, 11 July 2018, Exercise 2): a planar 4R arm at
//! q = (0, π/2, 0, π/2), ℓ = 0.2, at rest, asked for ẍ = (5, 0) under |q̈_i| ≤ (9, 6, 4, 2).
//! Expected values are the ones printed in the exercise solution.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test code: unwraps of known-good values, index loops over parallel arrays

use robodyn::nalgebra::{DMatrix, DVector, SMatrix, SVector};
use robodyn::sns::{
    Bound, Bounds, FixedSolver, Method, Options, Problem, Saturation, TraceStep, solve,
};

fn seed_problem() -> Problem {
    let j = DMatrix::from_row_slice(2, 4, &[-0.4, -0.4, -0.2, 0.0, 0.0, -0.2, -0.2, -0.2]);
    let bounds = Bounds::symmetric(&[9.0, 6.0, 4.0, 2.0]).unwrap();
    Problem::new(j, DVector::from_vec(vec![5.0, 0.0]), bounds).unwrap()
}

fn assert_vec(actual: &DVector<f64>, expected: &[f64], tol: f64) {
    assert_eq!(actual.len(), expected.len());
    for (a, e) in actual.iter().zip(expected) {
        assert!((a - e).abs() <= tol, "{actual} vs {expected:?}");
    }
}

#[test]
fn jacobian_of_the_exercise_matches_the_closed_form() {
    // J(q) = ℓ [[-(s1 + s12 + s123 + s1234), ...], [c1 + c12 + c123 + c1234, ...]] at q̄.
    let l = 0.2;
    let q = [
        0.0,
        std::f64::consts::FRAC_PI_2,
        0.0,
        std::f64::consts::FRAC_PI_2,
    ];
    let mut cum = [0.0; 4];
    let mut acc = 0.0;
    for i in 0..4 {
        acc += q[i];
        cum[i] = acc;
    }
    let mut j = DMatrix::zeros(2, 4);
    for col in 0..4 {
        for k in col..4 {
            j[(0, col)] -= l * cum[k].sin();
            j[(1, col)] += l * cum[k].cos();
        }
    }
    let expected = seed_problem();
    assert!((j - expected.jacobian()).abs().max() < 1e-15);
}

#[test]
fn pseudoinverse_solution_violates_joint_4() {
    // q̈_PS = J# a = (−8.3333, −4.1667, 0, 4.1667): the scaled method reports it as unscaled.
    let sol = solve(
        &seed_problem(),
        Method::ScaledPseudoinverse,
        &Options::traced(),
    )
    .unwrap();
    let trace = sol.trace.unwrap();
    let TraceStep::Scaled { unscaled, .. } = &trace.steps[0] else {
        panic!("unexpected first step {:?}", trace.steps[0]);
    };
    let expected = [-25.0 / 3.0, -25.0 / 6.0, 0.0, 25.0 / 6.0];
    for (a, e) in unscaled.iter().zip(expected) {
        assert!((a - e).abs() < 1e-12);
    }
}

#[test]
fn basic_sns_gives_the_exercise_solution() {
    let sol = solve(&seed_problem(), Method::Basic, &Options::traced()).unwrap();
    assert_eq!(sol.scale, 1.0);
    assert_vec(&sol.u, &[-9.0, -5.0, 3.0, 2.0], 1e-12);
    assert!((sol.norm - 10.9087).abs() < 5e-5);
    assert!((sol.norm - 119f64.sqrt()).abs() < 1e-12);
    assert_eq!(
        sol.saturated,
        vec![
            Saturation {
                joint: 0,
                bound: Bound::Lower
            },
            Saturation {
                joint: 3,
                bound: Bound::Upper
            },
        ]
    );
    // The intermediate step of the exercise: after saturating joint 4 at 2,
    // q̈ = (−9.7778, −3.4444, 1.4444, 2).
    let trace = sol.trace.unwrap();
    let iterations: Vec<&Vec<f64>> = trace
        .steps
        .iter()
        .filter_map(|s| match s {
            TraceStep::Iteration { u, .. } => Some(u),
            _ => None,
        })
        .collect();
    assert_eq!(iterations.len(), 3);
    let second = [-88.0 / 9.0, -31.0 / 9.0, 13.0 / 9.0, 2.0];
    for (a, e) in iterations[1].iter().zip(second) {
        assert!((a - e).abs() < 1e-12, "{:?}", iterations[1]);
    }
    let text = trace.to_string();
    assert!(
        text.contains("saturate joint 4 at its upper bound 2"),
        "{text}"
    );
    assert!(
        text.contains("saturate joint 1 at its lower bound -9"),
        "{text}"
    );
    assert!(text.contains("(-9.7778, -3.4444, 1.4444, 2)"), "{text}");
}

#[test]
fn optimal_sns_confirms_minimum_norm() {
    let sol = solve(&seed_problem(), Method::Optimal, &Options::traced()).unwrap();
    assert_eq!(sol.scale, 1.0);
    assert_vec(&sol.u, &[-9.0, -5.0, 3.0, 2.0], 1e-12);
    // Feasible family of the exercise: (−9, −7 + α, 7 − 2α, α), α ∈ [1.5, 2], norm² =
    // 6α² − 42α + 179, minimal at α = 2 within the interval.
    let family_min = (1..=1000)
        .map(|i| 1.5 + 0.5 * i as f64 / 1000.0)
        .map(|a: f64| (6.0 * a * a - 42.0 * a + 179.0).sqrt())
        .fold(f64::INFINITY, f64::min);
    assert!((sol.norm - family_min).abs() < 1e-12);
    let trace = sol.trace.unwrap();
    // Multipliers at the solution, by hand: λ = (40, −55); ν₁ = u₁ − J₁ᵀλ = −9 + 16 = 7,
    // ν₄ = J₄ᵀλ − u₄ = 11 − 2 = 9.
    let last = trace
        .steps
        .iter()
        .rev()
        .find_map(|s| match s {
            TraceStep::Multipliers { values, .. } => Some(values.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!(last.len(), 2);
    assert!(
        (last[0].2 - 7.0).abs() < 1e-10 && (last[1].2 - 9.0).abs() < 1e-10,
        "{last:?}"
    );
}

#[test]
fn scaled_pseudoinverse_gives_the_conventional_solution() {
    let sol = solve(
        &seed_problem(),
        Method::ScaledPseudoinverse,
        &Options::default(),
    )
    .unwrap();
    assert!((sol.scale - 0.48).abs() < 1e-14);
    assert!((1.0 / sol.scale - 2.0833).abs() < 1e-4);
    assert_vec(&sol.u, &[-4.0, -2.0, 0.0, 2.0], 1e-12);
    assert_eq!(sol.saturated_joints(), vec![3]);
}

#[test]
fn fixed_size_path_agrees_on_the_exercise() {
    let j = SMatrix::<f64, 2, 4>::from_row_slice(&[-0.4, -0.4, -0.2, 0.0, 0.0, -0.2, -0.2, -0.2]);
    let hi = SVector::<f64, 4>::new(9.0, 6.0, 4.0, 2.0);
    let x = SVector::<f64, 2>::new(5.0, 0.0);
    let mut solver = FixedSolver::<2, 4>::new(Options::default());
    for (method, expected, scale) in [
        (Method::Basic, [-9.0, -5.0, 3.0, 2.0], 1.0),
        (Method::Optimal, [-9.0, -5.0, 3.0, 2.0], 1.0),
        (Method::ScaledPseudoinverse, [-4.0, -2.0, 0.0, 2.0], 0.48),
    ] {
        let sol = solver.solve(&j, &x, None, &(-hi), &hi, method).unwrap();
        assert!((sol.scale - scale).abs() < 1e-14);
        assert!((sol.u - SVector::<f64, 4>::from(expected)).norm() < 1e-12);
    }
}
