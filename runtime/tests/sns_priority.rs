//! Strict priorities: a lower-priority level never changes J_i u of a higher one; each level gets
//! its own scale; the posture term lives in the remaining null space; bounds always hold.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test code: unwraps of known-good values, index loops over parallel arrays

mod common;

use common::{Kind, random_problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::nalgebra::{DMatrix, DVector};
use robodyn::sns::priority::solve_priority;
use robodyn::sns::{
    Bounds, LevelStatus, Method, Options, PriorityProblem, Problem, TaskLevel, solve,
};

fn bounds(lo: &[f64], hi: &[f64]) -> Bounds {
    Bounds::new(
        DVector::from_column_slice(lo),
        DVector::from_column_slice(hi),
    )
    .unwrap()
}

#[test]
fn single_level_equals_the_single_task_solve() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for case in 0..300 {
        let m = rng.gen_range(1..=4);
        let n = m + rng.gen_range(0..=3);
        let kind = if case % 2 == 0 {
            Kind::Plain
        } else {
            Kind::FeasibleDrift
        };
        let p = random_problem(&mut rng, m, n, kind);
        let mut level = TaskLevel::new(p.j.clone(), p.x.clone()).unwrap();
        let mut single = Problem::new(p.j.clone(), p.x.clone(), bounds(&p.lo, &p.hi)).unwrap();
        if let Some(d) = &p.d {
            level = level.with_drift(d.clone()).unwrap();
            single = single.with_drift(d.clone()).unwrap();
        }
        let stack = PriorityProblem::new(vec![level], bounds(&p.lo, &p.hi)).unwrap();
        for method in [Method::Basic, Method::Optimal] {
            let a = stack.solve(method).unwrap();
            let b = solve(&single, method, &Options::default()).unwrap();
            assert!((a.levels[0].scale - b.scale).abs() < 1e-10, "{method:?}");
            assert!(
                (&a.u - &b.u).amax() < 1e-9,
                "{method:?}: {} vs {}",
                a.u,
                b.u
            );
        }
    }
}

#[test]
fn lower_levels_never_change_higher_tasks() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut executed = [0usize; 3];
    let mut scaled_lower = 0;
    let cases: usize = std::env::var("SNS_PRIORITY_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(400);
    for _ in 0..cases {
        let n = rng.gen_range(3..=8);
        let sizes: Vec<usize> = (0..rng.gen_range(2..=3))
            .map(|_| rng.gen_range(1..=3))
            .collect();
        let lo: Vec<f64> = (0..n).map(|_| -rng.gen_range(0.3..2.0)).collect();
        let hi: Vec<f64> = (0..n).map(|_| rng.gen_range(0.3..2.0)).collect();
        let mut levels = Vec::new();
        for &mk in &sizes {
            let j = DMatrix::from_fn(mk, n, |_, _| rng.gen_range(-1.0..1.0));
            let x = DVector::from_fn(mk, |_, _| rng.gen_range(-3.0..3.0));
            let mut level = TaskLevel::new(j.clone(), x).unwrap();
            if rng.gen_bool(0.3) {
                let ud = DVector::from_fn(n, |i, _| 0.5 * rng.gen_range(lo[i]..hi[i]));
                level = level.with_drift(-(j * ud)).unwrap();
            }
            levels.push(level);
        }
        for method in [Method::Basic, Method::Optimal] {
            let full = PriorityProblem::new(levels.clone(), bounds(&lo, &hi))
                .unwrap()
                .solve(method)
                .unwrap();
            for i in 0..n {
                assert!(full.u[i] >= lo[i] && full.u[i] <= hi[i]);
            }
            for k in 0..levels.len() {
                // The same stack cut after level k.
                let prefix = PriorityProblem::new(levels[..=k].to_vec(), bounds(&lo, &hi))
                    .unwrap()
                    .solve(method)
                    .unwrap();
                for i in 0..=k {
                    let ji = levels[i].jacobian();
                    let diff = (ji * &full.u - ji * &prefix.u).amax();
                    assert!(
                        diff < 1e-9,
                        "{method:?}: level {i} changed by {diff} after adding lower levels"
                    );
                    assert_eq!(full.levels[i].scale, prefix.levels[i].scale);
                }
                let out = &full.levels[k];
                if out.status == LevelStatus::Executed {
                    executed[k] += 1;
                    if k > 0 && out.scale < 1.0 {
                        scaled_lower += 1;
                    }
                    // J_k u + d_k = s_k x_k on the part of x_k achievable in the null space of the
                    // higher levels; with n ≥ total rows and random data that is all of it.
                    let total: usize = sizes[..=k].iter().sum();
                    if total <= n {
                        assert!(
                            out.task_residual < 1e-9,
                            "level {k} residual {}",
                            out.task_residual
                        );
                    }
                }
            }
        }
    }
    assert!(
        executed.iter().all(|&c| c > 0) && scaled_lower > 0,
        "{executed:?} {scaled_lower}"
    );
}

#[test]
fn conflicting_lower_task_is_executed_only_where_it_can() {
    // Level 1: u1 + u2 = 1. Level 2: u1 + u2 = 3 (fully conflicting) and u3 = 0.5.
    let l1 = TaskLevel::new(
        DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 0.0]),
        DVector::from_vec(vec![1.0]),
    )
    .unwrap();
    let l2 = TaskLevel::new(
        DMatrix::from_row_slice(2, 3, &[1.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
        DVector::from_vec(vec![3.0, 0.5]),
    )
    .unwrap();
    let sol = PriorityProblem::new(vec![l1, l2], Bounds::symmetric(&[2.0; 3]).unwrap())
        .unwrap()
        .solve(Method::Optimal)
        .unwrap();
    assert!((sol.u[0] + sol.u[1] - 1.0).abs() < 1e-14);
    assert!((sol.u[2] - 0.5).abs() < 1e-14);
    assert_eq!(sol.levels[1].scale, 1.0);
    assert_eq!(sol.levels[1].rank, 1);
    // Residual: only the conflicting row, 1 − 3.
    assert!((sol.levels[1].task_residual - 2.0).abs() < 1e-14);
}

#[test]
fn posture_moves_in_the_null_space_and_is_scaled_by_the_bounds() {
    // One task u1 + u2 + u3 = 0.3; posture u0 = (1, −1, 0.5).
    let j = DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 1.0]);
    let x = DVector::from_vec(vec![0.3]);
    let u0 = DVector::from_vec(vec![1.0, -1.0, 0.5]);
    // Wide bounds: closed form u = J⁺x + (I − J⁺J) u0.
    let pinv = j.clone().pseudo_inverse(1e-14).unwrap();
    let expected = &pinv * &x + (DMatrix::identity(3, 3) - &pinv * &j) * &u0;
    let level = TaskLevel::new(j.clone(), x.clone()).unwrap();
    let wide = PriorityProblem::new(vec![level.clone()], Bounds::symmetric(&[5.0; 3]).unwrap())
        .unwrap()
        .with_posture(u0.clone())
        .unwrap();
    let sol = wide.solve(Method::Optimal).unwrap();
    assert!(
        (&sol.u - &expected).amax() < 1e-14,
        "{} vs {}",
        sol.u,
        expected
    );
    assert_eq!(sol.posture_scale, Some(1.0));
    // Tight bounds |u| ≤ 0.6: the projected posture motion from J⁺x = (0.1, 0.1, 0.1) is
    // P u0 = (0.8333, −1.1667, 0.3333); joint 2 limits it: 0.1 − 1.1667 s ≥ −0.6 → s = 0.6.
    let tight = PriorityProblem::new(vec![level], Bounds::symmetric(&[0.6; 3]).unwrap())
        .unwrap()
        .with_posture(u0)
        .unwrap();
    let sol = solve_priority(&tight, Method::Optimal, &Options::default()).unwrap();
    let s = sol.posture_scale.unwrap();
    assert!((s - 0.6).abs() < 1e-14, "posture scale {s}");
    assert!((sol.u.sum() - 0.3).abs() < 1e-14);
    assert!(sol.u.iter().all(|v| v.abs() <= 0.6));
    assert_eq!(sol.saturated_joints_for_test(), vec![0, 1]);
}

trait SaturatedJoints {
    fn saturated_joints_for_test(&self) -> Vec<usize>;
}

impl SaturatedJoints for robodyn::sns::PrioritySolution {
    fn saturated_joints_for_test(&self) -> Vec<usize> {
        self.saturated.iter().map(|s| s.joint).collect()
    }
}

#[test]
fn infeasible_lower_level_is_skipped() {
    // Level 1 forces u1 = 1 (at its bound); level 2 asks u1 − u2 = 0 with drift 5 → needs
    // u1 − u2 = −5 at s = 0, impossible within |u| ≤ 1: skipped, u unchanged.
    let l1 = TaskLevel::new(
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DVector::from_vec(vec![1.0]),
    )
    .unwrap();
    let l2 = TaskLevel::new(
        DMatrix::from_row_slice(1, 2, &[1.0, -1.0]),
        DVector::from_vec(vec![0.0]),
    )
    .unwrap()
    .with_drift(DVector::from_vec(vec![5.0]))
    .unwrap();
    let sol = PriorityProblem::new(vec![l1, l2], Bounds::symmetric(&[1.0, 1.0]).unwrap())
        .unwrap()
        .solve(Method::Optimal)
        .unwrap();
    assert_eq!(sol.levels[1].status, LevelStatus::Skipped);
    assert_eq!(sol.u.as_slice(), &[1.0, 0.0]);
}
