//! Feedback linearization of the all-elastic reduced-model robots (the seed's 2R and the elastic
//! Panda), by independent routes:
//! - `linearizing_state`'s `q̈` against the link rows of the inverse dynamics (they vanish), and
//!   its `q⁽³⁾` against a central difference of that `q̈` along the motion;
//! - the closed loop is `q⁽⁴⁾ = v`: under the torque of `feedback_linearization`, a central
//!   difference of `q⁽³⁾` along the motion that the forward dynamics produces equals `v`;
//! - tracking from a perturbed state: the simulated link error (RK4 on the full elastic model)
//!   follows the linear error dynamics of the chosen poles, integrated separately with the same
//!   step, to 1e-7 rad, and falls below 1% of its peak within 2 s (motors start at the link
//!   angles, springs unloaded, so the transient starts with the gravity-driven acceleration);
//! - unstable poles are refused.

// The desired trajectory writes the five derivatives of one joint together, by index.
#![allow(clippy::needless_range_loop)]

use nalgebra::SVector;
use robodyn::elastic::{
    ElasticControl, GainError, Tracking, feedback_linearization, linearizing_state,
};
use robodyn_tests::finite_difference::derivative;

fn stack<const L: usize, const N: usize>(
    a: &SVector<f64, L>,
    b: &SVector<f64, L>,
) -> SVector<f64, N> {
    let mut v = SVector::<f64, N>::zeros();
    v.fixed_rows_mut::<L>(0).copy_from(a);
    v.fixed_rows_mut::<L>(L).copy_from(b);
    v
}

fn split<const L: usize, const N: usize>(
    x: &SVector<f64, N>,
) -> (SVector<f64, L>, SVector<f64, L>) {
    (
        x.fixed_rows::<L>(0).into_owned(),
        x.fixed_rows::<L>(L).into_owned(),
    )
}

fn assert_close<const L: usize>(
    got: &SVector<f64, L>,
    want: &SVector<f64, L>,
    tol: f64,
    what: &str,
) {
    let err = (got - want).amax();
    let scale = got.amax() + want.amax();
    assert!(
        err <= tol * scale + 1e-12,
        "{what}: error {err:e} (scale {scale:e})\n got {got}\nwant {want}"
    );
}

/// A deterministic pseudo-random vector in [−a, a].
fn vector<const L: usize>(seed: u64, a: f64) -> SVector<f64, L> {
    SVector::<f64, L>::from_fn(|i, _| {
        a * ((seed as f64 * 12.9898 + i as f64 * 78.233).sin() * 43758.5453).fract()
    })
}

fn check<R, const L: usize, const N: usize>(r: &R, name: &str)
where
    R: ElasticControl<L, N>,
{
    for trial in 0..3u64 {
        let q = vector::<L>(10 + trial, 1.5);
        let qd = vector::<L>(20 + trial, 1.0);
        let theta = q + vector::<L>(30 + trial, 0.01);
        let theta_dot = qd + vector::<L>(40 + trial, 0.05);
        let v = vector::<L>(50 + trial, 20.0);
        let (qdd, q3) =
            linearizing_state::<R, L, N>(r, &q, &qd, &theta, &theta_dot).expect("state");
        let u = feedback_linearization::<R, L, N>(r, &q, &qd, &theta, &theta_dot, &v).expect("u");
        let tau = stack::<L, N>(&SVector::zeros(), &u);
        let x = stack::<L, N>(&q, &theta);
        let vel = stack::<L, N>(&qd, &theta_dot);
        let acc = r
            .forward_dynamics(&x, &vel, &tau)
            .expect("forward dynamics");
        // q̈ solves the link equations of the inverse dynamics (a different program from the
        // forward dynamics that produced it): their rows vanish at (x, ẋ, (q̈, θ̈)) for any θ̈
        let link_rows = r.inverse_dynamics(&x, &vel, &stack::<L, N>(&qdd, &SVector::zeros()));
        let scale = 1.0 + r.joint_forces(&x, &vel).amax();
        let residual = link_rows.fixed_rows::<L>(0).amax();
        assert!(
            residual <= 1e-12 * scale,
            "{name}: link equations at linearizing_state's qdd: residual {residual:e} (scale {scale:e})"
        );
        // along the motion x(t) = x + t ẋ, ẋ(t) = ẋ + t ẍ (first order is all a first
        // derivative needs)
        let along = |t: f64| {
            let (q, th) = split::<L, N>(&(x + vel * t));
            let (qd, thd) = split::<L, N>(&(vel + acc * t));
            linearizing_state::<R, L, N>(r, &q, &qd, &th, &thd).expect("state")
        };
        let h = 1e-4;
        assert_close(
            &q3,
            &derivative(|t| along(t).0, h),
            1e-7,
            &format!("{name}: q3"),
        );
        // second order path for q⁽⁴⁾: q3 depends on (x, ẋ) and ẋ's rate is the acceleration
        // under u
        let q4 = derivative(|t| along(t).1, h);
        assert_close(
            &q4,
            &v,
            1e-6,
            &format!("{name} trial {trial}: closed loop q4 = v"),
        );
    }

    // tracking from a perturbed initial state
    let ctrl = Tracking::from_poles([-6.0, -7.0, -8.0, -9.0]).expect("stable poles");
    let desired = |t: f64| -> [SVector<f64, L>; 5] {
        let mut d = [SVector::<f64, L>::zeros(); 5];
        for i in 0..L {
            let w = 1.5 + 0.2 * i as f64;
            let (s, c) = (w * t + 0.3 * i as f64).sin_cos();
            let a = 0.3;
            d[0][i] = a * s;
            d[1][i] = a * w * c;
            d[2][i] = -a * w * w * s;
            d[3][i] = -a * w.powi(3) * c;
            d[4][i] = a * w.powi(4) * s;
        }
        d
    };
    let d0 = desired(0.0);
    let q0 = d0[0] + SVector::<f64, L>::repeat(0.05);
    // motors at the static deflection of the desired start (so the links start near rest)
    let mut x = stack::<L, N>(&q0, &q0);
    let mut v = stack::<L, N>(&d0[1], &d0[1]);
    let (qdd0, q30) = linearizing_state::<R, L, N>(r, &q0, &d0[1], &q0, &d0[1]).expect("state");
    let mut e = [d0[0] - q0, SVector::zeros(), d0[2] - qdd0, d0[3] - q30];
    let e0 = e[0].amax();
    let k = ctrl.gains;
    let lin = |e: &[SVector<f64, L>; 4]| -> [SVector<f64, L>; 4] {
        [
            e[1],
            e[2],
            e[3],
            -(e[3] * k[3] + e[2] * k[2] + e[1] * k[1] + e[0] * k[0]),
        ]
    };
    let f = |t: f64, x: &SVector<f64, N>, v: &SVector<f64, N>| -> SVector<f64, N> {
        let (q, th) = split::<L, N>(x);
        let (qd, thd) = split::<L, N>(v);
        let u = ctrl
            .torque::<R, L, N>(r, &desired(t), &q, &qd, &th, &thd)
            .expect("torque");
        r.forward_dynamics(x, v, &stack::<L, N>(&SVector::zeros(), &u))
            .expect("forward dynamics")
    };
    let dt = 1e-3;
    let mut worst: f64 = 0.0;
    let mut peak: f64 = e0;
    for step in 0..2000 {
        let t = step as f64 * dt;
        let a1 = f(t, &x, &v);
        let (x2, v2) = (x + v * (dt / 2.0), v + a1 * (dt / 2.0));
        let a2 = f(t + dt / 2.0, &x2, &v2);
        let (x3, v3) = (x + v2 * (dt / 2.0), v + a2 * (dt / 2.0));
        let a3 = f(t + dt / 2.0, &x3, &v3);
        let (x4, v4) = (x + v3 * dt, v + a3 * dt);
        let a4 = f(t + dt, &x4, &v4);
        x += (v + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
        v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
        // the linear error dynamics, same RK4 step
        let add =
            |a: &[SVector<f64, L>; 4], b: &[SVector<f64, L>; 4], s: f64| -> [SVector<f64, L>; 4] {
                [
                    a[0] + b[0] * s,
                    a[1] + b[1] * s,
                    a[2] + b[2] * s,
                    a[3] + b[3] * s,
                ]
            };
        let k1 = lin(&e);
        let k2 = lin(&add(&e, &k1, dt / 2.0));
        let k3 = lin(&add(&e, &k2, dt / 2.0));
        let k4 = lin(&add(&e, &k3, dt));
        for i in 0..4 {
            e[i] += (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * (dt / 6.0);
        }
        let (q, _) = split::<L, N>(&x);
        let err = desired(t + dt)[0] - q;
        worst = worst.max((err - e[0]).amax());
        peak = peak.max(err.amax());
    }
    let (q, _) = split::<L, N>(&x);
    let final_err = (desired(2.0)[0] - q).amax();
    eprintln!(
        "{name}: tracking error {e0:.2e} (peak {peak:.2e}) -> {final_err:.2e} rad in 2 s; deviation from the linear error dynamics {worst:.2e} rad"
    );
    assert!(
        worst < 1e-7,
        "{name}: closed loop deviates from the linear error dynamics by {worst:e}"
    );
    assert!(
        final_err < 1e-2 * peak,
        "{name}: error peak {peak:e} -> {final_err:e}"
    );
}

#[test]
fn planar_2r_elastic_is_linearized_exactly() {
    use robodyn_tests::planar_2r_elastic_simplified as m;
    check::<_, 2, 4>(
        &m::Planar2rElasticSimplified::default(),
        "planar_2r_elastic_simplified",
    );
}

#[test]
fn elastic_panda_is_linearized_exactly() {
    use robodyn_tests::panda_elastic as m;
    check::<_, 7, 14>(&m::PandaElastic::default(), "panda_elastic");
}

#[test]
fn unstable_poles_are_refused() {
    assert_eq!(
        Tracking::from_poles([-1.0, -2.0, 0.5, -3.0]),
        Err(GainError::UnstablePole(0.5))
    );
    assert!(Tracking::from_poles([-1.0, f64::NAN, -2.0, -3.0]).is_err());
    // (s + 1)(s + 2)(s + 3)(s + 4) = s⁴ + 10 s³ + 35 s² + 50 s + 24
    let t = Tracking::from_poles([-1.0, -2.0, -3.0, -4.0]).expect("stable");
    assert_eq!(t.gains, [24.0, 50.0, 35.0, 10.0]);
}
