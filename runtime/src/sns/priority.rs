//! Several tasks with strict priorities, each with its own scale, plus an optional joint-space
//! (posture) term, all under the same joint bounds.
//!
//! Level `k` sees the joint command `u` left by the higher levels and looks for a correction `δ`
//! in the null space of all higher-priority Jacobians `J_A = [J_1; …; J_{k−1}]`, so that their
//! executed tasks `J_i u` never change. With `Z` an orthonormal basis of the row space of `J_A` and
//! `P = I − Z Zᵀ`, level `k` is the single-task SNS problem in `δ`:
//!
//! `[ρ Zᵀ; J_k P] δ + [0; drift_k + J_k u] = s_k [0; x_k]`,  `lower − u ≤ δ ≤ upper − u`,
//!
//! (`ρ` = largest row norm of `J_k`, only for scaling), solved by the chosen method. Hence
//! `J_k (u + δ) + drift_k = s_k x_k`: each level's own scale multiplies its own task, exactly as for
//! a single task. Directions of `x_k` that conflict with higher levels (outside the range of
//! `J_k P`) cannot be executed and show in [`LevelOutcome::task_residual`]. Saturating a joint at
//! level `k` is compensated by the remaining free joints inside that null space, never by the higher
//! levels. A level for which no scale in `[0, 1]` is admissible is skipped (`δ = 0`), reported as
//! [`LevelStatus::Skipped`].
//!
//! The posture term `u₀` (for example a velocity toward a preferred configuration) comes last:
//! `δ = s₀ N Nᵀ (u₀ − u)` with `N` an orthonormal basis of the null space of all task Jacobians and
//! the largest `s₀ ≤ 1` keeping the bounds (the scaled pseudoinverse of that last level; there is
//! no redundancy left to saturate into). `s₀ = 0` is always admissible.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::error::SnsError;
use super::kernel::TaskInput;
use super::problem::{Bounds, Method, Options, check_finite, check_len};
use super::solution::{Saturation, classify};
use super::trace::Trace;
use super::{solution::JointStatus, solve_input};

/// One priority level: a task Jacobian, its desired task and an optional drift.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskLevel {
    jacobian: DMatrix<f64>,
    task: DVector<f64>,
    drift: Option<DVector<f64>>,
}

impl TaskLevel {
    /// A level `J u = s x` (sizes and finiteness checked; `1 ≤ m`).
    pub fn new(jacobian: DMatrix<f64>, task: DVector<f64>) -> Result<Self, SnsError> {
        if jacobian.nrows() == 0 {
            return Err(SnsError::EmptyTask);
        }
        check_len("task", task.len(), jacobian.nrows())?;
        check_finite("jacobian", jacobian.as_slice())?;
        check_finite("task", task.as_slice())?;
        Ok(Self {
            jacobian,
            task,
            drift: None,
        })
    }

    /// The same level with a drift (`J u + drift = s x`).
    pub fn with_drift(mut self, drift: DVector<f64>) -> Result<Self, SnsError> {
        check_len("drift", drift.len(), self.task.len())?;
        check_finite("drift", drift.as_slice())?;
        self.drift = Some(drift);
        Ok(self)
    }

    /// The level's Jacobian.
    pub fn jacobian(&self) -> &DMatrix<f64> {
        &self.jacobian
    }

    /// The level's desired task.
    pub fn task(&self) -> &DVector<f64> {
        &self.task
    }

    /// The level's drift, if any.
    pub fn drift(&self) -> Option<&DVector<f64>> {
        self.drift.as_ref()
    }
}

/// Tasks in decreasing priority, shared joint bounds and an optional posture term.
#[derive(Debug, Clone, PartialEq)]
pub struct PriorityProblem {
    levels: Vec<TaskLevel>,
    posture: Option<DVector<f64>>,
    bounds: Bounds,
}

impl PriorityProblem {
    /// At least one level; every level has `n` columns (`n` = joints of `bounds`) and at most `n`
    /// rows.
    pub fn new(levels: Vec<TaskLevel>, bounds: Bounds) -> Result<Self, SnsError> {
        let n = bounds.len();
        if n == 0 {
            return Err(SnsError::NoJoints);
        }
        if levels.is_empty() {
            return Err(SnsError::EmptyTask);
        }
        for level in &levels {
            check_len("level jacobian columns", level.jacobian.ncols(), n)?;
            if level.jacobian.nrows() > n {
                return Err(SnsError::MoreRowsThanJoints {
                    rows: level.jacobian.nrows(),
                    joints: n,
                });
            }
        }
        Ok(Self {
            levels,
            posture: None,
            bounds,
        })
    }

    /// Adds the joint-space posture term `u₀` (`n` finite entries).
    pub fn with_posture(mut self, posture: DVector<f64>) -> Result<Self, SnsError> {
        check_len("posture", posture.len(), self.bounds.len())?;
        check_finite("posture", posture.as_slice())?;
        self.posture = Some(posture);
        Ok(self)
    }

    /// The levels, highest priority first.
    pub fn levels(&self) -> &[TaskLevel] {
        &self.levels
    }

    /// The joint bounds.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }
}

/// Whether a level was executed (possibly scaled) or skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LevelStatus {
    /// Executed with the reported scale.
    Executed,
    /// No admissible scale in the null space of the higher levels; left out (`δ = 0`).
    Skipped,
}

/// The outcome of one level.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelOutcome {
    /// The level's scale (`0` when skipped).
    pub scale: f64,
    /// Executed or skipped.
    pub status: LevelStatus,
    /// Rank of this level's task inside the null space of the higher levels.
    pub rank: usize,
    /// `‖J_k u + drift_k − s_k x_k‖` for the final `u`: round-off, unless the level conflicts with
    /// higher ones or is singular.
    pub task_residual: f64,
    /// The level's trace, when requested.
    pub trace: Option<Trace>,
}

/// The result of a prioritized solve.
#[derive(Debug, Clone, PartialEq)]
pub struct PrioritySolution {
    /// The joint command, exactly within the bounds.
    pub u: DVector<f64>,
    /// One outcome per level, in priority order.
    pub levels: Vec<LevelOutcome>,
    /// The posture scale `s₀` (`None` without a posture term; `1` when there is no null space left,
    /// the projected posture motion being zero).
    pub posture_scale: Option<f64>,
    /// Joints at a bound in `u`.
    pub saturated: Vec<Saturation>,
    /// `‖u‖`.
    pub norm: f64,
}

/// Orthonormal basis (columns) of the row space of `m`: the right singular vectors whose singular
/// value exceeds `tol × reference` (`reference` is the largest row norm of the level's own
/// Jacobian, as in the single-task solver, so round-off left by the projection is not mistaken for
/// new directions).
fn row_space(m: &DMatrix<f64>, tol: f64, reference: f64) -> DMatrix<f64> {
    let n = m.ncols();
    if m.nrows() == 0 {
        return DMatrix::zeros(n, 0);
    }
    let svd = m.clone().svd(false, true);
    let Some(v_t) = svd.v_t else {
        return DMatrix::zeros(n, 0);
    };
    let keep: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| reference > 0.0 && svd.singular_values[i] > tol * reference)
        .collect();
    DMatrix::from_fn(n, keep.len(), |r, c| v_t[(keep[c], r)])
}

/// Orthonormal basis (columns) of the orthogonal complement of the orthonormal columns `z`: the
/// eigenvectors of the projector `I − Z Zᵀ` with eigenvalue 1 (its eigenvalues are 0 or 1).
fn null_space(z: &DMatrix<f64>) -> DMatrix<f64> {
    let n = z.nrows();
    let projector = DMatrix::<f64>::identity(n, n) - z * z.transpose();
    let eig = SymmetricEigen::new(projector);
    let keep: Vec<usize> = (0..n).filter(|&i| eig.eigenvalues[i] > 0.5).collect();
    DMatrix::from_fn(n, keep.len(), |r, c| eig.eigenvectors[(r, keep[c])])
}

fn max_row_norm(m: &DMatrix<f64>) -> f64 {
    (0..m.nrows())
        .map(|k| m.row(k).norm())
        .fold(0.0_f64, f64::max)
}

/// Extends the orthonormal basis `z` with the row space of `rows` (already orthogonal to `z` up to
/// round-off), re-orthogonalizing against `z`.
fn extend_basis(z: &DMatrix<f64>, rows: &DMatrix<f64>, tol: f64, reference: f64) -> DMatrix<f64> {
    let mut extra = row_space(rows, tol, reference);
    for c in 0..extra.ncols() {
        for _ in 0..2 {
            let mut col = extra.column(c).clone_owned();
            for i in 0..z.ncols() {
                let zi = z.column(i);
                col -= zi * zi.dot(&col);
            }
            let norm = col.norm();
            if norm > 0.0 {
                extra.set_column(c, &(col / norm));
            }
        }
    }
    let mut out = DMatrix::zeros(z.nrows(), z.ncols() + extra.ncols());
    out.columns_mut(0, z.ncols()).copy_from(z);
    out.columns_mut(z.ncols(), extra.ncols()).copy_from(&extra);
    out
}

/// Solves the prioritized problem; every level uses `method`.
pub fn solve_priority(
    problem: &PriorityProblem,
    method: Method,
    options: &Options,
) -> Result<PrioritySolution, SnsError> {
    options.validate()?;
    let n = problem.bounds.len();
    let lo = problem.bounds.lower();
    let hi = problem.bounds.upper();
    let mut u = DVector::<f64>::zeros(n);
    let mut z = DMatrix::<f64>::zeros(n, 0);
    let mut outcomes = Vec::with_capacity(problem.levels.len());
    for level in &problem.levels {
        let jk = &level.jacobian;
        let mk = jk.nrows();
        let projector = DMatrix::<f64>::identity(n, n) - &z * z.transpose();
        let projected = jk * &projector;
        let rho = max_row_norm(jk);
        let rho = if rho > 0.0 { rho } else { 1.0 };
        let ra = z.ncols();
        let rows = ra + mk;
        let mut stacked = DMatrix::<f64>::zeros(rows, n);
        stacked.rows_mut(0, ra).copy_from(&(z.transpose() * rho));
        stacked.rows_mut(ra, mk).copy_from(&projected);
        let mut task = DVector::<f64>::zeros(rows);
        task.rows_mut(ra, mk).copy_from(&level.task);
        let mut drift = DVector::<f64>::zeros(rows);
        let mut dk = jk * &u;
        if let Some(d) = &level.drift {
            dk += d;
        }
        drift.rows_mut(ra, mk).copy_from(&dk);
        let lower = lo - &u;
        let upper = hi - &u;
        let input = TaskInput {
            m: rows,
            n,
            jacobian: stacked.as_slice(),
            task: task.as_slice(),
            drift: Some(drift.as_slice()),
            lower: lower.as_slice(),
            upper: upper.as_slice(),
            allow_wide: true,
        };
        match solve_input(&input, method, options) {
            Ok(sol) => {
                u += &sol.u;
                for j in 0..n {
                    u[j] = u[j].clamp(lo[j], hi[j]);
                }
                outcomes.push(LevelOutcome {
                    scale: sol.scale,
                    status: LevelStatus::Executed,
                    rank: sol.rank.saturating_sub(ra),
                    task_residual: 0.0,
                    trace: sol.trace,
                });
            }
            Err(SnsError::Infeasible | SnsError::NoAdmissibleScale { .. })
                if (0..n).all(|j| lo[j] <= u[j] && u[j] <= hi[j]) =>
            {
                outcomes.push(LevelOutcome {
                    scale: 0.0,
                    status: LevelStatus::Skipped,
                    rank: 0,
                    task_residual: 0.0,
                    trace: None,
                });
            }
            Err(e) => return Err(e),
        }
        z = extend_basis(&z, &projected, options.rank_tolerance, max_row_norm(jk));
    }

    let mut posture_scale = None;
    if let Some(u0) = &problem.posture {
        let ra = z.ncols();
        if ra >= n {
            posture_scale = Some(1.0);
        } else {
            let null = null_space(&z);
            let k = null.ncols();
            let mut stacked = DMatrix::<f64>::zeros(ra + k, n);
            stacked.rows_mut(0, ra).copy_from(&z.transpose());
            stacked.rows_mut(ra, k).copy_from(&null.transpose());
            let mut task = DVector::<f64>::zeros(ra + k);
            task.rows_mut(ra, k)
                .copy_from(&(null.transpose() * (u0 - &u)));
            let lower = lo - &u;
            let upper = hi - &u;
            let input = TaskInput {
                m: ra + k,
                n,
                jacobian: stacked.as_slice(),
                task: task.as_slice(),
                drift: None,
                lower: lower.as_slice(),
                upper: upper.as_slice(),
                allow_wide: false,
            };
            let sol = solve_input(
                &input,
                Method::ScaledPseudoinverse,
                &Options {
                    trace: false,
                    ..*options
                },
            )?;
            u += &sol.u;
            for j in 0..n {
                u[j] = u[j].clamp(lo[j], hi[j]);
            }
            posture_scale = Some(sol.scale);
        }
    }

    for (level, outcome) in problem.levels.iter().zip(outcomes.iter_mut()) {
        let mut r = &level.jacobian * &u - &level.task * outcome.scale;
        if let Some(d) = &level.drift {
            r += d;
        }
        outcome.task_residual = r.norm();
    }
    let mut status = vec![JointStatus::Free; n];
    classify(u.as_slice(), lo.as_slice(), hi.as_slice(), &mut status);
    let saturated = status
        .iter()
        .enumerate()
        .filter_map(|(joint, s)| s.bound().map(|bound| Saturation { joint, bound }))
        .collect();
    let norm = u.norm();
    Ok(PrioritySolution {
        u,
        levels: outcomes,
        posture_scale,
        saturated,
        norm,
    })
}

impl PriorityProblem {
    /// Solves with `method` at every level and default [`Options`].
    pub fn solve(&self, method: Method) -> Result<PrioritySolution, SnsError> {
        solve_priority(self, method, &Options::default())
    }
}
