//! The task scaling factor: for a solution parametrized as `u(s) = a s + b`, the interval of scales
//! each joint admits, their intersection, and the most critical joints on either side.
//!
//! Joint `j` admits `lower_j ≤ a_j s + b_j ≤ upper_j` (bounds widened by the round-off slack):
//! for `a_j > 0`, `s ∈ [(lower_j − b_j)/a_j, (upper_j − b_j)/a_j]`; for `a_j < 0` the ends swap; for
//! `a_j = 0` every `s` if `b_j` is within bounds, none otherwise. No threshold is applied to `a_j`
//! (tiny tasks stay exact); a quotient by a tiny `a_j` is a large finite number or an infinity,
//! never NaN.

use super::kernel::Data;
use super::solution::JointStatus;

/// The admissible scales of a parametrized solution.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ScaleLimits {
    /// Largest lower end over the joints, exact bounds (`−∞` if none).
    pub(crate) smin: f64,
    /// Smallest upper end over the joints, exact bounds (`+∞` if none).
    pub(crate) smax: f64,
    /// The same ends with the bounds widened by the round-off slack (used only to decide
    /// admissibility, never for the value of the scale).
    pub(crate) smin_slack: f64,
    pub(crate) smax_slack: f64,
    /// The joint giving `smax` and the bound it reaches there (the most critical joint).
    pub(crate) upper: (usize, JointStatus),
    /// The joint giving `smin` and the bound it reaches there.
    pub(crate) lower: (usize, JointStatus),
}

impl ScaleLimits {
    /// The largest admissible scale in `[0, 1]`, if any: `s = min(1, smax)` (clipped at 0), taken
    /// when it lies within the slack-widened interval.
    pub(crate) fn best_scale(&self) -> Option<f64> {
        let s = self.smax.clamp(0.0, 1.0);
        (s <= self.smax_slack && s >= self.smin_slack).then_some(s)
    }

    /// The joint to saturate next: the one that limits the scale from above (Flacco's rule) when
    /// that limit is below 1; otherwise (possible only when `s = 0` is itself infeasible) the one
    /// that demands the largest scale from below.
    pub(crate) fn critical(&self) -> (usize, JointStatus) {
        if self.smax < 1.0 {
            self.upper
        } else {
            self.lower
        }
    }
}

/// The interval of `s` for one joint: `(s_min, side at s_min, s_max, side at s_max)`, or `None`
/// when every `s` is admissible.
fn joint_interval(
    aj: f64,
    bj: f64,
    lo: f64,
    hi: f64,
    slack: f64,
) -> Option<(f64, JointStatus, f64, JointStatus)> {
    if aj > 0.0 {
        Some((
            (lo - bj) / aj,
            JointStatus::AtLower,
            (hi - bj) / aj,
            JointStatus::AtUpper,
        ))
    } else if aj < 0.0 {
        Some((
            (hi - bj) / aj,
            JointStatus::AtUpper,
            (lo - bj) / aj,
            JointStatus::AtLower,
        ))
    } else if bj > hi + slack {
        Some((
            f64::INFINITY,
            JointStatus::AtUpper,
            f64::NEG_INFINITY,
            JointStatus::AtUpper,
        ))
    } else if bj < lo - slack {
        Some((
            f64::INFINITY,
            JointStatus::AtLower,
            f64::NEG_INFINITY,
            JointStatus::AtLower,
        ))
    } else {
        None
    }
}

/// Scale limits of `u(s) = a s + b` over all joints; ties go to the lowest joint index.
pub(crate) fn scale_limits(d: &Data, a: &[f64], b: &[f64]) -> ScaleLimits {
    let mut lim = ScaleLimits {
        smin: f64::NEG_INFINITY,
        smax: f64::INFINITY,
        smin_slack: f64::NEG_INFINITY,
        smax_slack: f64::INFINITY,
        upper: (usize::MAX, JointStatus::Free),
        lower: (usize::MAX, JointStatus::Free),
    };
    for j in 0..d.n {
        let slack = d.slack(j);
        let Some((jmin, side_min, jmax, side_max)) =
            joint_interval(a[j], b[j], d.lo[j], d.hi[j], slack)
        else {
            continue;
        };
        if jmax < lim.smax || lim.upper.0 == usize::MAX && jmax == lim.smax {
            lim.smax = jmax;
            lim.upper = (j, side_max);
        }
        if jmin > lim.smin || lim.lower.0 == usize::MAX && jmin == lim.smin {
            lim.smin = jmin;
            lim.lower = (j, side_min);
        }
        if let Some((wmin, _, wmax, _)) =
            joint_interval(a[j], b[j], d.lo[j] - slack, d.hi[j] + slack, 0.0)
        {
            lim.smin_slack = lim.smin_slack.max(wmin);
            lim.smax_slack = lim.smax_slack.min(wmax);
        }
    }
    lim
}

/// True when every joint of `u` is within its bounds (with the round-off slack).
pub(crate) fn within_bounds(d: &Data, u: &[f64]) -> bool {
    (0..d.n).all(|j| {
        let slack = d.slack(j);
        u[j] >= d.lo[j] - slack && u[j] <= d.hi[j] + slack
    })
}

/// Joints of `u` outside their bounds (with the slack), for the trace.
pub(crate) fn violations(d: &Data, u: &[f64]) -> Vec<(usize, super::solution::Bound)> {
    use super::solution::Bound;
    (0..d.n)
        .filter_map(|j| {
            let slack = d.slack(j);
            if u[j] > d.hi[j] + slack {
                Some((j, Bound::Upper))
            } else if u[j] < d.lo[j] - slack {
                Some((j, Bound::Lower))
            } else {
                None
            }
        })
        .collect()
}
