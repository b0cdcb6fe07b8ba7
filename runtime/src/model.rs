//! The traits that generated robot modules implement, so that user code can be generic over
//! robots, and the few numerical helpers that generated code calls.
//!
//! Conventions (shared by every generated module):
//! - `q` holds the generalized coordinates in model order: link (joint) coordinates first, then,
//!   for elastic joints, the motor coordinates in joint order (`q = (θ, θm)`).
//! - Motor coordinates are motor angles reflected through the gear, `θm = θ_rotor / r`, so that the
//!   elastic torque of joint `i` is `k_i (θ_i − θm_i)` on the link side and its opposite on the
//!   motor side.
//! - `τ` is the vector of generalized forces: `M(q) q̈ + c(q, q̇) + g(q) + τ_j(q, q̇) = τ` where
//!   `τ_j` collects elastic and friction forces. For an elastic joint the link rows of `τ` are
//!   forces that no actuator provides (zero in free motion); the motor rows are the motor torques.
//! - SI units throughout (m, kg, s, rad, N, N·m). Non-finite inputs propagate as NaN through the
//!   closed-form functions; [`solve_forward`] (forward dynamics) rejects them with an error.

use nalgebra::{SMatrix, SVector};
use std::fmt;

/// `sign(x)` with `sign(0) = 0` (Coulomb friction); NaN stays NaN.
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x * 0.0
    }
}

/// Why forward dynamics could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum DynamicsError {
    /// An input component is NaN or infinite.
    NonFinite {
        /// Which input (`"q"`, `"qd"`, `"tau"`).
        input: &'static str,
        /// Index of the offending component.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The inertia matrix is not positive definite (non-physical parameters).
    NotPositiveDefinite,
    /// A floating base's configuration is unusable (a quaternion of zero norm).
    Configuration(crate::floating::FloatingBaseError),
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DynamicsError::NonFinite {
                input,
                index,
                value,
            } => write!(f, "{input}[{index}] = {value} is not a finite number"),
            DynamicsError::NotPositiveDefinite => write!(
                f,
                "the inertia matrix is not positive definite: check masses and inertias"
            ),
            DynamicsError::Configuration(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for DynamicsError {}

/// Checks that the floating-base configuration `q` (position, quaternion `x y z w`, joints) has
/// a quaternion of finite, nonzero norm (the generated functions normalize it).
pub fn check_quaternion<const N: usize>(q: &SVector<f64, N>) -> Result<(), DynamicsError> {
    crate::floating::orientation(q.as_slice())
        .map(|_| ())
        .map_err(DynamicsError::Configuration)
}

/// Checks that every component of `v` is finite.
pub fn check_finite<const N: usize>(
    input: &'static str,
    v: &SVector<f64, N>,
) -> Result<(), DynamicsError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(DynamicsError::NonFinite {
            input,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// Solves `M q̈ = rhs` by Cholesky factorization.
pub fn solve_forward<const N: usize>(
    m: SMatrix<f64, N, N>,
    rhs: SVector<f64, N>,
) -> Result<SVector<f64, N>, DynamicsError> {
    let chol = m.cholesky().ok_or(DynamicsError::NotPositiveDefinite)?;
    let x = chol.solve(&rhs);
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(DynamicsError::NotPositiveDefinite)
    }
}

/// Checks the pivots of a generated `Lᵀ D L` factorization of `M`: all finite and positive
/// exactly when `M` is positive definite.
pub fn checked_pivots<const N: usize>(pivots: &[f64; N]) -> Result<(), DynamicsError> {
    if pivots.iter().all(|&d| d > 0.0 && d.is_finite()) {
        Ok(())
    } else {
        Err(DynamicsError::NotPositiveDefinite)
    }
}

/// The solution of a generated forward dynamics, accepted when the factorization's pivots pass
/// [`checked_pivots`] and every component is finite.
pub fn checked_solution<const N: usize>(
    pivots: &[f64; N],
    qdd: SVector<f64, N>,
) -> Result<SVector<f64, N>, DynamicsError> {
    checked_pivots(pivots)?;
    if qdd.iter().all(|v| v.is_finite()) {
        Ok(qdd)
    } else {
        Err(DynamicsError::NotPositiveDefinite)
    }
}

/// A robot whose generated code knows the joint-space inertia matrix.
pub trait MassMatrix<const N: usize> {
    /// Names of the generalized coordinates, in order.
    const COORDINATES: [&'static str; N];

    /// The symmetric positive-definite inertia matrix `M(q)`: `T = ½ q̇ᵀ M(q) q̇`.
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
}

/// The full dynamic model.
pub trait Dynamics<const N: usize>: MassMatrix<N> {
    /// `τ = M(q) q̈ + c(q, q̇) + g(q) + τ_j(q, q̇)`.
    fn inverse_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N>;
    /// Gravity term `g(q) = ∂U/∂q`.
    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N>;
    /// Coriolis and centrifugal term `c(q, q̇) = C(q, q̇) q̇`.
    fn coriolis(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N>;
    /// Factorization `C(q, q̇)` from the Christoffel symbols of `M` (`Ṁ − 2C` is skew-symmetric).
    fn coriolis_matrix(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// Elastic and friction forces `τ_j(q, q̇)`.
    fn joint_forces(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N>;
    /// `q̈ = M(q)⁻¹ (τ − c − g − τ_j)`.
    fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, DynamicsError> {
        check_finite("q", q)?;
        check_finite("qd", qd)?;
        check_finite("tau", tau)?;
        let rhs = tau - self.coriolis(q, qd) - self.gravity(q) - self.joint_forces(q, qd);
        solve_forward(self.mass_matrix(q), rhs)
    }
}

/// Linear parametrization of the full model, `τ = Y(q, q̇, q̈) a`, with a minimal coefficient set.
pub trait Regressor<const N: usize, const P: usize> {
    /// Names of the coefficients.
    const COEFFICIENTS: [&'static str; P];
    /// The coefficient values `a` of this robot.
    fn coefficients(&self) -> SVector<f64, P>;
    /// The regressor `Y(q, q̇, q̈)`.
    fn regressor(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SMatrix<f64, N, P>;
}

/// Linear parametrization of the inertial term, `M(q) q̈ = Y_M(q, q̈) a_M`, minimal.
pub trait InertialRegressor<const N: usize, const P: usize> {
    /// Names of the coefficients.
    const INERTIAL_COEFFICIENTS: [&'static str; P];
    /// The coefficient values `a_M`.
    fn inertial_coefficients(&self) -> SVector<f64, P>;
    /// The regressor `Y_M(q, q̈)`.
    fn inertial_regressor(&self, q: &SVector<f64, N>, qdd: &SVector<f64, N>) -> SMatrix<f64, N, P>;
}

/// Position and orientation of a frame in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Origin of the frame in base coordinates [m].
    pub position: nalgebra::Vector3<f64>,
    /// Rotation matrix whose columns are the frame's axes in base coordinates.
    pub rotation: nalgebra::Matrix3<f64>,
}

/// Kinematics of the named frames of a model.
///
/// Jacobians follow Pinocchio's LOCAL_WORLD_ALIGNED convention: rows 0–2 the linear velocity of
/// the frame origin, rows 3–5 the angular velocity, both in base coordinates. Motor coordinates of
/// elastic joints have zero columns.
pub trait Kinematics<const N: usize> {
    /// The model's frames.
    type Frame: Copy + 'static;
    /// Every frame, in model order.
    const FRAMES: &'static [Self::Frame];
    /// Pose of `frame`.
    fn pose(&self, frame: Self::Frame, q: &SVector<f64, N>) -> Pose;
    /// Geometric Jacobian `J(q)` (6 × N) of `frame`.
    fn jacobian(&self, frame: Self::Frame, q: &SVector<f64, N>) -> SMatrix<f64, 6, N>;
    /// Drift `J̇(q, q̇) q̇` of `frame`: the classical acceleration of its origin and its angular
    /// acceleration when `q̈ = 0`.
    fn jacobian_dot_qdot(
        &self,
        frame: Self::Frame,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, 6>;
}

/// The generated functions of a floating-base model (`[base] type = "floating"`), with `NQ`
/// configuration entries `q = (position, quaternion x y z w, joints)` and `NV = NQ − 1`
/// velocity coordinates `v = (base linear, base angular velocity in the base frame, joint
/// rates)`, Pinocchio's free-flyer convention. Frames and the centre of mass are in world
/// coordinates; Jacobians are LOCAL_WORLD_ALIGNED with the base's six columns first.
pub trait FloatingBase<const NQ: usize, const NV: usize> {
    /// The model's frames.
    type Frame: Copy + 'static;
    /// Every frame, in model order.
    const FRAMES: &'static [Self::Frame];
    /// Names of the velocity coordinates (the base's six, then the joints).
    const COORDINATES: [&'static str; NV];
    /// `M(q)` (NV × NV).
    fn mass_matrix(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NV, NV>;
    /// `τ(q, v, a)`: the base wrench in the base frame (force, torque), then joint forces.
    fn inverse_dynamics(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
    ) -> SVector<f64, NV>;
    /// `g(q)`.
    fn gravity(&self, q: &SVector<f64, NQ>) -> SVector<f64, NV>;
    /// `c(q, v)`.
    fn coriolis(&self, q: &SVector<f64, NQ>, v: &SVector<f64, NV>) -> SVector<f64, NV>;
    /// `C(q, v)`: `C v = c` and `Ṁ = C + Cᵀ` (Pinocchio's `computeCoriolisMatrix`).
    fn coriolis_matrix(&self, q: &SVector<f64, NQ>, v: &SVector<f64, NV>) -> SMatrix<f64, NV, NV>;
    /// `a = M⁻¹ (τ − c − g − τ_j)`, checked.
    fn forward_dynamics(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        tau: &SVector<f64, NV>,
    ) -> Result<SVector<f64, NV>, DynamicsError>;
    /// Pose of `frame` in the world.
    fn pose(&self, frame: Self::Frame, q: &SVector<f64, NQ>) -> Pose;
    /// Jacobian of `frame` (6 × NV).
    fn jacobian(&self, frame: Self::Frame, q: &SVector<f64, NQ>) -> SMatrix<f64, 6, NV>;
    /// Drift `J̇ v` of `frame` at `a = 0`.
    fn jacobian_dot_v(
        &self,
        frame: Self::Frame,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
    ) -> SVector<f64, 6>;
    /// Centroidal momentum matrix `A_g(q)` (linear, then angular momentum about the centre of
    /// mass, world axes).
    fn centroidal_map(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, 6, NV>;
    /// `Ȧ_g(q, v) v`.
    fn centroidal_map_dot_v(&self, q: &SVector<f64, NQ>, v: &SVector<f64, NV>) -> SVector<f64, 6>;
    /// Centre of mass in the world.
    fn center_of_mass(&self, q: &SVector<f64, NQ>) -> SVector<f64, 3>;
    /// Jacobian of the centre of mass (3 × NV).
    fn center_of_mass_jacobian(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, 3, NV>;
    /// Total mass.
    fn total_mass(&self) -> f64;
}

/// First-order derivatives of a floating-base model's dynamics (conventions of
/// [`FloatingBase`]), Pinocchio's `computeRNEADerivatives` / `computeABADerivatives` with a free
/// flyer. Derivatives with respect to `q` are taken on the configuration's tangent space: column
/// `j` is the derivative of `f(integrate(q, δ e_j, 1))` at `δ = 0` (the base's linear
/// displacement in base coordinates, its rotation about the base axes, then the joints), with
/// `v`, `a` held in base coordinates; every matrix is `NV × NV`.
pub trait FloatingDerivatives<const NQ: usize, const NV: usize>: FloatingBase<NQ, NV> {
    /// `(∂τ/∂q, ∂τ/∂v)` at `(q, v, a)`; `∂τ/∂a` is [`FloatingBase::mass_matrix`].
    fn inverse_dynamics_derivatives(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
    ) -> (SMatrix<f64, NV, NV>, SMatrix<f64, NV, NV>);
    /// `∂g/∂q`.
    fn gravity_derivative(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NV, NV>;
    /// `M(q)⁻¹`.
    fn mass_matrix_inverse(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NV, NV>;
    /// `(∂a/∂q, ∂a/∂v, ∂a/∂τ)` of the forward dynamics at `(q, v, τ)`.
    #[allow(clippy::type_complexity)]
    fn forward_dynamics_derivatives(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        tau: &SVector<f64, NV>,
    ) -> Result<
        (
            SMatrix<f64, NV, NV>,
            SMatrix<f64, NV, NV>,
            SMatrix<f64, NV, NV>,
        ),
        DynamicsError,
    >;
    /// `∂τ/∂q dq + ∂τ/∂v dv + M da` at `(q, v, a)`, `dq` a tangent direction.
    #[allow(clippy::too_many_arguments)]
    fn inverse_dynamics_jvp(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
        dq: &SVector<f64, NV>,
        dv: &SVector<f64, NV>,
        da: &SVector<f64, NV>,
    ) -> SVector<f64, NV>;
}

/// Time derivatives of a floating-base model's dynamics along a motion (conventions of
/// [`FloatingBase`]): velocity `v`, acceleration `a = v̇`, `ȧ`, `ä`, the configuration moving as
/// `integrate` does (`ṗ = R v_lin`, `Ṙ = R [ω]×`, the joints by their rates).
pub trait FloatingTimeDerivatives<const NQ: usize, const NV: usize>: FloatingBase<NQ, NV> {
    /// `Ṁ(q, v)`.
    fn mass_matrix_dot(&self, q: &SVector<f64, NQ>, v: &SVector<f64, NV>) -> SMatrix<f64, NV, NV>;
    /// `M̈(q, v, a)`.
    fn mass_matrix_ddot(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
    ) -> SMatrix<f64, NV, NV>;
    /// `ġ(q, v)`.
    fn gravity_dot(&self, q: &SVector<f64, NQ>, v: &SVector<f64, NV>) -> SVector<f64, NV>;
    /// `g̈(q, v, a)`.
    fn gravity_ddot(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
    ) -> SVector<f64, NV>;
    /// `(τ_r, τ̇_r, τ̈_r)` of the rigid-body inverse dynamics `M a + c + g` (springs and friction
    /// left out) along the motion `(q, v, a, ȧ, ä)`.
    fn inverse_dynamics_jet(
        &self,
        q: &SVector<f64, NQ>,
        v: &SVector<f64, NV>,
        a: &SVector<f64, NV>,
        a_dot: &SVector<f64, NV>,
        a_ddot: &SVector<f64, NV>,
    ) -> (SVector<f64, NV>, SVector<f64, NV>, SVector<f64, NV>);
}

/// First-order derivatives of the dynamics: what model-predictive control, DDP/iLQR, trajectory
/// optimization and implicit integrators linearize. Matrices are `N × N` with row `i`, column
/// `j` holding `∂(output)_i/∂(input)_j`.
pub trait DynamicsDerivatives<const N: usize>: Dynamics<N> {
    /// `(∂τ/∂q, ∂τ/∂q̇)` at `(q, q̇, q̈)`; `∂τ/∂q̈` is [`MassMatrix::mass_matrix`].
    fn inverse_dynamics_derivatives(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>);
    /// `∂g/∂q`.
    fn gravity_derivative(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// `M(q)⁻¹`.
    fn mass_matrix_inverse(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// `(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ)` of the forward dynamics at `(q, q̇, τ)`.
    #[allow(clippy::type_complexity)]
    fn forward_dynamics_derivatives(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<(SMatrix<f64, N, N>, SMatrix<f64, N, N>, SMatrix<f64, N, N>), DynamicsError>;
    /// `∂τ/∂q dq + ∂τ/∂q̇ dq̇ + M dq̈` at `(q, q̇, q̈)`.
    #[allow(clippy::too_many_arguments)]
    fn inverse_dynamics_jvp(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        dqd: &SVector<f64, N>,
        dqdd: &SVector<f64, N>,
    ) -> SVector<f64, N>;
}

/// Derivatives of the frames' kinematics (conventions of [`Kinematics`]).
pub trait KinematicsDerivatives<const N: usize>: Kinematics<N> {
    /// `J̇(q, q̇)` of `frame` (6 × N): `J̇ q̇` is [`Kinematics::jacobian_dot_qdot`].
    fn jacobian_dot(
        &self,
        frame: Self::Frame,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SMatrix<f64, 6, N>;
    /// `(∂a/∂q, ∂a/∂q̇, ∂a/∂q̈)` of the frame's acceleration `a = J q̈ + J̇ q̇`: the classical
    /// acceleration of its origin (rows 0–2) and its angular acceleration (rows 3–5).
    #[allow(clippy::type_complexity)]
    fn acceleration_derivatives(
        &self,
        frame: Self::Frame,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> (SMatrix<f64, 6, N>, SMatrix<f64, 6, N>, SMatrix<f64, 6, N>);
}

/// Time derivatives of the dynamics along a trajectory (what exact feedforward and feedback
/// linearization of elastic-joint robots need).
pub trait TimeDerivatives<const N: usize>: Dynamics<N> {
    /// `Ṁ(q, q̇)`.
    fn mass_matrix_dot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// `M̈(q, q̇, q̈)`.
    fn mass_matrix_ddot(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SMatrix<f64, N, N>;
    /// `ġ(q, q̇)`.
    fn gravity_dot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N>;
    /// `g̈(q, q̇, q̈)`.
    fn gravity_ddot(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N>;
    /// `(τ_r, τ̇_r, τ̈_r)` of the rigid-body inverse dynamics `M q̈ + c + g` (springs and friction
    /// left out) along the jet `(q, q̇, q̈, q⁽³⁾, q⁽⁴⁾)`.
    fn inverse_dynamics_jet(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
        q3: &SVector<f64, N>,
        q4: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>);
}
