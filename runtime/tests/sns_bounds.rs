//! Bound shaping: the shaped bounds keep the joint within its position, velocity and acceleration
//! limits over one period (checked by simulating the period), inconsistent cases are reported or
//! relaxed as documented, and the shaped bounds plug into SNS.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test code: unwraps of known-good values, index loops over parallel arrays

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::nalgebra::{DMatrix, DVector};
use robodyn::sns::{JointLimits, Method, Problem, ShapingPolicy, SnsError, solve};

fn limits(qmin: &[f64], qmax: &[f64], v: &[f64], a: &[f64]) -> JointLimits {
    JointLimits::new(
        DVector::from_column_slice(qmin),
        DVector::from_column_slice(qmax),
        DVector::from_column_slice(v),
        DVector::from_column_slice(a),
    )
    .unwrap()
}

#[test]
fn velocity_bounds_keep_position_and_stopping_distance() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..2000 {
        let qmin = -rng.gen_range(0.5..2.0);
        let qmax = rng.gen_range(0.5..2.0);
        let v = rng.gen_range(0.1..3.0);
        let a = rng.gen_range(0.5..20.0);
        let t = rng.gen_range(1e-3..0.05);
        let q = rng.gen_range(qmin..=qmax);
        let lim = limits(&[qmin], &[qmax], &[v], &[a]);
        let b = lim
            .velocity_bounds(&DVector::from_vec(vec![q]), t, ShapingPolicy::Strict)
            .unwrap();
        let (lo, hi) = (b.lower()[0], b.upper()[0]);
        assert!(
            lo <= 0.0 && 0.0 <= hi,
            "q inside the limits: zero velocity is admissible"
        );
        for u in [lo, hi] {
            // Within one period the position stays inside, the speed below V, and braking at A
            // from speed u stops before the limit: u² ≤ 2 A · distance.
            assert!(q + u * t <= qmax + 1e-12 && q + u * t >= qmin - 1e-12);
            assert!(u.abs() <= v + 1e-15);
            let distance = if u > 0.0 { qmax - q } else { q - qmin };
            assert!(u * u <= 2.0 * a * distance + 1e-12);
        }
        // Tightness: each bound equals one of its three terms.
        let hi_terms = [(qmax - q) / t, v, (2.0 * a * (qmax - q)).sqrt()];
        assert!(hi_terms.contains(&hi));
    }
}

#[test]
fn acceleration_bounds_keep_position_velocity_and_acceleration() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut consistent = 0;
    let mut inconsistent = 0;
    for _ in 0..4000 {
        let (qmin, qmax) = (-1.0, 1.0);
        let v = rng.gen_range(0.5..3.0);
        let a = rng.gen_range(1.0..30.0);
        let t = rng.gen_range(1e-3..0.05);
        let q = rng.gen_range(-1.0..=1.0);
        let qd = rng.gen_range(-1.2 * v..1.2 * v);
        let lim = limits(&[qmin], &[qmax], &[v], &[a]);
        let (qv, qdv) = (DVector::from_vec(vec![q]), DVector::from_vec(vec![qd]));
        match lim.acceleration_bounds(&qv, &qdv, t, ShapingPolicy::Strict) {
            Ok(b) => {
                consistent += 1;
                let (lo, hi) = (b.lower()[0], b.upper()[0]);
                for u in [lo, hi, 0.5 * (lo + hi)] {
                    let q_next = q + qd * t + 0.5 * u * t * t;
                    let qd_next = qd + u * t;
                    assert!(q_next <= qmax + 1e-12 && q_next >= qmin - 1e-12);
                    assert!(qd_next.abs() <= v + 1e-12);
                    assert!(u.abs() <= a + 1e-12);
                }
                // The relaxed policy changes nothing when the strict bounds are consistent.
                let r = lim
                    .acceleration_bounds(&qv, &qdv, t, ShapingPolicy::Relax)
                    .unwrap();
                assert_eq!((r.lower()[0], r.upper()[0]), (lo, hi));
            }
            Err(SnsError::InconsistentShapedBounds {
                joint: 0,
                lower,
                upper,
            }) => {
                inconsistent += 1;
                assert!(lower > upper);
                let r = lim
                    .acceleration_bounds(&qv, &qdv, t, ShapingPolicy::Relax)
                    .unwrap();
                let (lo, hi) = (r.lower()[0], r.upper()[0]);
                assert!(
                    lo <= hi && lo >= -a && hi <= a,
                    "relaxed bounds stay within ±A"
                );
                // Relaxed bounds collapse to full braking against the direction of the violation.
                assert_eq!(lo, hi);
                assert!(
                    if qd > 0.0 { lo == -a } else { lo == a },
                    "q {q} qd {qd} -> {lo}"
                );
            }
            Err(e) => panic!("unexpected {e}"),
        }
    }
    assert!(
        consistent > 100 && inconsistent > 100,
        "{consistent} {inconsistent}"
    );
}

#[test]
fn inconsistent_acceleration_bounds_example() {
    // q = 0.99 rad moving at 2 rad/s toward Q_max = 1 with A_max = 10, T = 10 ms: stopping within
    // the period needs q̈ ≤ 2 (1 − 0.99 − 0.02)/1e-4 = −200 < −A_max.
    let lim = limits(&[-1.0], &[1.0], &[2.0], &[10.0]);
    let (q, qd) = (DVector::from_vec(vec![0.99]), DVector::from_vec(vec![2.0]));
    let err = lim
        .acceleration_bounds(&q, &qd, 0.01, ShapingPolicy::Strict)
        .unwrap_err();
    match err {
        SnsError::InconsistentShapedBounds {
            joint,
            lower,
            upper,
        } => {
            assert_eq!(joint, 0);
            assert_eq!(lower, -10.0);
            assert!((upper - -200.0).abs() < 1e-9);
        }
        other => panic!("{other}"),
    }
    assert!(err.to_string().contains("inconsistent"));
    let b = lim
        .acceleration_bounds(&q, &qd, 0.01, ShapingPolicy::Relax)
        .unwrap();
    assert_eq!((b.lower()[0], b.upper()[0]), (-10.0, -10.0));
}

#[test]
fn velocity_bounds_outside_the_position_limits_push_back() {
    // q = 1.01 beyond Q_max = 1: the only admissible velocities move back, at most V:
    // [−V, (Q_max − q)/T] = [−2, −1].
    let lim = limits(&[-1.0], &[1.0], &[2.0], &[10.0]);
    let b = lim
        .velocity_bounds(&DVector::from_vec(vec![1.01]), 0.01, ShapingPolicy::Strict)
        .unwrap();
    assert!((b.upper()[0] - -1.0).abs() < 1e-12 && b.lower()[0] == -2.0);
    // Further (1.05): returning within one period would need −5 rad/s < −V: inconsistent.
    let q = DVector::from_vec(vec![1.05]);
    assert!(matches!(
        lim.velocity_bounds(&q, 0.01, ShapingPolicy::Strict),
        Err(SnsError::InconsistentShapedBounds { .. })
    ));
    let b = lim.velocity_bounds(&q, 0.01, ShapingPolicy::Relax).unwrap();
    assert_eq!((b.lower()[0], b.upper()[0]), (-2.0, -2.0));
}

#[test]
fn invalid_limits_are_rejected() {
    let v = |x: &[f64]| DVector::from_column_slice(x);
    assert!(matches!(
        JointLimits::new(v(&[1.0]), v(&[0.0]), v(&[1.0]), v(&[1.0])),
        Err(SnsError::InvertedBounds { joint: 0, .. })
    ));
    assert!(matches!(
        JointLimits::new(v(&[0.0]), v(&[1.0]), v(&[-1.0]), v(&[1.0])),
        Err(SnsError::NegativeLimit {
            what: "velocity limit",
            ..
        })
    ));
    assert!(matches!(
        JointLimits::new(v(&[0.0]), v(&[f64::NAN]), v(&[1.0]), v(&[1.0])),
        Err(SnsError::NonFinite { .. })
    ));
    let lim = limits(&[-1.0], &[1.0], &[1.0], &[1.0]);
    for t in [0.0, -0.01, f64::NAN] {
        assert!(matches!(
            lim.velocity_bounds(&v(&[0.0]), t, ShapingPolicy::Strict),
            Err(SnsError::InvalidParameter {
                what: "sampling period",
                ..
            })
        ));
    }
    assert!(matches!(
        lim.acceleration_bounds(&v(&[0.0, 0.0]), &v(&[0.0]), 0.01, ShapingPolicy::Strict),
        Err(SnsError::DimensionMismatch { .. })
    ));
}

#[test]
fn shaped_acceleration_bounds_drive_sns() {
    // The seed robot moving, with a joint close to its limit: SNS at the acceleration level with
    // drift J̇q̇ and the shaped bounds keeps every joint within them.
    let lim = limits(
        &[-3.0; 4],
        &[3.0, 3.0, 3.0, 0.5],
        &[2.0; 4],
        &[9.0, 6.0, 4.0, 2.0],
    );
    let q = DVector::from_vec(vec![0.0, 1.0, 0.0, 0.4997]);
    let qd = DVector::from_vec(vec![0.1, -0.2, 0.3, 0.05]);
    let bounds = lim
        .acceleration_bounds(&q, &qd, 0.01, ShapingPolicy::Relax)
        .unwrap();
    let j = DMatrix::from_row_slice(2, 4, &[-0.4, -0.4, -0.2, 0.0, 0.0, -0.2, -0.2, -0.2]);
    let drift = DVector::from_vec(vec![0.05, -0.02]);
    let p = Problem::new(j.clone(), DVector::from_vec(vec![5.0, 0.0]), bounds.clone())
        .unwrap()
        .with_drift(drift.clone())
        .unwrap();
    for method in [Method::Basic, Method::Optimal] {
        let sol = solve(&p, method, &Default::default()).unwrap();
        for i in 0..4 {
            assert!(sol.u[i] >= bounds.lower()[i] && sol.u[i] <= bounds.upper()[i]);
        }
        let r = &j * &sol.u + &drift - DVector::from_vec(vec![5.0, 0.0]) * sol.scale;
        assert!(r.amax() < 1e-12);
        // Joint 4 cannot stop before its limit within the period (it would need
        // 2 (0.5 − 0.4997 − 0.0005)/1e-4 = −4 < −A₄): relaxed to full braking, q̈₄ = −2.
        assert_eq!((bounds.lower()[3], bounds.upper()[3]), (-2.0, -2.0));
        assert_eq!(sol.u[3], -2.0);
    }
}
