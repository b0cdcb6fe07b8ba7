//! Optimal SNS: the largest admissible task scale and, at that scale, the minimum-norm joint command.
//!
//! 1. Run basic SNS. If it executes the task fully (`s = 1`) its saturation set is a valid start.
//! 2. Otherwise (basic SNS scaled the task, or found nothing) compute the exact maximum scale with
//!    the simplex of `max_scale.rs`; this also proves infeasibility when no scale works. When basic
//!    SNS found a scaled point, the simplex is warm-started from it (a feasible point, so no phase
//!    1; when basic SNS already reached the maximum, phase 2 only prices).
//! 3. At that fixed scale run the minimum-norm stage of `active_set.rs`: KKT multiplier signs of
//!    the saturated joints, releasing wrongly saturated ones and saturating joints that block the
//!    way. When the simplex certifies that the feasible set at the maximum scale is a single point,
//!    that point is the answer: the stage is skipped if the point is basic SNS's own, and otherwise
//!    stops at its first candidate.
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
use super::trace::{TraceSink, TraceStep};

/// Which shortcuts the optimal method may take. Every combination computes the same solution (to
/// round-off); [`Strategy::FAST`] is the one used, [`Strategy::PLAIN`] (cold simplex, full
/// minimum-norm stage) is kept as the reference the shortcuts are tested against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Strategy {
    /// Warm-start the maximum-scale simplex from basic SNS's scaled point.
    pub(crate) warm_start: bool,
    /// Use the simplex's certificate that the point at the maximum scale is unique.
    pub(crate) unique_shortcut: bool,
    /// On a warm start, build the simplex basis directly from the warm point's interior variables
    /// (one elimination) instead of driving artificials out one pivot at a time.
    pub(crate) direct_basis: bool,
}

impl Strategy {
    /// All shortcuts.
    pub(crate) const FAST: Self = Self {
        warm_start: true,
        unique_shortcut: true,
        direct_basis: true,
    };
    /// All shortcuts, but the warm simplex starts from artificials driven out one pivot at a time
    /// (the reference of [`Strategy::direct_basis`]).
    #[cfg(test)]
    pub(crate) const DRIVE_OUT: Self = Self {
        direct_basis: false,
        ..Self::FAST
    };
    /// No shortcut: cold simplex, then the full minimum-norm stage.
    #[cfg(test)]
    pub(crate) const PLAIN: Self = Self {
        warm_start: false,
        unique_shortcut: false,
        direct_basis: false,
    };
}

/// Runs optimal SNS; writes `u` and returns the scale.
pub(crate) fn optimal<T: TraceSink>(
    d: &Data,
    w: &mut WorkBufs,
    lp: &mut LpBufs,
    u: &mut [f64],
    strategy: Strategy,
    trace: &mut T,
) -> Result<f64, SnsError> {
    let (s, unique) = match basic(d, w, u, trace) {
        Ok(s) if s >= 1.0 => {
            for j in 0..d.n {
                u[j] = u[j].clamp(d.lo[j], d.hi[j]);
                if w.state[j] != JointStatus::Free {
                    u[j] = w.un[j];
                }
            }
            // Basic SNS ended on a full-rank factorization of exactly this saturation set.
            w.cached_factorization = Some(d.m);
            (1.0, false)
        }
        basic_result => {
            let warm = basic_result.ok().filter(|_| strategy.warm_start);
            let found = max_scale(d, w, lp, u, warm, strategy.direct_basis, trace)?;
            let unique = found.unique && strategy.unique_shortcut;
            if unique && found.unchanged {
                // Basic SNS's point is the only feasible point at the maximum scale.
                trace.record(|| TraceStep::UniqueAtMaxScale);
                return Ok(found.scale);
            }
            (found.scale, unique)
        }
    };
    minimum_norm(d, s, w, u, unique, trace)?;
    Ok(s)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::sns::kernel::{TaskInput, solve_task_with};
    use crate::sns::max_scale::direct_tally;
    use crate::sns::problem::{Method, Options};
    use crate::sns::scratch::HeapArenas;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    struct Outcome {
        u: Vec<f64>,
        scale: f64,
        steps: Vec<TraceStep>,
    }

    /// A random problem with a reachable task, column-major `m × n` Jacobian.
    struct Random {
        m: usize,
        n: usize,
        jac: Vec<f64>,
        x: Vec<f64>,
        drift: Option<Vec<f64>>,
        lo: Vec<f64>,
        hi: Vec<f64>,
    }

    /// `m ∈ 1..=6`, `n ∈ m..=m + spare`; bounds mostly around zero, a fifth of them one-sided (which
    /// can make the drift unreachable: infeasible problems); task `gain · J dir`, and half the time
    /// a drift `−J u_d` with `u_d` in ±0.4 of the upper bounds.
    fn random_problem(rng: &mut ChaCha8Rng, spare: usize) -> Random {
        let m = rng.gen_range(1..=6);
        let n = rng.gen_range(m..=m + spare);
        let jac: Vec<f64> = (0..m * n).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let hi: Vec<f64> = (0..n).map(|_| rng.gen_range(0.2..1.5)).collect();
        let lo: Vec<f64> = hi
            .iter()
            .map(|h| {
                if rng.gen_bool(0.2) {
                    rng.gen_range(-0.2..0.5) * h
                } else {
                    -rng.gen_range(0.2..1.5)
                }
            })
            .collect();
        let dir: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let gain = rng.gen_range(0.5..4.0);
        let x: Vec<f64> = (0..m)
            .map(|k| gain * (0..n).map(|j| jac[j * m + k] * dir[j]).sum::<f64>())
            .collect();
        let drift: Option<Vec<f64>> = rng.gen_bool(0.5).then(|| {
            let ud: Vec<f64> = hi.iter().map(|h| rng.gen_range(-0.4..0.4) * h).collect();
            (0..m)
                .map(|k| -(0..n).map(|j| jac[j * m + k] * ud[j]).sum::<f64>())
                .collect()
        });
        Random {
            m,
            n,
            jac,
            x,
            drift,
            lo,
            hi,
        }
    }

    fn run(p: &Random, strategy: Strategy) -> Result<Outcome, SnsError> {
        let (m, n) = (p.m, p.n);
        let input = TaskInput {
            m,
            n,
            jacobian: &p.jac,
            task: &p.x,
            drift: p.drift.as_deref(),
            lower: &p.lo,
            upper: &p.hi,
            allow_wide: false,
        };
        let mut arenas = HeapArenas::new(m, n);
        let mut u = vec![0.0; n];
        let mut status = vec![JointStatus::Free; n];
        let mut steps = Vec::new();
        let out = solve_task_with(
            &input,
            Method::Optimal,
            &Options::default(),
            strategy,
            arenas.arenas(),
            &mut u,
            &mut status,
            &mut steps,
        )?;
        Ok(Outcome {
            u,
            scale: out.scale,
            steps,
        })
    }

    /// The same scale to 1e-12 and the same joint command to 1e-10, or the same error.
    fn assert_same(
        strategy: Strategy,
        reference: &Result<Outcome, SnsError>,
        got: &Result<Outcome, SnsError>,
    ) {
        match (reference, got) {
            (Ok(a), Ok(b)) => {
                assert!(
                    (a.scale - b.scale).abs() <= 1e-12,
                    "{strategy:?}: scale {} vs reference {}",
                    b.scale,
                    a.scale
                );
                let diff =
                    a.u.iter()
                        .zip(&b.u)
                        .fold(0.0_f64, |acc, (p, q)| acc.max((p - q).abs()));
                assert!(diff <= 1e-10, "{strategy:?}: u differs by {diff}");
            }
            (Err(a), Err(b)) => assert_eq!(a, b, "{strategy:?}"),
            _ => panic!(
                "{strategy:?}: reference {:?} vs {:?}",
                reference.as_ref().map(|o| o.scale),
                got.as_ref().map(|o| o.scale)
            ),
        }
    }

    /// Warm start and uniqueness shortcuts against the plain cold simplex and full minimum-norm
    /// stage, on random problems that scale the task (the path the shortcuts change): the same
    /// scale to 1e-12 and the same joint command to 1e-10, each shortcut alone and all together.
    #[test]
    fn shortcuts_match_the_plain_optimal_method() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let strategies = [
            Strategy::FAST,
            Strategy::DRIVE_OUT,
            Strategy {
                unique_shortcut: false,
                ..Strategy::FAST
            },
            Strategy {
                warm_start: false,
                ..Strategy::FAST
            },
        ];
        let (mut scaled, mut skipped, mut first_candidate) = (0, 0, 0);
        for _ in 0..4000 {
            let p = random_problem(&mut rng, 4);
            let plain = run(&p, Strategy::PLAIN);
            for strategy in strategies {
                assert_same(strategy, &plain, &run(&p, strategy));
            }
            if let Ok(a) = &plain {
                if a.scale < 1.0 {
                    scaled += 1;
                }
            }
            if let Ok(fast) = run(&p, Strategy::FAST) {
                let has = |f: fn(&TraceStep) -> bool| fast.steps.iter().any(f);
                if has(|s| matches!(s, TraceStep::UniqueAtMaxScale)) {
                    skipped += 1;
                } else if has(|s| matches!(s, TraceStep::MaxScale { .. }))
                    && !has(|s| matches!(s, TraceStep::Multipliers { .. }))
                {
                    first_candidate += 1;
                }
            }
        }
        // The comparison must have covered the scaled path, and both shortcuts, many times.
        assert!(scaled > 1000, "only {scaled} scaled problems");
        assert!(
            skipped > 300,
            "minimum-norm stage skipped only {skipped} times"
        );
        assert!(
            first_candidate > 30,
            "stopped at the first candidate only {first_candidate} times"
        );
    }

    /// The direct warm basis against the artificial drive-out it replaces (every other shortcut on
    /// in both), on random problems with at most two spare joints, so that basic SNS's best point
    /// often has exactly `m` interior variables: the same scale to 1e-12, the same joint command to
    /// 1e-10, the same errors (infeasibility verdicts included). The direct basis must have been
    /// built thousands of times, and completed for phase-2 pivots many times.
    #[test]
    fn direct_warm_basis_matches_the_drive_out() {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let (built0, completed0) = direct_tally::get();
        let mut infeasible = 0;
        for _ in 0..6000 {
            let p = random_problem(&mut rng, 2);
            let reference = run(&p, Strategy::DRIVE_OUT);
            assert_same(Strategy::FAST, &reference, &run(&p, Strategy::FAST));
            if matches!(reference, Err(SnsError::Infeasible)) {
                infeasible += 1;
            }
        }
        let (built, completed) = direct_tally::get();
        let (built, completed) = (built - built0, completed - completed0);
        assert!(built > 2000, "direct basis built only {built} times");
        assert!(completed > 100, "completed only {completed} times");
        assert!(infeasible > 100, "only {infeasible} infeasible problems");
    }
}
