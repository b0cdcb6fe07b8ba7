//! The shared single-task driver behind every entry point (dynamic, fixed-size, priority levels):
//! input validation, copying the problem into the workspace, compression of a rank-deficient task
//! to its achievable rows, dispatch to a method, and the final clipping and bookkeeping.
//!
//! Also the two building blocks every method uses: the factorization of the free-joint Jacobian and
//! the parametrization `u(s) = a s + b` of the SNS solution for the current saturation set.

use super::basic::basic;
use super::error::SnsError;
use super::linalg::{
    apply_q, norm2, qr_pivoted, safe_sum_of_squares, solve_least_squares, solve_min_norm_pair,
};
use super::optimal::{Strategy, optimal};
use super::problem::{Method, Options, check_bounds, check_finite, check_len};
use super::scaled::scaled;
use super::scratch::{Arenas, ProblemBufs, Scratch, WorkBufs};
use super::solution::{JointStatus, classify};
use super::trace::{TraceSink, TraceStep};

/// A single task as column-major slices (`jacobian` is `m × n`).
pub(crate) struct TaskInput<'a> {
    pub(crate) m: usize,
    pub(crate) n: usize,
    pub(crate) jacobian: &'a [f64],
    pub(crate) task: &'a [f64],
    pub(crate) drift: Option<&'a [f64]>,
    pub(crate) lower: &'a [f64],
    pub(crate) upper: &'a [f64],
    /// Accept `m > n` (stacked priority problems, whose extra rows are removed by compression).
    pub(crate) allow_wide: bool,
}

/// What the kernel reports besides `u` and the joint statuses.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TaskOutcome {
    pub(crate) scale: f64,
    pub(crate) rank: usize,
    pub(crate) task_residual: f64,
}

/// The (possibly compressed) problem the methods work on.
pub(crate) struct Data<'a> {
    pub(crate) m: usize,
    pub(crate) n: usize,
    /// `m × n` column-major.
    pub(crate) c: &'a [f64],
    pub(crate) cx: &'a [f64],
    pub(crate) cd: &'a [f64],
    pub(crate) lo: &'a [f64],
    pub(crate) hi: &'a [f64],
    /// Absolute pivot threshold of the rank decision.
    pub(crate) rank_threshold: f64,
    pub(crate) bound_tolerance: f64,
    pub(crate) multiplier_tolerance: f64,
}

impl Data<'_> {
    /// Absolute slack of joint `j`'s bound checks.
    #[inline]
    pub(crate) fn slack(&self, j: usize) -> f64 {
        self.bound_tolerance * self.lo[j].abs().max(self.hi[j].abs())
    }

    /// Entry `(k, j)` of the Jacobian.
    #[inline]
    pub(crate) fn jac(&self, k: usize, j: usize) -> f64 {
        self.c[j * self.m + k]
    }

    /// The value of joint `j`'s bound on side `side` (`AtLower` or `AtUpper`).
    #[inline]
    pub(crate) fn bound_value(&self, j: usize, side: JointStatus) -> f64 {
        match side {
            JointStatus::AtUpper => self.hi[j],
            _ => self.lo[j],
        }
    }
}

/// Factors the transposed Jacobian of the free joints (`state == Free`), `J_Fᵀ Π = Q R`, into
/// `w.qr` (leading dimension `n`). Returns `(number of free joints, numerical rank)`.
///
/// With fewer free joints than task rows (`p < m`) the rank is below `m` whatever the entries, so
/// unless `exact_rank` is set the factorization is skipped and `p` (an upper bound of the rank,
/// itself `< m`) is returned; `w.qr` then holds no factorization. Callers that only test
/// `rank < m` pass `exact_rank = false`; the trace, which reports the rank, passes `true`.
pub(crate) fn factor_free(d: &Data, w: &mut WorkBufs, exact_rank: bool) -> (usize, usize) {
    let mut p = 0;
    for j in 0..d.n {
        if w.state[j] == JointStatus::Free {
            w.free[p] = j;
            p += 1;
        }
    }
    if let Some(rank) = w.cached_factorization.take() {
        return (p, rank);
    }
    if p < d.m && !exact_rank {
        return (p, p);
    }
    let ld = d.n;
    for i in 0..p {
        let j = w.free[i];
        for k in 0..d.m {
            w.qr[k * ld + i] = d.c[j * d.m + k];
        }
    }
    if p == 0 {
        return (0, 0);
    }
    let rank = qr_pivoted(w.qr, ld, p, d.m, w.tau, w.perm, d.rank_threshold);
    (p, rank)
}

/// With the free-joint factorization of rank `m` in `w`, writes the SNS parametrization
/// `u(s) = a s + b` on every joint:
///
/// `a = (J W)⁺ task`, `b = u_N + (J W)⁺ (−drift − J u_N)`,
///
/// where `W` selects the free joints and `u_N` holds the saturated joints at their bounds (so
/// `a_j = 0`, `b_j = u_N,j` for saturated `j`).
pub(crate) fn parametrize(d: &Data, w: &mut WorkBufs, p: usize) {
    for k in 0..d.m {
        w.y2[k] = -d.cd[k];
    }
    for j in 0..d.n {
        if w.state[j] != JointStatus::Free {
            let v = w.un[j];
            for k in 0..d.m {
                w.y2[k] -= d.jac(k, j) * v;
            }
            w.a[j] = 0.0;
            w.b[j] = v;
        }
    }
    solve_min_norm_pair(w.qr, d.n, p, d.m, w.tau, w.perm, d.cx, w.y2, w.tmp, w.step);
    for i in 0..p {
        w.a[w.free[i]] = w.tmp[i];
        w.b[w.free[i]] = w.step[i];
    }
}

/// Lists the saturated joints of `state` with their bound values (for the trace).
pub(crate) fn saturated_list(
    d: &Data,
    state: &[JointStatus],
) -> Vec<(usize, super::solution::Bound, f64)> {
    state
        .iter()
        .enumerate()
        .filter_map(|(j, s)| s.bound().map(|b| (j, b, d.bound_value(j, *s))))
        .collect()
}

fn validate(input: &TaskInput) -> Result<(), SnsError> {
    let (m, n) = (input.m, input.n);
    if n == 0 {
        return Err(SnsError::NoJoints);
    }
    if m == 0 {
        return Err(SnsError::EmptyTask);
    }
    if m > n && !input.allow_wide {
        return Err(SnsError::MoreRowsThanJoints { rows: m, joints: n });
    }
    check_len("jacobian", input.jacobian.len(), m * n)?;
    check_len("task", input.task.len(), m)?;
    check_len("lower bounds", input.lower.len(), n)?;
    check_len("upper bounds", input.upper.len(), n)?;
    check_finite("jacobian", input.jacobian)?;
    check_finite("task", input.task)?;
    if let Some(drift) = input.drift {
        check_len("drift", drift.len(), m)?;
        check_finite("drift", drift)?;
    }
    check_bounds(input.lower, input.upper)
}

/// Compresses a rank-deficient task to its achievable rows. With `Jᵀ Π = Q R` of numerical rank
/// `r < m`, `J ≈ G Q₁ᵀ` with `G = Π [R₁₁ R₁₂]ᵀ` (`m × r`, full column rank). The least-squares
/// meaning of `J u = y` is `Q₁ᵀ u = G⁺ y`, so the compressed task has the orthonormal rows
/// `C = Q₁ᵀ`, task `G⁺ x` and drift `G⁺ drift`. Returns the number of rows kept.
fn compress(
    input: &TaskInput,
    prob: &mut ProblemBufs,
    w: &mut WorkBufs,
    threshold: f64,
) -> Result<usize, SnsError> {
    let (m, n) = (input.m, input.n);
    for j in 0..n {
        for k in 0..m {
            w.qr[k * n + j] = input.jacobian[j * m + k];
        }
    }
    let r = qr_pivoted(w.qr, n, n, m, w.tau, w.perm, threshold);
    if r == m {
        // The same factorization the first SNS iteration needs (all joints free).
        w.cached_factorization = Some(r);
        return Ok(m);
    }
    // G (m × r, leading dimension m).
    for i in 0..r {
        for k in 0..m {
            prob.g[i * m + w.perm[k]] = if i <= k { w.qr[k * n + i] } else { 0.0 };
        }
    }
    // C = Q₁ᵀ (r × n, leading dimension r).
    for i in 0..r {
        prob.qcol.fill(0.0);
        prob.qcol[i] = 1.0;
        apply_q(w.qr, n, n, r, w.tau, prob.qcol);
        for j in 0..n {
            prob.c[j * r + i] = prob.qcol[j];
        }
    }
    let gr = qr_pivoted(prob.g, m, m, r, prob.gtau, prob.gperm, 0.0);
    if gr < r {
        return Err(SnsError::NumericalBreakdown {
            stage: "task compression",
        });
    }
    w.y1[..m].copy_from_slice(input.task);
    solve_least_squares(prob.g, m, m, r, prob.gtau, prob.gperm, w.y1, prob.cx);
    match input.drift {
        Some(drift) => {
            w.y1[..m].copy_from_slice(drift);
            solve_least_squares(prob.g, m, m, r, prob.gtau, prob.gperm, w.y1, prob.cd);
        }
        None => prob.cd[..r].fill(0.0),
    }
    Ok(r)
}

/// Largest Euclidean row norm of the `m × n` column-major `jacobian`, equal bit for bit to the
/// largest [`norm2`] of its gathered rows. The rows' sums of squares are accumulated in one pass
/// down the columns, each in the order `norm2` sums it (`row_ss` needs `m` entries); only a row
/// whose sum leaves the safe range is gathered into `row` (`n` entries) and handed to `norm2`.
fn largest_row_norm(
    jacobian: &[f64],
    m: usize,
    n: usize,
    row_ss: &mut [f64],
    row: &mut [f64],
) -> f64 {
    let row_ss = &mut row_ss[..m];
    row_ss.fill(0.0);
    for column in jacobian.chunks_exact(m).take(n) {
        for (ss, x) in row_ss.iter_mut().zip(column) {
            *ss += x * x;
        }
    }
    let mut largest: f64 = 0.0;
    for (k, &ss) in row_ss.iter().enumerate() {
        let norm = if safe_sum_of_squares(ss) {
            ss.sqrt()
        } else {
            for j in 0..n {
                row[j] = jacobian[j * m + k];
            }
            norm2(&row[..n])
        };
        largest = largest.max(norm);
    }
    largest
}

/// Solves one task with `method`, writing `u` and each joint's status in the result.
pub(crate) fn solve_task<T: TraceSink>(
    input: &TaskInput,
    method: Method,
    options: &Options,
    arenas: Arenas<'_>,
    u: &mut [f64],
    status: &mut [JointStatus],
    trace: &mut T,
) -> Result<TaskOutcome, SnsError> {
    solve_task_with(
        input,
        method,
        options,
        Strategy::FAST,
        arenas,
        u,
        status,
        trace,
    )
}

/// [`solve_task`] with the shortcuts of the optimal method chosen by `strategy`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_task_with<T: TraceSink>(
    input: &TaskInput,
    method: Method,
    options: &Options,
    strategy: Strategy,
    arenas: Arenas<'_>,
    u: &mut [f64],
    status: &mut [JointStatus],
    trace: &mut T,
) -> Result<TaskOutcome, SnsError> {
    options.validate()?;
    validate(input)?;
    check_len("solution buffer", u.len(), input.n)?;
    check_len("status buffer", status.len(), input.n)?;
    let (m, n) = (input.m, input.n);
    let Scratch {
        prob,
        mut work,
        mut lp,
    } = Scratch::carve(arenas, m, n)?;
    let mut prob = prob;

    // Scale of the rank decision: the largest row norm of J.
    let row_norm = largest_row_norm(input.jacobian, m, n, work.y1, work.tmp);
    let threshold = options.rank_tolerance * row_norm;
    let rows = compress(input, &mut prob, &mut work, threshold)?;
    let rank_threshold = if rows < m {
        trace.record(|| TraceStep::Compressed {
            rows: m,
            rank: rows,
        });
        options.rank_tolerance
    } else {
        prob.c.copy_from_slice(input.jacobian);
        prob.cx.copy_from_slice(input.task);
        match input.drift {
            Some(drift) => prob.cd.copy_from_slice(drift),
            None => prob.cd.fill(0.0),
        }
        threshold
    };
    let data = Data {
        m: rows,
        n,
        c: &prob.c[..rows * n],
        cx: &prob.cx[..rows],
        cd: &prob.cd[..rows],
        lo: input.lower,
        hi: input.upper,
        rank_threshold,
        bound_tolerance: options.bound_tolerance,
        multiplier_tolerance: options.multiplier_tolerance,
    };

    let scale = match method {
        Method::Basic => basic(&data, &mut work, u, trace)?,
        Method::ScaledPseudoinverse => scaled(&data, &mut work, u, trace)?,
        Method::Optimal => optimal(&data, &mut work, &mut lp, u, strategy, trace)?,
    };

    for j in 0..n {
        u[j] = u[j].clamp(input.lower[j], input.upper[j]);
    }
    classify(u, input.lower, input.upper, status);
    // Residual of the executed task on the original rows: J u + drift − s·task.
    for k in 0..m {
        let mut acc = -scale * input.task[k];
        if let Some(drift) = input.drift {
            acc += drift[k];
        }
        for j in 0..n {
            acc += input.jacobian[j * m + k] * u[j];
        }
        work.y1[k] = acc;
    }
    Ok(TaskOutcome {
        scale,
        rank: rows,
        task_residual: norm2(&work.y1[..m]),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The one-pass row norms against `norm2` of each gathered row, bit for bit, with entries of
    /// ordinary size, tiny (1e-200, sums underflow) and huge (1e200, sums overflow) rows.
    #[test]
    fn largest_row_norm_equals_the_gathered_row_norms() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..3000 {
            let m = rng.gen_range(1..=7);
            let n = rng.gen_range(1..=9);
            let row_scale: Vec<f64> = (0..m)
                .map(|_| match rng.gen_range(0..4) {
                    0 => 1e-200,
                    1 => 1e200,
                    2 => 0.0,
                    _ => 1.0,
                })
                .collect();
            let jac: Vec<f64> = (0..m * n)
                .map(|i| row_scale[i % m] * rng.gen_range(-1.0..1.0))
                .collect();
            let expected = (0..m).fold(0.0_f64, |acc, k| {
                let row: Vec<f64> = (0..n).map(|j| jac[j * m + k]).collect();
                acc.max(norm2(&row))
            });
            let (mut ss, mut row) = (vec![0.0; m], vec![0.0; n]);
            let got = largest_row_norm(&jac, m, n, &mut ss, &mut row);
            assert_eq!(got.to_bits(), expected.to_bits(), "{got} vs {expected}");
        }
    }
}
