//! Independent references for the SNS tests: a textbook two-phase simplex in standard form (dense
//! tableau, Bland's rule), the maximum-scale LP written with it, a KKT certificate LP, brute-force
//! vertex enumeration and active-set enumeration of the minimum-norm QP, and a seeded problem
//! generator. None of this code is shared with the implementation under test.
#![allow(dead_code, clippy::unwrap_used, clippy::needless_range_loop)]

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use robodyn::nalgebra::{DMatrix, DVector};
use robodyn::sns::{Bounds, Problem};

pub enum Lp {
    Optimal { x: Vec<f64>, value: f64 },
    Infeasible,
    Unbounded,
}

/// min cᵀy  s.t.  A y = b, y ≥ 0 — two-phase simplex on the full tableau, Bland's rule.
pub fn simplex(a: &DMatrix<f64>, b: &DVector<f64>, c: &[f64]) -> Lp {
    const EPS: f64 = 1e-11;
    let (r, k) = a.shape();
    let width = k + r + 1;
    let rhs = width - 1;
    let mut t = DMatrix::<f64>::zeros(r, width);
    for i in 0..r {
        let sign = if b[i] < 0.0 { -1.0 } else { 1.0 };
        for j in 0..k {
            t[(i, j)] = sign * a[(i, j)];
        }
        t[(i, k + i)] = 1.0;
        t[(i, rhs)] = sign * b[i];
    }
    let mut basis: Vec<usize> = (k..k + r).collect();
    let mut dead = vec![false; k + r];
    let pivot = |t: &mut DMatrix<f64>, row: usize, col: usize| {
        let p = t[(row, col)];
        for j in 0..width {
            t[(row, j)] /= p;
        }
        for i in 0..t.nrows() {
            if i != row {
                let f = t[(i, col)];
                if f != 0.0 {
                    for j in 0..width {
                        let v = t[(row, j)];
                        t[(i, j)] -= f * v;
                    }
                }
            }
        }
    };
    let run = |t: &mut DMatrix<f64>,
               basis: &mut Vec<usize>,
               cost: &dyn Fn(usize) -> f64,
               dead: &[bool]|
     -> bool {
        for _ in 0..10_000 {
            let mut enter = None;
            for j in 0..k + r {
                if dead[j] || basis.contains(&j) {
                    continue;
                }
                let mut d = cost(j);
                for (i, &bv) in basis.iter().enumerate() {
                    d -= cost(bv) * t[(i, j)];
                }
                if d < -1e-10 {
                    enter = Some(j);
                    break;
                }
            }
            let Some(j) = enter else { return true };
            let mut leave: Option<(usize, f64)> = None;
            for i in 0..r {
                if t[(i, j)] > EPS {
                    let ratio = t[(i, rhs)] / t[(i, j)];
                    let better = match leave {
                        None => true,
                        Some((li, lr)) => ratio < lr || (ratio == lr && basis[i] < basis[li]),
                    };
                    if better {
                        leave = Some((i, ratio));
                    }
                }
            }
            let Some((i, _)) = leave else { return false };
            pivot(t, i, j);
            basis[i] = j;
        }
        panic!("reference simplex did not terminate");
    };
    let phase1 = |j: usize| if j >= k { 1.0 } else { 0.0 };
    run(&mut t, &mut basis, &phase1, &dead);
    let infeas: f64 = (0..r).filter(|&i| basis[i] >= k).map(|i| t[(i, rhs)]).sum();
    if infeas > 1e-9 * (1.0 + b.amax()) {
        return Lp::Infeasible;
    }
    for i in 0..r {
        if basis[i] >= k {
            if let Some(j) = (0..k).find(|&j| !basis.contains(&j) && t[(i, j)].abs() > 1e-9) {
                pivot(&mut t, i, j);
                basis[i] = j;
            }
        }
    }
    for d in dead.iter_mut().skip(k) {
        *d = true;
    }
    let phase2 = |j: usize| if j < k { c[j] } else { 0.0 };
    if !run(&mut t, &mut basis, &phase2, &dead) {
        return Lp::Unbounded;
    }
    let mut x = vec![0.0; k];
    for (i, &bv) in basis.iter().enumerate() {
        if bv < k {
            x[bv] = t[(i, rhs)];
        }
    }
    let value = x.iter().zip(c).map(|(a, b)| a * b).sum();
    Lp::Optimal { x, value }
}

/// max s  s.t.  J u + d = s x, lo ≤ u ≤ hi, 0 ≤ s ≤ 1, in standard form with v = u − lo and
/// explicit slack rows for the upper bounds. `None` when infeasible.
pub fn reference_max_scale(
    j: &DMatrix<f64>,
    x: &DVector<f64>,
    d: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Option<(f64, Vec<f64>)> {
    let (m, n) = j.shape();
    let k = 2 * n + 2;
    let rows = m + n + 1;
    let mut a = DMatrix::zeros(rows, k);
    let mut b = DVector::zeros(rows);
    for r in 0..m {
        let mut rhs = -d[r];
        for c in 0..n {
            a[(r, c)] = j[(r, c)];
            rhs -= j[(r, c)] * lo[c];
        }
        a[(r, n)] = -x[r];
        b[r] = rhs;
    }
    for c in 0..n {
        a[(m + c, c)] = 1.0;
        a[(m + c, n + 1 + c)] = 1.0;
        b[m + c] = hi[c] - lo[c];
    }
    a[(m + n, n)] = 1.0;
    a[(m + n, 2 * n + 1)] = 1.0;
    b[m + n] = 1.0;
    let mut cost = vec![0.0; k];
    cost[n] = -1.0;
    match simplex(&a, &b, &cost) {
        Lp::Optimal { x: y, .. } => Some((y[n], (0..n).map(|c| y[c] + lo[c]).collect())),
        Lp::Infeasible => None,
        Lp::Unbounded => panic!("max-scale LP cannot be unbounded"),
    }
}

/// Brute-force maximum scale by enumerating the vertices of {(u, s)} (small problems only).
pub fn vertex_max_scale(
    j: &DMatrix<f64>,
    x: &DVector<f64>,
    d: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Option<f64> {
    let (m, n) = j.shape();
    let nv = n + 1;
    let lo_v: Vec<f64> = lo.iter().copied().chain([0.0]).collect();
    let hi_v: Vec<f64> = hi.iter().copied().chain([1.0]).collect();
    let col = |v: usize, r: usize| if v < n { j[(r, v)] } else { -x[r] };
    let mut best: Option<f64> = None;
    for mask in 0u32..(1 << nv) {
        if mask.count_ones() as usize != m {
            continue;
        }
        let basic: Vec<usize> = (0..nv).filter(|v| mask & (1 << v) != 0).collect();
        let nonbasic: Vec<usize> = (0..nv).filter(|v| mask & (1 << v) == 0).collect();
        let bm = DMatrix::from_fn(m, m, |r, c| col(basic[c], r));
        let Some(inv) = bm.clone().try_inverse() else {
            continue;
        };
        if bm.clone().svd(false, false).singular_values.min() < 1e-9 {
            continue;
        }
        for choice in 0u32..(1 << nonbasic.len()) {
            let mut z = vec![0.0; nv];
            for (i, &v) in nonbasic.iter().enumerate() {
                z[v] = if choice & (1 << i) != 0 {
                    hi_v[v]
                } else {
                    lo_v[v]
                };
            }
            let mut rhs = DVector::from_fn(m, |r, _| -d[r]);
            for &v in &nonbasic {
                for r in 0..m {
                    rhs[r] -= col(v, r) * z[v];
                }
            }
            let zb = &inv * rhs;
            for (i, &v) in basic.iter().enumerate() {
                z[v] = zb[i];
            }
            if (0..nv).all(|v| z[v] >= lo_v[v] - 1e-9 && z[v] <= hi_v[v] + 1e-9) {
                best = Some(best.map_or(z[n], |b: f64| b.max(z[n])));
            }
        }
    }
    best
}

/// Minimum ‖u‖ over {J u = t, lo ≤ u ≤ hi} by enumerating every assignment of each joint to
/// free / lower / upper (3ⁿ equality-constrained least-norm problems).
pub fn enumerated_min_norm(
    j: &DMatrix<f64>,
    t: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Option<f64> {
    let (m, n) = j.shape();
    let scale = 1.0 + t.amax() + lo.iter().chain(hi).fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut best: Option<f64> = None;
    let total = 3usize.pow(n as u32);
    for code in 0..total {
        let mut c = code;
        let mut u = vec![0.0; n];
        let mut free = Vec::new();
        for i in 0..n {
            match c % 3 {
                0 => free.push(i),
                1 => u[i] = lo[i],
                _ => u[i] = hi[i],
            }
            c /= 3;
        }
        let mut r = t.clone();
        for i in 0..n {
            if !free.contains(&i) {
                for k in 0..m {
                    r[k] -= j[(k, i)] * u[i];
                }
            }
        }
        let jf = DMatrix::from_fn(m, free.len(), |k, c| j[(k, free[c])]);
        let uf = if free.is_empty() {
            DVector::zeros(0)
        } else {
            match jf.clone().pseudo_inverse(1e-13) {
                Ok(p) => p * &r,
                Err(_) => continue,
            }
        };
        let resid = if free.is_empty() {
            r.amax()
        } else {
            (&jf * &uf - &r).amax()
        };
        if resid > 1e-9 * scale {
            continue;
        }
        for (c, &i) in free.iter().enumerate() {
            u[i] = uf[c];
        }
        if (0..n).all(|i| u[i] >= lo[i] - 1e-9 * scale && u[i] <= hi[i] + 1e-9 * scale) {
            let norm = u.iter().map(|v| v * v).sum::<f64>().sqrt();
            best = Some(best.map_or(norm, |b: f64| b.min(norm)));
        }
    }
    best
}

/// KKT certificate of minimum norm: the smallest τ ≥ 0 such that some λ gives
/// |u_i − (Jᵀλ)_i| ≤ τ on free joints, u_i − (Jᵀλ)_i ≤ τ at upper bounds and (Jᵀλ)_i − u_i ≤ τ at
/// lower bounds (τ = 0 iff u satisfies the KKT conditions of min ½‖u‖² on the feasible set).
pub fn kkt_violation(j: &DMatrix<f64>, u: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    let (m, n) = j.shape();
    let scale = 1.0 + lo.iter().chain(hi).fold(0.0_f64, |a, v| a.max(v.abs()));
    // Rows: (coefficient sign on g_i, rhs) with g_i = (Jᵀ(λ⁺ − λ⁻))_i:  sign·g_i − τ ≤ sign·u_i.
    let mut rows: Vec<(usize, f64)> = Vec::new();
    for i in 0..n {
        let at_hi = (u[i] - hi[i]).abs() <= 1e-9 * scale;
        let at_lo = (u[i] - lo[i]).abs() <= 1e-9 * scale;
        match (at_lo, at_hi) {
            (true, true) => {}
            (false, true) => rows.push((i, -1.0)),
            (true, false) => rows.push((i, 1.0)),
            (false, false) => {
                rows.push((i, 1.0));
                rows.push((i, -1.0));
            }
        }
    }
    if rows.is_empty() {
        return 0.0;
    }
    let nr = rows.len();
    let k = 2 * m + 1 + nr;
    let mut a = DMatrix::zeros(nr, k);
    let mut b = DVector::zeros(nr);
    for (r, &(i, sign)) in rows.iter().enumerate() {
        for kk in 0..m {
            a[(r, kk)] = sign * j[(kk, i)];
            a[(r, m + kk)] = -sign * j[(kk, i)];
        }
        a[(r, 2 * m)] = -1.0;
        a[(r, 2 * m + 1 + r)] = 1.0;
        b[r] = sign * u[i];
    }
    let mut cost = vec![0.0; k];
    cost[2 * m] = 1.0;
    match simplex(&a, &b, &cost) {
        Lp::Optimal { value, .. } => value,
        _ => f64::INFINITY,
    }
}

/// Kinds of random problems.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// No drift, 0 inside every joint's bounds.
    Plain,
    /// Drift compensated by a joint command inside the bounds (s = 0 feasible).
    FeasibleDrift,
    /// Bounds that may exclude zero, locked joints, arbitrary drift: possibly infeasible.
    Shifted,
}

pub struct RandomProblem {
    pub kind: Kind,
    pub j: DMatrix<f64>,
    pub x: DVector<f64>,
    pub d: Option<DVector<f64>>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl RandomProblem {
    /// The problem as the library's [`Problem`].
    pub fn problem(&self) -> Problem {
        let bounds = Bounds::new(
            DVector::from_vec(self.lo.clone()),
            DVector::from_vec(self.hi.clone()),
        )
        .unwrap();
        let problem = Problem::new(self.j.clone(), self.x.clone(), bounds).unwrap();
        match &self.d {
            Some(d) => problem.with_drift(d.clone()).unwrap(),
            None => problem,
        }
    }

    pub fn drift(&self) -> DVector<f64> {
        self.d
            .clone()
            .unwrap_or_else(|| DVector::zeros(self.x.len()))
    }
}

/// A random problem with `m` rows and `n` joints; `J` has full row rank (σ_min/σ_max > 1e-4).
pub fn random_problem(rng: &mut ChaCha8Rng, m: usize, n: usize, kind: Kind) -> RandomProblem {
    let j = loop {
        let mut j = DMatrix::from_fn(m, n, |_, _| rng.gen_range(-1.0..1.0));
        if n > m && rng.gen_bool(0.15) {
            let c = rng.gen_range(0..n);
            j.column_mut(c).fill(0.0);
        }
        let sv = j.clone().svd(false, false).singular_values;
        if sv.min() > 1e-4 * sv.max() {
            break j;
        }
    };
    let mut lo = vec![0.0; n];
    let mut hi = vec![0.0; n];
    for i in 0..n {
        lo[i] = -rng.gen_range(0.2..2.0);
        hi[i] = rng.gen_range(0.2..2.0);
        if kind == Kind::Shifted {
            let roll: f64 = rng.r#gen();
            if roll < 0.2 {
                lo[i] = rng.gen_range(0.02..0.5);
                hi[i] = lo[i] + rng.gen_range(0.2..2.0);
            } else if roll < 0.4 {
                hi[i] = -rng.gen_range(0.02..0.5);
                lo[i] = hi[i] - rng.gen_range(0.2..2.0);
            } else if roll < 0.45 {
                lo[i] = rng.gen_range(-0.5..0.5);
                hi[i] = lo[i];
            }
        }
    }
    let dir = DVector::from_fn(n, |_, _| rng.gen_range(-1.0..1.0));
    let magnitude = 10f64.powf(rng.gen_range(-1.0..1.0));
    let x = &j * dir * magnitude;
    let d = match kind {
        Kind::Plain => None,
        Kind::FeasibleDrift => {
            let ud = DVector::from_fn(n, |i, _| rng.gen_range(lo[i]..=hi[i]) * 0.8);
            Some(-(&j * ud))
        }
        Kind::Shifted => {
            if rng.gen_bool(0.5) {
                let ud = DVector::from_fn(n, |_, _| rng.gen_range(-1.5..1.5));
                Some(-(&j * ud))
            } else {
                None
            }
        }
    };
    RandomProblem {
        kind,
        j,
        x,
        d,
        lo,
        hi,
    }
}
