//! Small dense linear algebra on column-major slices, free of heap allocation: Householder QR with
//! column pivoting (rank revealing) and the minimum-norm / least-squares solves built on it.
//!
//! Matrices are stored column-major with a leading dimension `ld`: entry `(i, j)` of a `p × q`
//! matrix lives at `a[i + j * ld]` (`ld ≥ p`). The factorization `A Π = Q R` overwrites `A`: `R` in
//! the upper triangle, the Householder vectors (unit first entry implied) below it, their scalars
//! in `tau`, and `perm[k]` is the original column at position `k`.
//!
//! The pseudoinverse is never formed and never damped: for a wide matrix `M = Aᵀ` of full row rank,
//! `M⁺ y = Q₁ R₁⁻ᵀ Πᵀ y` (a forward substitution and the reflectors), which is backward stable; the
//! rank decision is the pivoting threshold, a relative tolerance chosen by the caller.

/// Euclidean norm. The plain sum of squares is used when it is safely inside the normal range;
/// otherwise the entries are scaled first, so tiny (1e-200) or huge entries neither underflow nor
/// overflow.
pub(crate) fn norm2(v: &[f64]) -> f64 {
    let ss: f64 = v.iter().map(|x| x * x).sum();
    if ss.is_finite() && ss > 1e-280 {
        return ss.sqrt();
    }
    if ss == 0.0 && v.iter().all(|x| *x == 0.0) {
        return 0.0;
    }
    let scale = v.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let sum: f64 = v.iter().map(|x| (x / scale) * (x / scale)).sum();
    scale * sum.sqrt()
}

/// Largest absolute entry (0 for an empty slice).
pub(crate) fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()))
}

/// Householder QR with column pivoting of the `p × q` matrix in `a` (leading dimension `ld`).
///
/// At step `k` the remaining column of largest norm is moved to position `k`; the factorization
/// stops, and that `k` is returned as the numerical rank, as soon as this largest norm is not above
/// `threshold` (or is zero). `tau` and `perm` need `q` entries.
pub(crate) fn qr_pivoted(
    a: &mut [f64],
    ld: usize,
    p: usize,
    q: usize,
    tau: &mut [f64],
    perm: &mut [usize],
    threshold: f64,
) -> usize {
    for (k, slot) in perm.iter_mut().enumerate().take(q) {
        *slot = k;
    }
    let steps = p.min(q);
    for k in 0..steps {
        let mut best = k;
        let mut best_norm = -1.0;
        for j in k..q {
            let nrm = norm2(&a[j * ld + k..j * ld + p]);
            if nrm > best_norm {
                best_norm = nrm;
                best = j;
            }
        }
        if best_norm <= threshold || best_norm <= 0.0 {
            return k;
        }
        if best != k {
            for i in 0..p {
                a.swap(k * ld + i, best * ld + i);
            }
            perm.swap(k, best);
        }
        let x0 = a[k * ld + k];
        let beta = if x0 >= 0.0 { -best_norm } else { best_norm };
        let denom = x0 - beta;
        tau[k] = (beta - x0) / beta;
        for i in k + 1..p {
            a[k * ld + i] /= denom;
        }
        a[k * ld + k] = beta;
        for j in k + 1..q {
            let mut w = a[j * ld + k];
            for i in k + 1..p {
                w += a[k * ld + i] * a[j * ld + i];
            }
            w *= tau[k];
            a[j * ld + k] -= w;
            for i in k + 1..p {
                a[j * ld + i] -= w * a[k * ld + i];
            }
        }
    }
    steps
}

/// Applies one stored reflector `H_k = I − τ v vᵀ` (rows `k..p`) to `y`.
fn reflect(a: &[f64], ld: usize, p: usize, k: usize, tau: f64, y: &mut [f64]) {
    let mut w = y[k];
    for i in k + 1..p {
        w += a[k * ld + i] * y[i];
    }
    w *= tau;
    y[k] -= w;
    for i in k + 1..p {
        y[i] -= w * a[k * ld + i];
    }
}

/// `y ← Qᵀ y` for the first `rank` reflectors (`y` has `p` entries).
pub(crate) fn apply_qt(a: &[f64], ld: usize, p: usize, rank: usize, tau: &[f64], y: &mut [f64]) {
    for k in 0..rank {
        reflect(a, ld, p, k, tau[k], y);
    }
}

/// `y ← Q y` for the first `rank` reflectors (`y` has `p` entries).
pub(crate) fn apply_q(a: &[f64], ld: usize, p: usize, rank: usize, tau: &[f64], y: &mut [f64]) {
    for k in (0..rank).rev() {
        reflect(a, ld, p, k, tau[k], y);
    }
}

/// Minimum-norm solution `z` (`p` entries) of the wide system `Aᵀ z = y` (`q` equations), given the
/// factorization of the `p × q` matrix `A` with full column rank `q` (`rank == q`).
///
/// `Aᵀ = Π Rᵀ Qᵀ`, so with `w = Qᵀ z`: `R₁ᵀ w₁ = Πᵀ y` (forward substitution), `w₂ = 0`, `z = Q w`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_min_norm(
    a: &[f64],
    ld: usize,
    p: usize,
    q: usize,
    tau: &[f64],
    perm: &[usize],
    y: &[f64],
    z: &mut [f64],
) {
    for k in 0..q {
        let mut acc = y[perm[k]];
        for i in 0..k {
            acc -= a[k * ld + i] * z[i];
        }
        z[k] = acc / a[k * ld + k];
    }
    for zi in z.iter_mut().take(p).skip(q) {
        *zi = 0.0;
    }
    apply_q(a, ld, p, q, tau, &mut z[..p]);
}

/// Least-squares solution `x` (`q` entries) of the tall system `A x = z` (`p` equations) for the
/// factorization of `A` with full column rank `q`; `z` is overwritten by `Qᵀ z`.
///
/// `R₁ (Πᵀ x) = (Qᵀ z)₁` by back substitution.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_least_squares(
    a: &[f64],
    ld: usize,
    p: usize,
    q: usize,
    tau: &[f64],
    perm: &[usize],
    z: &mut [f64],
    x: &mut [f64],
) {
    apply_qt(a, ld, p, q, tau, &mut z[..p]);
    for k in (0..q).rev() {
        let mut acc = z[k];
        for j in k + 1..q {
            acc -= a[j * ld + k] * z[j];
        }
        z[k] = acc / a[k * ld + k];
    }
    for k in 0..q {
        x[perm[k]] = z[k];
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn min_norm_solution_of_a_wide_system_matches_the_normal_equations() {
        // M = [[1, 2, 0], [0, 1, 1]] (2 × 3); A = Mᵀ stored 3 × 2 column-major.
        let mut a = [1.0, 2.0, 0.0, 0.0, 1.0, 1.0];
        let mut tau = [0.0; 2];
        let mut perm = [0; 2];
        let rank = qr_pivoted(&mut a, 3, 3, 2, &mut tau, &mut perm, 1e-12);
        assert_eq!(rank, 2);
        let y = [3.0, -1.0];
        let mut z = [0.0; 3];
        solve_min_norm(&a, 3, 3, 2, &tau, &perm, &y, &mut z);
        // Closed form: z = Mᵀ (M Mᵀ)⁻¹ y with M Mᵀ = [[5, 2], [2, 2]], inverse [[2, −2], [−2, 5]]/6.
        let (y0, y1) = (y[0], y[1]);
        let w = [(2.0 * y0 - 2.0 * y1) / 6.0, (-2.0 * y0 + 5.0 * y1) / 6.0];
        let expected = [w[0], 2.0 * w[0] + w[1], w[1]];
        for (zi, ei) in z.iter().zip(expected) {
            assert!((zi - ei).abs() < 1e-14, "{zi} vs {ei}");
        }
    }

    #[test]
    fn rank_is_revealed_for_dependent_columns() {
        // Columns (1, 2, 3) and (2, 4, 6) are dependent.
        let mut a = [1.0, 2.0, 3.0, 2.0, 4.0, 6.0];
        let mut tau = [0.0; 2];
        let mut perm = [0; 2];
        let rank = qr_pivoted(&mut a, 3, 3, 2, &mut tau, &mut perm, 1e-10 * 56f64.sqrt());
        assert_eq!(rank, 1);
    }

    #[test]
    fn scaled_norm_handles_tiny_entries() {
        let v = [3e-200, 4e-200];
        assert!((norm2(&v) - 5e-200).abs() < 1e-214);
    }
}
