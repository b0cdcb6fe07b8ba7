//! The constrained forward dynamics for static sizes (`SMatrix`, no allocation), by the Schur
//! complement of the KKT system.

use nalgebra::{SMatrix, SVector};

use super::error::ConstraintError;
#[allow(unused_imports)] // named by the doc links below
use super::terms::SYMMETRY_TOLERANCE;
use super::terms::check_symmetric;

/// Largest accepted condition-number estimate `κ∞(A M⁻¹ Aᵀ) = ‖S‖∞ ‖S⁻¹‖∞` in
/// [`kkt_solve_static`]. `κ(S)` grows like the square of the condition of `A`, so `1e14`
/// corresponds to `σ_min(A)/σ_max(A)` of roughly `1e-7` (for a well-conditioned `M`).
pub const STATIC_CONDITION_LIMIT: f64 = 1e14;

/// Static-size version of [`kkt_solve`](super::kkt_solve): returns `(q̈, λ)` solving
/// `M q̈ + n = τ + Aᵀ λ`, `A q̈ = −Ȧq̇`, for `N` coordinates and `1 ≤ K ≤ N` constraints.
///
/// Method (range-space / Schur complement, two Cholesky factorizations on the stack):
///
/// ```text
/// S = A M⁻¹ Aᵀ,   S λ = −Ȧq̇ − A M⁻¹ (τ − n),   q̈ = M⁻¹ (τ − n + Aᵀ λ)
/// ```
///
/// Checks: finite inputs, `M` symmetric ([`SYMMETRY_TOLERANCE`]) and positive definite, and `S`
/// positive definite with `κ∞(S) ≤` [`STATIC_CONDITION_LIMIT`]. The rank test is cheaper and
/// coarser than the SVD test of [`ConstrainedTerms`](super::ConstrainedTerms), which dynamic
/// callers get.
///
/// ```
/// use robodyn::constrained::kkt_solve_static;
/// use robodyn::nalgebra::{Matrix2, RowVector2, Vector1, Vector2};
/// let (qdd, lambda) = kkt_solve_static(
///     &Matrix2::identity(),
///     &Vector2::new(0.0, 9.81),
///     &RowVector2::new(1.0, 1.0),
///     &Vector1::zeros(),
///     &Vector2::zeros(),
/// )?;
/// assert!((lambda[0] - 4.905).abs() < 1e-12 && (qdd[1] + 4.905).abs() < 1e-12);
/// # Ok::<(), robodyn::constrained::ConstraintError>(())
/// ```
pub fn kkt_solve_static<const N: usize, const K: usize>(
    mass: &SMatrix<f64, N, N>,
    bias: &SVector<f64, N>,
    jacobian: &SMatrix<f64, K, N>,
    a_dot_qdot: &SVector<f64, K>,
    tau: &SVector<f64, N>,
) -> Result<(SVector<f64, N>, SVector<f64, K>), ConstraintError> {
    if N == 0 {
        return Err(ConstraintError::NoCoordinates);
    }
    if K == 0 {
        return Err(ConstraintError::NoConstraints);
    }
    if K > N {
        return Err(ConstraintError::TooManyConstraints {
            constraints: K,
            dof: N,
        });
    }
    check_finite("M", mass.as_slice(), N)?;
    check_finite("n", bias.as_slice(), N)?;
    check_finite("A", jacobian.as_slice(), K)?;
    check_finite("Ȧq̇", a_dot_qdot.as_slice(), K)?;
    check_finite("τ", tau.as_slice(), N)?;
    check_symmetric(N, mass.amax(), |r, c| mass[(r, c)])?;
    let m_factor = mass
        .cholesky()
        .ok_or(ConstraintError::NotPositiveDefinite { what: "M" })?;
    let m_inv_at = m_factor.solve(&jacobian.transpose()); // M⁻¹ Aᵀ, N×K
    let s = jacobian * m_inv_at;
    let s = (s + s.transpose()) * 0.5;
    let ill = |condition_estimate| ConstraintError::IllConditionedConstraints {
        condition_estimate,
        limit: STATIC_CONDITION_LIMIT,
    };
    let s_factor = s.cholesky().ok_or(ill(f64::INFINITY))?;
    let condition = infinity_norm(&s) * infinity_norm(&s_factor.inverse());
    if condition.is_nan() || condition > STATIC_CONDITION_LIMIT {
        return Err(ill(condition));
    }
    let free = m_factor.solve(&(tau - bias)); // M⁻¹ (τ − n)
    let lambda = s_factor.solve(&(-a_dot_qdot - jacobian * free));
    let qdd = free + m_inv_at * lambda;
    if qdd.iter().chain(lambda.iter()).all(|x| x.is_finite()) {
        Ok((qdd, lambda))
    } else {
        Err(ConstraintError::NonFiniteResult {
            what: "KKT solution",
        })
    }
}

/// Checks a column-major slice of a matrix with `rows` rows.
fn check_finite(what: &'static str, data: &[f64], rows: usize) -> Result<(), ConstraintError> {
    match data.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(ConstraintError::NonFinite {
            what,
            row: i % rows,
            col: i / rows,
            value: data[i],
        }),
        None => Ok(()),
    }
}

fn infinity_norm<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.row_iter()
        .map(|row| row.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3, RowVector3, Vector1, Vector2, Vector3};

    #[test]
    fn static_errors_are_named() {
        let m = Matrix3::identity();
        let n = Vector3::zeros();
        let redundant = nalgebra::Matrix2x3::new(1.0, 1.0, 0.0, 2.0, 2.0, 0.0);
        assert!(matches!(
            kkt_solve_static(&m, &n, &redundant, &Vector2::zeros(), &n),
            Err(ConstraintError::IllConditionedConstraints { .. })
        ));
        let a = RowVector3::new(1.0, 0.0, 0.0);
        let mut bad = m;
        bad[(2, 1)] = f64::NAN;
        assert!(matches!(
            kkt_solve_static(&bad, &n, &a, &Vector1::zeros(), &n),
            Err(ConstraintError::NonFinite {
                what: "M",
                row: 2,
                col: 1,
                ..
            })
        ));
        let neg = -Matrix3::identity();
        assert_eq!(
            kkt_solve_static(&neg, &n, &a, &Vector1::zeros(), &n),
            Err(ConstraintError::NotPositiveDefinite { what: "M" })
        );
        let wide = nalgebra::SMatrix::<f64, 3, 2>::zeros();
        assert_eq!(
            kkt_solve_static(
                &Matrix2::identity(),
                &Vector2::zeros(),
                &wide,
                &Vector3::zeros(),
                &Vector2::zeros()
            ),
            Err(ConstraintError::TooManyConstraints {
                constraints: 3,
                dof: 2
            })
        );
    }
}
