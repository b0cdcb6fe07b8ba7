//! The reduced dynamics of a floating-base robot with joints held fixed: solo12 with its
//! front-left leg (`fl_haa`, `fl_hfe`, `fl_kfe`) locked at random angles, the base still free.
//! Against the full solo12 by an independent route: the constrained forward dynamics of the
//! full model with the constraint `q_b = q_b,d` (`robodyn::constrained::kkt_solve` on the full
//! `M` and `τ(q, v, 0)`) gives the same accelerations and the same constraint forces; the
//! reduced `M_aa`, `M_ab` are the full `M`'s blocks; the reduced model checks its quaternion.

use nalgebra::{DMatrix, DVector, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::constrained::{ConstrainedTerms, kkt_solve};
use robodyn::model::DynamicsError;
use robodyn_tests::{solo12, solo12_leg_locked as red_mod};

#[test]
fn solo12_with_a_locked_leg_matches_the_constrained_full_model() {
    const NV: usize = 18;
    assert_eq!(red_mod::NA, 15);
    assert_eq!(red_mod::NQ, 16);
    assert_eq!(red_mod::FIXED, ["fl_haa", "fl_hfe", "fl_kfe"]);
    assert_eq!(red_mod::FREE[..6], solo12::COORDINATES[..6]);
    // velocity coordinates: the base's six, then the joints (fl_* are joints 0..3)
    let fixed = [6usize, 7, 8];
    let free: Vec<usize> = (0..NV).filter(|i| !fixed.contains(i)).collect();
    let full = solo12::Solo12::default();
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let mut coupled = 0.0f64;
    for _ in 0..20 {
        let qb: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-1.5..1.5));
        let red = red_mod::Solo12LegLocked::new(red_mod::Params {
            fl_haa: qb[0],
            fl_hfe: qb[1],
            fl_kfe: qb[2],
        });
        // the reduced configuration: base position and unit quaternion, then the free joints
        let mut qa = SVector::<f64, 16>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let n = qa.fixed_rows::<4>(3).norm();
        for k in 3..7 {
            qa[k] /= n;
        }
        let va = SVector::<f64, 15>::from_fn(|_, _| rng.gen_range(-2.0..2.0));
        let tau = SVector::<f64, NV>::from_fn(|_, _| rng.gen_range(-5.0..5.0));
        let mut q = SVector::<f64, 19>::zeros();
        q.fixed_rows_mut::<7>(0).copy_from(&qa.fixed_rows::<7>(0));
        let mut v = SVector::<f64, NV>::zeros();
        for (k, &i) in free.iter().enumerate() {
            v[i] = va[k];
            if i >= 6 {
                q[i + 1] = qa[k + 1];
            }
        }
        for (k, &i) in fixed.iter().enumerate() {
            q[i + 1] = qb[k];
        }
        let m = full.mass_matrix(&q);
        let nle = full.inverse_dynamics(&q, &v, &SVector::zeros());
        let md = DMatrix::from_fn(NV, NV, |i, j| m[(i, j)]);
        let nd = DVector::from_fn(NV, |i, _| nle[i]);
        let a = DMatrix::from_fn(
            fixed.len(),
            NV,
            |r, c| if c == fixed[r] { 1.0 } else { 0.0 },
        );
        let adq = DVector::zeros(fixed.len());
        let terms = ConstrainedTerms::new(&md, &nd, &a, &adq).expect("terms");
        let sol = kkt_solve(&terms, &DVector::from_fn(NV, |i, _| tau[i])).expect("KKT");
        let tau_a = SVector::<f64, 15>::from_fn(|k, _| tau[free[k]]);
        let tau_b = SVector::<f64, 3>::from_fn(|k, _| tau[fixed[k]]);
        let acc = red
            .forward_dynamics(&qa, &va, &tau_a)
            .expect("positive definite");
        let lambda = red.constraint_forces(&qa, &va, &acc, &tau_b);
        let scale = sol.qdd.amax().max(1.0);
        for (k, &i) in free.iter().enumerate() {
            assert!(
                (acc[k] - sol.qdd[i]).abs() < 1e-9 * scale,
                "a[{k}] {} vs {}",
                acc[k],
                sol.qdd[i]
            );
        }
        let lscale = sol.lambda.amax().max(1.0);
        for k in 0..3 {
            assert!(
                (lambda[k] - sol.lambda[k]).abs() < 1e-9 * lscale,
                "lambda[{k}] {} vs {}",
                lambda[k],
                sol.lambda[k]
            );
        }
        let maa = red.mass_matrix(&qa);
        let mab = red.coupling_matrix(&qa);
        let mscale = m.amax();
        for (r, &i) in free.iter().enumerate() {
            for (c, &j) in free.iter().enumerate() {
                assert!((maa[(r, c)] - m[(i, j)]).abs() < 1e-14 * mscale);
            }
            for (c, &j) in fixed.iter().enumerate() {
                assert!((mab[(r, c)] - m[(i, j)]).abs() < 1e-14 * mscale);
                coupled = coupled.max(m[(i, j)].abs());
            }
        }
        // the zero-force torque makes the constraint force vanish
        let tb0 = red
            .zero_force_torque(&qa, &va, &tau_a)
            .expect("positive definite");
        let l0 = red.constraint_forces(&qa, &va, &acc, &tb0);
        assert!(l0.amax() < 1e-12 * lscale, "{l0:?}");
    }
    // the locked leg's mass moves with the base: the coupling is not zero
    assert!(coupled > 1e-3, "coupling {coupled:e}");
    // a quaternion of zero norm is an error
    let red = red_mod::Solo12LegLocked::default();
    let err = red
        .forward_dynamics(&SVector::zeros(), &SVector::zeros(), &SVector::zeros())
        .expect_err("zero quaternion");
    assert!(matches!(err, DynamicsError::Configuration(_)), "{err:?}");
}
