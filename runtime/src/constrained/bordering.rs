//! Completing the constraint Jacobian `A` to an invertible `(A; D)` and splitting its inverse into
//! `(E F)`: the change of variables between `q̇` and the pseudo-velocity `v = D q̇`.

use nalgebra::{DMatrix, DVector};

use super::error::ConstraintError;
use super::terms::{RANK_TOLERANCE, check_matrix, check_vector};

/// How to choose the (n−k)×n matrix `D` that borders the k×n constraint Jacobian `A`.
///
/// Whatever the choice, `q̈` and `λ` of the constrained motion are the same (they are defined by the
/// dynamics and the constraint alone); `D` only fixes which pseudo-velocity `v = D q̇` parametrizes
/// the admissible motions, and hence the meaning of `v̇` in a control law.
#[derive(Clone, Copy, Debug)]
pub enum Bordering<'a> {
    /// `D` = an orthonormal basis of the complement of the rows of `A` (from a Householder QR of
    /// `Aᵀ`), so `D Dᵀ = I`, `A Dᵀ = 0`, `F = Dᵀ` and `E = A⁺ = Aᵀ(AAᵀ)⁻¹`.
    ///
    /// This basis is recomputed from `A(q)` at each state and its time derivative is not
    /// available, so `Ḋq̇` is taken as zero: `v̇` then means `D q̈`, the rate of change of `v` in the
    /// basis frozen at the current instant. Prefer [`Bordering::Constant`] or
    /// [`Bordering::Varying`] when `v̇` must be the derivative of a smoothly defined `v`.
    Orthonormal,
    /// A constant user-given `D` (so `Ḋ = 0`).
    Constant(&'a DMatrix<f64>),
    /// A state-dependent user-given `D(q)` together with `Ḋ(q, q̇) q̇` ((n−k)-vector).
    Varying {
        /// `D(q)`, (n−k)×n.
        d: &'a DMatrix<f64>,
        /// `Ḋ(q, q̇) q̇`, (n−k)-vector.
        d_dot_qdot: &'a DVector<f64>,
    },
}

/// `D`, the blocks of `(A; D)⁻¹ = (E F)` and `Ḋq̇`.
#[derive(Clone, Debug)]
pub(super) struct Complement {
    pub(super) d: DMatrix<f64>,
    pub(super) e: DMatrix<f64>,
    pub(super) f: DMatrix<f64>,
    pub(super) d_dot_qdot: DVector<f64>,
}

/// Builds the complement of an already validated k×n full-row-rank `A` with `k < n`.
pub(super) fn complement(
    a: &DMatrix<f64>,
    bordering: Bordering<'_>,
) -> Result<Complement, ConstraintError> {
    let (k, n) = a.shape();
    match bordering {
        Bordering::Orthonormal => orthonormal_complement(a),
        Bordering::Constant(d) => {
            check_matrix("D", d, n - k, n)?;
            invert_bordered(a, d, DVector::zeros(n - k))
        }
        Bordering::Varying { d, d_dot_qdot } => {
            check_matrix("D", d, n - k, n)?;
            check_vector("Ḋq̇", d_dot_qdot, n - k)?;
            invert_bordered(a, d, d_dot_qdot.clone())
        }
    }
}

/// QR of the square `[Aᵀ 0] = Q R`: the first k columns `Q₁` of `Q` span the rows of `A`
/// (`Aᵀ = Q₁ R₁`), the others `Q₂` their orthogonal complement. Then `F = Q₂`, `D = Q₂ᵀ` and
/// `E = Q₁ R₁⁻ᵀ` satisfy `AE = I`, `AF = 0`, `DE = 0`, `DF = I`.
fn orthonormal_complement(a: &DMatrix<f64>) -> Result<Complement, ConstraintError> {
    let (k, n) = a.shape();
    let mut padded = DMatrix::zeros(n, n);
    padded.view_mut((0, 0), (n, k)).copy_from(&a.transpose());
    let qr = padded.qr();
    let q = qr.q();
    let r = qr.r();
    let r1 = r.view((0, 0), (k, k)).into_owned();
    let q1 = q.columns(0, k).into_owned();
    let f = q.columns(k, n - k).into_owned();
    // Eᵀ = R₁⁻¹ Q₁ᵀ; R₁ has a non-zero diagonal because A has full row rank (checked upstream).
    let e = r1
        .solve_upper_triangular(&q1.transpose())
        .ok_or(ConstraintError::NonFiniteResult {
            what: "E = Q₁R₁⁻ᵀ"
        })?
        .transpose();
    Ok(Complement {
        d: f.transpose(),
        e,
        f,
        d_dot_qdot: DVector::zeros(n - k),
    })
}

/// Inverts `(A; D)` through its SVD after checking `σ_min / σ_max > RANK_TOLERANCE`.
fn invert_bordered(
    a: &DMatrix<f64>,
    d: &DMatrix<f64>,
    d_dot_qdot: DVector<f64>,
) -> Result<Complement, ConstraintError> {
    let (k, n) = a.shape();
    let mut bordered = DMatrix::zeros(n, n);
    bordered.view_mut((0, 0), (k, n)).copy_from(a);
    bordered.view_mut((k, 0), (n - k, n)).copy_from(d);
    let svd = bordered.svd(true, true);
    let ratio = svd.singular_values.min() / svd.singular_values.max();
    if ratio.is_nan() || ratio <= RANK_TOLERANCE {
        return Err(ConstraintError::SingularBordering {
            reciprocal_condition: ratio,
            tolerance: RANK_TOLERANCE,
        });
    }
    let inverse = svd
        .pseudo_inverse(0.0)
        .map_err(|_| ConstraintError::NonFiniteResult {
            what: "(A; D)⁻¹"
        })?;
    Ok(Complement {
        d: d.clone(),
        e: inverse.columns(0, k).into_owned(),
        f: inverse.columns(k, n - k).into_owned(),
        d_dot_qdot,
    })
}
