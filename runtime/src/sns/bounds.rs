//! Bound shaping: joint command bounds for one sampling period `T` from the position limits
//! `Q_min ≤ q ≤ Q_max`, the velocity limit `|q̇| ≤ V_max` and the acceleration limit `|q̈| ≤ A_max`.
//!
//! Velocity level (`u = q̇`, held for one period):
//!
//! `max((Q_min − q)/T, −V_max, −√(2 A_max (q − Q_min)))  ≤ q̇ ≤  min((Q_max − q)/T, V_max, √(2 A_max (Q_max − q)))`
//!
//! (the square roots keep the joint able to stop before its position limit; their arguments are
//! clipped at zero when `q` lies outside its limits).
//!
//! Acceleration level (`u = q̈`, with `q(T) = q + q̇ T + ½ q̈ T²`, `q̇(T) = q̇ + q̈ T`):
//!
//! `max(2 (Q_min − q − q̇ T)/T², −(V_max + q̇)/T, −A_max)  ≤ q̈ ≤  min(2 (Q_max − q − q̇ T)/T², (V_max − q̇)/T, A_max)`
//!
//! At the velocity level the bounds are consistent whenever `Q_min ≤ q ≤ Q_max`. At the
//! acceleration level they can be inconsistent (lower > upper), for example when a joint moves
//! toward its position limit faster than `A_max` can stop it within one period. [`ShapingPolicy`]
//! says what to do then: fail ([`ShapingPolicy::Strict`]) or relax ([`ShapingPolicy::Relax`]).
//!
//! ```
//! use robodyn::nalgebra::DVector;
//! use robodyn::sns::{JointLimits, ShapingPolicy};
//! let limits = JointLimits::new(
//!     DVector::from_vec(vec![-1.0]), DVector::from_vec(vec![1.0]),
//!     DVector::from_vec(vec![2.0]), DVector::from_vec(vec![10.0]),
//! ).unwrap();
//! let (q, qdot) = (DVector::from_vec(vec![0.9]), DVector::from_vec(vec![2.0]));
//! // At q = 0.9 moving at the velocity limit: no more positive acceleration, brake up to A_max.
//! let b = limits.acceleration_bounds(&q, &qdot, 0.01, ShapingPolicy::Strict).unwrap();
//! assert_eq!((b.lower()[0], b.upper()[0]), (-10.0, 0.0));
//! // At q = 0.99 it cannot stop before q = 1 within one period: inconsistent.
//! let q = DVector::from_vec(vec![0.99]);
//! assert!(limits.acceleration_bounds(&q, &qdot, 0.01, ShapingPolicy::Strict).is_err());
//! // The relaxed bounds brake as hard as the actuator allows.
//! let b = limits.acceleration_bounds(&q, &qdot, 0.01, ShapingPolicy::Relax).unwrap();
//! assert_eq!((b.lower()[0], b.upper()[0]), (-10.0, -10.0));
//! ```

use nalgebra::DVector;

use super::error::SnsError;
use super::problem::{Bounds, check_finite, check_len};

/// What to do when the shaped bounds of a joint are inconsistent (lower > upper).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ShapingPolicy {
    /// Return [`SnsError::InconsistentShapedBounds`] naming the first such joint.
    #[default]
    Strict,
    /// Keep the actuator limit as hard and treat the others as soft, in order of importance.
    ///
    /// Velocity level: start from `[−V_max, V_max]`, then intersect with the position-derived
    /// interval. Acceleration level: start from `[−A_max, A_max]`, intersect with the velocity
    /// interval, then with the position interval. Whenever an intersection would be empty, the
    /// current interval collapses instead to its end nearest the conflicting interval (for example
    /// full braking, `q̈ = −A_max`, for a joint that cannot stop in time). The result is always
    /// consistent and always within the actuator limit.
    Relax,
}

/// Per-joint position, velocity and acceleration limits.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    q_min: DVector<f64>,
    q_max: DVector<f64>,
    v_max: DVector<f64>,
    a_max: DVector<f64>,
}

impl JointLimits {
    /// Limits for `n` joints: finite, `q_min ≤ q_max`, `v_max ≥ 0`, `a_max ≥ 0`.
    pub fn new(
        q_min: DVector<f64>,
        q_max: DVector<f64>,
        v_max: DVector<f64>,
        a_max: DVector<f64>,
    ) -> Result<Self, SnsError> {
        let n = q_min.len();
        check_len("position upper limits", q_max.len(), n)?;
        check_len("velocity limits", v_max.len(), n)?;
        check_len("acceleration limits", a_max.len(), n)?;
        check_finite("position lower limits", q_min.as_slice())?;
        check_finite("position upper limits", q_max.as_slice())?;
        check_finite("velocity limits", v_max.as_slice())?;
        check_finite("acceleration limits", a_max.as_slice())?;
        for j in 0..n {
            if q_min[j] > q_max[j] {
                return Err(SnsError::InvertedBounds {
                    joint: j,
                    lower: q_min[j],
                    upper: q_max[j],
                });
            }
            if v_max[j] < 0.0 {
                return Err(SnsError::NegativeLimit {
                    what: "velocity limit",
                    joint: j,
                    value: v_max[j],
                });
            }
            if a_max[j] < 0.0 {
                return Err(SnsError::NegativeLimit {
                    what: "acceleration limit",
                    joint: j,
                    value: a_max[j],
                });
            }
        }
        Ok(Self {
            q_min,
            q_max,
            v_max,
            a_max,
        })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.q_min.len()
    }

    /// True when there are no joints.
    pub fn is_empty(&self) -> bool {
        self.q_min.is_empty()
    }

    /// Velocity bounds for the next period `period` at position `q` (formula in the module docs).
    pub fn velocity_bounds(
        &self,
        q: &DVector<f64>,
        period: f64,
        policy: ShapingPolicy,
    ) -> Result<Bounds, SnsError> {
        check_period(period)?;
        check_len("joint positions", q.len(), self.len())?;
        check_finite("joint positions", q.as_slice())?;
        let n = self.len();
        let mut lower = DVector::zeros(n);
        let mut upper = DVector::zeros(n);
        for j in 0..n {
            let (v, a) = (self.v_max[j], self.a_max[j]);
            let position = (
                ((self.q_min[j] - q[j]) / period)
                    .max(-(2.0 * a * (q[j] - self.q_min[j]).max(0.0)).sqrt()),
                ((self.q_max[j] - q[j]) / period)
                    .min((2.0 * a * (self.q_max[j] - q[j]).max(0.0)).sqrt()),
            );
            let (lo, hi) = shape(j, (-v, v), &[position], policy)?;
            lower[j] = lo;
            upper[j] = hi;
        }
        Bounds::new(lower, upper)
    }

    /// Acceleration bounds for the next period `period` at position `q` and velocity `qdot`
    /// (formula in the module docs).
    pub fn acceleration_bounds(
        &self,
        q: &DVector<f64>,
        qdot: &DVector<f64>,
        period: f64,
        policy: ShapingPolicy,
    ) -> Result<Bounds, SnsError> {
        check_period(period)?;
        check_len("joint positions", q.len(), self.len())?;
        check_len("joint velocities", qdot.len(), self.len())?;
        check_finite("joint positions", q.as_slice())?;
        check_finite("joint velocities", qdot.as_slice())?;
        let n = self.len();
        let t2 = period * period;
        let mut lower = DVector::zeros(n);
        let mut upper = DVector::zeros(n);
        for j in 0..n {
            let (v, a) = (self.v_max[j], self.a_max[j]);
            let velocity = (-(v + qdot[j]) / period, (v - qdot[j]) / period);
            let position = (
                2.0 * (self.q_min[j] - q[j] - qdot[j] * period) / t2,
                2.0 * (self.q_max[j] - q[j] - qdot[j] * period) / t2,
            );
            let (lo, hi) = shape(j, (-a, a), &[velocity, position], policy)?;
            lower[j] = lo;
            upper[j] = hi;
        }
        Bounds::new(lower, upper)
    }
}

fn check_period(period: f64) -> Result<(), SnsError> {
    if !(period.is_finite() && period > 0.0) {
        return Err(SnsError::InvalidParameter {
            what: "sampling period",
            value: period,
        });
    }
    Ok(())
}

/// Intersects the hard interval with the soft ones (strict: all at once; relaxed: in order,
/// collapsing to the nearest end on conflict).
fn shape(
    joint: usize,
    hard: (f64, f64),
    soft: &[(f64, f64)],
    policy: ShapingPolicy,
) -> Result<(f64, f64), SnsError> {
    match policy {
        ShapingPolicy::Strict => {
            let (mut lo, mut hi) = hard;
            for &(l, h) in soft {
                lo = lo.max(l);
                hi = hi.min(h);
            }
            if lo > hi {
                return Err(SnsError::InconsistentShapedBounds {
                    joint,
                    lower: lo,
                    upper: hi,
                });
            }
            Ok((lo, hi))
        }
        ShapingPolicy::Relax => {
            let (mut lo, mut hi) = hard;
            for &(l, h) in soft {
                let (nl, nh) = (lo.max(l), hi.min(h));
                if nl <= nh {
                    (lo, hi) = (nl, nh);
                } else if h < lo {
                    hi = lo;
                } else {
                    lo = hi;
                }
            }
            Ok((lo, hi))
        }
    }
}
