//! The partial derivatives of every generated floating-base model (solo12, TALOS, the elastic
//! floating hand with its rotors) against fourth-order central differences of the generated
//! value functions: `∂τ/∂q` column `j` along the tangent curve `integrate(q, t e_j, 1)` (the
//! base's rotation and displacement in base coordinates, as Pinocchio differentiates), `∂τ/∂v`
//! along `v + t e_j`, `∂g/∂q` likewise; `M⁻¹` against `M`; the forward dynamics' derivatives
//! against differences of the generated forward dynamics; the JVP against the Jacobians. The
//! entry-by-entry comparison with Pinocchio's `computeRNEADerivatives` and
//! `computeABADerivatives` is in tests/pinocchio_floating.rs.

use nalgebra::{SMatrix, SVector};
use rand::Rng;
use robodyn::floating::integrate;
use robodyn::model::FloatingDerivatives;
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::floating_model_tests;
use robodyn_tests::sampling::rng;

/// A random configuration with a unit quaternion.
fn configuration<const NQ: usize>(r: &mut impl Rng) -> SVector<f64, NQ> {
    let mut q = SVector::<f64, NQ>::from_fn(|_, _| r.gen_range(-1.0..1.0));
    let n = q.fixed_rows::<4>(3).norm();
    for k in 3..7 {
        q[k] /= n;
    }
    q
}

/// `q ⊕ t e_j`.
fn moved<const NQ: usize, const NV: usize>(
    q: &SVector<f64, NQ>,
    j: usize,
    t: f64,
) -> SVector<f64, NQ> {
    let mut d = SVector::<f64, NV>::zeros();
    d[j] = t;
    SVector::from_column_slice(
        &integrate(q.as_slice(), d.as_slice(), 1.0).expect("unit quaternion"),
    )
}

/// Central differences of `f(q, v, w)` column by column: the first matrix along the tangent
/// curves `q ⊕ t e_j` (or, with `along_w`, left zero), the second along `v + t e_j` (with `along_w`:
/// along `w = t e_j`, `v` held).
fn differences<const NQ: usize, const NV: usize>(
    f: impl Fn(&SVector<f64, NQ>, &SVector<f64, NV>, &SVector<f64, NV>) -> SVector<f64, NV>,
    q: &SVector<f64, NQ>,
    v: &SVector<f64, NV>,
    along_w: bool,
    h: f64,
) -> (SMatrix<f64, NV, NV>, SMatrix<f64, NV, NV>) {
    let (mut dq, mut dv) = (
        SMatrix::<f64, NV, NV>::zeros(),
        SMatrix::<f64, NV, NV>::zeros(),
    );
    let zero = SVector::<f64, NV>::zeros();
    for j in 0..NV {
        let mut e = SVector::<f64, NV>::zeros();
        e[j] = 1.0;
        if !along_w {
            dq.set_column(
                j,
                &derivative(|t| f(&moved::<NQ, NV>(q, j, t), v, &zero), h),
            );
            dv.set_column(j, &derivative(|t| f(q, &(v + e * t), &zero), h));
        } else {
            dv.set_column(j, &derivative(|t| f(q, v, &(e * t)), h));
        }
    }
    (dq, dv)
}

/// Largest entry of `got − want` relative to the largest entry of `want`.
fn rel<const R: usize, const C: usize>(got: &SMatrix<f64, R, C>, want: &SMatrix<f64, R, C>) -> f64 {
    (got - want).amax() / want.amax().max(1e-300)
}

fn check<R, const NQ: usize, const NV: usize>(name: &str)
where
    R: FloatingDerivatives<NQ, NV> + Default,
{
    let model = R::default();
    let mut r = rng(91);
    let h = 1e-4;
    let mut worst = [0.0f64; 6];
    for _ in 0..2 {
        let q = configuration::<NQ>(&mut r);
        let v = SVector::<f64, NV>::from_fn(|_, _| r.gen_range(-1.5..1.5));
        let a = SVector::<f64, NV>::from_fn(|_, _| r.gen_range(-3.0..3.0));
        let (dq, dv) = model.inverse_dynamics_derivatives(&q, &v, &a);
        let dg = model.gravity_derivative(&q);
        let (fq, fv) = differences(|q, v, _| model.inverse_dynamics(q, v, &a), &q, &v, false, h);
        let (fg, _) = differences(|q, _, _| model.gravity(q), &q, &v, false, h);
        let errs = [rel(&dq, &fq), rel(&dv, &fv), rel(&dg, &fg)];
        for (what, e) in ["∂τ/∂q", "∂τ/∂v", "∂g/∂q"].iter().zip(errs) {
            assert!(
                e < 1e-7,
                "{name}: {what} against finite differences: {e:.2e}"
            );
        }

        let m = model.mass_matrix(&q);
        let minv = model.mass_matrix_inverse(&q);
        let e_inv = (minv * m - SMatrix::<f64, NV, NV>::identity()).amax();
        assert!(e_inv < 1e-9, "{name}: M⁻¹ M − I: {e_inv:.2e}");

        let tau = model.inverse_dynamics(&q, &v, &a);
        let (aq, av, at) = model
            .forward_dynamics_derivatives(&q, &v, &tau)
            .expect("positive definite M");
        let fd = |q: &SVector<f64, NQ>, v: &SVector<f64, NV>, tau: &SVector<f64, NV>| {
            model
                .forward_dynamics(q, v, tau)
                .expect("positive definite M")
        };
        let (gq, gv) = differences(|q, v, _| fd(q, v, &tau), &q, &v, false, h);
        // ∂a/∂τ by differences in τ (the forward dynamics is affine in τ)
        let (_, gt) = differences(|_, _, t| fd(&q, &v, &(tau + t)), &q, &v, true, h);
        let e_fd = [rel(&aq, &gq), rel(&av, &gv), rel(&at, &gt)];
        let checks = [("∂a/∂q", 1e-7), ("∂a/∂v", 1e-7), ("∂a/∂τ", 1e-8)];
        for ((what, tol), e) in checks.iter().zip(e_fd) {
            assert!(
                e < *tol,
                "{name}: {what} against finite differences: {e:.2e}"
            );
        }

        let (ddq, ddv, dda) = (
            SVector::<f64, NV>::from_fn(|_, _| r.gen_range(-1.0..1.0)),
            SVector::<f64, NV>::from_fn(|_, _| r.gen_range(-1.0..1.0)),
            SVector::<f64, NV>::from_fn(|_, _| r.gen_range(-1.0..1.0)),
        );
        let jvp = model.inverse_dynamics_jvp(&q, &v, &a, &ddq, &ddv, &dda);
        let want = dq * ddq + dv * ddv + m * dda;
        let e_jvp = rel(&jvp, &want);
        assert!(
            e_jvp < 1e-12,
            "{name}: JVP against the Jacobians: {e_jvp:.2e}"
        );
        for (w, e) in worst
            .iter_mut()
            .zip([errs[0], errs[1], errs[2], e_fd[0], e_fd[1], e_jvp])
        {
            *w = w.max(e);
        }
    }
    eprintln!(
        "{name}: ∂τ/∂q {:.1e}, ∂τ/∂v {:.1e}, ∂g/∂q {:.1e}, ∂a/∂q {:.1e}, ∂a/∂v {:.1e}, JVP {:.1e}",
        worst[0], worst[1], worst[2], worst[3], worst[4], worst[5]
    );
}

robodyn_tests::for_each_floating_model!(floating_model_tests);
