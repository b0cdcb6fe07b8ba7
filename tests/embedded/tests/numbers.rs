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
