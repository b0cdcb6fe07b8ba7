//! The reduced dynamics of a constrained system in pseudo-velocities `v = D q̇`, its constraint
//! multipliers, and the control laws that impose a pseudo-acceleration and a constraint force.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::bordering::{Bordering, Complement, complement};
use super::error::ConstraintError;
use super::terms::{ConstrainedTerms, check_vector, finite_result};

/// Pseudo-accelerations, joint accelerations and multipliers of the reduced forward dynamics.
#[derive(Clone, Debug, PartialEq)]
pub struct ReducedMotion {
    /// `v̇`, (n−k)-vector.
    pub vdot: DVector<f64>,
    /// `q̈ = F v̇ + Ḟ v`, n-vector.
    pub qdd: DVector<f64>,
    /// `λ`, k-vector.
    pub lambda: DVector<f64>,
}

/// The reduced model of `M q̈ + n = τ + Aᵀ λ`, `A q̈ + Ȧq̇ = 0`, at one state.
///
/// With `(A; D)` invertible and `(A; D)⁻¹ = (E F)` (so `AE = I`, `AF = 0`, `DE = 0`, `DF = I`,
/// `EA + FD = I`), every admissible velocity (`A q̇ = 0`) is `q̇ = F v` with `v = D q̇`, and
/// differentiating gives `q̈ = F v̇ + Ḟ v` with
///
/// ```text
/// Ḟ v = −(E Ȧ + F Ḋ) q̇ = −E (Ȧq̇) − F (Ḋq̇)
/// ```
///
/// (from `d/dt[(A; D)(E F)] = 0`). Projecting the dynamics on `Fᵀ` (which annihilates `Aᵀ λ`) and
/// on `Eᵀ` gives the reduced model and the multipliers:
///
/// ```text
/// (Fᵀ M F) v̇ = Fᵀ (τ − n − M Ḟ v)
/// λ = Eᵀ (M (F v̇ + Ḟ v) + n − τ)
/// ```
///
/// and the feedback-linearizing law that yields `v̇ = v̇_d` and `λ = λ_d` exactly:
///
/// ```text
/// τ = M (F v̇_d + Ḟ v) + n − Aᵀ λ_d
/// ```
///
/// What is required: [`ConstrainedTerms`] (`M`, `n`, `A`, `Ȧq̇` at the state) and a [`Bordering`]
/// (`D`, and `Ḋq̇` if `D` varies). The velocity `q̇` itself is not needed (it enters only through
/// `n`, `Ȧq̇` and `Ḋq̇`); the formulas assume it is admissible, `A q̇ = 0`. `q̈` and `λ` do not
/// depend on the choice of `D` or on `Ḋq̇`; only `v̇` does.
///
/// ```
/// use robodyn::constrained::{Bordering, ConstrainedTerms, ReducedModel};
/// use robodyn::nalgebra::{DMatrix, DVector};
/// // Unit point mass on the 45° incline x + y = c under gravity.
/// let (m, n) = (DMatrix::identity(2, 2), DVector::from_vec(vec![0.0, 9.81]));
/// let (a, a_dot_qdot) = (DMatrix::from_row_slice(1, 2, &[1.0, 1.0]), DVector::from_vec(vec![0.0]));
/// let terms = ConstrainedTerms::new(&m, &n, &a, &a_dot_qdot)?;
/// let model = ReducedModel::new(&terms, Bordering::Orthonormal)?;
/// let motion = model.forward_dynamics(&DVector::from_vec(vec![0.0, 0.0]))?;
/// assert!((motion.lambda[0] - 4.905).abs() < 1e-12);
/// // Hold the mass still while pressing on the incline with λ = 2:
/// let tau = model.control_law(&DVector::from_vec(vec![0.0]), &DVector::from_vec(vec![2.0]))?;
/// assert!((tau[0] + 2.0).abs() < 1e-12 && (tau[1] - 7.81).abs() < 1e-12);
/// # Ok::<(), robodyn::constrained::ConstraintError>(())
/// ```
#[derive(Clone, Debug)]
pub struct ReducedModel {
    complement: Complement,
    mass: DMatrix<f64>,
    bias: DVector<f64>,
    jacobian: DMatrix<f64>,
    f_dot_v: DVector<f64>,
    reduced_mass: DMatrix<f64>,
    reduced_mass_factor: Cholesky<f64, Dyn>,
}

impl ReducedModel {
    /// Builds the reduced model at the state where `terms` were evaluated.
    ///
    /// Errors: [`ConstraintError::TooManyConstraints`] if `k = n` (no free pseudo-velocity),
    /// shape/finiteness errors on `D` and `Ḋq̇`, [`ConstraintError::SingularBordering`] if a
    /// user-given `D` does not complete `A`.
    pub fn new(
        terms: &ConstrainedTerms<'_>,
        bordering: Bordering<'_>,
    ) -> Result<Self, ConstraintError> {
        let (n, k) = (terms.dof(), terms.constraint_count());
        if k >= n {
            return Err(ConstraintError::TooManyConstraints {
                constraints: k,
                dof: n,
            });
        }
        let complement = complement(terms.jacobian(), bordering)?;
        let mass = terms.mass().clone();
        let f_dot_v = finite_result(
            "Ḟv",
            -(&complement.e * terms.a_dot_qdot()) - &complement.f * &complement.d_dot_qdot,
        )?;
        let reduced_mass = complement.f.transpose() * &mass * &complement.f;
        // Symmetrize against rounding before factorizing.
        let reduced_mass = (&reduced_mass + reduced_mass.transpose()) * 0.5;
        let reduced_mass_factor = reduced_mass
            .clone()
            .cholesky()
            .ok_or(ConstraintError::NotPositiveDefinite { what: "FᵀMF" })?;
        Ok(Self {
            complement,
            mass,
            bias: terms.bias().clone(),
            jacobian: terms.jacobian().clone(),
            f_dot_v,
            reduced_mass,
            reduced_mass_factor,
        })
    }

    /// Number of coordinates `n`.
    pub fn dof(&self) -> usize {
        self.mass.nrows()
    }

    /// Number of pseudo-velocities `n − k`.
    pub fn reduced_dof(&self) -> usize {
        self.complement.f.ncols()
    }

    /// `D`, (n−k)×n.
    pub fn d(&self) -> &DMatrix<f64> {
        &self.complement.d
    }

    /// `E`, n×k: the first k columns of `(A; D)⁻¹`.
    pub fn e(&self) -> &DMatrix<f64> {
        &self.complement.e
    }

    /// `F`, n×(n−k): the last n−k columns of `(A; D)⁻¹`; `q̇ = F v`.
    pub fn f(&self) -> &DMatrix<f64> {
        &self.complement.f
    }

    /// `Ḟ v = −E (Ȧq̇) − F (Ḋq̇)`, n-vector.
    pub fn f_dot_v(&self) -> &DVector<f64> {
        &self.f_dot_v
    }

    /// The reduced inertia `Fᵀ M F`, (n−k)×(n−k), symmetric positive definite.
    pub fn reduced_mass(&self) -> &DMatrix<f64> {
        &self.reduced_mass
    }

    /// The reduced generalized force `Fᵀ (τ − n − M Ḟ v)`.
    pub fn reduced_force(&self, tau: &DVector<f64>) -> Result<DVector<f64>, ConstraintError> {
        check_vector("τ", tau, self.dof())?;
        let rhs = self.complement.f.transpose() * (tau - &self.bias - &self.mass * &self.f_dot_v);
        finite_result("reduced force", rhs)
    }

    /// The pseudo-velocity `v = D q̇`.
    pub fn pseudo_velocity(&self, qdot: &DVector<f64>) -> Result<DVector<f64>, ConstraintError> {
        check_vector("q̇", qdot, self.dof())?;
        finite_result("v", &self.complement.d * qdot)
    }

    /// The admissible velocity `q̇ = F v` of a pseudo-velocity `v`.
    pub fn velocity(&self, v: &DVector<f64>) -> Result<DVector<f64>, ConstraintError> {
        check_vector("v", v, self.reduced_dof())?;
        finite_result("q̇", &self.complement.f * v)
    }

    /// Forward dynamics: `v̇ = (FᵀMF)⁻¹ Fᵀ(τ − n − M Ḟ v)`, `q̈ = F v̇ + Ḟ v`,
    /// `λ = Eᵀ(M q̈ + n − τ)`.
    pub fn forward_dynamics(&self, tau: &DVector<f64>) -> Result<ReducedMotion, ConstraintError> {
        let rhs = self.reduced_force(tau)?;
        let vdot = finite_result("v̇", self.reduced_mass_factor.solve(&rhs))?;
        let qdd = finite_result("q̈", &self.complement.f * &vdot + &self.f_dot_v)?;
        let lambda = finite_result(
            "λ",
            self.complement.e.transpose() * (&self.mass * &qdd + &self.bias - tau),
        )?;
        Ok(ReducedMotion { vdot, qdd, lambda })
    }

    /// The multipliers that go with a pseudo-acceleration `v̇` under the force `τ`:
    /// `λ = Eᵀ (M (F v̇ + Ḟ v) + n − τ)`.
    pub fn multipliers(
        &self,
        vdot: &DVector<f64>,
        tau: &DVector<f64>,
    ) -> Result<DVector<f64>, ConstraintError> {
        check_vector("v̇", vdot, self.reduced_dof())?;
        check_vector("τ", tau, self.dof())?;
        let qdd = &self.complement.f * vdot + &self.f_dot_v;
        finite_result(
            "λ",
            self.complement.e.transpose() * (&self.mass * qdd + &self.bias - tau),
        )
    }

    /// The feedback-linearizing law `τ = M (F v̇_d + Ḟ v) + n − Aᵀ λ_d`, which yields
    /// `v̇ = v̇_d` (so `q̈ = F v̇_d + Ḟ v`) and `λ = λ_d`. With `λ_d = 0` the motion needs no
    /// constraint force at all.
    pub fn control_law(
        &self,
        vdot_desired: &DVector<f64>,
        lambda_desired: &DVector<f64>,
    ) -> Result<DVector<f64>, ConstraintError> {
        check_vector("v̇_d", vdot_desired, self.reduced_dof())?;
        check_vector("λ_d", lambda_desired, self.jacobian.nrows())?;
        let qdd = &self.complement.f * vdot_desired + &self.f_dot_v;
        finite_result(
            "τ",
            &self.mass * qdd + &self.bias - self.jacobian.transpose() * lambda_desired,
        )
    }

    /// The force `τ' = τ + Aᵀ (λ(τ) − λ_d)`: the same motion as `τ` (`Fᵀ Aᵀ = 0`, so `v̇` does not
    /// change) with the constraint force `λ_d` instead of `λ(τ)`. With `λ_d = 0` this is the
    /// zero-constraint-force torque for the motion `τ` produces.
    pub fn torque_for_force(
        &self,
        tau: &DVector<f64>,
        lambda_desired: &DVector<f64>,
    ) -> Result<DVector<f64>, ConstraintError> {
        check_vector("λ_d", lambda_desired, self.jacobian.nrows())?;
        let lambda = self.forward_dynamics(tau)?.lambda;
        finite_result(
            "τ",
            tau + self.jacobian.transpose() * (lambda - lambda_desired),
        )
    }
}
