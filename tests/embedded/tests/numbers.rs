//! The no_std generated code computes what it should: the f32 elastic 2R against the closed-form
//! inertia matrix of the seed (with a1 including m2·dc2²), the f64 4R against the seed's Jacobian.

use nalgebra::{SMatrix, SVector};
use robodyn_embedded_check::{planar_2r_elastic, planar_4r};

#[test]
fn elastic_2r_f32_matches_the_closed_form() {
    let r = planar_2r_elastic::Planar2rElastic::default();
    let p = *r.params();
    for k in 0..50 {
        let t2 = -3.0 + 0.12 * k as f32;
        let q = SVector::<f32, 4>::new(0.3, t2, -0.2, 0.9);
        let m = r.mass_matrix(&q);
        let a1 = p.I1
            + p.m1 * p.dc1 * p.dc1
            + p.I2
            + p.m2 * p.dc2 * p.dc2
            + p.m2 * p.l1 * p.l1
            + p.Im2
            + p.mm2 * p.l1 * p.l1;
        let a2 = p.m2 * p.l1 * p.dc2;
        let a3 = p.I2 + p.m2 * p.dc2 * p.dc2;
        let c2 = t2.cos();
        let expected = SMatrix::<f32, 4, 4>::from_row_slice(&[
            a1 + 2.0 * a2 * c2,
            a3 + a2 * c2,
            0.0,
            p.Im2,
            a3 + a2 * c2,
            a3,
            0.0,
            0.0,
            0.0,
            0.0,
            p.Im1,
            0.0,
            p.Im2,
            0.0,
            0.0,
            p.Im2,
        ]);
        assert!(
            (m - expected).amax() < 1e-6 * expected.amax(),
            "{m} vs {expected}"
        );
    }
}

#[test]
fn planar_4r_no_std_jacobian_is_the_seeds() {
    let r = planar_4r::Planar4r::default();
    let h = core::f64::consts::FRAC_PI_2;
    let j = r.tool_planar_jacobian(&SVector::<f64, 4>::new(0.0, h, 0.0, h));
    let expected = [[-0.4, -0.4, -0.2, 0.0], [0.0, -0.2, -0.2, -0.2]];
    for (i, row) in expected.iter().enumerate() {
        for (k, v) in row.iter().enumerate() {
            assert!((j[(i, k)] - v).abs() < 1e-15, "J[{i}][{k}] = {}", j[(i, k)]);
        }
    }
    // pose as a tuple (no runtime types in no_std code)
    let (p, rot) = r.tool_pose(&SVector::<f64, 4>::zeros());
    assert!((p[0] - 0.8).abs() < 1e-15 && p[1].abs() < 1e-15);
    assert!((rot[(0, 0)] - 1.0).abs() < 1e-15);
}

/// The f32 no_std code of a floating base against the f64 std code of the same model file
/// (`robodyn-tests`, itself checked against the multibody oracle and Pinocchio's conventions):
/// `M`, `τ`, `A_g`, a frame's pose and Jacobian, `∂τ/∂q` at random states, to f32 precision.
#[test]
fn floating_base_f32_matches_the_f64_code() {
    use robodyn_embedded_check::floating_2r_elastic as small;
    use robodyn_tests::floating_2r_elastic as full;
    let (r32, r64) = (
        small::Floating2rElastic::default(),
        full::Floating2rElastic::default(),
    );
    fn rel<const R: usize, const C: usize>(a: &SMatrix<f32, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
        (a.cast::<f64>() - b).amax() / b.amax().max(1.0)
    }
    let n64 = r64.neutral();
    assert_eq!(r32.neutral().cast::<f64>(), n64);
    for k in 0..20 {
        let s = |i: usize| ((k * 7 + i * 3) as f64 * 0.37).sin();
        let mut q = SVector::<f64, { full::NQ }>::from_fn(|i, _| s(i));
        let n = q.fixed_rows::<4>(3).norm();
        for i in 3..7 {
            q[i] /= n;
        }
        let v = SVector::<f64, { full::NV }>::from_fn(|i, _| 1.3 * s(i + 20));
        let a = SVector::<f64, { full::NV }>::from_fn(|i, _| 2.1 * s(i + 40));
        let (q32, v32, a32) = (q.cast::<f32>(), v.cast::<f32>(), a.cast::<f32>());
        let checks = [
            ("M", rel(&r32.mass_matrix(&q32), &r64.mass_matrix(&q))),
            (
                "tau",
                rel(
                    &r32.inverse_dynamics(&q32, &v32, &a32),
                    &r64.inverse_dynamics(&q, &v, &a),
                ),
            ),
            (
                "A_g",
                rel(&r32.centroidal_map(&q32), &r64.centroidal_map(&q)),
            ),
            (
                "J",
                rel(
                    &r32.jacobian(small::Frame::Tip, &q32),
                    &r64.jacobian(full::Frame::Tip, &q),
                ),
            ),
            (
                "dtau_dq",
                rel(
                    &r32.inverse_dynamics_derivatives(&q32, &v32, &a32).0,
                    &r64.inverse_dynamics_derivatives(&q, &v, &a).0,
                ),
            ),
        ];
        for (what, e) in checks {
            assert!(e < 2e-5, "{what}: f32 against f64 {e:.1e}");
        }
        let (p32, rot32) = r32.pose(small::Frame::Tip, &q32);
        let p64 = r64.pose(full::Frame::Tip, &q);
        assert!((p32.cast::<f64>() - p64.position).amax() < 1e-5);
        assert!((rot32.cast::<f64>() - p64.rotation).amax() < 1e-5);
    }
}
