//! Basic SNS (Flacco, De Luca, Khatib): saturate the most critical joint, one at a time, and return
//! the best scaled solution seen when the free joints can no longer span the task.
//!
//! Iteration, with `W` the free-joint selector and `u_N` the saturated joints at their bounds:
//! 1. `u = u_N + (J W)⁺ (task − drift − J u_N)`; if within bounds, done with `s = 1`.
//! 2. Otherwise write `u(s) = a s + b` (`a = (J W)⁺ task`), take the largest admissible `s ≤ 1`
//!    (the task scaling factor of this saturation set) and remember it if it is the best so far.
//! 3. Saturate the most critical joint (the one whose bound limits `s` first) at that bound.
//! 4. If `rank (J W) < m`, return the best remembered scaled solution.
//!
//! Every iteration saturates one more joint, so there are at most `n + 1` factorizations. Basic SNS
//! promises neither the largest possible scale nor, when it executes the task fully, the minimum
//! norm: [`Method::Optimal`](super::Method::Optimal) does.

use super::error::SnsError;
use super::kernel::{Data, factor_free, parametrize, saturated_list};
use super::scaling::{scale_limits, violations, within_bounds};
use super::scratch::WorkBufs;
use super::solution::JointStatus;
use super::trace::{TraceSink, TraceStep};

/// Runs basic SNS; on success `u` holds the solution (before clipping) and `w.state` / `w.un` the
/// saturation set of the returned solution. Returns the scale.
pub(crate) fn basic<T: TraceSink>(
    d: &Data,
    w: &mut WorkBufs,
    u: &mut [f64],
    trace: &mut T,
) -> Result<f64, SnsError> {
    let n = d.n;
    w.state[..n].fill(JointStatus::Free);
    w.un[..n].fill(0.0);
    let mut best: Option<f64> = None;
    for number in 1..=n + 1 {
        let (p, rank) = factor_free(d, w);
        if rank < d.m {
            trace.record(|| TraceStep::RankLoss {
                rank,
                rows: d.m,
                best,
            });
            return match best {
                Some(s) => {
                    u[..n].copy_from_slice(&w.best_u[..n]);
                    w.state[..n].copy_from_slice(&w.best_state[..n]);
                    for j in 0..n {
                        w.un[j] = if w.state[j] == JointStatus::Free {
                            0.0
                        } else {
                            u[j]
                        };
                    }
                    Ok(s)
                }
                None => Err(SnsError::NoAdmissibleScale { method: "basic" }),
            };
        }
        parametrize(d, w, p);
        for j in 0..n {
            u[j] = w.a[j] + w.b[j];
        }
        let ok = within_bounds(d, u);
        if T::ENABLED {
            let (saturated, candidate, viol) = (
                saturated_list(d, w.state),
                u[..n].to_vec(),
                violations(d, u),
            );
            trace.record(|| TraceStep::Iteration {
                number,
                saturated,
                u: candidate,
                violations: viol,
            });
        }
        if ok {
            trace.record(|| TraceStep::WithinBounds);
            return Ok(1.0);
        }
        let lim = scale_limits(d, w.a, w.b);
        let candidate = lim.best_scale();
        let (critical, side) = lim.critical();
        if critical >= n || w.state[critical] != JointStatus::Free {
            return Err(SnsError::NumericalBreakdown {
                stage: "basic SNS (no critical joint)",
            });
        }
        let bound = side.bound().unwrap_or(super::solution::Bound::Lower);
        trace.record(|| TraceStep::ScaleFactor {
            scale: candidate,
            critical,
            bound,
        });
        if let Some(s) = candidate {
            if best.is_none_or(|b| s > b) {
                best = Some(s);
                for j in 0..n {
                    w.best_u[j] = w.a[j] * s + w.b[j];
                }
                w.best_state[..n].copy_from_slice(&w.state[..n]);
                trace.record(|| TraceStep::NewBest { scale: s });
            }
        }
        let value = d.bound_value(critical, side);
        w.state[critical] = side;
        w.un[critical] = value;
        trace.record(|| TraceStep::Saturate {
            joint: critical,
            bound,
            value,
        });
    }
    Err(SnsError::IterationLimit {
        stage: "basic SNS",
        limit: n + 1,
    })
}
