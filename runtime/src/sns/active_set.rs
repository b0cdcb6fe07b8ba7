//! The minimum-norm stage of optimal SNS at a fixed scale `s`: a primal active-set method for
//!
//! `min ½‖u‖²  subject to  J u = s·task − drift,  lower ≤ u ≤ upper`,
//!
//! in SNS language. The working set is the saturation set. Each iteration computes the minimum-norm
//! candidate with the current saturations, `u* = u_N + (J W)⁺ (s·task − drift − J u_N)`, and moves
//! toward it; a free joint that reaches a bound on the way is saturated. At the candidate, the KKT
//! conditions `u − Jᵀλ + ν_upper − ν_lower = 0` give, with `J_Fᵀ λ = u_F` on the free joints, the
//! multiplier of each saturated joint: `ν_j = J_jᵀλ − u_j` at an upper bound, `ν_j = u_j − J_jᵀλ` at a
//! lower bound. A negative multiplier marks a wrongly saturated joint (the bound does not hold it
//! back); the most negative one is released. When none is negative the candidate is the unique
//! minimum-norm solution. Joints with equal bounds are never released.
//!
//! A blocking joint is always independent of the current saturations and the task rows, so the
//! free-joint Jacobian keeps full row rank throughout; a rank drop is reported as a numerical
//! breakdown, and the iteration cap `2 (n + 1)(n + 2)` as [`SnsError::IterationLimit`], never as
//! success.

use super::error::SnsError;
use super::kernel::{Data, factor_free};
use super::linalg::{norm_inf, solve_least_squares, solve_min_norm};
use super::scratch::WorkBufs;
use super::solution::JointStatus;
use super::trace::{TraceSink, TraceStep};

/// Steps below this fraction of `‖u‖∞` count as zero (round-off of the candidate).
const STEP_TOLERANCE: f64 = 1e-12;
/// Absolute floor of the zero-step test, relative to the size of the box (`β = max |bound|`):
/// round-off left in a problem whose answer is (nearly) `u = 0` is not a step.
const STEP_FLOOR: f64 = 1e-14;
/// Floor of the multiplier scale, relative to `β` (multipliers are compared with
/// `multiplier_tolerance × max(‖u‖∞, MULTIPLIER_FLOOR × β)`).
const MULTIPLIER_FLOOR: f64 = 1e-4;

/// Runs the minimum-norm stage. Requires a feasible `u`, saturated joints (`w.state`) at their
/// bounds in `u`, and free joints whose Jacobian has full row rank. Leaves the optimum in `u`.
///
/// `unique`: the feasible set at `s` is known to be a single point (the maximum-scale simplex
/// certified it), so the first candidate reached by a full step is that point and the multiplier
/// checks are skipped.
pub(crate) fn minimum_norm<T: TraceSink>(
    d: &Data,
    s: f64,
    w: &mut WorkBufs,
    u: &mut [f64],
    unique: bool,
    trace: &mut T,
) -> Result<(), SnsError> {
    let (m, n) = (d.m, d.n);
    if T::ENABLED {
        let saturated: Vec<_> = (0..n)
            .filter_map(|j| w.state[j].bound().map(|b| (j, b)))
            .collect();
        trace.record(|| TraceStep::MinimumNormStart {
            scale: s,
            saturated,
        });
    }
    let cap = 2 * (n + 1) * (n + 2);
    let beta = (0..n).fold(0.0_f64, |acc, j| acc.max(d.lo[j].abs()).max(d.hi[j].abs()));
    // The joint saturated by the last blocking step, in case that step was only round-off.
    let mut last_block: Option<usize> = None;
    for _ in 0..cap {
        let (mut p, mut rank) = factor_free(d, w, false);
        let mut stationary = false;
        if rank < m {
            // A genuine blocking joint keeps the free Jacobian at full rank; losing rank means the
            // step that saturated it was round-off: undo it and treat the point as stationary.
            let Some(k) = last_block.take() else {
                return Err(SnsError::NumericalBreakdown {
                    stage: "minimum-norm active set (free joints lost rank)",
                });
            };
            w.state[k] = JointStatus::Free;
            (p, rank) = factor_free(d, w, false);
            if rank < m {
                return Err(SnsError::NumericalBreakdown {
                    stage: "minimum-norm active set (free joints lost rank)",
                });
            }
            stationary = true;
        }
        last_block = None;
        // Round-off level of this factorization: ε × (condition estimate from the diagonal of R).
        let noise = if m > 0 {
            let (first, last) = (w.qr[0].abs(), w.qr[(m - 1) * n + (m - 1)].abs());
            64.0 * f64::EPSILON * (first / last)
        } else {
            0.0
        };
        for k in 0..m {
            w.y2[k] = s * d.cx[k] - d.cd[k];
        }
        for j in 0..n {
            if w.state[j] != JointStatus::Free {
                for k in 0..m {
                    w.y2[k] -= d.jac(k, j) * u[j];
                }
            }
        }
        solve_min_norm(w.qr, n, p, m, w.tau, w.perm, w.y2, w.tmp);
        let scale = norm_inf(&u[..n]).max(norm_inf(&w.tmp[..p]));
        let tiny = STEP_TOLERANCE.max(noise) * scale + STEP_FLOOR * beta;
        let mut alpha = 1.0;
        let mut block = None;
        for i in 0..p {
            let j = w.free[i];
            let step = w.tmp[i] - u[j];
            w.step[j] = step;
            if stationary {
                continue;
            }
            let limit = if step > tiny {
                ((d.hi[j] - u[j]) / step, JointStatus::AtUpper)
            } else if step < -tiny {
                ((d.lo[j] - u[j]) / step, JointStatus::AtLower)
            } else {
                continue;
            };
            if limit.0 < alpha {
                alpha = limit.0.max(0.0);
                block = Some((j, limit.1));
            }
        }
        if let Some((k, side)) = block {
            for i in 0..p {
                let j = w.free[i];
                u[j] = (u[j] + alpha * w.step[j]).clamp(d.lo[j], d.hi[j]);
            }
            u[k] = d.bound_value(k, side);
            w.state[k] = side;
            last_block = Some(k);
            let bound = side.bound().unwrap_or(super::solution::Bound::Lower);
            trace.record(|| TraceStep::Blocked {
                joint: k,
                bound,
                step: alpha,
            });
            continue;
        }
        // Full step: u is the minimum-norm candidate of this saturation set.
        for i in 0..p {
            let j = w.free[i];
            u[j] = w.tmp[i].clamp(d.lo[j], d.hi[j]);
            w.step[i] = w.tmp[i];
        }
        if unique {
            verify(d, s, u, beta)?;
            let norm = super::linalg::norm2(&u[..n]);
            trace.record(|| TraceStep::MinimumNorm { norm });
            return Ok(());
        }
        // λ from J_Fᵀ λ = u_F (a consistent tall system).
        solve_least_squares(w.qr, n, p, m, w.tau, w.perm, w.step, w.y1);
        let tol =
            d.multiplier_tolerance.max(noise) * norm_inf(&u[..n]).max(MULTIPLIER_FLOOR * beta);
        let mut worst: Option<(usize, f64)> = None;
        for j in 0..n {
            let side = w.state[j];
            if side == JointStatus::Free {
                w.b[j] = 0.0;
                continue;
            }
            let mut g = 0.0;
            for k in 0..m {
                g += d.jac(k, j) * w.y1[k];
            }
            let nu = if side == JointStatus::AtUpper {
                g - u[j]
            } else {
                u[j] - g
            };
            w.b[j] = nu;
            if d.hi[j] > d.lo[j] && nu < -tol && worst.is_none_or(|(_, v)| nu < v) {
                worst = Some((j, nu));
            }
        }
        if T::ENABLED {
            let values: Vec<_> = (0..n)
                .filter_map(|j| w.state[j].bound().map(|b| (j, b, w.b[j])))
                .collect();
            let candidate = u[..n].to_vec();
            trace.record(|| TraceStep::Multipliers {
                values,
                u: candidate,
            });
        }
        match worst {
            Some((j, nu)) => {
                let bound = w.state[j].bound().unwrap_or(super::solution::Bound::Lower);
                w.state[j] = JointStatus::Free;
                trace.record(|| TraceStep::Release {
                    joint: j,
                    bound,
                    multiplier: nu,
                });
            }
            None => {
                verify(d, s, u, beta)?;
                let norm = super::linalg::norm2(&u[..n]);
                trace.record(|| TraceStep::MinimumNorm { norm });
                return Ok(());
            }
        }
    }
    Err(SnsError::IterationLimit {
        stage: "minimum-norm active set",
        limit: cap,
    })
}

/// Final check of the minimum-norm stage: `J u = s·task − drift` to round-off (relative to the
/// magnitudes involved), so a numerically failed run is reported, never returned as a solution.
fn verify(d: &Data, s: f64, u: &[f64], beta: f64) -> Result<(), SnsError> {
    let mut worst: f64 = 0.0;
    let mut size: f64 = beta;
    for k in 0..d.m {
        let mut r = d.cd[k] - s * d.cx[k];
        size = size.max(d.cd[k].abs()).max((s * d.cx[k]).abs());
        for j in 0..d.n {
            r += d.jac(k, j) * u[j];
            size = size.max((d.jac(k, j) * u[j]).abs());
        }
        worst = worst.max(r.abs());
    }
    if worst > 1e-9 * size {
        return Err(SnsError::NumericalBreakdown {
            stage: "minimum-norm active set (task equation not met)",
        });
    }
    Ok(())
}
