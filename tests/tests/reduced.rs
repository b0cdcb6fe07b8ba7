//! The generated reduced model of the seed's 4R with q3, q4 held fixed (Exercise 4) against the
//! full model solved as a KKT system `[[M, −Aᵀ], [A, 0]] [q̈; λ] = [τ − n; 0]` with `A = (0 I)`,
//! and against energy conservation of the free reduced motion. The same KKT comparison for a tree:
//! the Panda with both fingers free with its left finger (coordinate 7, one branch of the two on
//! the hand) held fixed, so that the arm, the right finger and the constraint force all couple.

use nalgebra::{DMatrix, DVector, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::constrained::{ConstrainedTerms, kkt_solve};
use robodyn_tests::{planar_4r, planar_4r_fixed};

fn reduced_with(q3: f64, q4: f64) -> planar_4r_fixed::Planar4rFixed {
    planar_4r_fixed::Planar4rFixed::new(planar_4r_fixed::Params {
        q3,
        q4,
        ..Default::default()
    })
}

/// Full-model KKT solution at `q = (qa, q3, q4)`, `q̇ = (q̇a, 0, 0)`.
fn kkt(
    full: &planar_4r::Planar4r,
    q: &SVector<f64, 4>,
    qd: &SVector<f64, 4>,
    tau: &SVector<f64, 4>,
) -> (DVector<f64>, DVector<f64>) {
    let m = full.mass_matrix(q);
    let n = full.inverse_dynamics(q, qd, &SVector::zeros());
    let m = DMatrix::from_fn(4, 4, |i, j| m[(i, j)]);
    let n = DVector::from_fn(4, |i, _| n[i]);
    let a = DMatrix::from_row_slice(2, 4, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let adq = DVector::zeros(2);
    let terms = ConstrainedTerms::new(&m, &n, &a, &adq).expect("valid terms");
    let t = DVector::from_fn(4, |i, _| tau[i]);
    let sol = kkt_solve(&terms, &t).expect("KKT solvable");
    (sol.qdd, sol.lambda)
}

#[test]
fn reduced_model_equals_kkt_solution() {
    let full = planar_4r::Planar4r::default();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..200 {
        let (q3, q4) = (rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0));
        let red = reduced_with(q3, q4);
        let qa = SVector::<f64, 2>::new(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0));
        let qda = SVector::<f64, 2>::new(rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0));
        let tau = SVector::<f64, 4>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let q = SVector::<f64, 4>::new(qa[0], qa[1], q3, q4);
        let qd = SVector::<f64, 4>::new(qda[0], qda[1], 0.0, 0.0);
        let (qdd_ref, lambda_ref) = kkt(&full, &q, &qd, &tau);
        let tau_a = SVector::<f64, 2>::new(tau[0], tau[1]);
        let tau_b = SVector::<f64, 2>::new(tau[2], tau[3]);
        let qdd = red.forward_dynamics(&qa, &qda, &tau_a).expect("finite");
        let lambda = red.constraint_forces(&qa, &qda, &qdd, &tau_b);
        assert!(
            (qdd[0] - qdd_ref[0]).abs() < 1e-10 && (qdd[1] - qdd_ref[1]).abs() < 1e-10,
            "{qdd} vs {qdd_ref}"
        );
        assert!(qdd_ref[2].abs() < 1e-12 && qdd_ref[3].abs() < 1e-12);
        assert!(
            (lambda[0] - lambda_ref[0]).abs() < 1e-10 && (lambda[1] - lambda_ref[1]).abs() < 1e-10,
            "{lambda} vs {lambda_ref}"
        );

        // zero-force torque: the KKT multipliers vanish
        let tb0 = red.zero_force_torque(&qa, &qda, &tau_a).expect("finite");
        let (_, l0) = kkt(
            &full,
            &q,
            &qd,
            &SVector::<f64, 4>::new(tau[0], tau[1], tb0[0], tb0[1]),
        );
        assert!(l0.amax() < 1e-10, "λ = {l0}");

        // feedback linearization: q̈_a = a, λ = λ_d
        let a = SVector::<f64, 2>::new(rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
        let ld = SVector::<f64, 2>::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
        let (ta, tb) = red.control_law(&qa, &qda, &a, &ld);
        let (qdd_c, l_c) = kkt(
            &full,
            &q,
            &qd,
            &SVector::<f64, 4>::new(ta[0], ta[1], tb[0], tb[1]),
        );
        assert!((qdd_c[0] - a[0]).abs() < 1e-9 && (qdd_c[1] - a[1]).abs() < 1e-9);
        assert!(
            (l_c[0] - ld[0]).abs() < 1e-10 && (l_c[1] - ld[1]).abs() < 1e-10,
            "{l_c} vs {ld}"
        );
    }
}

#[test]
fn reduced_blocks_are_the_full_blocks() {
    let full = planar_4r::Planar4r::default();
    let red = reduced_with(0.7, -1.2);
    let qa = SVector::<f64, 2>::new(0.3, 2.1);
    let m = full.mass_matrix(&SVector::<f64, 4>::new(0.3, 2.1, 0.7, -1.2));
    assert!((red.mass_matrix(&qa) - m.fixed_view::<2, 2>(0, 0)).amax() < 1e-15);
    assert!((red.coupling_matrix(&qa) - m.fixed_view::<2, 2>(0, 2)).amax() < 1e-15);
}

#[test]
fn free_reduced_motion_conserves_energy() {
    // planar_4r moves in a horizontal plane: with τ_a = 0 the kinetic energy is constant.
    let red = reduced_with(0.4, -0.9);
    let f = |x: &SVector<f64, 4>| -> SVector<f64, 4> {
        let (q, qd) = (
            SVector::<f64, 2>::new(x[0], x[1]),
            SVector::<f64, 2>::new(x[2], x[3]),
        );
        let qdd = red
            .forward_dynamics(&q, &qd, &SVector::zeros())
            .expect("finite");
        SVector::<f64, 4>::new(qd[0], qd[1], qdd[0], qdd[1])
    };
    let energy = |x: &SVector<f64, 4>| {
        let q = SVector::<f64, 2>::new(x[0], x[1]);
        let qd = SVector::<f64, 2>::new(x[2], x[3]);
        0.5 * (qd.transpose() * red.mass_matrix(&q) * qd)[0]
    };
    let mut x = SVector::<f64, 4>::new(0.1, 0.5, 2.0, -3.0);
    let e0 = energy(&x);
    let dt = 1e-3;
    for _ in 0..2000 {
        let k1 = f(&x);
        let k2 = f(&(x + k1 * (dt / 2.0)));
        let k3 = f(&(x + k2 * (dt / 2.0)));
        let k4 = f(&(x + k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    let drift = (energy(&x) - e0).abs() / e0;
    // RK4 at dt = 1e-3 over 2 s with |q̇| ~ 3 rad/s: local error ~ (ω dt)^5, drift well below 1e-8.
    assert!(drift < 1e-8, "relative energy drift {drift:e}");
}

/// The reduced Panda (left finger locked) against the full tree's KKT solution with `A`
/// selecting the finger's coordinate: `q̈_a`, the constraint force `λ`, and `M_aa`, `M_ab` equal to
/// the full model's blocks.
#[test]
fn reduced_tree_equals_kkt_solution() {
    use robodyn_tests::{panda_fingers, panda_left_finger_locked as red_mod};
    const N: usize = 9;
    let fixed = [7usize];
    let free: Vec<usize> = (0..N).filter(|i| !fixed.contains(i)).collect();
    let full = panda_fingers::PandaFingers::default();
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let mut coupled = 0.0f64;
    for _ in 0..50 {
        let qb: [f64; 1] = [rng.gen_range(0.0..0.04)];
        let red = red_mod::PandaLeftFingerLocked::new(red_mod::Params {
            panda_finger_joint1: qb[0],
        });
        let qa = SVector::<f64, 8>::from_fn(|_, _| rng.gen_range(-1.5..1.5));
        let qda = SVector::<f64, 8>::from_fn(|_, _| rng.gen_range(-2.0..2.0));
        let tau = SVector::<f64, N>::from_fn(|_, _| rng.gen_range(-5.0..5.0));
        let mut q = SVector::<f64, N>::zeros();
        let mut qd = SVector::<f64, N>::zeros();
        for (k, &i) in free.iter().enumerate() {
            q[i] = qa[k];
            qd[i] = qda[k];
        }
        for (k, &i) in fixed.iter().enumerate() {
            q[i] = qb[k];
        }
        let m = full.mass_matrix(&q);
        let n = full.inverse_dynamics(&q, &qd, &SVector::zeros());
        let md = DMatrix::from_fn(N, N, |i, j| m[(i, j)]);
        let nd = DVector::from_fn(N, |i, _| n[i]);
        let a = DMatrix::from_fn(fixed.len(), N, |r, c| if c == fixed[r] { 1.0 } else { 0.0 });
        let adq = DVector::zeros(fixed.len());
        let terms = ConstrainedTerms::new(&md, &nd, &a, &adq).expect("terms");
        let sol = kkt_solve(&terms, &DVector::from_fn(N, |i, _| tau[i])).expect("KKT");
        let tau_a = SVector::<f64, 8>::from_fn(|k, _| tau[free[k]]);
        let tau_b = SVector::<f64, 1>::from_fn(|k, _| tau[fixed[k]]);
        let qdd = red.forward_dynamics(&qa, &qda, &tau_a).expect("finite");
        let lambda = red.constraint_forces(&qa, &qda, &qdd, &tau_b);
        let scale = sol.qdd.amax().max(1.0);
        for (k, &i) in free.iter().enumerate() {
            assert!(
                (qdd[k] - sol.qdd[i]).abs() < 1e-9 * scale,
                "qdd[{k}] {} vs {}",
                qdd[k],
                sol.qdd[i]
            );
        }
        for &i in &fixed {
            assert!(sol.qdd[i].abs() < 1e-9 * scale);
        }
        let lscale = sol.lambda.amax().max(1.0);
        assert!(
            (lambda[0] - sol.lambda[0]).abs() < 1e-9 * lscale,
            "lambda {} vs {}",
            lambda[0],
            sol.lambda[0]
        );
        let maa = red.mass_matrix(&qa);
        let mab = red.coupling_matrix(&qa);
        for (r, &i) in free.iter().enumerate() {
            for (c, &j) in free.iter().enumerate() {
                assert!((maa[(r, c)] - m[(i, j)]).abs() < 1e-15);
            }
            for (c, &j) in fixed.iter().enumerate() {
                assert!((mab[(r, c)] - m[(i, j)]).abs() < 1e-15);
                coupled = coupled.max(m[(i, j)].abs());
            }
        }
        // the two fingers are on separate branches: no inertial coupling between them
        assert_eq!(m[(7, 8)], 0.0);
    }
    assert!(
        coupled > 1e-4,
        "the locked finger couples with the arm ({coupled:e})"
    );
}
