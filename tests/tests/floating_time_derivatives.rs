//! The time derivatives of every generated floating-base model (solo12, TALOS, the elastic
//! floating hand with its rotors) along a motion, each by an independent route:
//!
//! - `Ṁ` against `C + Cᵀ` (the generated Coriolis matrix, a separate derivation);
//! - `ġ` against a fourth-order central difference of the generated `g` along the
//!   constant-velocity curve `integrate(q, v t)` (its velocity at `t = 0` is exactly `v`);
//! - `τ̇_r` against the generated JVP along `(v, a, ȧ)` (the total derivative is the
//!   directional derivative along the motion's own tangent) and against a central difference of
//!   `τ_r` along `q(t) = integrate(q, v t)`, `v(t) = v + a t`, `a(t) = a + ȧ t`;
//! - the second derivatives `M̈`, `g̈`, `τ̈_r` against central differences of the first ones
//!   along the same curve (first-order agreement of the curve with the jet is all a first
//!   derivative needs).

use nalgebra::SVector;
use rand::Rng;
use robodyn::floating::integrate;
use robodyn::model::{FloatingDerivatives, FloatingTimeDerivatives};
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::floating_model_tests;
use robodyn_tests::sampling::rng;

fn rel<const R: usize, const C: usize>(
    got: &nalgebra::SMatrix<f64, R, C>,
    want: &nalgebra::SMatrix<f64, R, C>,
) -> f64 {
    (got - want).amax() / want.amax().max(1e-300)
}

fn random<const N: usize>(r: &mut impl Rng, s: f64) -> SVector<f64, N> {
    SVector::from_fn(|_, _| r.gen_range(-s..s))
}

fn check<R, const NQ: usize, const NV: usize>(name: &str)
where
    R: FloatingTimeDerivatives<NQ, NV> + FloatingDerivatives<NQ, NV> + Default,
{
    let model = R::default();
    let mut r = rng(123);
    let h = 1e-3;
    let mut worst = [0.0f64; 7];
    let mut jvp_checked = 0;
    for _ in 0..3 {
        let mut q = SVector::<f64, NQ>::from_fn(|_, _| r.gen_range(-1.0..1.0));
        let n = q.fixed_rows::<4>(3).norm();
        for k in 3..7 {
            q[k] /= n;
        }
        let (v, a, ad, add) = (
            random::<NV>(&mut r, 1.5),
            random::<NV>(&mut r, 2.0),
            random::<NV>(&mut r, 2.0),
            random::<NV>(&mut r, 2.0),
        );
        // the curve and its jet at time t (first order in t is all a first derivative needs)
        let at = |t: f64| {
            let qt = SVector::<f64, NQ>::from_column_slice(
                &integrate(q.as_slice(), v.as_slice(), t).expect("unit quaternion"),
            );
            (qt, v + a * t, a + ad * t, ad + add * t)
        };

        let md = model.mass_matrix_dot(&q, &v);
        let c = model.coriolis_matrix(&q, &v);
        let e0 = rel(&md, &(c + c.transpose()));
        assert!(e0 < 1e-12, "{name}: Ṁ against C + Cᵀ: {e0:.2e}");
        let mdd = model.mass_matrix_ddot(&q, &v, &a);
        let fd = derivative(
            |t| {
                let (qt, vt, _, _) = at(t);
                model.mass_matrix_dot(&qt, &vt)
            },
            h,
        );
        let e1 = rel(&mdd, &fd);
        assert!(e1 < 1e-8, "{name}: M̈ against a difference of Ṁ: {e1:.2e}");

        let gd = model.gravity_dot(&q, &v);
        let fd = derivative(|t| model.gravity(&at(t).0), h);
        let e2 = rel(&gd, &fd);
        assert!(e2 < 1e-8, "{name}: ġ against a difference of g: {e2:.2e}");
        let gdd = model.gravity_ddot(&q, &v, &a);
        let fd = derivative(
            |t| {
                let (qt, vt, _, _) = at(t);
                model.gravity_dot(&qt, &vt)
            },
            h,
        );
        let e3 = rel(&gdd, &fd);
        assert!(e3 < 1e-8, "{name}: g̈ against a difference of ġ: {e3:.2e}");

        let (tau, td, tdd) = model.inverse_dynamics_jet(&q, &v, &a, &ad, &add);
        let tau_full = model.inverse_dynamics(&q, &v, &a);
        assert!(tau.amax() > 0.0 && tau_full.amax() > 0.0);
        let jvp = model.inverse_dynamics_jvp(&q, &v, &a, &v, &a, &ad);
        let fd = derivative(
            |t| {
                let (qt, vt, at_, adt) = at(t);
                model.inverse_dynamics_jet(&qt, &vt, &at_, &adt, &add).0
            },
            h,
        );
        let e4 = rel(&td, &fd);
        assert!(e4 < 1e-8, "{name}: τ̇ against a difference of τ: {e4:.2e}");
        let fd = derivative(
            |t| {
                let (qt, vt, at_, adt) = at(t);
                model.inverse_dynamics_jet(&qt, &vt, &at_, &adt, &add).1
            },
            h,
        );
        let e5 = rel(&tdd, &fd);
        assert!(e5 < 1e-8, "{name}: τ̈ against a difference of τ̇: {e5:.2e}");
        // τ_r leaves out springs and friction, the JVP includes them: on a model without either
        // (τ_r = τ) the JVP along the motion is τ̇ itself
        let rigid = rel(&tau, &tau_full) < 1e-13;
        jvp_checked += usize::from(rigid);
        let e6 = if rigid {
            let e = rel(&td, &jvp);
            assert!(
                e < 1e-12,
                "{name}: τ̇ against the JVP along the motion: {e:.2e}"
            );
            e
        } else {
            0.0
        };
        for (w, e) in worst.iter_mut().zip([e0, e1, e2, e3, e4, e5, e6]) {
            *w = w.max(e);
        }
    }
    eprintln!(
        "{name}: Ṁ vs C+Cᵀ {:.1e}, M̈ {:.1e}, ġ {:.1e}, g̈ {:.1e}, τ̇ {:.1e}, τ̈ {:.1e}, τ̇ vs JVP {:.1e} ({jvp_checked} of 3 states: no springs or friction)",
        worst[0], worst[1], worst[2], worst[3], worst[4], worst[5], worst[6]
    );
}

robodyn_tests::for_each_floating_model!(floating_model_tests);
