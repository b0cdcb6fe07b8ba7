//! SNS at the acceleration level on the seed's planar 4R (`models/planar_4r.toml`) along a
//! Cartesian circle, as in the seed's Exercise 2 but over a whole motion instead of one instant.
//!
//! At every control period `Δt`:
//! 1. the desired tool point `x_d(t)` with `ẋ_d`, `ẍ_d` comes from [`CirclePath`];
//! 2. the tracking law asks for `ẍ = ẍ_d + Kd (ẋ_d − ẋ) + Kp (x_d − x)`, with `x` and `ẋ = J q̇`
//!    from the generated kinematics (rows 0 and 1: the planar position of the tool);
//! 3. the joint-acceleration box comes from [`JointLimits::acceleration_bounds`] over one period
//!    (position, velocity and the seed's acceleration limits `A = (9, 6, 4, 2)` rad/s²);
//! 4. SNS ([`Method::Optimal`]) returns `q̈` within the box with `J q̈ + J̇ q̇ = s ẍ` and the largest
//!    scale `s ∈ [0, 1]`;
//! 5. `q̈` is held over the period: `q ← q + q̇ Δt + ½ q̈ Δt²`, `q̇ ← q̇ + q̈ Δt` (exact for a
//!    piecewise-constant acceleration, the model the bound shaping assumes).

use nalgebra::{DMatrix, DVector, SVector, Vector2};
use robodyn::sns::{JointLimits, Method, Problem, ShapingPolicy, SnsError};

use crate::ExampleError;
use crate::error::check_horizon;
use crate::planar_4r::Planar4r;

type Vector4 = SVector<f64, 4>;

/// The desired point, velocity and acceleration at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Position [m].
    pub x: Vector2<f64>,
    /// Velocity [m/s].
    pub xd: Vector2<f64>,
    /// Acceleration [m/s²].
    pub xdd: Vector2<f64>,
}

/// One turn of a circle, rest to rest, with the quintic time law
/// `φ(t) = φ0 + 2π σ(t/T)`, `σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵` (zero velocity and acceleration at both
/// ends), held at its end point after `T`.
///
/// `x_d = c + ρ (cos φ, sin φ)`, `ẋ_d = ρ φ̇ (−sin φ, cos φ)`,
/// `ẍ_d = ρ φ̈ (−sin φ, cos φ) − ρ φ̇² (cos φ, sin φ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CirclePath {
    /// Centre `c` [m].
    pub center: Vector2<f64>,
    /// Radius `ρ` [m].
    pub radius: f64,
    /// Angle of the start point seen from the centre, `φ0` [rad].
    pub phase0: f64,
    /// Duration of the turn `T` [s].
    pub duration: f64,
}

impl CirclePath {
    /// The circle of radius `radius` whose point at angle `phase0` is `start`.
    pub fn through(start: Vector2<f64>, radius: f64, phase0: f64, duration: f64) -> Self {
        Self {
            center: start - radius * Vector2::new(phase0.cos(), phase0.sin()),
            radius,
            phase0,
            duration,
        }
    }

    /// The desired point at time `t` (clamped to `[0, T]`).
    pub fn at(&self, t: f64) -> PathPoint {
        let tau = (t / self.duration).clamp(0.0, 1.0);
        let two_pi = std::f64::consts::TAU;
        let sigma = tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let dsigma = 30.0 * tau * tau * (1.0 - tau).powi(2) / self.duration;
        let ddsigma =
            60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (self.duration * self.duration);
        let phi = self.phase0 + two_pi * sigma;
        let (dphi, ddphi) = (two_pi * dsigma, two_pi * ddsigma);
        let radial = Vector2::new(phi.cos(), phi.sin());
        let tangent = Vector2::new(-phi.sin(), phi.cos());
        PathPoint {
            x: self.center + self.radius * radial,
            xd: self.radius * dphi * tangent,
            xdd: self.radius * (ddphi * tangent - dphi * dphi * radial),
        }
    }
}

/// Settings of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Control period `Δt` [s] (also the bound-shaping horizon).
    pub dt: f64,
    /// Simulated time [s].
    pub duration: f64,
    /// Position gain `Kp` of the tracking law [1/s²].
    pub kp: f64,
    /// Velocity gain `Kd` of the tracking law [1/s].
    pub kd: f64,
    /// Joint limits for bound shaping.
    pub limits: JointLimits,
}

/// What happened at one control period.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time at the start of the period [s].
    pub t: f64,
    /// Joint positions [rad].
    pub q: Vector4,
    /// Joint velocities [rad/s].
    pub qd: Vector4,
    /// The SNS joint accelerations held over the period [rad/s²].
    pub qdd: Vector4,
    /// Lower bounds of the shaped box [rad/s²].
    pub lower: Vector4,
    /// Upper bounds of the shaped box [rad/s²].
    pub upper: Vector4,
    /// True when the strict shaped bounds were inconsistent and [`ShapingPolicy::Relax`] was used.
    pub relaxed: bool,
    /// The task scale `s`.
    pub scale: f64,
    /// Tool position [m].
    pub x: Vector2<f64>,
    /// Desired tool position [m].
    pub x_des: Vector2<f64>,
    /// The commanded task acceleration `ẍ` [m/s²].
    pub task: Vector2<f64>,
    /// The drift `J̇ q̇` [m/s²].
    pub drift: Vector2<f64>,
}

/// The seed's acceleration limits `A = (9, 6, 4, 2)` [rad/s²].
pub const SEED_ACCELERATION_LIMITS: [f64; 4] = [9.0, 6.0, 4.0, 2.0];

/// Position limits of the example [rad] (lower, upper): wide enough that the path stays clear of
/// them (bound shaping over one period cannot brake a joint in time before a position limit, see
/// [`JointLimits::acceleration_bounds`]).
pub const EXAMPLE_POSITION_LIMITS: ([f64; 4], [f64; 4]) = ([-2.8; 4], [2.8; 4]);
/// Velocity limits of the example [rad/s]: joint 1 reaches its limit on this path.
pub const EXAMPLE_VELOCITY_LIMITS: [f64; 4] = [1.2, 2.0, 2.0, 2.0];

/// The example's scenario: start at rest in the seed's configuration `q0 = (0, π/2, 0, π/2)`
/// (tool at (0, 0.4) m), one turn of a circle of radius 0.06 m through the start point (centre
/// below it) in 2 s, run for `duration` seconds with a 1 ms period, tracking gains `Kp = 400`,
/// `Kd = 40` (critically damped at 20 rad/s), the seed's acceleration limits and the limits
/// [`EXAMPLE_POSITION_LIMITS`] and [`EXAMPLE_VELOCITY_LIMITS`].
pub fn seed_scenario(
    robot: &Planar4r,
    duration: f64,
) -> Result<(Vector4, CirclePath, Settings), ExampleError> {
    let h = std::f64::consts::FRAC_PI_2;
    let q0 = Vector4::new(0.0, h, 0.0, h);
    let p0 = robot.tool_pose(&q0).position;
    let path = CirclePath::through(Vector2::new(p0[0], p0[1]), 0.06, h, 2.0);
    let (q_min, q_max) = EXAMPLE_POSITION_LIMITS;
    let limits = JointLimits::new(
        DVector::from_column_slice(&q_min),
        DVector::from_column_slice(&q_max),
        DVector::from_column_slice(&EXAMPLE_VELOCITY_LIMITS),
        DVector::from_column_slice(&SEED_ACCELERATION_LIMITS),
    )
    .map_err(|source| ExampleError::Sns { t: 0.0, source })?;
    let settings = Settings {
        dt: 1e-3,
        duration,
        kp: 400.0,
        kd: 40.0,
        limits,
    };
    Ok((q0, path, settings))
}

/// The planar position rows (0, 1) of the tool Jacobian.
pub fn planar_jacobian(robot: &Planar4r, q: &Vector4) -> DMatrix<f64> {
    let j = robot.tool_jacobian(q);
    DMatrix::from_fn(2, 4, |r, c| j[(r, c)])
}

/// Runs the loop of the module documentation from `(q0, q̇0)` along `path`.
///
/// Errors: a non-positive period or horizon, or an SNS failure (inputs out of range, or no
/// admissible scale in `[0, 1]` with the shaped box).
pub fn run(
    robot: &Planar4r,
    q0: &Vector4,
    qd0: &Vector4,
    path: &CirclePath,
    settings: &Settings,
) -> Result<Vec<Sample>, ExampleError> {
    let dt = settings.dt;
    let steps = check_horizon(dt, settings.duration)?;
    let (mut q, mut qd) = (*q0, *qd0);
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * dt;
        let sns = |source: SnsError| ExampleError::Sns { t, source };
        let desired = path.at(t);
        let pose = robot.tool_pose(&q);
        let x = Vector2::new(pose.position[0], pose.position[1]);
        let j = planar_jacobian(robot, &q);
        let xd = Vector2::new(
            (0..4).map(|c| j[(0, c)] * qd[c]).sum(),
            (0..4).map(|c| j[(1, c)] * qd[c]).sum(),
        );
        let jd = robot.tool_jacobian_dot_qdot(&q, &qd);
        let drift = Vector2::new(jd[0], jd[1]);
        let task = desired.xdd + settings.kd * (desired.xd - xd) + settings.kp * (desired.x - x);
        let (qv, qdv) = (
            DVector::from_column_slice(q.as_slice()),
            DVector::from_column_slice(qd.as_slice()),
        );
        let (bounds, relaxed) =
            match settings
                .limits
                .acceleration_bounds(&qv, &qdv, dt, ShapingPolicy::Strict)
            {
                Ok(b) => (b, false),
                Err(SnsError::InconsistentShapedBounds { .. }) => (
                    settings
                        .limits
                        .acceleration_bounds(&qv, &qdv, dt, ShapingPolicy::Relax)
                        .map_err(sns)?,
                    true,
                ),
                Err(e) => return Err(sns(e)),
            };
        let lower = Vector4::from_column_slice(bounds.lower().as_slice());
        let upper = Vector4::from_column_slice(bounds.upper().as_slice());
        let problem = Problem::new(j, DVector::from_column_slice(task.as_slice()), bounds)
            .and_then(|p| p.with_drift(DVector::from_column_slice(drift.as_slice())))
            .map_err(sns)?;
        let solution = problem.solve(Method::Optimal).map_err(sns)?;
        let qdd = Vector4::from_column_slice(solution.u.as_slice());
        out.push(Sample {
            t,
            q,
            qd,
            qdd,
            lower,
            upper,
            relaxed,
            scale: solution.scale,
            x,
            x_des: desired.x,
            task,
            drift,
        });
        q += qd * dt + qdd * (0.5 * dt * dt);
        qd += qdd * dt;
    }
    Ok(out)
}
