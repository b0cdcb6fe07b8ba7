//! The exact maximum task scale: a bounded-variable primal simplex (dense tableau, Bland's rule)
//! for
//!
//! `max s  subject to  J u − s·task = −drift,  lower ≤ u ≤ upper,  0 ≤ s ≤ 1`.
//!
//! Cold start: phase 1 starts every joint at the bound nearest zero and `s = 0`, with one artificial
//! variable per row, and minimizes their sum: a positive optimum proves the problem infeasible
//! ([`SnsError::Infeasible`]). Phase 2 fixes the artificials at zero and maximizes `s`.
//!
//! Warm start (from basic SNS): a feasible point `(u₀, s₀)` is already known, so phase 1 is not
//! needed. Its saturated joints start non-basic at their bounds, the other joints and `s` non-basic
//! at their values inside the bounds (a non-basic variable may sit strictly between its bounds and
//! then moves either way), and the artificials, all at round-off level, are pivoted out at once,
//! preferring such interior variables. When exactly `m` variables are interior, `s` among them
//! (the usual case), that basis is built directly instead, by one elimination that yields the row
//! of `s` of the tableau (all that pricing needs), completed to the full tableau only if phase 2
//! has to pivot. Phase 2 then starts from `s₀`; when basic SNS already found the maximum it only
//! prices. Every variable that leaves the interior stays at a bound or in the
//! basis, so Bland's rule still terminates. Columns are
//! scaled by the joint bound magnitudes and rows by their largest coefficient, so the fixed
//! tolerances below act relatively: pivots `|t| > 1e-9`, reduced costs `1e-10`, phase-1 residual
//! `1e-9`.
//!
//! In SNS terms a nonbasic joint is a saturated one, a basic joint a free one; the ratio test picks
//! the most critical joint, and entering a saturated joint with a favourable reduced cost releases
//! it. The optimal vertex leaves the joint command `u` at the maximum scale and a saturation set
//! whose free joints span the task, the starting point of the minimum-norm stage.
//!
//! Uniqueness: when every non-basic, non-fixed variable has a reduced cost of the non-improving sign
//! with margin `1e-4` (and none is left inside its bounds), every feasible direction lowers `s`, so
//! the feasible set at the maximum scale is this vertex alone, and it is also the minimum-norm
//! point: the caller may skip the minimum-norm iterations ([`MaxScale::unique`]).

use super::error::SnsError;
use super::kernel::Data;
use super::scratch::{LpBufs, WorkBufs};
use super::solution::JointStatus;
use super::trace::{TraceSink, TraceStep};

const EPS_PIVOT: f64 = 1e-9;
const EPS_COST: f64 = 1e-10;
const EPS_FEASIBLE: f64 = 1e-9;
const EPS_DRIVE_OUT: f64 = 1e-12;
/// Reduced-cost margin of the uniqueness certificate (scaled units: a move of one bound magnitude of
/// a non-basic joint lowers `s` by at least this much).
const EPS_UNIQUE: f64 = 1e-4;
/// Smallest pivot for which a warm-start artificial is exchanged with an interior variable rather
/// than with the largest entry overall.
const EPS_INTERIOR_PIVOT: f64 = 1e-6;

/// Test-only tally of the direct warm starts of this thread: `(bases built, of which completed to a
/// full tableau for phase-2 pivots)`, so that tests can check that they exercise both.
#[cfg(test)]
pub(crate) mod direct_tally {
    use core::cell::Cell;

    std::thread_local! {
        static TALLY: Cell<(usize, usize)> = const { Cell::new((0, 0)) };
    }

    pub(crate) fn add(completed: bool) {
        TALLY.with(|t| {
            let (a, b) = t.get();
            t.set((a + 1, b + usize::from(completed)));
        });
    }

    pub(crate) fn get() -> (usize, usize) {
        TALLY.with(Cell::get)
    }
}

/// The result of [`max_scale`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct MaxScale {
    /// The maximum admissible scale.
    pub(crate) scale: f64,
    /// The feasible set at `scale` is a single point (the vertex found).
    pub(crate) unique: bool,
    /// Warm start only: no step changed a value, so the warm-start point in `u` is the vertex.
    pub(crate) unchanged: bool,
}

struct Lp<'b, 'a> {
    m: usize,
    l: usize,
    /// Columns kept up to date by a pivot: all `l` in phase 1; only the `n + 1` structural ones
    /// once the artificials are out of the basis and fixed at zero (their columns are never read
    /// again, and each column is updated independently of the others).
    width: usize,
    bufs: &'b mut LpBufs<'a>,
}

impl Lp<'_, '_> {
    fn pivot(&mut self, r: usize, j: usize) {
        let (m, l, width) = (self.m, self.l, self.width);
        let tab = &mut self.bufs.tab[..m * l];
        let (before, rest) = tab.split_at_mut(r * l);
        let (pivot_row, after) = rest.split_at_mut(l);
        let pivot_row = &mut pivot_row[..width];
        let piv = pivot_row[j];
        for v in pivot_row.iter_mut() {
            *v /= piv;
        }
        let pivot_row = &*pivot_row;
        for row in before.chunks_exact_mut(l).chain(after.chunks_exact_mut(l)) {
            let f = row[j];
            if f != 0.0 {
                for (x, v) in row[..width].iter_mut().zip(pivot_row) {
                    *x -= f * v;
                }
            }
        }
    }

    /// Reduced cost `c_j − c_Bᵀ B⁻¹ a_j` of variable `j` for the cost `cost(variable)`.
    fn reduced_cost(&self, cost: &impl Fn(usize) -> f64, j: usize) -> f64 {
        let (m, l) = (self.m, self.l);
        let mut dj = cost(j);
        for k in 0..m {
            let cb = cost(self.bufs.basis[k]);
            if cb != 0.0 {
                dj -= cb * self.bufs.tab[k * l + j];
            }
        }
        dj
    }

    /// Bland's entering variable for the cost `cost(variable)`: the first non-basic variable, among
    /// the `width` kept up to date, with a favourable reduced cost, and its direction (`±1`); `None`
    /// at an optimum. (Past the drive-out the artificials are fixed at zero, so skipping their
    /// columns changes nothing.)
    fn entering(&self, cost: &impl Fn(usize) -> f64) -> Option<(usize, f64)> {
        for j in 0..self.width {
            if self.bufs.vstat[j] == JointStatus::Free {
                continue;
            }
            // A non-basic variable moves away from the bound it sits at, or either way from
            // inside its bounds; a fixed one never moves.
            let (v, lo, hi) = (self.bufs.val[j], self.bufs.vlo[j], self.bufs.vhi[j]);
            let (up, down) = (v < hi, v > lo);
            if !up && !down {
                continue;
            }
            let dj = self.reduced_cost(cost, j);
            if up && dj < -EPS_COST {
                return Some((j, 1.0));
            }
            if down && dj > EPS_COST {
                return Some((j, -1.0));
            }
        }
        None
    }

    /// Runs the simplex for the cost `cost(variable)`; returns the number of iterations and whether
    /// any step had a positive length (changed a value).
    fn run(&mut self, cost: impl Fn(usize) -> f64, cap: usize) -> Result<(usize, bool), SnsError> {
        let (m, l) = (self.m, self.l);
        let mut moved = false;
        for iteration in 0..cap {
            let Some((j, dir)) = self.entering(&cost) else {
                return Ok((iteration, moved));
            };
            let mut theta = if dir > 0.0 {
                self.bufs.vhi[j] - self.bufs.val[j]
            } else {
                self.bufs.val[j] - self.bufs.vlo[j]
            };
            let mut leave: Option<(usize, JointStatus)> = None;
            for k in 0..m {
                let coef = dir * self.bufs.tab[k * l + j];
                let bv = self.bufs.basis[k];
                let (limit, side) = if coef > EPS_PIVOT {
                    (
                        (self.bufs.beta[k] - self.bufs.vlo[bv]) / coef,
                        JointStatus::AtLower,
                    )
                } else if coef < -EPS_PIVOT {
                    if self.bufs.vhi[bv].is_infinite() {
                        continue;
                    }
                    (
                        (self.bufs.vhi[bv] - self.bufs.beta[k]) / -coef,
                        JointStatus::AtUpper,
                    )
                } else {
                    continue;
                };
                let limit = limit.max(0.0);
                let better = limit < theta
                    || (limit == theta && leave.is_some_and(|(r, _)| self.bufs.basis[r] > bv));
                if better {
                    theta = limit;
                    leave = Some((k, side));
                }
            }
            if !theta.is_finite() {
                return Err(SnsError::NumericalBreakdown {
                    stage: "maximum-scale simplex (unbounded ray)",
                });
            }
            moved |= theta > 0.0;
            for k in 0..m {
                self.bufs.beta[k] -= theta * dir * self.bufs.tab[k * l + j];
            }
            match leave {
                None => {
                    if dir > 0.0 {
                        self.bufs.vstat[j] = JointStatus::AtUpper;
                        self.bufs.val[j] = self.bufs.vhi[j];
                    } else {
                        self.bufs.vstat[j] = JointStatus::AtLower;
                        self.bufs.val[j] = self.bufs.vlo[j];
                    }
                }
                Some((r, side)) => {
                    let lv = self.bufs.basis[r];
                    self.bufs.vstat[lv] = side;
                    self.bufs.val[lv] = if side == JointStatus::AtUpper {
                        self.bufs.vhi[lv]
                    } else {
                        self.bufs.vlo[lv]
                    };
                    let entering_value = self.bufs.val[j] + dir * theta;
                    self.pivot(r, j);
                    self.bufs.basis[r] = j;
                    self.bufs.vstat[j] = JointStatus::Free;
                    self.bufs.beta[r] = entering_value;
                }
            }
        }
        Err(SnsError::IterationLimit {
            stage: "maximum-scale simplex",
            limit: cap,
        })
    }
}

/// Column scales, scaled bounds and starting values of the structural variables (joints, then
/// `s`). Cold (`warm == None`): every joint at the bound nearest zero, `s = 0`. Warm (`Some(s0)`):
/// the joints saturated in `state` at their bounds, the others at their values in `u` (snapped to a
/// bound within the round-off slack), `s = s0`. Every structural variable starts non-basic.
fn start_point(d: &Data, state: &[JointStatus], bufs: &mut LpBufs, u: &[f64], warm: Option<f64>) {
    let si = d.n;
    for j in 0..d.n {
        let wj = d.lo[j].abs().max(d.hi[j].abs());
        let wj = if wj > 0.0 { wj } else { 1.0 };
        bufs.colscale[j] = wj;
        bufs.vlo[j] = d.lo[j] / wj;
        bufs.vhi[j] = d.hi[j] / wj;
        let (st, v) = match warm {
            None if bufs.vhi[j].abs() < bufs.vlo[j].abs() => (JointStatus::AtUpper, bufs.vhi[j]),
            None => (JointStatus::AtLower, bufs.vlo[j]),
            Some(_) => {
                let uj = u[j].clamp(d.lo[j], d.hi[j]);
                let slack = d.slack(j);
                match state[j] {
                    JointStatus::AtUpper => (JointStatus::AtUpper, bufs.vhi[j]),
                    JointStatus::AtLower => (JointStatus::AtLower, bufs.vlo[j]),
                    JointStatus::Free if uj - d.lo[j] <= slack => {
                        (JointStatus::AtLower, bufs.vlo[j])
                    }
                    JointStatus::Free if d.hi[j] - uj <= slack => {
                        (JointStatus::AtUpper, bufs.vhi[j])
                    }
                    // Non-basic inside its bounds (the status only marks it non-basic).
                    JointStatus::Free => (JointStatus::AtLower, uj / wj),
                }
            }
        };
        bufs.vstat[j] = st;
        bufs.val[j] = v;
    }
    bufs.vlo[si] = 0.0;
    bufs.vhi[si] = 1.0;
    bufs.vstat[si] = JointStatus::AtLower;
    bufs.val[si] = warm.map_or(0.0, |s0| s0.clamp(0.0, 1.0));
}

/// Writes the structural part of every tableau row: `[J diag(colscale) | −task]`, divided by the
/// row's largest coefficient (and, when `signed`, multiplied by the sign of the row's residual, so
/// that the residuals are `≥ 0`), where the residual at the start point is
/// `−drift − J u − (warm: −task s)`; stores the residuals' magnitudes in `beta` and returns their
/// sum (the total scaled infeasibility). The sign flip is exact, so leaving it out (`signed =
/// false`, for [`direct_basis`], which needs no artificials) changes no entry's magnitude.
fn scaled_rows(d: &Data, bufs: &mut LpBufs, warm: bool, signed: bool) -> f64 {
    let (m, n) = (d.m, d.n);
    let l = n + 1 + m;
    let si = n;
    // Column by column (the Jacobian is column-major), with the row maxima gathered in `beta`.
    for (b, x) in bufs.beta[..m].iter_mut().zip(d.cx) {
        *b = x.abs();
    }
    for (j, (col, &wj)) in d.c[..m * n]
        .chunks_exact(m)
        .zip(&*bufs.colscale)
        .enumerate()
    {
        for (k, (&c, b)) in col.iter().zip(bufs.beta.iter_mut()).enumerate() {
            let t = c * wj;
            bufs.tab[k * l + j] = t;
            *b = b.max(t.abs());
        }
    }
    let mut infeasibility = 0.0;
    for k in 0..m {
        let scale = bufs.beta[k];
        let scale = if scale > 0.0 { scale } else { 1.0 };
        let row = &mut bufs.tab[k * l..k * l + n + 1];
        for v in row[..n].iter_mut() {
            *v /= scale;
        }
        row[si] = -d.cx[k] / scale;
        let mut residual = -d.cd[k] / scale;
        for (r, v) in row[..n].iter().zip(&*bufs.val) {
            residual -= r * v;
        }
        if warm {
            residual -= row[si] * bufs.val[si];
        }
        // Flip unless `residual ≥ 0` (a NaN residual, from an overflowed row, flips too).
        if signed && residual.partial_cmp(&0.0).is_none_or(|o| o.is_lt()) {
            for v in row.iter_mut() {
                *v = -*v;
            }
        }
        bufs.beta[k] = residual.abs();
        infeasibility += bufs.beta[k];
    }
    infeasibility
}

/// Sets up the tableau with the artificial basis (one artificial per row, equal to the row's
/// residual) from the start point of [`start_point`]. Returns the total (scaled) infeasibility,
/// the sum of the artificials.
fn setup(d: &Data, state: &[JointStatus], bufs: &mut LpBufs, u: &[f64], warm: Option<f64>) -> f64 {
    let (m, n) = (d.m, d.n);
    let l = n + 1 + m;
    start_point(d, state, bufs, u, warm);
    let infeasibility = scaled_rows(d, bufs, warm.is_some(), true);
    for k in 0..m {
        let a = n + 1 + k;
        bufs.vlo[a] = 0.0;
        bufs.vhi[a] = f64::INFINITY;
        bufs.val[a] = 0.0;
        let row = &mut bufs.tab[k * l + n + 1..(k + 1) * l];
        for (i, v) in row.iter_mut().enumerate() {
            *v = if i == k { 1.0 } else { 0.0 };
        }
        bufs.basis[k] = a;
        bufs.vstat[a] = JointStatus::Free;
    }
    infeasibility
}

/// What [`direct_basis`] made of the warm point.
enum Direct {
    /// The warm point's interior variables form the basis: `basis`, `beta` and `vstat` are set and
    /// the last tableau row (the row of `s`, which is basic there) holds row `s` of `B⁻¹ A`. The
    /// other rows hold the upper-triangular rows of the elimination (not yet `B⁻¹ A`): only the
    /// row of `s` is read until [`Lp::complete_tableau`] runs, since the phase-2 cost is zero on
    /// every other variable.
    Vertex,
    /// The warm point is infeasible beyond round-off: cold start.
    Infeasible,
    /// No direct basis (not exactly `m` interior variables, `s` not among them, or a pivot at most
    /// [`EPS_INTERIOR_PIVOT`]): the artificial basis and its drive-out decide.
    Unsuitable,
}

/// Warm start without artificials: when the warm point has exactly `m` variables strictly inside
/// their bounds, `s` among them, these are the basis `B` the artificial drive-out would aim for,
/// and the point is its vertex (every other variable is at a bound). Instead of `m` pivots over
/// the full tableau, one Gaussian elimination of the scaled rows with row pivoting, over the basic
/// columns in index order (`s`, the largest index, last), leaves row `s` of `B⁻¹ A` as its last row
/// divided by the last pivot: `L⁻¹ P B` is upper triangular with `s`'s column last, so the last
/// component of `B⁻¹ a_j` is the last entry of `L⁻¹ P a_j` over that pivot. Row scales and signs
/// drop out of `B⁻¹ A`. The feasibility test is the one of [`setup`], on the same numbers.
fn direct_basis(d: &Data, state: &[JointStatus], bufs: &mut LpBufs, u: &[f64], s0: f64) -> Direct {
    let (m, n) = (d.m, d.n);
    let l = n + 1 + m;
    let si = n;
    let width = si + 1;
    start_point(d, state, bufs, u, Some(s0));
    // the interior variables first: when they cannot form the basis, the rows are left for
    // [`setup`] to build (with their signs), and its feasibility test decides as this one would
    let mut count = 0;
    for j in 0..=si {
        let v = bufs.val[j];
        if v > bufs.vlo[j] && v < bufs.vhi[j] {
            if count == m {
                return Direct::Unsuitable;
            }
            bufs.basis[count] = j;
            count += 1;
        }
    }
    if count < m || bufs.basis[m - 1] != si {
        return Direct::Unsuitable;
    }
    if scaled_rows(d, bufs, true, false) > EPS_FEASIBLE {
        return Direct::Infeasible;
    }
    let tab = &mut bufs.tab[..m * l];
    for k in 0..m {
        let c = bufs.basis[k];
        let (mut r, mut best) = (k, 0.0);
        for i in k..m {
            let t = tab[i * l + c].abs();
            if t > best {
                (r, best) = (i, t);
            }
        }
        if best <= EPS_INTERIOR_PIVOT {
            return Direct::Unsuitable;
        }
        if r != k {
            let (upper, lower) = tab.split_at_mut(r * l);
            upper[k * l..k * l + width].swap_with_slice(&mut lower[..width]);
        }
        let (head, tail) = tab.split_at_mut((k + 1) * l);
        let pivot_row = &head[k * l..k * l + width];
        let piv = pivot_row[c];
        for row in tail.chunks_exact_mut(l) {
            let f = row[c] / piv;
            if f != 0.0 {
                for (x, v) in row[..width].iter_mut().zip(pivot_row) {
                    *x -= f * v;
                }
            }
            row[c] = 0.0;
        }
    }
    let s_row = &mut tab[(m - 1) * l..(m - 1) * l + width];
    let piv = s_row[si];
    for v in s_row.iter_mut() {
        *v /= piv;
    }
    for k in 0..m {
        let j = bufs.basis[k];
        bufs.beta[k] = bufs.val[j];
        bufs.vstat[j] = JointStatus::Free;
    }
    Direct::Vertex
}

impl Lp<'_, '_> {
    /// After [`direct_basis`]: back substitution of the upper-triangular rows (last to first),
    /// each minus its entries in the later basic columns times those (final) rows, then divided by
    /// its pivot, so that every row is its row of `B⁻¹ A` (basic columns exactly unit vectors).
    fn complete_tableau(&mut self) {
        let (m, l, width) = (self.m, self.l, self.width);
        let basis = &*self.bufs.basis;
        let tab = &mut self.bufs.tab[..m * l];
        for k in (0..m - 1).rev() {
            let (head, tail) = tab.split_at_mut((k + 1) * l);
            let row = &mut head[k * l..k * l + width];
            for (q, later) in tail.chunks_exact(l).enumerate() {
                let f = row[basis[k + 1 + q]];
                if f != 0.0 {
                    for (x, v) in row.iter_mut().zip(&later[..width]) {
                        *x -= f * v;
                    }
                }
            }
            let piv = row[basis[k]];
            for v in row.iter_mut() {
                *v /= piv;
            }
        }
    }
}

/// Phase 1 (cold start) and the drive-out of the artificials, from the artificial basis of
/// [`setup`]. Returns the pivots used and whether the warm point was used.
fn artificial_start(
    d: &Data,
    state: &[JointStatus],
    bufs: &mut LpBufs,
    u: &[f64],
    warm: Option<f64>,
    cap: usize,
) -> Result<(usize, bool), SnsError> {
    let (m, n) = (d.m, d.n);
    let l = n + 1 + m;
    let si = n;
    let warm = warm.filter(|_| setup(d, state, bufs, u, warm) <= EPS_FEASIBLE);
    let mut pivots = 0;
    if warm.is_none() {
        setup(d, state, bufs, u, None);
        let mut lp = Lp {
            m,
            l,
            width: l,
            bufs: &mut *bufs,
        };
        pivots += lp.run(|v| if v > si { 1.0 } else { 0.0 }, cap)?.0;
        let infeasibility: f64 = (0..m)
            .filter(|&k| lp.bufs.basis[k] > si)
            .map(|k| lp.bufs.beta[k])
            .sum();
        if infeasibility > EPS_FEASIBLE {
            return Err(SnsError::Infeasible);
        }
    }
    let mut lp = Lp {
        m,
        l,
        width: si + 1,
        bufs,
    };
    // Drive the remaining (zero) artificials out of the basis, then fix every artificial at 0. On a
    // warm start a variable inside its bounds is preferred, so that the saturated joints stay
    // non-basic and the basis is the warm point's vertex where it has one.
    for k in 0..m {
        if lp.bufs.basis[k] <= si {
            continue;
        }
        let mut best = None;
        let mut best_key = (false, EPS_DRIVE_OUT);
        for j in 0..=si {
            if lp.bufs.vstat[j] == JointStatus::Free {
                continue;
            }
            let t = lp.bufs.tab[k * l + j].abs();
            let v = lp.bufs.val[j];
            let interior = warm.is_some()
                && t > EPS_INTERIOR_PIVOT
                && v > lp.bufs.vlo[j]
                && v < lp.bufs.vhi[j];
            if t > EPS_DRIVE_OUT && (interior, t) > best_key {
                best_key = (interior, t);
                best = Some(j);
            }
        }
        let Some(j) = best else {
            return Err(SnsError::NumericalBreakdown {
                stage: "maximum-scale simplex (redundant row)",
            });
        };
        let art = lp.bufs.basis[k];
        lp.pivot(k, j);
        lp.bufs.basis[k] = j;
        lp.bufs.beta[k] = lp.bufs.val[j];
        lp.bufs.vstat[j] = JointStatus::Free;
        lp.bufs.vstat[art] = JointStatus::AtLower;
        lp.bufs.val[art] = 0.0;
        pivots += 1;
    }
    for k in 0..m {
        lp.bufs.vhi[n + 1 + k] = 0.0;
    }
    Ok((pivots, warm.is_some()))
}

/// Computes the maximum admissible scale.
///
/// `warm`: `Some(s0)` when `u` holds a feasible point at scale `s0` whose saturated joints (at their
/// bounds) are marked in `w.state` (basic SNS's best point); `None` for a cold start. A warm point
/// that turns out infeasible beyond round-off falls back to the cold start. `direct`: start a warm
/// simplex from the warm point's own basis ([`direct_basis`]) where it has one, rather than from
/// artificials driven out one pivot at a time (the same basis, to round-off, at a fraction of the
/// work).
///
/// On success `u` holds a vertex solution at that scale (left untouched when
/// [`MaxScale::unchanged`]), `w.state` a saturation set whose free joints have full row rank, and
/// `w.un` the saturated values.
pub(crate) fn max_scale<T: TraceSink>(
    d: &Data,
    w: &mut WorkBufs,
    bufs: &mut LpBufs,
    u: &mut [f64],
    warm: Option<f64>,
    direct: bool,
    trace: &mut T,
) -> Result<MaxScale, SnsError> {
    let (m, n) = (d.m, d.n);
    let l = n + 1 + m;
    let si = n;
    let cap = 20 * (l + m) + 50;
    let phase2_cost = |v| if v == si { -1.0 } else { 0.0 };
    let mut warm = warm;
    let mut direct_vertex = false;
    if let (Some(s0), true) = (warm, direct) {
        match direct_basis(d, w.state, bufs, u, s0) {
            Direct::Vertex => direct_vertex = true,
            Direct::Infeasible => warm = None,
            Direct::Unsuitable => {}
        }
    }
    let mut pivots;
    if direct_vertex {
        // The m basic variables entered at once (reported as the m pivots of the drive-out).
        pivots = m;
    } else {
        let (used, warm_used) = artificial_start(d, w.state, bufs, u, warm, cap)?;
        pivots = used;
        if !warm_used {
            warm = None;
        }
    }
    let mut lp = Lp {
        m,
        l,
        width: si + 1,
        bufs,
    };
    let priced_out = direct_vertex && lp.entering(&phase2_cost).is_none();
    #[cfg(test)]
    if direct_vertex {
        direct_tally::add(!priced_out);
    }
    let moved = if priced_out {
        false
    } else {
        if direct_vertex {
            lp.complete_tableau();
        }
        let (phase2, moved) = lp.run(phase2_cost, cap)?;
        pivots += phase2;
        moved
    };

    // Uniqueness certificate: every non-basic, movable variable strictly non-improving.
    let mut unique = true;
    for j in 0..=si {
        if lp.bufs.vstat[j] == JointStatus::Free {
            continue;
        }
        let (v, lo, hi) = (lp.bufs.val[j], lp.bufs.vlo[j], lp.bufs.vhi[j]);
        if hi <= lo {
            continue;
        }
        let dj = lp.reduced_cost(&phase2_cost, j);
        let holds = if v <= lo {
            dj > EPS_UNIQUE
        } else if v >= hi {
            dj < -EPS_UNIQUE
        } else {
            false
        };
        if !holds {
            unique = false;
            break;
        }
    }
    let unchanged = warm.is_some() && !moved;

    let bufs = lp.bufs;
    let mut s = bufs.val[si];
    let mut s_row = None;
    for j in 0..n {
        let st = bufs.vstat[j];
        let v = bufs.val[j];
        w.state[j] = if st == JointStatus::Free || (v > bufs.vlo[j] && v < bufs.vhi[j]) {
            // Basic, or non-basic inside its bounds.
            if st != JointStatus::Free && !unchanged {
                u[j] = (v * bufs.colscale[j]).clamp(d.lo[j], d.hi[j]);
            }
            JointStatus::Free
        } else {
            st
        };
        if w.state[j] == JointStatus::AtUpper {
            u[j] = d.hi[j];
        } else if w.state[j] == JointStatus::AtLower {
            u[j] = d.lo[j];
        }
    }
    for k in 0..m {
        let v = bufs.basis[k];
        if v < n {
            if !unchanged {
                u[v] = (bufs.beta[k] * bufs.colscale[v]).clamp(d.lo[v], d.hi[v]);
            }
        } else if v == si {
            s = bufs.beta[k];
            s_row = Some(k);
        } else {
            return Err(SnsError::NumericalBreakdown {
                stage: "maximum-scale simplex (artificial in basis)",
            });
        }
    }
    let s = s.clamp(0.0, 1.0);
    if let Some(r) = s_row {
        // The free joints span only m − 1 directions: free one more saturated joint whose column
        // is independent of them (nonzero entry in the row of s), preferring a movable joint.
        let mut best = None;
        let mut best_key = (false, EPS_PIVOT);
        for j in 0..n {
            if w.state[j] == JointStatus::Free {
                continue;
            }
            let key = (d.hi[j] > d.lo[j], bufs.tab[r * l + j].abs());
            if key.1 > EPS_PIVOT && (key.0, key.1) > best_key {
                best_key = key;
                best = Some(j);
            }
        }
        let Some(j) = best else {
            return Err(SnsError::NumericalBreakdown {
                stage: "maximum-scale simplex (no independent joint)",
            });
        };
        w.state[j] = JointStatus::Free;
    }
    for j in 0..n {
        w.un[j] = if w.state[j] == JointStatus::Free {
            0.0
        } else {
            u[j]
        };
    }
    trace.record(|| TraceStep::MaxScale { scale: s, pivots });
    Ok(MaxScale {
        scale: s,
        unique,
        unchanged,
    })
}
