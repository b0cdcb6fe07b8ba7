//! Exact inverse dynamics of robots with elastic joints: the types that generated
//! `elastic_inverse_dynamics` functions return, and the trait that makes user code generic over
//! elastic robots.

use nalgebra::SVector;

/// The motor trajectory and actuator torques that make the links of an elastic robot follow a
/// link trajectory exactly (`L` joints, `E` of them elastic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticReference<const L: usize, const E: usize> {
    /// Motor angles reflected through the gear, one per elastic joint (joint order).
    pub theta: SVector<f64, E>,
    /// Their rates.
    pub theta_dot: SVector<f64, E>,
    /// Their accelerations.
    pub theta_ddot: SVector<f64, E>,
    /// Actuator torques, one per joint: the motor torque of an elastic joint, the joint torque
    /// of a rigid one.
    pub u: SVector<f64, L>,
}

/// A generated elastic-joint robot with an exact inverse dynamics.
pub trait ElasticInverseDynamics<const L: usize, const E: usize> {
    /// See [`ElasticReference`]: from the link-side jet `(q, q̇, q̈, q⁽³⁾, q⁽⁴⁾)`.
    fn elastic_inverse_dynamics(
        &self,
        q: &SVector<f64, L>,
        qd: &SVector<f64, L>,
        qdd: &SVector<f64, L>,
        q3: &SVector<f64, L>,
        q4: &SVector<f64, L>,
    ) -> ElasticReference<L, E>;
}
