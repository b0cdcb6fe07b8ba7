//! Optimal SNS: the largest admissible task scale and, at that scale, the minimum-norm joint command.
//!
//! 1. Run basic SNS. If it executes the task fully (`s = 1`) its saturation set is a valid start.
//! 2. Otherwise (basic SNS scaled the task, or found nothing) compute the exact maximum scale with
//!    the simplex of `max_scale.rs`; this also proves infeasibility when no scale
//!    works.
//! 3. At that fixed scale run the minimum-norm stage of `active_set.rs`: KKT
//!    multiplier signs of the saturated joints, releasing wrongly saturated ones and saturating
//!    joints that block the way.
//!
//! The result is unique: the maximum scale is a number, and the minimum-norm point of a convex set
//! is unique.

use super::active_set::minimum_norm;
use super::basic::basic;
use super::error::SnsError;
use super::kernel::Data;
use super::max_scale::max_scale;
use super::scratch::{LpBufs, WorkBufs};
use super::solution::JointStatus;
use super::trace::TraceSink;

/// Runs optimal SNS; writes `u` and returns the scale.
pub(crate) fn optimal<T: TraceSink>(
    d: &Data,
    w: &mut WorkBufs,
    lp: &mut LpBufs,
    u: &mut [f64],
    trace: &mut T,
) -> Result<f64, SnsError> {
    let s = match basic(d, w, u, trace) {
        Ok(s) if s >= 1.0 => {
            for j in 0..d.n {
                u[j] = u[j].clamp(d.lo[j], d.hi[j]);
                if w.state[j] != JointStatus::Free {
                    u[j] = w.un[j];
                }
            }
            // Basic SNS ended on a full-rank factorization of exactly this saturation set.
            w.cached_factorization = Some(d.m);
            1.0
        }
        _ => max_scale(d, w, lp, u, trace)?,
    };
    minimum_norm(d, s, w, u, trace)?;
    Ok(s)
}
