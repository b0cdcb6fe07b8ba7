//! The test crate's own numerical helpers (rank, rotations, finite differences) against cases
//! whose answers are known by hand. They live here rather than as unit tests of the library,
//! so that the library (every generated model) is compiled once, not a second time as a
//! unit-test harness.

use nalgebra::{DMatrix, Matrix3, Vector3};
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::oracle::pose::{rot_axis, rot_x, rot_y, rot_z, rpy};
use robodyn_tests::rank::numerical_rank;

#[test]
fn rank_counts_independent_columns_and_ignores_round_off_columns() {
    // columns: x, 2x, y, 1e-14·z (round-off), x + y
    let mut a = DMatrix::zeros(4, 5);
    let x = [1.0, 2.0, 0.5, -1.0];
    let y = [0.0, 1.0, -3.0, 2.0];
    let z = [1.0, 1.0, 1.0, 1.0];
    for i in 0..4 {
        a[(i, 0)] = x[i];
        a[(i, 1)] = 2.0 * x[i];
        a[(i, 2)] = y[i];
        a[(i, 3)] = 1e-14 * z[i];
        a[(i, 4)] = x[i] + y[i];
    }
    let r = numerical_rank(&a, 1e-9, 1e-8);
    assert_eq!(r.rank, 2);
    assert_eq!(r.kept_columns, vec![0, 1, 2, 4]);
    // without dropping the round-off column it would count as independent
    assert_eq!(numerical_rank(&a, 0.0, 1e-8).rank, 3);
}

#[test]
fn axis_rotation_matches_elementary_rotations() {
    let a = 0.7;
    let cases = [
        (Vector3::x(), rot_x(a)),
        (Vector3::y(), rot_y(a)),
        (Vector3::z(), rot_z(a)),
    ];
    for (u, r) in cases {
        assert!((rot_axis(&u, a) - r).norm() < 1e-15);
    }
}

#[test]
fn rotations_are_orthonormal_right_handed() {
    let r = rpy(0.3, -1.1, 2.0) * rot_axis(&Vector3::new(0.0, 0.6, 0.8), 0.9);
    assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
    assert!((r.determinant() - 1.0).abs() < 1e-14);
    // rot_z(pi/2) maps x to y
    assert!((rot_z(std::f64::consts::FRAC_PI_2) * Vector3::x() - Vector3::y()).norm() < 1e-15);
}

#[test]
fn finite_difference_differentiates_a_smooth_function_to_high_order() {
    // d/dx sin(1 + 2x) at 0 = 2 cos 1
    let d = derivative(|x| (1.0 + 2.0 * x).sin(), 1e-3);
    assert!((d - 2.0 * 1f64.cos()).abs() < 1e-11, "{d}");
}
