//! The evaluated terms of a constrained model, `M`, `n`, `A`, `Ȧq̇`, and the checks every entry point
//! applies to them (shapes, finiteness, symmetry and definiteness of `M`, rank of `A`).

use nalgebra::{DMatrix, DVector};

use super::error::ConstraintError;

/// Relative tolerance of the symmetry check on `M`: `|M_ij − M_ji| ≤ 1e-9 · max|M|`.
pub const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// Relative rank tolerance for `A`: a singular value `σ ≤ 1e-10 · σ_max(A)` counts as zero, and
/// `(A; D)` counts as singular when `σ_min / σ_max ≤ 1e-10`.
pub const RANK_TOLERANCE: f64 = 1e-10;

/// The terms of `M(q) q̈ + n(q, q̇) = τ + Aᵀ(q) λ` with `A(q) q̈ + Ȧ(q, q̇) q̇ = 0`, evaluated by the
/// caller at one state `(q, q̇)`.
///
/// - `mass`: `M(q)`, n×n, symmetric positive definite;
/// - `bias`: `n(q, q̇)`, all non-inertial terms (Coriolis/centrifugal, gravity, friction, elastic);
/// - `jacobian`: `A(q) = ∂h/∂q`, k×n with full row rank, `1 ≤ k ≤ n`;
/// - `a_dot_qdot`: `Ȧ(q, q̇) q̇`, the k-vector such that the constraint acceleration is
///   `A q̈ + Ȧq̇ = 0`. For Baumgarte stabilization pass `Ȧq̇ + 2α A q̇ + β² h(q)` instead: every
///   solver then enforces `A q̈ = −(Ȧq̇ + 2α A q̇ + β² h)`.
///
/// Construction checks everything once; the solvers then trust the terms.
///
/// ```
/// use robodyn::constrained::ConstrainedTerms;
/// use robodyn::nalgebra::{DMatrix, DVector};
/// let (m, n) = (DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]), DVector::from_vec(vec![0.0, 9.81]));
/// let (a, a_dot_qdot) = (DMatrix::from_row_slice(1, 2, &[1.0, 1.0]), DVector::from_vec(vec![0.0]));
/// let terms = ConstrainedTerms::new(&m, &n, &a, &a_dot_qdot)?;
/// assert_eq!((terms.dof(), terms.constraint_count()), (2, 1));
/// # Ok::<(), robodyn::constrained::ConstraintError>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct ConstrainedTerms<'a> {
    mass: &'a DMatrix<f64>,
    bias: &'a DVector<f64>,
    jacobian: &'a DMatrix<f64>,
    a_dot_qdot: &'a DVector<f64>,
}

impl<'a> ConstrainedTerms<'a> {
    /// Checks and wraps the evaluated terms (see the type documentation for their meaning).
    pub fn new(
        mass: &'a DMatrix<f64>,
        bias: &'a DVector<f64>,
        jacobian: &'a DMatrix<f64>,
        a_dot_qdot: &'a DVector<f64>,
    ) -> Result<Self, ConstraintError> {
        let n = check_mass(mass)?;
        check_vector("n", bias, n)?;
        let k = jacobian.nrows();
        if k == 0 {
            return Err(ConstraintError::NoConstraints);
        }
        check_matrix("A", jacobian, k, n)?;
        if k > n {
            return Err(ConstraintError::TooManyConstraints {
                constraints: k,
                dof: n,
            });
        }
        check_vector("Ȧq̇", a_dot_qdot, k)?;
        check_full_row_rank(jacobian)?;
        Ok(Self {
            mass,
            bias,
            jacobian,
            a_dot_qdot,
        })
    }

    /// Number of coordinates `n`.
    pub fn dof(&self) -> usize {
        self.mass.nrows()
    }

    /// Number of constraints `k`.
    pub fn constraint_count(&self) -> usize {
        self.jacobian.nrows()
    }

    /// `M(q)`.
    pub fn mass(&self) -> &'a DMatrix<f64> {
        self.mass
    }

    /// `n(q, q̇)`.
    pub fn bias(&self) -> &'a DVector<f64> {
        self.bias
    }

    /// `A(q)`.
    pub fn jacobian(&self) -> &'a DMatrix<f64> {
        self.jacobian
    }

    /// `Ȧ(q, q̇) q̇` (plus stabilization terms if the caller included them).
    pub fn a_dot_qdot(&self) -> &'a DVector<f64> {
        self.a_dot_qdot
    }

    /// Checks that a generalized force `τ` has length `n` and finite entries.
    pub(super) fn check_torque(&self, tau: &DVector<f64>) -> Result<(), ConstraintError> {
        check_vector("τ", tau, self.dof())
    }
}

/// Checks shape and finiteness of a matrix.
pub(super) fn check_matrix(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), ConstraintError> {
    if m.shape() != (rows, cols) {
        return Err(ConstraintError::DimensionMismatch {
            what,
            expected: (rows, cols),
            found: m.shape(),
        });
    }
    for c in 0..cols {
        for r in 0..rows {
            let value = m[(r, c)];
            if !value.is_finite() {
                return Err(ConstraintError::NonFinite {
                    what,
                    row: r,
                    col: c,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// Checks length and finiteness of a vector.
pub(super) fn check_vector(
    what: &'static str,
    v: &DVector<f64>,
    len: usize,
) -> Result<(), ConstraintError> {
    if v.len() != len {
        return Err(ConstraintError::DimensionMismatch {
            what,
            expected: (len, 1),
            found: (v.len(), 1),
        });
    }
    match v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        Some((row, &value)) => Err(ConstraintError::NonFinite {
            what,
            row,
            col: 0,
            value,
        }),
        None => Ok(()),
    }
}

/// Checks that the `n × n` matrix given by `entry` is symmetric to [`SYMMETRY_TOLERANCE`]
/// relative to `scale` (its largest entry), naming the worst pair otherwise.
pub(super) fn check_symmetric(
    n: usize,
    scale: f64,
    entry: impl Fn(usize, usize) -> f64,
) -> Result<(), ConstraintError> {
    let mut worst = (0, 0, 0.0_f64);
    for c in 0..n {
        for r in (c + 1)..n {
            let asymmetry = (entry(r, c) - entry(c, r)).abs();
            if asymmetry > worst.2 {
                worst = (r, c, asymmetry);
            }
        }
    }
    if worst.2 > SYMMETRY_TOLERANCE * scale {
        return Err(ConstraintError::MassNotSymmetric {
            row: worst.0,
            col: worst.1,
            asymmetry: worst.2,
            tolerance: SYMMETRY_TOLERANCE,
        });
    }
    Ok(())
}

/// Checks that `M` is a non-empty, finite, symmetric positive-definite square matrix; returns `n`.
pub(super) fn check_mass(m: &DMatrix<f64>) -> Result<usize, ConstraintError> {
    let n = m.nrows();
    if n == 0 {
        return Err(ConstraintError::NoCoordinates);
    }
    check_matrix("M", m, n, n)?;
    check_symmetric(n, m.amax(), |r, c| m[(r, c)])?;
    if m.clone().cholesky().is_none() {
        return Err(ConstraintError::NotPositiveDefinite { what: "M" });
    }
    Ok(n)
}

/// Checks that the (finite, k×n, k ≤ n) matrix `A` has rank `k` (see [`RANK_TOLERANCE`]).
pub(super) fn check_full_row_rank(a: &DMatrix<f64>) -> Result<(), ConstraintError> {
    let singular_values = a.singular_values();
    let largest = singular_values.max();
    let smallest = singular_values.min();
    let rank = singular_values
        .iter()
        .filter(|&&s| s > RANK_TOLERANCE * largest)
        .count();
    if rank < a.nrows() {
        return Err(ConstraintError::RankDeficientJacobian {
            rank,
            constraints: a.nrows(),
            smallest_singular_value: smallest,
            largest_singular_value: largest,
            tolerance: RANK_TOLERANCE,
        });
    }
    Ok(())
}

/// Maps a non-finite computed vector to [`ConstraintError::NonFiniteResult`].
pub(super) fn finite_result(
    what: &'static str,
    v: DVector<f64>,
) -> Result<DVector<f64>, ConstraintError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(ConstraintError::NonFiniteResult { what })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn every_bad_input_is_named() {
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let n = DVector::from_vec(vec![0.0, 1.0]);
        let a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let c = DVector::from_vec(vec![0.0]);
        assert!(ConstrainedTerms::new(&m, &n, &a, &c).is_ok());

        let err = ConstrainedTerms::new(&m, &DVector::from_vec(vec![0.0]), &a, &c).unwrap_err();
        assert_eq!(
            err,
            ConstraintError::DimensionMismatch {
                what: "n",
                expected: (2, 1),
                found: (1, 1)
            }
        );
        assert!(
            err.to_string().contains("n is 1×1 but must be 2×1"),
            "{err}"
        );

        let bad_m = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, f64::NAN, 1.0]);
        assert!(matches!(
            ConstrainedTerms::new(&bad_m, &n, &a, &c).unwrap_err(),
            ConstraintError::NonFinite {
                what: "M",
                row: 1,
                col: 0,
                ..
            }
        ));

        let asym = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.4, 1.0]);
        assert!(matches!(
            ConstrainedTerms::new(&asym, &n, &a, &c).unwrap_err(),
            ConstraintError::MassNotSymmetric { row: 1, col: 0, .. }
        ));
        let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(
            ConstrainedTerms::new(&indefinite, &n, &a, &c).unwrap_err(),
            ConstraintError::NotPositiveDefinite { what: "M" }
        );
        let empty = DMatrix::<f64>::zeros(0, 0);
        assert_eq!(
            ConstrainedTerms::new(&empty, &DVector::<f64>::zeros(0), &a, &c).unwrap_err(),
            ConstraintError::NoCoordinates
        );
        let no_rows = DMatrix::<f64>::zeros(0, 2);
        assert_eq!(
            ConstrainedTerms::new(&m, &n, &no_rows, &DVector::<f64>::zeros(0)).unwrap_err(),
            ConstraintError::NoConstraints
        );
        let three = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        assert_eq!(
            ConstrainedTerms::new(&m, &n, &three, &DVector::from_vec(vec![0.0, 0.0, 0.0]))
                .unwrap_err(),
            ConstraintError::TooManyConstraints {
                constraints: 3,
                dof: 2
            }
        );
        let wrong_cols = DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 1.0]);
        assert!(matches!(
            ConstrainedTerms::new(&m, &n, &wrong_cols, &c).unwrap_err(),
            ConstraintError::DimensionMismatch { what: "A", .. }
        ));
        assert!(matches!(
            ConstrainedTerms::new(&m, &n, &a, &DVector::from_vec(vec![f64::INFINITY])).unwrap_err(),
            ConstraintError::NonFinite { what: "Ȧq̇", .. }
        ));
        let redundant = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 2.0, 2.0]);
        let err = ConstrainedTerms::new(&m, &n, &redundant, &DVector::from_vec(vec![0.0, 0.0]))
            .unwrap_err();
        assert!(
            matches!(
                err,
                ConstraintError::RankDeficientJacobian {
                    rank: 1,
                    constraints: 2,
                    ..
                }
            ),
            "{err}"
        );
    }
}
