//! The Coriolis matrix `C(q, v)` of every generated floating-base model (solo12, TALOS, the
//! elastic floating hand with its rotors) by its two defining properties, each by an independent
//! route: `C v` equals the generated `c(q, v)` (a separate recursion), and `C + Cᵀ` equals `Ṁ`
//! obtained by a fourth-order central difference of the generated `M` along the motion
//! `q(t) = integrate(q, v, t)`. Together with the entry-by-entry comparison with Pinocchio's
//! `computeCoriolisMatrix` (tests/pinocchio_floating.rs), this pins down the one `C` with
//! Pinocchio's body-sum convention.

use nalgebra::SVector;
use rand::Rng;
use robodyn::floating::integrate;
use robodyn::model::FloatingBase;
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::floating_model_tests;
use robodyn_tests::sampling::rng;

fn check<R: FloatingBase<NQ, NV> + Default, const NQ: usize, const NV: usize>(name: &str) {
    let model = R::default();
    let mut r = rng(77);
    let (mut worst_cv, mut worst_skew) = (0.0f64, 0.0f64);
    for _ in 0..4 {
        let mut q = SVector::<f64, NQ>::zeros();
        for i in 0..NQ {
            q[i] = r.gen_range(-1.0..1.0);
        }
        let v = SVector::<f64, NV>::from_fn(|_, _| r.gen_range(-2.0..2.0));
        let c = model.coriolis_matrix(&q, &v);
        let cv = c * v;
        let want = model.coriolis(&q, &v);
        let e = (cv - want).amax() / want.amax().max(1e-300);
        assert!(e < 1e-11, "{name}: C v against c: {e:.2e}");
        worst_cv = worst_cv.max(e);
        let m_at = |t: f64| {
            let qt = integrate(q.as_slice(), v.as_slice(), t).expect("unit quaternion");
            model.mass_matrix(&SVector::from_column_slice(&qt))
        };
        let mdot = derivative(m_at, 1e-3);
        let e = (c + c.transpose() - mdot).amax() / mdot.amax().max(1e-300);
        assert!(
            e < 1e-8,
            "{name}: C + Cᵀ against Ṁ (finite difference): {e:.2e}"
        );
        worst_skew = worst_skew.max(e);
    }
    eprintln!("{name}: C v vs c {worst_cv:.1e}, C + Cᵀ vs Ṁ {worst_skew:.1e}");
}

robodyn_tests::for_each_floating_model!(floating_model_tests);
