//! SNS on a kinematic tree: the generated frame Jacobians of two fingertips of the Allegro hand
//! (index `link_3_0_tip`, thumb `link_15_0_tip`), stacked unchanged into one 6-row velocity task
//! and as two priority levels, with velocity bounds that the task exceeds. Checked: the bounds
//! hold exactly, `J u = s · task`, and the fingers that no task involves do not move (their
//! Jacobian columns are structural zeros and the minimum-norm command leaves them at rest);
//! the frame Jacobians themselves are checked against finite differences and Pinocchio elsewhere.

use nalgebra::{DMatrix, DVector, SVector};
use robodyn::sns::{Bounds, Method, PriorityProblem, Problem, TaskLevel};
use robodyn_tests::allegro_hand::{AllegroHand, Frame};

const N: usize = 16;

fn rows(j: &nalgebra::SMatrix<f64, 6, N>) -> DMatrix<f64> {
    DMatrix::from_fn(3, N, |r, c| j[(r, c)])
}

/// Coordinates of the index finger (0–3) and the thumb (4–7, the thumb comes second in the
/// URDF's joint-name order); the middle and ring fingers are 8–15.
fn involved(i: usize) -> bool {
    i < 8
}

#[test]
fn two_fingertip_tasks_move_only_their_fingers() {
    let hand = AllegroHand::default();
    let q = SVector::<f64, N>::from_fn(|i, _| 0.2 + 0.05 * i as f64);
    let ja = rows(&hand.jacobian(Frame::Link30Tip, &q));
    let jb = rows(&hand.jacobian(Frame::Link150Tip, &q));
    for c in 0..N {
        let a_moves = ja.column(c).amax() > 0.0;
        let b_moves = jb.column(c).amax() > 0.0;
        assert_eq!(a_moves, c < 4, "index fingertip column {c}");
        assert_eq!(b_moves, (4..8).contains(&c), "thumb tip column {c}");
    }
    let j = DMatrix::from_fn(6, N, |r, c| if r < 3 { ja[(r, c)] } else { jb[(r - 3, c)] });
    // fingertip velocities of 0.5 m/s, more than 1 rad/s joint bounds allow
    let task = DVector::from_vec(vec![0.5, -0.2, 0.3, -0.4, 0.1, 0.5]);
    let bounds = Bounds::symmetric(&[1.0; N]).expect("bounds");
    let p = Problem::new(j.clone(), task.clone(), bounds.clone()).expect("problem");
    let s = p.solve(Method::Optimal).expect("feasible");
    assert!(s.scale > 0.0 && s.scale < 1.0, "scale {}", s.scale);
    assert!(!s.saturated.is_empty());
    for i in 0..N {
        assert!(s.u[i].abs() <= 1.0, "u[{i}] = {}", s.u[i]);
        if !involved(i) {
            assert_eq!(s.u[i], 0.0, "finger joint {i} not in any task moved");
        }
    }
    let residual = (&j * &s.u - &task * s.scale).amax();
    assert!(residual < 1e-12, "J u - s task = {residual:e}");

    // the same two tasks as priorities: the index fingertip first, the thumb second; on
    // separate branches they do not compete, so both keep the scale they would have alone
    let levels = vec![
        TaskLevel::new(ja.clone(), task.rows(0, 3).into_owned()).expect("level 1"),
        TaskLevel::new(jb.clone(), task.rows(3, 3).into_owned()).expect("level 2"),
    ];
    let pp = PriorityProblem::new(levels, bounds.clone()).expect("priority problem");
    let sol = pp.solve(Method::Optimal).expect("solvable");
    for (k, (jk, tk)) in [(&ja, task.rows(0, 3)), (&jb, task.rows(3, 3))]
        .into_iter()
        .enumerate()
    {
        let alone = Problem::new(jk.clone(), tk.into_owned(), bounds.clone())
            .expect("problem")
            .solve(Method::Optimal)
            .expect("feasible");
        let got = sol.levels[k].scale;
        assert!(
            (got - alone.scale).abs() < 1e-9,
            "level {k}: scale {got} vs {} alone",
            alone.scale
        );
    }
    for i in 8..N {
        assert_eq!(sol.u[i], 0.0, "finger joint {i} not in any task moved");
    }
}
