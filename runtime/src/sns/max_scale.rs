//! The exact maximum task scale: a bounded-variable primal simplex (dense tableau, Bland's rule)
//! for
//!
//! `max s  subject to  J u − s·task = −drift,  lower ≤ u ≤ upper,  0 ≤ s ≤ 1`.
//!
//! Phase 1 starts every joint at the bound nearest zero and `s = 0`, with one artificial variable
//! per row, and minimizes their sum: a positive optimum proves the problem infeasible
//! ([`SnsError::Infeasible`]). Phase 2 fixes the artificials at zero and maximizes `s`. Columns are
//! scaled by the joint bound magnitudes and rows by their largest coefficient, so the fixed
//! tolerances below act relatively: pivots `|t| > 1e-9`, reduced costs `1e-10`, phase-1 residual
//! `1e-9`.
//!
//! In SNS terms a nonbasic joint is a saturated one, a basic joint a free one; the ratio test picks
//! the most critical joint, and entering a saturated joint with a favourable reduced cost releases
//! it. The optimal vertex leaves the joint command `u` at the maximum scale and a saturation set
//! whose free joints span the task, the starting point of the minimum-norm stage.

use super::error::SnsError;
use super::kernel::Data;
use super::scratch::{LpBufs, WorkBufs};
use super::solution::JointStatus;
use super::trace::{TraceSink, TraceStep};

const EPS_PIVOT: f64 = 1e-9;
const EPS_COST: f64 = 1e-10;
const EPS_FEASIBLE: f64 = 1e-9;
const EPS_DRIVE_OUT: f64 = 1e-12;

struct Lp<'b, 'a> {
    m: usize,
    l: usize,
    bufs: &'b mut LpBufs<'a>,
}

impl Lp<'_, '_> {
    fn pivot(&mut self, r: usize, j: usize) {
        let (m, l) = (self.m, self.l);
        let tab = &mut *self.bufs.tab;
        let piv = tab[r * l + j];
        for c in 0..l {
            tab[r * l + c] /= piv;
        }
        for k in 0..m {
            if k == r {
                continue;
            }
            let f = tab[k * l + j];
            if f != 0.0 {
                for c in 0..l {
                    let v = tab[r * l + c];
                    tab[k * l + c] -= f * v;
                }
            }
        }
    }

    /// Runs the simplex for the cost `cost(variable)`; returns the number of iterations.
    fn run(&mut self, cost: impl Fn(usize) -> f64, cap: usize) -> Result<usize, SnsError> {
        let (m, l) = (self.m, self.l);
        for iteration in 0..cap {
            let mut entering = None;
            for j in 0..l {
                let st = self.bufs.vstat[j];
                if st == JointStatus::Free || self.bufs.vhi[j] <= self.bufs.vlo[j] {
                    continue;
                }
                let mut dj = cost(j);
                for k in 0..m {
                    let cb = cost(self.bufs.basis[k]);
                    if cb != 0.0 {
                        dj -= cb * self.bufs.tab[k * l + j];
                    }
                }
                if st == JointStatus::AtLower && dj < -EPS_COST {
                    entering = Some((j, 1.0));
                    break;
                }
                if st == JointStatus::AtUpper && dj > EPS_COST {
                    entering = Some((j, -1.0));
                    break;
                }
            }
            let Some((j, dir)) = entering else {
                return Ok(iteration);
            };
            let mut theta = self.bufs.vhi[j] - self.bufs.vlo[j];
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

/// Computes the maximum admissible scale. On success `u` holds a vertex solution at that scale,
/// `w.state` a saturation set whose free joints have full row rank, and `w.un` the saturated values.
pub(crate) fn max_scale<T: TraceSink>(
    d: &Data,
    w: &mut WorkBufs,
    bufs: &mut LpBufs,
    u: &mut [f64],
    trace: &mut T,
) -> Result<f64, SnsError> {
    let (m, n) = (d.m, d.n);
    let l = n + 1 + m;
    let si = n;
    for j in 0..n {
        let wj = d.lo[j].abs().max(d.hi[j].abs());
        let wj = if wj > 0.0 { wj } else { 1.0 };
        bufs.colscale[j] = wj;
        bufs.vlo[j] = d.lo[j] / wj;
        bufs.vhi[j] = d.hi[j] / wj;
        let (st, v) = if bufs.vhi[j].abs() < bufs.vlo[j].abs() {
            (JointStatus::AtUpper, bufs.vhi[j])
        } else {
            (JointStatus::AtLower, bufs.vlo[j])
        };
        bufs.vstat[j] = st;
        bufs.val[j] = v;
    }
    bufs.vlo[si] = 0.0;
    bufs.vhi[si] = 1.0;
    bufs.vstat[si] = JointStatus::AtLower;
    bufs.val[si] = 0.0;
    for k in 0..m {
        let a = n + 1 + k;
        bufs.vlo[a] = 0.0;
        bufs.vhi[a] = f64::INFINITY;
        bufs.val[a] = 0.0;
    }
    for k in 0..m {
        let mut scale = d.cx[k].abs();
        for j in 0..n {
            scale = scale.max((d.jac(k, j) * bufs.colscale[j]).abs());
        }
        let scale = if scale > 0.0 { scale } else { 1.0 };
        let row = &mut bufs.tab[k * l..(k + 1) * l];
        for j in 0..n {
            row[j] = d.jac(k, j) * bufs.colscale[j] / scale;
        }
        row[si] = -d.cx[k] / scale;
        let mut residual = -d.cd[k] / scale;
        for j in 0..n {
            residual -= row[j] * bufs.val[j];
        }
        let sign = if residual >= 0.0 { 1.0 } else { -1.0 };
        for v in row.iter_mut().take(n + 1) {
            *v *= sign;
        }
        for i in 0..m {
            row[n + 1 + i] = if i == k { 1.0 } else { 0.0 };
        }
        bufs.beta[k] = residual.abs();
        bufs.basis[k] = n + 1 + k;
        bufs.vstat[n + 1 + k] = JointStatus::Free;
    }
    let cap = 20 * (l + m) + 50;
    let mut lp = Lp { m, l, bufs };
    let mut pivots = lp.run(|v| if v > si { 1.0 } else { 0.0 }, cap)?;
    let infeasibility: f64 = (0..m)
        .filter(|&k| lp.bufs.basis[k] > si)
        .map(|k| lp.bufs.beta[k])
        .sum();
    if infeasibility > EPS_FEASIBLE {
        return Err(SnsError::Infeasible);
    }
    // Drive the remaining (zero) artificials out of the basis, then fix every artificial at 0.
    for k in 0..m {
        if lp.bufs.basis[k] <= si {
            continue;
        }
        let mut best = None;
        let mut best_abs = EPS_DRIVE_OUT;
        for j in 0..=si {
            if lp.bufs.vstat[j] == JointStatus::Free {
                continue;
            }
            let t = lp.bufs.tab[k * l + j].abs();
            if t > best_abs {
                best_abs = t;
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
    pivots += lp.run(|v| if v == si { -1.0 } else { 0.0 }, cap)?;

    let bufs = lp.bufs;
    let mut s = bufs.val[si];
    let mut s_row = None;
    for j in 0..n {
        w.state[j] = bufs.vstat[j];
        if w.state[j] == JointStatus::AtUpper {
            u[j] = d.hi[j];
        } else if w.state[j] == JointStatus::AtLower {
            u[j] = d.lo[j];
        }
    }
    for k in 0..m {
        let v = bufs.basis[k];
        if v < n {
            u[v] = (bufs.beta[k] * bufs.colscale[v]).clamp(d.lo[v], d.hi[v]);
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
    Ok(s)
}
