//! The seed's elastic 2R under the reduced rotor model
//! (`tests/models/planar_2r_elastic_simplified.toml`, horizontal plane) with its tip on a
//! Cartesian circle: feedback linearization with a tracking controller (closed loop
//! `q⁽⁴⁾ = v`, error poles chosen) against a PD on the motor angles with gravity compensation
//! that treats the joints as rigid (`u = Kp (q_d − θm) + Kd (q̇_d − θ̇m) + g(q_d)`; `g = 0` in the
//! horizontal plane).
//!
//! The desired joint trajectory comes from the 2R's inverse kinematics (elbow up), with its four
//! time derivatives computed exactly by truncated Taylor arithmetic ([`Taylor`]): the circle
//! `x(t) = c + R (cos ωt, sin ωt)` is pushed through `atan2`, `√` and the arithmetic of the
//! closed-form inverse kinematics coefficient by coefficient.

use nalgebra::{SVector, Vector2, Vector4};
use robodyn::elastic::Tracking;

use crate::ExampleError;
use crate::error::check_horizon;
use crate::integrate::rk4_step;
use crate::planar_2r_elastic_simplified::Planar2rElasticSimplified;

/// A function of time near `t₀` by its normalized Taylor coefficients `f⁽ᵏ⁾(t₀) / k!`, `k ≤ 4`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Taylor(pub [f64; 5]);

impl Taylor {
    /// A constant.
    pub fn constant(c: f64) -> Self {
        Taylor([c, 0.0, 0.0, 0.0, 0.0])
    }
    /// `s · self`.
    pub fn scale(self, s: f64) -> Self {
        Taylor(self.0.map(|x| x * s))
    }
    /// `√self`.
    pub fn sqrt(self) -> Self {
        let mut s = [0.0; 5];
        s[0] = self.0[0].sqrt();
        for k in 1..5 {
            let c: f64 = (1..k).map(|j| s[j] * s[k - j]).sum();
            s[k] = (self.0[k] - c) / (2.0 * s[0]);
        }
        Taylor(s)
    }
    /// The series of the time derivative (its last coefficient is lost: zero).
    fn derivative(self) -> Self {
        Taylor(std::array::from_fn(|k| {
            if k < 4 {
                (k + 1) as f64 * self.0[k + 1]
            } else {
                0.0
            }
        }))
    }
    /// `atan2(y, x)`: the value at `t₀`, then `θ̇ = (x ẏ − y ẋ) / (x² + y²)` integrated
    /// coefficient by coefficient.
    pub fn atan2(y: Self, x: Self) -> Self {
        let rate = (x * y.derivative() - y * x.derivative()) / (x * x + y * y);
        Taylor(std::array::from_fn(|k| {
            if k == 0 {
                y.0[0].atan2(x.0[0])
            } else {
                rate.0[k - 1] / k as f64
            }
        }))
    }
    /// The derivatives `f⁽ᵏ⁾(t₀)`.
    pub fn derivatives(self) -> [f64; 5] {
        let mut f = 1.0;
        std::array::from_fn(|k| {
            if k > 0 {
                f *= k as f64;
            }
            self.0[k] * f
        })
    }
}

impl std::ops::Add for Taylor {
    type Output = Taylor;
    fn add(self, o: Self) -> Self {
        Taylor(std::array::from_fn(|k| self.0[k] + o.0[k]))
    }
}

impl std::ops::Sub for Taylor {
    type Output = Taylor;
    fn sub(self, o: Self) -> Self {
        Taylor(std::array::from_fn(|k| self.0[k] - o.0[k]))
    }
}

/// The Cauchy product, truncated.
impl std::ops::Mul for Taylor {
    type Output = Taylor;
    fn mul(self, o: Self) -> Self {
        Taylor(std::array::from_fn(|k| {
            (0..=k).map(|j| self.0[j] * o.0[k - j]).sum()
        }))
    }
}

/// `c = a / b` from `a = b c`, coefficient by coefficient.
impl std::ops::Div for Taylor {
    type Output = Taylor;
    fn div(self, o: Self) -> Self {
        let mut c = [0.0; 5];
        for k in 0..5 {
            let s: f64 = (1..=k).map(|j| o.0[j] * c[k - j]).sum();
            c[k] = (self.0[k] - s) / o.0[0];
        }
        Taylor(c)
    }
}

/// The tip circle and the arm's link lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre [m].
    pub center: [f64; 2],
    /// Radius [m].
    pub radius: f64,
    /// Angular rate [rad/s].
    pub omega: f64,
    /// Link lengths `l1`, `l2` [m].
    pub links: [f64; 2],
}

impl Circle {
    /// `[q_d, q̇_d, q̈_d, q_d⁽³⁾, q_d⁽⁴⁾]` at time `t` (elbow-up inverse kinematics).
    pub fn joint_jet(&self, t: f64) -> [Vector2<f64>; 5] {
        let (w, r) = (self.omega, self.radius);
        // x = cx + R cos(ωt), y = cy + R sin(ωt): k-th coefficient R ω^k cos(ωt + kπ/2) / k!
        let mut fact = 1.0;
        let mut xs = [0.0; 5];
        let mut ys = [0.0; 5];
        for k in 0..5 {
            if k > 0 {
                fact *= k as f64;
            }
            let phase = w * t + k as f64 * std::f64::consts::FRAC_PI_2;
            xs[k] = r * w.powi(k as i32) * phase.cos() / fact;
            ys[k] = r * w.powi(k as i32) * phase.sin() / fact;
        }
        xs[0] += self.center[0];
        ys[0] += self.center[1];
        let (x, y) = (Taylor(xs), Taylor(ys));
        let [l1, l2] = self.links;
        let c2 = (x * x + y * y - Taylor::constant(l1 * l1 + l2 * l2)).scale(1.0 / (2.0 * l1 * l2));
        let s2 = (Taylor::constant(1.0) - c2 * c2).sqrt();
        let q2 = Taylor::atan2(s2, c2);
        let q1 =
            Taylor::atan2(y, x) - Taylor::atan2(s2.scale(l2), Taylor::constant(l1) + c2.scale(l2));
        let (d1, d2) = (q1.derivatives(), q2.derivatives());
        std::array::from_fn(|k| Vector2::new(d1[k], d2[k]))
    }
}

/// What drives the motors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Controller {
    /// Feedback linearization with the tracking law of `robodyn::elastic::Tracking`.
    Linearizing(Tracking),
    /// PD on the motor angles toward the link reference, as if the joints were rigid, with
    /// gravity compensation `g(q_d)`.
    MotorPd {
        /// Proportional gains [N·m/rad].
        kp: [f64; 2],
        /// Derivative gains [N·m·s/rad].
        kd: [f64; 2],
    },
}

/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// Link error `q_d − q` [rad].
    pub error: [f64; 2],
    /// Motor torques [N·m].
    pub torque: [f64; 2],
    /// Tip position error [m] (distance to the desired point).
    pub tip_error: f64,
}

/// The motor torques of `ctrl` at state `x = (q, θm, q̇, θ̇m)`.
pub fn torque(
    robot: &Planar2rElasticSimplified,
    circle: &Circle,
    ctrl: &Controller,
    t: f64,
    x: &SVector<f64, 8>,
) -> Result<Vector2<f64>, robodyn::model::DynamicsError> {
    let q = Vector2::new(x[0], x[1]);
    let th = Vector2::new(x[2], x[3]);
    let qd = Vector2::new(x[4], x[5]);
    let thd = Vector2::new(x[6], x[7]);
    let d = circle.joint_jet(t);
    match ctrl {
        Controller::Linearizing(tr) => tr.torque::<_, 2, 4>(robot, &d, &q, &qd, &th, &thd),
        Controller::MotorPd { kp, kd } => {
            let g = robot.gravity(&Vector4::new(d[0][0], d[0][1], d[0][0], d[0][1]));
            Ok(Vector2::new(
                kp[0] * (d[0][0] - th[0]) + kd[0] * (d[1][0] - thd[0]) + g[2],
                kp[1] * (d[0][1] - th[1]) + kd[1] * (d[1][1] - thd[1]) + g[3],
            ))
        }
    }
}

/// Simulates `duration` seconds with RK4 steps of `dt` from the desired state at `t = 0` with
/// the links offset by `offset` [rad] (motors at the offset link angles, springs unloaded),
/// recording every `record_every` steps.
pub fn simulate(
    robot: &Planar2rElasticSimplified,
    circle: &Circle,
    ctrl: &Controller,
    offset: [f64; 2],
    dt: f64,
    duration: f64,
    record_every: usize,
) -> Result<Vec<Sample>, ExampleError> {
    let steps = check_horizon(dt, duration)?;
    let d0 = circle.joint_jet(0.0);
    let q0 = [d0[0][0] + offset[0], d0[0][1] + offset[1]];
    let mut x = SVector::<f64, 8>::from_column_slice(&[
        q0[0], q0[1], q0[0], q0[1], d0[1][0], d0[1][1], d0[1][0], d0[1][1],
    ]);
    let f = |t: f64, x: &SVector<f64, 8>| -> Result<SVector<f64, 8>, ExampleError> {
        let dyn_err = |source| ExampleError::Dynamics { t, source };
        let u = torque(robot, circle, ctrl, t, x).map_err(dyn_err)?;
        let q = Vector4::new(x[0], x[1], x[2], x[3]);
        let v = Vector4::new(x[4], x[5], x[6], x[7]);
        let a = robot
            .forward_dynamics(&q, &v, &Vector4::new(0.0, 0.0, u[0], u[1]))
            .map_err(dyn_err)?;
        Ok(SVector::<f64, 8>::from_column_slice(&[
            v[0], v[1], v[2], v[3], a[0], a[1], a[2], a[3],
        ]))
    };
    let record = |t: f64, x: &SVector<f64, 8>| -> Result<Sample, ExampleError> {
        let d = circle.joint_jet(t);
        let u = torque(robot, circle, ctrl, t, x)
            .map_err(|source| ExampleError::Dynamics { t, source })?;
        let [l1, l2] = circle.links;
        let tip = |a: f64, b: f64| {
            [
                l1 * a.cos() + l2 * (a + b).cos(),
                l1 * a.sin() + l2 * (a + b).sin(),
            ]
        };
        let (p, pd) = (tip(x[0], x[1]), tip(d[0][0], d[0][1]));
        Ok(Sample {
            t,
            error: [d[0][0] - x[0], d[0][1] - x[1]],
            torque: [u[0], u[1]],
            tip_error: ((p[0] - pd[0]).powi(2) + (p[1] - pd[1]).powi(2)).sqrt(),
        })
    };
    let mut out = vec![record(0.0, &x)?];
    for k in 0..steps {
        let t = k as f64 * dt;
        x = rk4_step(f, t, &x, dt)?;
        if (k + 1) % record_every.max(1) == 0 {
            out.push(record(t + dt, &x)?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Taylor jets of the inverse kinematics agree with central differences of the values,
    /// and the joint angles put the tip on the circle.
    #[test]
    fn the_joint_jet_is_the_derivative_of_the_inverse_kinematics() {
        let c = Circle {
            center: [0.5, 0.2],
            radius: 0.15,
            omega: 2.0,
            links: [0.5, 0.4],
        };
        for t in [0.0, 0.4, 1.3] {
            let j = c.joint_jet(t);
            let h = 1e-3;
            for k in 0..4 {
                let fd = (c.joint_jet(t + h)[k] - c.joint_jet(t - h)[k]) / (2.0 * h);
                assert!(
                    (fd - j[k + 1]).amax() < 1e-4 * (1.0 + j[k + 1].amax()),
                    "order {}",
                    k + 1
                );
            }
            let (a, b) = (j[0][0], j[0][1]);
            let x = 0.5 * a.cos() + 0.4 * (a + b).cos();
            let y = 0.5 * a.sin() + 0.4 * (a + b).sin();
            let want = [0.5 + 0.15 * (2.0 * t).cos(), 0.2 + 0.15 * (2.0 * t).sin()];
            assert!((x - want[0]).abs() < 1e-12 && (y - want[1]).abs() < 1e-12);
        }
    }

    /// On a short horizon, feedback linearization tracks far better than the rigid motor PD.
    #[test]
    fn feedback_linearization_beats_the_rigid_motor_pd() {
        let robot = Planar2rElasticSimplified::default();
        let c = Circle {
            center: [0.5, 0.2],
            radius: 0.15,
            omega: 2.0,
            links: [0.5, 0.4],
        };
        let fl = Controller::Linearizing(
            Tracking::from_poles([-10.0, -11.0, -12.0, -13.0]).expect("stable"),
        );
        let pd = Controller::MotorPd {
            kp: [200.0, 150.0],
            kd: [20.0, 15.0],
        };
        let run =
            |ctrl| simulate(&robot, &c, &ctrl, [0.02, -0.02], 2e-4, 1.5, 50).expect("simulates");
        let last = |r: &[Sample]| r.last().map_or(f64::NAN, |s| s.tip_error);
        let (a, b) = (run(fl), run(pd));
        assert!(
            last(&a) < 1e-4 && last(&a) < 1e-2 * last(&b),
            "{} vs {}",
            last(&a),
            last(&b)
        );
    }
}
