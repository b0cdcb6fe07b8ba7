//! Numerical rank of stacked regressors: columns whose norm is negligible (below
//! `column_zero_tol` times the largest column norm, i.e. round-off) are dropped, the others are
//! scaled to unit norm, and the singular values above `rtol` times the largest are counted.

use nalgebra::DMatrix;

/// Result of [`numerical_rank`].
#[derive(Debug, Clone, PartialEq)]
pub struct RankReport {
    /// Number of singular values above `rtol · σ_max`.
    pub rank: usize,
    /// Indices of the columns kept (non-negligible norm).
    pub kept_columns: Vec<usize>,
    /// Singular values of the normalized matrix divided by the largest, descending.
    pub singular_values: Vec<f64>,
}

impl RankReport {
    /// Smallest counted relative singular value (1 if rank is 0).
    pub fn smallest_counted(&self) -> f64 {
        self.rank
            .checked_sub(1)
            .map_or(1.0, |i| self.singular_values[i])
    }
    /// Largest relative singular value not counted (0 if none).
    pub fn largest_dropped(&self) -> f64 {
        self.singular_values.get(self.rank).copied().unwrap_or(0.0)
    }
}

/// Rows of all blocks stacked (all with the same number of columns).
pub fn stack(blocks: &[DMatrix<f64>]) -> DMatrix<f64> {
    let cols = blocks.first().map_or(0, |b| b.ncols());
    let rows: usize = blocks.iter().map(|b| b.nrows()).sum();
    let mut out = DMatrix::zeros(rows, cols);
    let mut r = 0;
    for b in blocks {
        assert_eq!(b.ncols(), cols);
        out.view_mut((r, 0), (b.nrows(), cols)).copy_from(b);
        r += b.nrows();
    }
    out
}

/// The numerical rank of `a` (see the module documentation).
pub fn numerical_rank(a: &DMatrix<f64>, column_zero_tol: f64, rtol: f64) -> RankReport {
    let norms: Vec<f64> = a.column_iter().map(|c| c.norm()).collect();
    let max = norms.iter().copied().fold(0.0, f64::max);
    let kept_columns: Vec<usize> = (0..a.ncols())
        .filter(|&c| max > 0.0 && norms[c] > column_zero_tol * max)
        .collect();
    if kept_columns.is_empty() {
        return RankReport {
            rank: 0,
            kept_columns,
            singular_values: Vec::new(),
        };
    }
    let mut b = DMatrix::zeros(a.nrows(), kept_columns.len());
    for (k, &c) in kept_columns.iter().enumerate() {
        b.set_column(k, &(a.column(c) / norms[c]));
    }
    let mut sv: Vec<f64> = b.singular_values().iter().copied().collect();
    sv.sort_by(|x, y| y.total_cmp(x));
    let top = sv[0];
    let singular_values: Vec<f64> = sv.iter().map(|s| s / top).collect();
    let rank = singular_values.iter().filter(|&&s| s > rtol).count();
    RankReport {
        rank,
        kept_columns,
        singular_values,
    }
}
