//! Tolerance checks with informative failures (model, quantity, state, both values).
//!
//! Matrices of inertia are compared entry by entry against the natural scale of a positive
//! (semi-)definite matrix, `|ΔM_ij| ≤ tol · sqrt(M_ii M_jj)` (an entry can never exceed it), so
//! that small entries next to large rotor terms are still checked tightly. Vectors are compared
//! in the max norm against a scale supplied by the caller (the size of the terms that were summed,
//! which is what round-off is proportional to).

use nalgebra::{DMatrix, DVector};

/// Asserts `|got_ij − want_ij| ≤ tol · sqrt(|want_ii| |want_jj|)` for every entry.
pub fn assert_inertia_close(
    what: &str,
    got: &DMatrix<f64>,
    want: &DMatrix<f64>,
    tol: f64,
    context: &str,
) {
    assert_eq!(
        got.shape(),
        want.shape(),
        "{what}: shapes differ ({context})"
    );
    let n = want.nrows();
    let mut worst = (0.0, 0, 0);
    for i in 0..n {
        for j in 0..n {
            let scale = (want[(i, i)].abs() * want[(j, j)].abs())
                .sqrt()
                .max(f64::MIN_POSITIVE);
            let err = (got[(i, j)] - want[(i, j)]).abs() / scale;
            if err.is_nan() || err > worst.0 {
                worst = (err, i, j);
            }
        }
    }
    let (err, i, j) = worst;
    assert!(
        err <= tol,
        "{what}: entry ({i},{j}) differs by {err:.3e} (relative to sqrt(M_ii M_jj)) > {tol:.1e}\n  {context}\n  got  {got:.12e}\n  want {want:.12e}"
    );
}

/// Largest `|got_i − want_i|`.
pub fn max_abs_diff(got: &DVector<f64>, want: &DVector<f64>) -> f64 {
    (got - want).amax()
}

/// Asserts `‖got − want‖∞ ≤ tol · scale`.
pub fn assert_vector_close(
    what: &str,
    got: &DVector<f64>,
    want: &DVector<f64>,
    scale: f64,
    tol: f64,
    context: &str,
) {
    assert_eq!(got.len(), want.len(), "{what}: lengths differ ({context})");
    let err = max_abs_diff(got, want);
    assert!(
        err.is_finite() && err <= tol * scale,
        "{what}: differs by {err:.3e} (relative {:.3e} of scale {scale:.3e}) > {tol:.1e}\n  {context}\n  got  {}\n  want {}",
        err / scale,
        got.transpose(),
        want.transpose()
    );
}

/// Asserts `‖got − want‖_F ≤ tol · scale` for matrices.
pub fn assert_matrix_close(
    what: &str,
    got: &DMatrix<f64>,
    want: &DMatrix<f64>,
    scale: f64,
    tol: f64,
    context: &str,
) {
    assert_eq!(
        got.shape(),
        want.shape(),
        "{what}: shapes differ ({context})"
    );
    let err = (got - want).norm();
    assert!(
        err.is_finite() && err <= tol * scale,
        "{what}: differs by {err:.3e} (relative {:.3e} of scale {scale:.3e}) > {tol:.1e}\n  {context}\n  got  {got:.12e}\n  want {want:.12e}",
        err / scale
    );
}

/// `‖v‖∞`, for scales.
pub fn amax(v: &DVector<f64>) -> f64 {
    v.amax()
}

/// Converts a fixed-size generated vector.
pub fn dvec<const N: usize>(v: &nalgebra::SVector<f64, N>) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

/// Converts a fixed-size generated matrix.
pub fn dmat<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

/// A fixed-size vector from a slice.
pub fn svec<const N: usize>(v: &[f64]) -> nalgebra::SVector<f64, N> {
    nalgebra::SVector::<f64, N>::from_column_slice(v)
}

/// Asserts `max|got − want| ≤ tol (max|want| + max|got|) + 1e-12`: entrywise agreement relative
/// to the size of the matrices, for derivatives whose entries span many magnitudes.
pub fn assert_entries_close(got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64, what: &str) {
    assert_eq!(got.shape(), want.shape(), "{what}: shapes");
    let err = (got - want).amax();
    let scale = want.amax() + got.amax();
    assert!(
        err <= tol * scale + 1e-12,
        "{what}: error {err:e} (scale {scale:e})\ngot {got}\nwant {want}"
    );
}

/// [`assert_entries_close`] for vectors.
pub fn assert_components_close(got: &DVector<f64>, want: &DVector<f64>, tol: f64, what: &str) {
    let m = |v: &DVector<f64>| DMatrix::from_column_slice(v.len(), 1, v.as_slice());
    assert_entries_close(&m(got), &m(want), tol, what);
}
