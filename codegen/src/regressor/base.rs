//! Base (minimal) parameters by numerical rank, with exact reconstruction.
//!
//! The regressor columns of the grouped parameters are evaluated at random states (and random
//! values of any symbolic geometry), stacked, normalized, and swept in a fixed preference order
//! with twice-orthogonalized Gram–Schmidt: a column whose residual is below `RANK_TOL` of its norm
//! depends on the columns kept before it. Its dependency coefficients `β` are solved from the same
//! factorization, snapped to small-denominator rationals when they are within 1e-9 of one, and
//! checked on a second, independent sample (a different geometry draw): the base coefficient of a
//! kept column `b` is `a_b = G_b + Σ_d β_bd G_d`.

use crate::expr::Number;

/// Relative residual below which a column counts as dependent.
pub const RANK_TOL: f64 = 1e-8;
/// Relative norm below which a column counts as zero.
pub const ZERO_TOL: f64 = 1e-10;

/// A deterministic SplitMix64 generator (no dependency, same stream on every platform).
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The outcome of the rank analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct Basis {
    /// Kept (base) columns, in preference order.
    pub kept: Vec<usize>,
    /// For each kept column, the dependent columns it absorbs with their coefficients.
    pub absorbs: Vec<Vec<(usize, Number)>>,
    /// Columns that are identically zero (their parameter has no effect).
    pub zero: Vec<usize>,
    /// The smallest relative residual among kept columns and the largest among dependent ones
    /// (a wide gap means a clear-cut rank decision).
    pub gap: (f64, f64),
    /// Kept columns that are *nearly* dependent (relative residual below [`NEAR_TOL`]), with their
    /// residual: typically rounded angles in a URDF (`1.5708` for π/2). They are kept so that the
    /// model stays exact; a tolerance-based rank (as Pinocchio's at 1e-4) would not count them.
    pub near: Vec<(usize, f64)>,
}

/// Relative residual below which a kept column is reported as nearly dependent.
pub const NEAR_TOL: f64 = 1e-4;

/// Why no basis could be established.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BasisError {
    /// The dependency coefficients differ between two geometry samples.
    #[error(
        "the dependency of grouped parameter `{dependent}` on the base parameters changes with the symbolic geometry (coefficient {a} in one sample, {b} in another); make the geometric parameters it involves numeric"
    )]
    GeometryDependent {
        /// Name of the dependent parameter.
        dependent: String,
        /// Coefficient in the first sample.
        a: f64,
        /// Coefficient in the second sample.
        b: f64,
    },
}

/// Stacked samples: `rows[r][k]` is column `k` at row `r`.
pub type Stack = Vec<Vec<f64>>;

/// Finds the basis from two independent stacks of the same columns (`order` gives the preference
/// order of column indices; `names` label errors).
pub fn find_basis(
    first: &Stack,
    second: &Stack,
    order: &[usize],
    names: &[String],
) -> Result<Basis, BasisError> {
    // the two stacks on two threads (each analysis is deterministic, so the result is the same)
    let (b1, b2) = crate::parallel::both(
        || analyze(first, order, names),
        || analyze(second, order, names),
    );
    let (b1, b2) = (b1?, b2?);
    // the structure must agree; then the coefficients.
    let mut absorbs = Vec::with_capacity(b1.kept.len());
    for (i, deps) in b1.absorbs.iter().enumerate() {
        let mut out = Vec::with_capacity(deps.len());
        for &(d, c1) in deps {
            let c2 = b2
                .absorbs
                .get(i)
                .and_then(|v| v.iter().find(|x| x.0 == d))
                .map_or(0.0, |x| x.1);
            if (c1 - c2).abs() > 1e-7 * (1.0 + c1.abs()) || b1.kept != b2.kept {
                return Err(BasisError::GeometryDependent {
                    dependent: names[d].clone(),
                    a: c1,
                    b: c2,
                });
            }
            if c1.abs() > 1e-12 {
                out.push((d, snap(0.5 * (c1 + c2))));
            }
        }
        absorbs.push(out);
    }
    Ok(Basis {
        kept: b1.kept,
        absorbs,
        zero: b1.zero,
        gap: b1.gap,
        near: b1.near,
    })
}

fn snap(x: f64) -> Number {
    for den in 1..=12i128 {
        let v = x * den as f64;
        let r = v.round();
        if (v - r).abs() < 1e-9 * v.abs().max(1.0) {
            return Number::ratio(r as i128, den);
        }
    }
    Number::Float(x)
}

struct Raw {
    kept: Vec<usize>,
    absorbs: Vec<Vec<(usize, f64)>>,
    zero: Vec<usize>,
    gap: (f64, f64),
    near: Vec<(usize, f64)>,
}

/// `a · b` with four partial sums (so that the loop vectorizes; the order of the additions is
/// fixed, so the result is the same on every machine).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

fn analyze(stack: &Stack, order: &[usize], names: &[String]) -> Result<Raw, BasisError> {
    // column-major copy: the sweep reads whole columns
    let columns: Vec<Vec<f64>> = (0..names.len())
        .map(|k| stack.iter().map(|row| row[k]).collect())
        .collect();
    let col = |k: usize| -> &[f64] { &columns[k] };
    let norm = |v: &[f64]| dot(v, v).sqrt();
    let norms: Vec<f64> = (0..names.len()).map(|k| norm(col(k))).collect();
    let max = norms.iter().cloned().fold(0.0, f64::max);
    let mut q: Vec<Vec<f64>> = Vec::new(); // orthonormal basis of kept (normalized) columns
    let mut r: Vec<Vec<f64>> = Vec::new(); // r[i][j]: coefficient of q_i in kept column j (normalized)
    let mut kept = Vec::new();
    let mut dependent: Vec<(usize, Vec<f64>)> = Vec::new();
    let mut zero = Vec::new();
    let (mut min_kept, mut max_dep) = (f64::INFINITY, 0.0f64);
    let mut near = Vec::new();
    for &k in order {
        if norms[k] <= ZERO_TOL * max || max == 0.0 {
            zero.push(k);
            continue;
        }
        let mut v: Vec<f64> = col(k).iter().map(|x| x / norms[k]).collect();
        let mut coefs = vec![0.0; q.len()];
        for _ in 0..2 {
            for (i, qi) in q.iter().enumerate() {
                let d = dot(qi, &v);
                coefs[i] += d;
                for (x, y) in v.iter_mut().zip(qi) {
                    *x -= d * y;
                }
            }
        }
        let res = norm(&v);
        if res > RANK_TOL {
            if res < NEAR_TOL {
                near.push((k, res));
            }
            min_kept = min_kept.min(res);
            for (i, c) in coefs.iter().enumerate() {
                r[i].push(*c);
            }
            let mut row = vec![0.0; kept.len()];
            row.push(res);
            r.push(row);
            // pad earlier rows
            let width = kept.len() + 1;
            for ri in r.iter_mut() {
                ri.resize(width, 0.0);
            }
            q.push(v.iter().map(|x| x / res).collect());
            kept.push(k);
        } else {
            max_dep = max_dep.max(res);
            dependent.push((k, coefs));
        }
    }
    // β for dependents: kept_normalized · β_n = dep_normalized  →  R β_n = coefs
    let p = kept.len();
    let mut absorbs: Vec<Vec<(usize, f64)>> = vec![Vec::new(); p];
    for (d, coefs) in dependent {
        let mut beta = vec![0.0; p];
        for i in (0..p).rev() {
            let mut s = coefs.get(i).copied().unwrap_or(0.0);
            for j in i + 1..p {
                s -= r[i][j] * beta[j];
            }
            beta[i] = s / r[i][i];
        }
        for (i, b) in beta.iter().enumerate() {
            let scaled = b * norms[d] / norms[kept[i]];
            if scaled.abs() > 1e-11 {
                absorbs[i].push((d, scaled));
            }
        }
    }
    Ok(Raw {
        kept,
        absorbs,
        zero,
        gap: (min_kept, max_dep),
        near,
    })
}
