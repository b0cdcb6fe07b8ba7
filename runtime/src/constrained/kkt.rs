//! The direct (KKT, saddle-point) solve of the constrained forward dynamics.

use nalgebra::{DMatrix, DVector};

use super::error::ConstraintError;
use super::terms::{ConstrainedTerms, finite_result};

/// Joint accelerations and constraint multipliers at one state.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstrainedMotion {
    /// `q̈`, n-vector.
    pub qdd: DVector<f64>,
    /// `λ`, k-vector: the constraint generalized force is `Aᵀ λ`.
    pub lambda: DVector<f64>,
}

/// Forward dynamics of `M q̈ + n = τ + Aᵀ λ` under `A q̈ + Ȧq̇ = 0` by one linear solve of the KKT
/// system
///
/// ```text
/// ⎡ M  −Aᵀ ⎤ ⎡ q̈ ⎤   ⎡ τ − n ⎤
/// ⎣ A   0  ⎦ ⎣ λ  ⎦ = ⎣ −Ȧq̇  ⎦
/// ```
///
/// (LU with full pivoting of the (n+k)×(n+k) matrix). It is nonsingular because
/// [`ConstrainedTerms`] guarantees `M` positive definite and `A` of full row rank. Unlike a reduced
/// model it needs no complement `D`; it is the reference the reduced models are tested against.
///
/// Example: a unit point mass `q = (x, y)` under gravity on the 45° incline `x + y = c`
/// (`A = (1 1)`, `n = (0, g)`): `λ = g/2` and `q̈ = (g/2, −g/2)`.
///
/// ```
/// use robodyn::constrained::{ConstrainedTerms, kkt_solve};
/// use robodyn::nalgebra::{DMatrix, DVector};
/// let (m, n) = (DMatrix::identity(2, 2), DVector::from_vec(vec![0.0, 9.81]));
/// let (a, a_dot_qdot) = (DMatrix::from_row_slice(1, 2, &[1.0, 1.0]), DVector::from_vec(vec![0.0]));
/// let terms = ConstrainedTerms::new(&m, &n, &a, &a_dot_qdot)?;
/// let sol = kkt_solve(&terms, &DVector::from_vec(vec![0.0, 0.0]))?;
/// assert!((sol.lambda[0] - 4.905).abs() < 1e-12);
/// assert!((sol.qdd[0] - 4.905).abs() < 1e-12 && (sol.qdd[1] + 4.905).abs() < 1e-12);
/// # Ok::<(), robodyn::constrained::ConstraintError>(())
/// ```
pub fn kkt_solve(
    terms: &ConstrainedTerms<'_>,
    tau: &DVector<f64>,
) -> Result<ConstrainedMotion, ConstraintError> {
    terms.check_torque(tau)?;
    let (n, k) = (terms.dof(), terms.constraint_count());
    let a = terms.jacobian();
    let mut kkt = DMatrix::zeros(n + k, n + k);
    kkt.view_mut((0, 0), (n, n)).copy_from(terms.mass());
    kkt.view_mut((0, n), (n, k)).copy_from(&(-a.transpose()));
    kkt.view_mut((n, 0), (k, n)).copy_from(a);
    let mut rhs = DVector::zeros(n + k);
    rhs.rows_mut(0, n).copy_from(&(tau - terms.bias()));
    rhs.rows_mut(n, k).copy_from(&(-terms.a_dot_qdot()));
    let solution = kkt
        .full_piv_lu()
        .solve(&rhs)
        .ok_or(ConstraintError::NonFiniteResult {
            what: "KKT solution",
        })?;
    let solution = finite_result("KKT solution", solution)?;
    Ok(ConstrainedMotion {
        qdd: solution.rows(0, n).into_owned(),
        lambda: solution.rows(n, k).into_owned(),
    })
}
