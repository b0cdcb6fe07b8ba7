//! Exact inverse dynamics of robots with elastic joints: the types that generated
//! `elastic_inverse_dynamics` functions return (fixed and floating bases), and the traits that
//! make user code generic over elastic robots.

use crate::model::{Dynamics, DynamicsError, TimeDerivatives};
use nalgebra::{SMatrix, SVector};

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

impl<const L: usize, const E: usize> ElasticReference<L, E> {
    /// The full model's generalized forces (`N = L + E` coordinates: links, then motors): the
    /// joint torque of each rigid joint, zero on the link rows of the elastic ones (their springs
    /// carry the load), the motor torques on the motor rows. `elastic_joints` is the generated
    /// module's `ELASTIC_JOINTS`. `None` when `N` is not `L + E` or an index is not a joint.
    pub fn generalized_forces<const N: usize>(
        &self,
        elastic_joints: &[usize; E],
    ) -> Option<SVector<f64, N>> {
        let mut tau = SVector::<f64, N>::zeros();
        place(&self.u, elastic_joints, 0, tau.as_mut_slice())?;
        Some(tau)
    }
}

/// Writes `u` into `tau` (`base` leading rows untouched): rigid joints on their rows, elastic
/// ones on their motors'.
fn place<const L: usize, const E: usize>(
    u: &SVector<f64, L>,
    elastic_joints: &[usize; E],
    base: usize,
    tau: &mut [f64],
) -> Option<()> {
    if tau.len() != base + L + E || elastic_joints.iter().any(|&j| j >= L) {
        return None;
    }
    for j in 0..L {
        let row = match elastic_joints.iter().position(|&e| e == j) {
            Some(k) => base + L + k,
            None => base + j,
        };
        tau[row] = u[j];
    }
    Some(())
}

/// A generated elastic-joint robot with an exact inverse dynamics from the jet up to `q⁽⁴⁾`
/// (the reduced rotor model, or a complete one that needs no more).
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

/// A generated elastic-joint robot with an exact inverse dynamics, whatever the rotor model:
/// `J` is the length of the link-side jet `[q, q̇, q̈, q⁽³⁾, …]` it takes (the generated
/// module's `ELASTIC_INVERSE_ORDER + 1`: 5 for the reduced rotor model, more for the complete
/// one).
pub trait ElasticInverseJet<const L: usize, const E: usize, const J: usize> {
    /// The index among the joints of each elastic joint, in motor order.
    const ELASTIC_JOINTS: [usize; E];
    /// See [`ElasticReference`]: from the link-side jet `jet[k] = q⁽ᵏ⁾`.
    fn elastic_inverse_jet(&self, jet: &[SVector<f64, L>; J]) -> ElasticReference<L, E>;
}

/// The motor trajectory, actuator torques and base wrench that make a floating-base robot with
/// elastic joints follow a motion of its base and links exactly (`L` joints, `E` of them
/// elastic). The base is not actuated: `base_wrench` is what the environment (contacts, a
/// support) must apply to it, in the base frame (force, then torque about the base origin); it
/// is zero along a motion the robot can make in free flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloatingElasticReference<const L: usize, const E: usize> {
    /// Motor angles reflected through the gear, one per elastic joint (joint order).
    pub theta: SVector<f64, E>,
    /// Their rates.
    pub theta_dot: SVector<f64, E>,
    /// Their accelerations.
    pub theta_ddot: SVector<f64, E>,
    /// Actuator torques, one per joint: the motor torque of an elastic joint, the joint torque
    /// of a rigid one.
    pub u: SVector<f64, L>,
    /// The wrench on the base the motion needs (base frame: force, then torque).
    pub base_wrench: SVector<f64, 6>,
}

impl<const L: usize, const E: usize> FloatingElasticReference<L, E> {
    /// The full model's generalized forces (`NV = 6 + L + E`: the base, the joints, the motors):
    /// the base wrench, the joint torque of each rigid joint, zero on the link rows of the elastic
    /// ones, the motor torques on the motor rows. `elastic_joints` is the generated module's
    /// `ELASTIC_JOINTS`. `None` when `NV` is not `6 + L + E` or an index is not a joint.
    pub fn generalized_forces<const NV: usize>(
        &self,
        elastic_joints: &[usize; E],
    ) -> Option<SVector<f64, NV>> {
        let mut tau = SVector::<f64, NV>::zeros();
        place(&self.u, elastic_joints, 6, tau.as_mut_slice())?;
        tau.fixed_rows_mut::<6>(0).copy_from(&self.base_wrench);
        Some(tau)
    }
}

/// A generated floating-base robot with elastic joints and an exact inverse dynamics from the
/// link-side motion up to `ä` (the reduced rotor model, or a complete one that needs no more):
/// `QL = 7 + L` configuration entries and `VL = 6 + L` velocity coordinates of the base and
/// the links (the motors left out).
pub trait FloatingElasticInverseDynamics<
    const QL: usize,
    const VL: usize,
    const L: usize,
    const E: usize,
>
{
    /// See [`FloatingElasticReference`]: from the base and link configuration `q`, velocity
    /// `v`, acceleration `a` and its first two derivatives (the configuration moving as
    /// `integrate` does).
    fn elastic_inverse_dynamics(
        &self,
        q: &SVector<f64, QL>,
        v: &SVector<f64, VL>,
        a: &SVector<f64, VL>,
        a_dot: &SVector<f64, VL>,
        a_ddot: &SVector<f64, VL>,
    ) -> FloatingElasticReference<L, E>;
}

/// A generated floating-base robot with elastic joints and an exact inverse dynamics, whatever
/// the rotor model: `J` is the number of acceleration derivatives `[a, ȧ, ä, …]` it takes (the
/// generated module's `ELASTIC_INVERSE_ORDER − 1`).
pub trait FloatingElasticInverseJet<
    const QL: usize,
    const VL: usize,
    const L: usize,
    const E: usize,
    const J: usize,
>
{
    /// The index among the joints of each elastic joint, in motor order.
    const ELASTIC_JOINTS: [usize; E];
    /// See [`FloatingElasticReference`]: `accel[m] = a⁽ᵐ⁾`.
    fn elastic_inverse_jet(
        &self,
        q: &SVector<f64, QL>,
        v: &SVector<f64, VL>,
        accel: &[SVector<f64, VL>; J],
    ) -> FloatingElasticReference<L, E>;
}

/// An elastic-joint robot with every joint elastic under the reduced rotor model (`L` joints,
/// `N = 2L` coordinates `q = (q_links, θ_motors)`): what feedback linearization needs besides the
/// generated dynamics and time derivatives.
pub trait ElasticControl<const L: usize, const N: usize>: Dynamics<N> + TimeDerivatives<N> {
    /// The transmission stiffnesses `K` (diagonal), one per joint.
    fn stiffness(&self) -> SVector<f64, L>;
}

fn stack<const L: usize, const N: usize>(
    link: &SVector<f64, L>,
    motor: &SVector<f64, L>,
) -> SVector<f64, N> {
    let mut v = SVector::<f64, N>::zeros();
    v.fixed_rows_mut::<L>(0).copy_from(link);
    v.fixed_rows_mut::<L>(L).copy_from(motor);
    v
}

fn link_block<const L: usize, const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, L, L> {
    m.fixed_view::<L, L>(0, 0).into_owned()
}

/// `(q̈, q⁽³⁾)` of the links from the measured link and motor states: `q̈` from the link rows of
/// the forward dynamics (the motor torque does not enter them in the reduced model), `q⁽³⁾`
/// from the time derivative of the link equations, `τ̇_r,L(q, q̇, q̈, q⁽³⁾) + K (q̇ − θ̇) = 0`,
/// which is affine in `q⁽³⁾` with the link block of `M`.
pub fn linearizing_state<R, const L: usize, const N: usize>(
    r: &R,
    q: &SVector<f64, L>,
    qd: &SVector<f64, L>,
    theta: &SVector<f64, L>,
    theta_dot: &SVector<f64, L>,
) -> Result<(SVector<f64, L>, SVector<f64, L>), DynamicsError>
where
    R: ElasticControl<L, N> + ?Sized,
{
    assert_eq!(
        N,
        2 * L,
        "an all-elastic robot has twice as many coordinates as joints"
    );
    let x = stack::<L, N>(q, theta);
    let v = stack::<L, N>(qd, theta_dot);
    let acc = r.forward_dynamics(&x, &v, &SVector::zeros())?;
    let qdd = acc.fixed_rows::<L>(0).into_owned();
    let zero = SVector::<f64, N>::zeros();
    let (_, tau_dot, _) = r.inverse_dynamics_jet(&x, &v, &acc, &zero, &zero);
    let k = r.stiffness();
    let rhs = -(tau_dot.fixed_rows::<L>(0) + k.component_mul(&(qd - theta_dot)));
    let m = link_block::<L, N>(&r.mass_matrix(&x));
    let q3 = m
        .cholesky()
        .ok_or(DynamicsError::NotPositiveDefinite)?
        .solve(&rhs);
    Ok((qdd, q3))
}

/// The static state feedback `u(q, q̇, θ, θ̇, v)` that makes the closed loop `q⁽⁴⁾ = v`
/// (decoupling matrix `B K⁻¹ M`): with `(q̈, q⁽³⁾)` from [`linearizing_state`], the motor
/// acceleration that satisfies the second derivative of the link equations with `q⁽⁴⁾ = v`,
/// `θ̈ = q̈ + K⁻¹ τ̈_r,L(q, q̇, q̈, q⁽³⁾, v)`, and the motor torques of the inverse dynamics at that
/// state (`B θ̈ + K (θ − q)` plus motor friction).
pub fn feedback_linearization<R, const L: usize, const N: usize>(
    r: &R,
    q: &SVector<f64, L>,
    qd: &SVector<f64, L>,
    theta: &SVector<f64, L>,
    theta_dot: &SVector<f64, L>,
    v: &SVector<f64, L>,
) -> Result<SVector<f64, L>, DynamicsError>
where
    R: ElasticControl<L, N> + ?Sized,
{
    let (qdd, q3) = linearizing_state::<R, L, N>(r, q, qd, theta, theta_dot)?;
    Ok(motor_torque::<R, L, N>(
        r,
        &stack::<L, N>(q, theta),
        &stack::<L, N>(qd, theta_dot),
        &qdd,
        &q3,
        v,
    ))
}

/// The motor torques of [`feedback_linearization`] at the state `(x, ẋ)` whose link
/// acceleration and jerk `(q̈, q⁽³⁾)` are already known.
fn motor_torque<R, const L: usize, const N: usize>(
    r: &R,
    x: &SVector<f64, N>,
    vel: &SVector<f64, N>,
    qdd: &SVector<f64, L>,
    q3: &SVector<f64, L>,
    v: &SVector<f64, L>,
) -> SVector<f64, L>
where
    R: ElasticControl<L, N> + ?Sized,
{
    let zero = SVector::<f64, L>::zeros();
    let (_, _, tau_ddot) = r.inverse_dynamics_jet(
        x,
        vel,
        &stack::<L, N>(qdd, &zero),
        &stack::<L, N>(q3, &zero),
        &stack::<L, N>(v, &zero),
    );
    let k = r.stiffness();
    let theta_ddot = qdd + tau_ddot.fixed_rows::<L>(0).component_div(&k);
    let tau = r.inverse_dynamics(x, vel, &stack::<L, N>(qdd, &theta_ddot));
    tau.fixed_rows::<L>(L).into_owned()
}

/// Why a [`Tracking`] controller cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GainError {
    /// A pole is not a finite negative real number.
    #[error("closed-loop pole {0} is not a finite negative real number")]
    UnstablePole(f64),
}

/// Trajectory tracking on the feedback-linearized elastic robot:
/// `v = q_d⁽⁴⁾ + Σ_{i<4} k_i (q_d⁽ⁱ⁾ − q⁽ⁱ⁾)`, the same gains for every joint, chosen so that the
/// error of each joint obeys `e⁽⁴⁾ + k₃ e⁽³⁾ + k₂ ë + k₁ ė + k₀ e = 0` with the given poles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking {
    /// `k₀ … k₃`.
    pub gains: [f64; 4],
}

impl Tracking {
    /// Gains placing the closed-loop poles at `poles` (each real and negative, e.g.
    /// `[-5.0, -6.0, -7.0, -8.0]`): the coefficients of `(s − p₁)(s − p₂)(s − p₃)(s − p₄)`.
    pub fn from_poles(poles: [f64; 4]) -> Result<Self, GainError> {
        if let Some(&p) = poles.iter().find(|p| !(p.is_finite() && **p < 0.0)) {
            return Err(GainError::UnstablePole(p));
        }
        // polynomial coefficients, lowest degree first, of Π (s − p)
        let mut c = vec![1.0];
        for p in poles {
            let mut next = vec![0.0; c.len() + 1];
            for (i, &ci) in c.iter().enumerate() {
                next[i + 1] += ci;
                next[i] -= p * ci;
            }
            c = next;
        }
        Ok(Tracking {
            gains: [c[0], c[1], c[2], c[3]],
        })
    }

    /// `v` from the desired jet `[q_d, q̇_d, q̈_d, q_d⁽³⁾, q_d⁽⁴⁾]` and the actual
    /// `[q, q̇, q̈, q⁽³⁾]`.
    pub fn command<const L: usize>(
        &self,
        desired: &[SVector<f64, L>; 5],
        actual: &[SVector<f64, L>; 4],
    ) -> SVector<f64, L> {
        let mut v = desired[4];
        for i in 0..4 {
            v += (desired[i] - actual[i]) * self.gains[i];
        }
        v
    }

    /// The motor torques that track `desired` from the measured link and motor states
    /// (`linearizing_state` once, then `command`, then the torque of `feedback_linearization`).
    pub fn torque<R, const L: usize, const N: usize>(
        &self,
        r: &R,
        desired: &[SVector<f64, L>; 5],
        q: &SVector<f64, L>,
        qd: &SVector<f64, L>,
        theta: &SVector<f64, L>,
        theta_dot: &SVector<f64, L>,
    ) -> Result<SVector<f64, L>, DynamicsError>
    where
        R: ElasticControl<L, N> + ?Sized,
    {
        let (qdd, q3) = linearizing_state::<R, L, N>(r, q, qd, theta, theta_dot)?;
        let v = self.command(desired, &[*q, *qd, qdd, q3]);
        Ok(motor_torque::<R, L, N>(
            r,
            &stack::<L, N>(q, theta),
            &stack::<L, N>(qd, theta_dot),
            &qdd,
            &q3,
            &v,
        ))
    }
}
