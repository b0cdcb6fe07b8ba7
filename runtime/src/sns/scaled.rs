//! The conventional alternative to SNS: the pseudoinverse solution of the whole task, shrunk.
//!
//! `u(s) = J⁺ (s·task − drift) = a s + b` with `a = J⁺ task`, `b = −J⁺ drift`, and the largest
//! `s ≤ 1` keeping every joint within its bounds. Without drift and with `0` inside the bounds,
//! `s = min(1, min_j bound_j / |a_j|)` over the joints that move toward the bound they face; the
//! direction of the joint command never changes, and no null-space motion is used.

use super::error::SnsError;
use super::kernel::{Data, factor_free, parametrize};
use super::scaling::scale_limits;
use super::scratch::WorkBufs;
use super::solution::JointStatus;
use super::trace::{TraceSink, TraceStep};

/// Runs the scaled pseudoinverse; writes `u` and returns the scale.
pub(crate) fn scaled<T: TraceSink>(
    d: &Data,
    w: &mut WorkBufs,
    u: &mut [f64],
    trace: &mut T,
) -> Result<f64, SnsError> {
    let n = d.n;
    w.state[..n].fill(JointStatus::Free);
    w.un[..n].fill(0.0);
    let (p, rank) = factor_free(d, w, false);
    if rank < d.m {
        return Err(SnsError::NumericalBreakdown {
            stage: "scaled pseudoinverse",
        });
    }
    parametrize(d, w, p);
    let lim = scale_limits(d, w.a, w.b);
    let Some(s) = lim.best_scale() else {
        return Err(SnsError::NoAdmissibleScale { method: "scaled" });
    };
    for j in 0..n {
        u[j] = w.a[j] * s + w.b[j];
    }
    if T::ENABLED {
        let unscaled: Vec<f64> = (0..n).map(|j| w.a[j] + w.b[j]).collect();
        let critical = (lim.smax < 1.0)
            .then(|| lim.upper.1.bound().map(|b| (lim.upper.0, b)))
            .flatten();
        trace.record(|| TraceStep::Scaled {
            unscaled,
            scale: s,
            critical,
        });
    }
    Ok(s)
}
