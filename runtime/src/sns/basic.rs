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
        let (p, rank) = factor_free(d, w, T::ENABLED);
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::sns::kernel::{TaskInput, solve_task};
    use crate::sns::problem::{Method, Options};
    use crate::sns::scratch::HeapArenas;
    use crate::sns::trace::NoTrace;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    type Run = Result<(Vec<f64>, Vec<JointStatus>, f64, usize), SnsError>;

    fn run<T: TraceSink>(input: &TaskInput, method: Method, trace: &mut T) -> Run {
        let mut arenas = HeapArenas::new(input.m, input.n);
        let mut u = vec![0.0; input.n];
        let mut status = vec![JointStatus::Free; input.n];
        let out = solve_task(
            input,
            method,
            &Options::default(),
            arenas.arenas(),
            &mut u,
            &mut status,
            trace,
        )?;
        Ok((u, status, out.scale, out.rank))
    }

    /// Untraced runs skip the factorization of a free-joint Jacobian with fewer columns than task
    /// rows (its rank is below `m` whatever the entries); traced runs factor it to report the
    /// rank. On random problems, some with dependent rows or columns, both must give bit for bit
    /// the same solution, statuses, scale and rank (or the same error), for every method.
    #[test]
    fn skipping_the_structurally_rank_deficient_factorization_changes_nothing() {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let mut skipped = 0;
        for _ in 0..4000 {
            let m = rng.gen_range(1..=6);
            let n = rng.gen_range(m..=m + 4);
            let mut jac: Vec<f64> = (0..m * n).map(|_| rng.gen_range(-1.0..1.0)).collect();
            if m > 1 && rng.gen_bool(0.1) {
                // Row 1 a multiple of row 0 (rank-deficient task, compressed).
                let f = rng.gen_range(-2.0..2.0);
                for j in 0..n {
                    jac[j * m + 1] = f * jac[j * m];
                }
            }
            if n > 1 && rng.gen_bool(0.1) {
                // Column 1 equal to column 0 (two joints acting alike).
                for k in 0..m {
                    jac[m + k] = jac[k];
                }
            }
            let hi: Vec<f64> = (0..n).map(|_| rng.gen_range(0.2..1.5)).collect();
            let lo: Vec<f64> = hi.iter().map(|_| -rng.gen_range(0.2..1.5)).collect();
            let gain = rng.gen_range(0.5..4.0);
            let dir: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let x: Vec<f64> = (0..m)
                .map(|k| gain * (0..n).map(|j| jac[j * m + k] * dir[j]).sum::<f64>())
                .collect();
            let drift: Option<Vec<f64>> = rng
                .gen_bool(0.5)
                .then(|| (0..m).map(|_| rng.gen_range(-0.3..0.3)).collect());
            let input = TaskInput {
                m,
                n,
                jacobian: &jac,
                task: &x,
                drift: drift.as_deref(),
                lower: &lo,
                upper: &hi,
                allow_wide: false,
            };
            for method in [Method::Basic, Method::ScaledPseudoinverse, Method::Optimal] {
                let mut steps = Vec::new();
                let traced = run(&input, method, &mut steps);
                let untraced = run(&input, method, &mut NoTrace);
                match (&traced, &untraced) {
                    (Ok(a), Ok(b)) => {
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        assert_eq!(bits(&a.0), bits(&b.0), "{method:?}: u");
                        assert_eq!(a.1, b.1, "{method:?}: statuses");
                        assert_eq!(a.2.to_bits(), b.2.to_bits(), "{method:?}: scale");
                        assert_eq!(a.3, b.3, "{method:?}: rank");
                    }
                    (Err(a), Err(b)) => assert_eq!(a, b, "{method:?}"),
                    _ => panic!("{method:?}: traced {traced:?} vs untraced {untraced:?}"),
                }
                let rows = traced.as_ref().map_or(m, |t| t.3);
                // Basic SNS ended with fewer free joints than rows: the skipped case.
                let free = n - steps
                    .iter()
                    .filter(|s| matches!(s, TraceStep::Saturate { .. }))
                    .count();
                if steps
                    .iter()
                    .any(|s| matches!(s, TraceStep::RankLoss { .. }))
                    && free < rows
                {
                    skipped += 1;
                }
            }
        }
        assert!(
            skipped > 1000,
            "the skip was exercised only {skipped} times"
        );
    }
}
