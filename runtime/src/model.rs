//! The traits that generated robot modules implement, so that user code can be generic over robots.
//!
//! Conventions (shared by every generated module):
//! - `q` is the vector of generalized coordinates in model order: link (joint) coordinates first, then,
//!   for elastic joints, the motor coordinates in joint order (`q = (θ, θm)`).
//! - Motor coordinates are motor angles reflected through the gear: `θm = θ_rotor / r`, so that the
//!   elastic torque of joint `i` is `k_i (θ_i − θm_i)` on the link side and its opposite on the motor side.
//! - SI units throughout (m, kg, s, rad, N, N·m).

use nalgebra::{SMatrix, SVector};

/// A robot whose generated code knows the joint-space inertia matrix.
pub trait MassMatrix<const N: usize> {
    /// Names of the generalized coordinates, in order.
    const COORDINATES: [&'static str; N];

    /// The symmetric positive-definite inertia matrix `M(q)` such that the kinetic energy is
    /// `T = ½ q̇ᵀ M(q) q̇`.
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
}
