//! The seed's elastic-joint planar 2R (`models/planar_2r_elastic.toml`, horizontal plane, no
//! gravity) simulated with RK4 under a PD law on the motor angles, with energy bookkeeping.
//!
//! Coordinates `q = (θ1, θ2, θm1, θm2)`. The control acts on the motor rows only:
//!
//! `τ = (0, 0, Kp1 (r1 − θm1) − Kd1 θ̇m1, Kp2 (r2 − θm2) − Kd2 θ̇m2)`.
//!
//! Energy: `E = T + U_e` with `T = ½ q̇ᵀ M(q) q̇` and `U_e = ½ Σ k_i (θ_i − θm_i)²`. Along any motion
//! `dE/dt = τᵀ q̇` (the model has no friction), so `E(t) − E(0) = W(t) = ∫ τᵀ q̇ dt`. For the PD law
//! `τᵀ q̇ = −d/dt(½ Σ Kp_i (r_i − θm_i)²) − Σ Kd_i θ̇m_i²`, so `E + U_c + D` stays constant, with
//! `U_c` the energy of the controller's virtual springs and `D = ∫ Σ Kd_i θ̇m_i² dt` the energy its
//! dampers dissipated. `W` and `D` are integrated together with the state.

use nalgebra::{SVector, Vector4};

use crate::ExampleError;
use crate::error::check_horizon;
use crate::integrate::rk4_step;
use crate::planar_2r_elastic::Planar2rElastic;

/// PD gains and set-points for the two motor angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorPd {
    /// Motor-angle references `r` [rad] (a step applied at `t = 0`).
    pub reference: [f64; 2],
    /// Proportional gains `Kp` [N·m/rad].
    pub kp: [f64; 2],
    /// Derivative gains `Kd` [N·m·s/rad].
    pub kd: [f64; 2],
}

/// What drives the motors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// No input: free motion (energy is conserved).
    Free,
    /// PD on the motor angles.
    MotorPd(MotorPd),
}

impl Control {
    /// The generalized forces `τ` (zero link rows).
    pub fn torque(&self, q: &Vector4<f64>, qd: &Vector4<f64>) -> Vector4<f64> {
        match self {
            Control::Free => Vector4::zeros(),
            Control::MotorPd(pd) => Vector4::new(
                0.0,
                0.0,
                pd.kp[0] * (pd.reference[0] - q[2]) - pd.kd[0] * qd[2],
                pd.kp[1] * (pd.reference[1] - q[3]) - pd.kd[1] * qd[3],
            ),
        }
    }

    /// Energy of the controller's virtual springs, `U_c = ½ Σ Kp_i (r_i − θm_i)²` [J].
    pub fn spring_energy(&self, q: &Vector4<f64>) -> f64 {
        match self {
            Control::Free => 0.0,
            Control::MotorPd(pd) => (0..2)
                .map(|i| 0.5 * pd.kp[i] * (pd.reference[i] - q[2 + i]).powi(2))
                .sum(),
        }
    }

    /// Power dissipated by the controller's dampers, `Σ Kd_i θ̇m_i²` [W].
    pub fn dissipation_rate(&self, qd: &Vector4<f64>) -> f64 {
        match self {
            Control::Free => 0.0,
            Control::MotorPd(pd) => (0..2).map(|i| pd.kd[i] * qd[2 + i].powi(2)).sum(),
        }
    }
}

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// RK4 step [s].
    pub dt: f64,
    /// Simulated time [s].
    pub duration: f64,
    /// Record one sample every this many steps (the first and last states are always recorded).
    pub record_every: usize,
}

/// The state and the energy terms at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// `q = (θ1, θ2, θm1, θm2)` [rad].
    pub q: Vector4<f64>,
    /// `q̇` [rad/s].
    pub qd: Vector4<f64>,
    /// Applied `τ` [N·m].
    pub tau: Vector4<f64>,
    /// Kinetic energy `T` [J].
    pub kinetic: f64,
    /// Elastic energy of the transmissions `U_e` [J].
    pub elastic: f64,
    /// Energy of the controller's virtual springs `U_c` [J].
    pub controller_spring: f64,
    /// Work done by the inputs since `t = 0`, `W = ∫ τᵀ q̇ dt` [J].
    pub input_work: f64,
    /// Energy dissipated by the controller's dampers since `t = 0`, `D` [J].
    pub dissipated: f64,
}

impl Sample {
    /// Elastic deflections `θ_i − θm_i` [rad].
    pub fn deflection(&self) -> [f64; 2] {
        [self.q[0] - self.q[2], self.q[1] - self.q[3]]
    }
    /// Mechanical energy of the robot `E = T + U_e` [J].
    pub fn energy(&self) -> f64 {
        self.kinetic + self.elastic
    }
}

/// Kinetic energy `½ q̇ᵀ M(q) q̇` [J].
pub fn kinetic_energy(robot: &Planar2rElastic, q: &Vector4<f64>, qd: &Vector4<f64>) -> f64 {
    0.5 * qd.dot(&(robot.mass_matrix(q) * qd))
}

/// Elastic energy `½ (k1 (θ1 − θm1)² + k2 (θ2 − θm2)²)` [J].
pub fn elastic_energy(robot: &Planar2rElastic, q: &Vector4<f64>) -> f64 {
    let p = robot.params();
    0.5 * (p.k1 * (q[0] - q[2]).powi(2) + p.k2 * (q[1] - q[3]).powi(2))
}

type State = SVector<f64, 10>;

fn split(x: &State) -> (Vector4<f64>, Vector4<f64>) {
    (
        Vector4::new(x[0], x[1], x[2], x[3]),
        Vector4::new(x[4], x[5], x[6], x[7]),
    )
}

fn sample(robot: &Planar2rElastic, control: &Control, t: f64, x: &State) -> Sample {
    let (q, qd) = split(x);
    Sample {
        t,
        q,
        qd,
        tau: control.torque(&q, &qd),
        kinetic: kinetic_energy(robot, &q, &qd),
        elastic: elastic_energy(robot, &q),
        controller_spring: control.spring_energy(&q),
        input_work: x[8],
        dissipated: x[9],
    }
}

/// Simulates from `(q0, qd0)` at `t = 0` with the RK4 step `settings.dt` for `settings.duration`
/// seconds. The state integrated is `(q, q̇, W, D)`:
/// `q̈ = M⁻¹(τ − c − τ_j)`, `Ẇ = τᵀ q̇`, `Ḋ = Σ Kd_i θ̇m_i²`.
///
/// Errors: a non-positive step or horizon, or a forward-dynamics failure (non-finite state).
pub fn simulate(
    robot: &Planar2rElastic,
    q0: &Vector4<f64>,
    qd0: &Vector4<f64>,
    control: &Control,
    settings: &Settings,
) -> Result<Vec<Sample>, ExampleError> {
    let steps = check_horizon(settings.dt, settings.duration)?;
    let every = settings.record_every.max(1);
    let mut x = State::zeros();
    x.fixed_rows_mut::<4>(0).copy_from(q0);
    x.fixed_rows_mut::<4>(4).copy_from(qd0);
    let rhs = |t: f64, x: &State| -> Result<State, ExampleError> {
        let (q, qd) = split(x);
        let tau = control.torque(&q, &qd);
        let qdd = robot
            .forward_dynamics(&q, &qd, &tau)
            .map_err(|source| ExampleError::Dynamics { t, source })?;
        let mut dx = State::zeros();
        dx.fixed_rows_mut::<4>(0).copy_from(&qd);
        dx.fixed_rows_mut::<4>(4).copy_from(&qdd);
        dx[8] = tau.dot(&qd);
        dx[9] = control.dissipation_rate(&qd);
        Ok(dx)
    };
    let mut out = vec![sample(robot, control, 0.0, &x)];
    for k in 0..steps {
        let t = k as f64 * settings.dt;
        x = rk4_step(rhs, t, &x, settings.dt)?;
        if (k + 1) % every == 0 || k + 1 == steps {
            out.push(sample(robot, control, (k + 1) as f64 * settings.dt, &x));
        }
    }
    Ok(out)
}
