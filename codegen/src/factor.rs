//! Symbolic factorization of the joint-space inertia matrix, `M = Lᵀ D L` (`L` unit lower
//! triangular, `D` diagonal), eliminating from the last coordinate to the first, and the solves
//! and the inverse built on it.
//!
//! Eliminating in reverse order is Featherstone's `LTDL`: on a kinematic tree it creates no
//! fill-in (row `k` of `L` is nonzero only at the ancestors of `k`), and for an elastic model,
//! whose motor coordinates come last with a diagonal motor block, it takes the motors first so
//! the link block only receives their Schur complement. Zeros of `M` are skipped structurally:
//! an entry that folds to the constant zero never costs an operation. Every intermediate is a
//! shared temporary ([`Arena::share`]), so the straight-line program has the cost of the numeric
//! factorization on the model's sparsity pattern, never of an expanded closed form.

use crate::expr::{Arena, Id};

/// `M = Lᵀ D L` of a symmetric matrix given by expressions.
#[derive(Debug, Clone)]
pub struct Ltdl {
    /// `l[k][i]` for `i < k`: the strictly lower part of `L` (row `k` has `k` entries).
    pub l: Vec<Vec<Id>>,
    /// The pivots `D_k` (all positive exactly when `M` is positive definite).
    pub pivots: Vec<Id>,
    /// `1 / D_k`.
    pub recips: Vec<Id>,
}

/// Factors the symmetric matrix `m` (only its lower triangle is read).
pub fn ltdl(a: &mut Arena, m: &[Vec<Id>]) -> Ltdl {
    let n = m.len();
    let mut h: Vec<Vec<Id>> = (0..n).map(|i| m[i][..=i].to_vec()).collect();
    let mut recips = vec![a.zero(); n];
    for k in (0..n).rev() {
        let r = reciprocal(a, h[k][k]);
        recips[k] = r;
        for i in (0..k).rev() {
            if a.is_zero(h[k][i]) {
                continue;
            }
            let alpha = a.mul2(h[k][i], r);
            let alpha = a.share(alpha);
            for j in 0..=i {
                if a.is_zero(h[k][j]) {
                    continue;
                }
                let p = a.mul2(alpha, h[k][j]);
                let v = a.sub(h[i][j], p);
                h[i][j] = a.share(v);
            }
            h[k][i] = alpha;
        }
    }
    let pivots = (0..n).map(|k| h[k][k]).collect();
    let l = (0..n).map(|k| h[k][..k].to_vec()).collect();
    Ltdl { l, pivots, recips }
}

/// `1/x` as a shared temporary; a pivot that folds to the constant zero (a structurally singular
/// matrix) gives `1/0`, which evaluates to infinity, so every result that depends on it is
/// non-finite instead of silently wrong.
fn reciprocal(a: &mut Arena, x: Id) -> Id {
    match a.recip(x) {
        Some(r) => a.share(r),
        None => a.recip_of_zero(),
    }
}

impl Ltdl {
    /// Dimension.
    pub fn len(&self) -> usize {
        self.pivots.len()
    }
    /// True for a 0 × 0 matrix.
    pub fn is_empty(&self) -> bool {
        self.pivots.is_empty()
    }

    /// `x = M⁻¹ b`: `Lᵀ u = b` (last row first), `w = D⁻¹ u`, `L x = w` (first row first).
    pub fn solve(&self, a: &mut Arena, b: &[Id]) -> Vec<Id> {
        let n = self.len();
        let mut u = b.to_vec();
        for i in (0..n).rev() {
            let mut terms = vec![u[i]];
            for k in i + 1..n {
                let lk = self.l[k][i];
                if a.is_zero(lk) || a.is_zero(u[k]) {
                    continue;
                }
                let p = a.mul2(lk, u[k]);
                terms.push(a.neg(p));
            }
            let s = a.add(terms);
            u[i] = a.share(s);
        }
        let mut x: Vec<Id> = (0..n)
            .map(|i| {
                let w = a.mul2(u[i], self.recips[i]);
                a.share(w)
            })
            .collect();
        for i in 0..n {
            let mut terms = vec![x[i]];
            for j in 0..i {
                let lij = self.l[i][j];
                if a.is_zero(lij) || a.is_zero(x[j]) {
                    continue;
                }
                let p = a.mul2(lij, x[j]);
                terms.push(a.neg(p));
            }
            let s = a.add(terms);
            x[i] = a.share(s);
        }
        x
    }

    /// `M⁻¹ = W D⁻¹ Wᵀ` with `W = L⁻¹` (unit lower triangular), row-major and symmetric by
    /// construction (each entry below the diagonal is computed once and mirrored).
    pub fn inverse(&self, a: &mut Arena) -> Vec<Vec<Id>> {
        let n = self.len();
        let zero = a.zero();
        let one = a.one();
        // W = L⁻¹: W_ii = 1, W_ij = −Σ_{j ≤ k < i} L_ik W_kj
        let mut w = vec![vec![zero; n]; n];
        for i in 0..n {
            w[i][i] = one;
            for j in (0..i).rev() {
                let mut terms = Vec::new();
                for k in j..i {
                    let lik = self.l[i][k];
                    if a.is_zero(lik) || a.is_zero(w[k][j]) {
                        continue;
                    }
                    let p = a.mul2(lik, w[k][j]);
                    terms.push(a.neg(p));
                }
                let s = a.add(terms);
                w[i][j] = a.share(s);
            }
        }
        // (W D⁻¹ Wᵀ)_ij = Σ_{k ≤ min(i, j)} W_ik W_jk / D_k; W_ik / D_k shared per (i, k)
        let mut scaled = vec![vec![zero; n]; n];
        for i in 0..n {
            for k in 0..=i {
                if !a.is_zero(w[i][k]) {
                    let p = a.mul2(w[i][k], self.recips[k]);
                    scaled[i][k] = a.share(p);
                }
            }
        }
        let mut inv = vec![vec![zero; n]; n];
        for i in 0..n {
            for j in 0..=i {
                let mut terms = Vec::new();
                for k in 0..=j {
                    if a.is_zero(scaled[i][k]) || a.is_zero(w[j][k]) {
                        continue;
                    }
                    terms.push(a.mul2(scaled[i][k], w[j][k]));
                }
                let s = a.add(terms);
                inv[i][j] = s;
                inv[j][i] = s;
            }
        }
        inv
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{Number, Var, eval::Program};

    /// A random symmetric positive-definite matrix with a zero pattern, as expressions in
    /// variables (so nothing folds) or constants where the pattern has zeros.
    fn matrix(a: &mut Arena, n: usize, zeros: &[(usize, usize)]) -> (Vec<Vec<Id>>, Vec<f64>) {
        // values: B Bᵀ + n I with the zero pattern imposed afterwards on a diagonally dominant
        // matrix (still positive definite)
        let mut vals = vec![vec![0.0; n]; n];
        let mut s = 0.37_f64;
        for i in 0..n {
            for j in 0..=i {
                s = (s * 97.31 + 0.123).fract();
                let v = if i == j { n as f64 + s } else { s - 0.5 };
                vals[i][j] = v;
                vals[j][i] = v;
            }
        }
        for &(i, j) in zeros {
            vals[i][j] = 0.0;
            vals[j][i] = 0.0;
        }
        let mut env = Vec::new();
        let mut m = vec![vec![a.zero(); n]; n];
        for i in 0..n {
            for j in 0..=i {
                let e = if vals[i][j] == 0.0 {
                    a.zero()
                } else {
                    env.push(vals[i][j]);
                    a.var(Var::Input(env.len() as u32 - 1))
                };
                m[i][j] = e;
                m[j][i] = e;
            }
        }
        (m, env)
    }

    fn eval(a: &Arena, outs: &[Id], env: &[f64]) -> Vec<f64> {
        Program::new(a, outs).eval(&|v| match v {
            Var::Input(i) => env[i as usize],
            _ => f64::NAN,
        })
    }

    #[test]
    fn solve_and_inverse_agree_with_the_matrix() {
        for (n, zeros) in [
            (1, vec![]),
            (3, vec![]),
            (5, vec![(4, 0), (3, 1), (2, 0)]),
            (6, vec![(5, 0), (5, 1), (5, 2), (4, 0)]),
        ] {
            let mut a = Arena::new();
            let (m, env) = matrix(&mut a, n, &zeros);
            let f = ltdl(&mut a, &m);
            let b: Vec<Id> = (0..n)
                .map(|i| a.num(Number::ratio(i as i128 + 1, 3)))
                .collect();
            let x = f.solve(&mut a, &b);
            let inv = f.inverse(&mut a);
            let mv = eval(&a, &m.concat(), &env);
            let xv = eval(&a, &x, &env);
            let iv = eval(&a, &inv.concat(), &env);
            let pv = eval(&a, &f.pivots, &env);
            assert!(pv.iter().all(|&d| d > 0.0), "pivots {pv:?}");
            for i in 0..n {
                // M x = b
                let r: f64 = (0..n).map(|j| mv[i * n + j] * xv[j]).sum();
                assert!(
                    (r - (i as f64 + 1.0) / 3.0).abs() < 1e-12,
                    "n {n} row {i}: {r}"
                );
                // M M⁻¹ = I
                for j in 0..n {
                    let e: f64 = (0..n).map(|k| mv[i * n + k] * iv[k * n + j]).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((e - want).abs() < 1e-12, "n {n} ({i}, {j}): {e}");
                }
            }
        }
    }

    #[test]
    fn a_tree_pattern_creates_no_fill_in() {
        // coordinates 1 and 2 both children of 0 (M_12 = 0): eliminating from the last keeps
        // L_21 zero
        let mut a = Arena::new();
        let (m, _) = matrix(&mut a, 3, &[(2, 1)]);
        let f = ltdl(&mut a, &m);
        assert!(a.is_zero(f.l[2][1]));
    }

    #[test]
    fn an_indefinite_matrix_has_a_non_positive_pivot() {
        let mut a = Arena::new();
        let x = a.var(Var::Input(0));
        let y = a.var(Var::Input(1));
        let m = vec![vec![x, y], vec![y, x]];
        let f = ltdl(&mut a, &m);
        let pv = eval(&a, &f.pivots, &[1.0, 2.0]);
        assert!(pv.iter().any(|&d| d <= 0.0), "pivots {pv:?}");
    }
}
