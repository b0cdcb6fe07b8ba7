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

/// Whether a sum of squares `ss` is safely inside the normal range, so that `√ss` is the norm it
/// stands for (no overflow, no loss to underflow).
#[inline]
pub(crate) fn safe_sum_of_squares(ss: f64) -> bool {
    ss.is_finite() && ss > 1e-280
}

/// Euclidean norm. The plain sum of squares is used when it is safely inside the normal range;
/// otherwise the entries are scaled first, so tiny (1e-200) or huge entries neither underflow nor
/// overflow.
pub(crate) fn norm2(v: &[f64]) -> f64 {
    let ss: f64 = v.iter().map(|x| x * x).sum();
    if safe_sum_of_squares(ss) {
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

/// Norm of a column from its precomputed sum of squares `ss`: `√ss` when that is safely inside the
/// normal range (what [`norm2`] computes from the same entries), otherwise [`norm2`] of the entries.
#[inline]
fn column_norm(ss: f64, column: &[f64]) -> f64 {
    if safe_sum_of_squares(ss) {
        ss.sqrt()
    } else {
        norm2(column)
    }
}

/// Householder QR with column pivoting of the `p × q` matrix in `a` (leading dimension `ld`).
///
/// At step `k` the remaining column of largest norm is moved to position `k`; the factorization
/// stops, and that `k` is returned as the numerical rank, as soon as this largest norm is not above
/// `threshold` (or is zero). `tau` and `perm` need `q` entries.
///
/// The squared norms of the remaining columns are accumulated while each reflector is applied
/// (the same sums, in the same order, as recomputing them) and kept in the not yet used entries
/// `tau[k..q]`; only `tau[..rank]` is meaningful on return.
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
    for j in 0..q {
        let mut ss = 0.0;
        for x in &a[j * ld..j * ld + p] {
            ss += x * x;
        }
        tau[j] = ss;
    }
    let steps = p.min(q);
    for k in 0..steps {
        let mut best = k;
        let mut best_norm = -1.0;
        for j in k..q {
            let nrm = column_norm(tau[j], &a[j * ld + k..j * ld + p]);
            if nrm > best_norm {
                best_norm = nrm;
                best = j;
            }
        }
        if best_norm <= threshold || best_norm <= 0.0 {
            return k;
        }
        if best != k {
            let (head, tail) = a.split_at_mut(best * ld);
            head[k * ld..k * ld + p].swap_with_slice(&mut tail[..p]);
            perm.swap(k, best);
            tau.swap(k, best);
        }
        let (head, tail) = a.split_at_mut((k + 1) * ld);
        let pivot_column = &mut head[k * ld..k * ld + p];
        let x0 = pivot_column[k];
        let beta = if x0 >= 0.0 { -best_norm } else { best_norm };
        let denom = x0 - beta;
        let tk = (beta - x0) / beta;
        tau[k] = tk;
        let v = &mut pivot_column[k + 1..];
        for x in v.iter_mut() {
            *x /= denom;
        }
        pivot_column[k] = beta;
        let v = &pivot_column[k + 1..];
        for j in k + 1..q {
            let column = &mut tail[(j - k - 1) * ld..(j - k - 1) * ld + p];
            let (top, below) = column[k..].split_at_mut(1);
            let mut w = top[0];
            for (vi, ci) in v.iter().zip(below.iter()) {
                w += vi * ci;
            }
            w *= tk;
            top[0] -= w;
            let mut ss = 0.0;
            for (vi, ci) in v.iter().zip(below.iter_mut()) {
                *ci -= w * vi;
                ss += *ci * *ci;
            }
            tau[j] = ss;
        }
    }
    steps
}

/// Applies one stored reflector `H_k = I − τ v vᵀ` (rows `k..p`) to `y`.
fn reflect(a: &[f64], ld: usize, p: usize, k: usize, tau: f64, y: &mut [f64]) {
    let v = &a[k * ld + k + 1..k * ld + p];
    let Some((yk, rest)) = y[k..p].split_first_mut() else {
        return;
    };
    let mut w = *yk;
    for (vi, yi) in v.iter().zip(rest.iter()) {
        w += vi * yi;
    }
    w *= tau;
    *yk -= w;
    for (vi, yi) in v.iter().zip(rest.iter_mut()) {
        *yi -= w * vi;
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
        let column = &a[k * ld..k * ld + k + 1];
        for (aik, zi) in column.iter().zip(&z[..k]) {
            acc -= aik * zi;
        }
        z[k] = acc / column[k];
    }
    for zi in z.iter_mut().take(p).skip(q) {
        *zi = 0.0;
    }
    apply_q(a, ld, p, q, tau, &mut z[..p]);
}

/// [`solve_min_norm`] for two right-hand sides at once: `z1` solves `Aᵀ z1 = y1`, `z2` solves
/// `Aᵀ z2 = y2`. Each reflector is applied to both vectors in one pass; every entry is computed by
/// the same operations, in the same order, as two separate calls, so the results are identical.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_min_norm_pair(
    a: &[f64],
    ld: usize,
    p: usize,
    q: usize,
    tau: &[f64],
    perm: &[usize],
    y1: &[f64],
    y2: &[f64],
    z1: &mut [f64],
    z2: &mut [f64],
) {
    for k in 0..q {
        let (mut acc1, mut acc2) = (y1[perm[k]], y2[perm[k]]);
        let column = &a[k * ld..k * ld + k + 1];
        for ((aik, zi1), zi2) in column.iter().zip(&z1[..k]).zip(&z2[..k]) {
            acc1 -= aik * zi1;
            acc2 -= aik * zi2;
        }
        z1[k] = acc1 / column[k];
        z2[k] = acc2 / column[k];
    }
    for zi in z1.iter_mut().take(p).skip(q) {
        *zi = 0.0;
    }
    for zi in z2.iter_mut().take(p).skip(q) {
        *zi = 0.0;
    }
    for k in (0..q).rev() {
        let v = &a[k * ld + k + 1..k * ld + p];
        let (Some((yk1, rest1)), Some((yk2, rest2))) =
            (z1[k..p].split_first_mut(), z2[k..p].split_first_mut())
        else {
            return;
        };
        let (mut w1, mut w2) = (*yk1, *yk2);
        for ((vi, yi1), yi2) in v.iter().zip(rest1.iter()).zip(rest2.iter()) {
            w1 += vi * yi1;
            w2 += vi * yi2;
        }
        w1 *= tau[k];
        w2 *= tau[k];
        *yk1 -= w1;
        *yk2 -= w2;
        for ((vi, yi1), yi2) in v.iter().zip(rest1.iter_mut()).zip(rest2.iter_mut()) {
            *yi1 -= w1 * vi;
            *yi2 -= w2 * vi;
        }
    }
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

    /// The paired solve against two single solves, bit for bit, on random tall factorizations.
    #[test]
    fn paired_min_norm_solve_equals_two_single_solves() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..3000 {
            let q = rng.gen_range(1..=6);
            let p = rng.gen_range(q..=q + 4);
            let ld = p + rng.gen_range(0..3);
            let mut a: Vec<f64> = (0..ld * q).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let (mut tau, mut perm) = (vec![0.0; q], vec![0; q]);
            assert_eq!(qr_pivoted(&mut a, ld, p, q, &mut tau, &mut perm, 1e-12), q);
            let y1: Vec<f64> = (0..q).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let y2: Vec<f64> = (0..q).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let (mut s1, mut s2) = (vec![0.0; p], vec![0.0; p]);
            solve_min_norm(&a, ld, p, q, &tau, &perm, &y1, &mut s1);
            solve_min_norm(&a, ld, p, q, &tau, &perm, &y2, &mut s2);
            let (mut z1, mut z2) = (vec![7.0; p], vec![-7.0; p]);
            solve_min_norm_pair(&a, ld, p, q, &tau, &perm, &y1, &y2, &mut z1, &mut z2);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&z1), bits(&s1));
            assert_eq!(bits(&z2), bits(&s2));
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
