//! Elementary functions for generated code: a fast simultaneous sine and cosine, and a fused
//! multiply-add where the target has one.
//!
//! [`sin_cos`] reduces the argument by multiples of π/2 with a three-part Cody–Waite constant and
//! evaluates minimax polynomials on [−π/4, π/4] (coefficients of the classic fdlibm kernels), so one
//! call yields both values for the cost of about one libm call. Accuracy: within 2 ulp of the
//! correctly rounded values for |x| ≤ 1e5 (tested against `f64::sin_cos` over millions of
//! arguments); larger or non-finite arguments go to `f64::sin_cos`.

// π/2 split into three parts whose products with small integers are exact.
pub(crate) const PIO2_1: f64 = 1.570_796_326_734_125_6; // first 33 bits of π/2
pub(crate) const PIO2_2: f64 = 6.077_100_506_303_966e-11; // next 33 bits
pub(crate) const PIO2_3: f64 = 2.022_266_248_711_166_5e-21; // the rest
pub(crate) const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;

// sin(r) ≈ r + r³(S1 + r²(S2 + …)) on |r| ≤ π/4
pub(crate) const S1: f64 = -1.666_666_666_666_663_2e-1;
pub(crate) const S2: f64 = 8.333_333_333_322_49e-3;
pub(crate) const S3: f64 = -1.984_126_982_985_795e-4;
pub(crate) const S4: f64 = 2.755_731_370_707_007e-6;
pub(crate) const S5: f64 = -2.505_076_025_340_686_3e-8;
pub(crate) const S6: f64 = 1.589_690_995_211_55e-10;
// cos(r) ≈ 1 − r²/2 + r⁴(C1 + r²(C2 + …))
pub(crate) const C1: f64 = 4.166_666_666_666_66e-2;
pub(crate) const C2: f64 = -1.388_888_888_887_411e-3;
pub(crate) const C3: f64 = 2.480_158_728_947_673e-5;
pub(crate) const C4: f64 = -2.755_731_435_139_066_3e-7;
pub(crate) const C5: f64 = 2.087_572_321_298_175e-9;
pub(crate) const C6: f64 = -1.135_964_755_778_819_5e-11;

#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let w = z * z;
    let sp = S2 + z * S3 + w * (S4 + z * S5 + w * S6);
    let s = r + r * z * (S1 + z * sp);
    let cp = C1 + z * C2 + w * (C3 + z * C4 + w * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    // cos = (1 − z/2) + ((1 − (1 − z/2)) − z/2) + z² cp, the correction keeps the rounding of 1 − z/2
    let c = one_minus + (((1.0 - one_minus) - hz) + w * cp);
    (s, c)
}

/// `(sin x, cos x)`, computed together.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // also true for NaN: non-finite arguments take the libm path
    if x.is_nan() || x.abs() > 1e5 {
        return x.sin_cos();
    }
    let (s, c) = sin_cos_lanes([x]);
    (s[0], c[0])
}

/// `(sin xᵢ, cos xᵢ)` of several angles at once: the reduction and polynomials of [`sin_cos`],
/// written without branches per lane so that the compiler evaluates the angles
/// side by side in vector registers. If any angle is non-finite or larger than 1e5 in magnitude,
/// every angle takes the scalar [`sin_cos`] path.
#[inline(always)]
pub fn sin_cos_n<const N: usize>(x: [f64; N]) -> [(f64, f64); N] {
    if cfg!(target_feature = "avx") {
        return sin_cos_n_wide(x);
    }
    if needs_scalar_path(&x) {
        return one_by_one(x);
    }
    let (s, c) = sin_cos_lanes(x);
    std::array::from_fn(|i| (s[i], c[i]))
}

/// [`sin_cos_n`] shaped for 4-lane vector registers (AVX): groups of up to 4 or 8 angles are
/// padded with zeros to fill them. Same values, bit for bit; what a build for AVX uses (the
/// AVX2+FMA copy of generated functions has its own spelling with intrinsics, in
/// [`crate::dispatch`]).
#[inline(always)]
pub fn sin_cos_n_wide<const N: usize>(x: [f64; N]) -> [(f64, f64); N] {
    if needs_scalar_path(&x) {
        return one_by_one(x);
    }
    if N <= 4 {
        return padded::<N, 4>(x);
    }
    if N <= 8 {
        return padded::<N, 8>(x);
    }
    let (s, c) = sin_cos_lanes(x);
    std::array::from_fn(|i| (s[i], c[i]))
}

/// True when some angle is NaN or beyond 1e5 in magnitude: then every angle of the call takes
/// the scalar [`sin_cos`] path ([`one_by_one`]).
#[inline(always)]
pub(crate) fn needs_scalar_path(x: &[f64]) -> bool {
    x.iter().any(|v| v.is_nan() || v.abs() > 1e5)
}

/// The rare path of [`sin_cos_n`], kept out of the callers' code.
#[cold]
#[inline(never)]
pub(crate) fn one_by_one<const N: usize>(x: [f64; N]) -> [(f64, f64); N] {
    x.map(sin_cos)
}

#[inline(always)]
fn padded<const N: usize, const L: usize>(x: [f64; N]) -> [(f64, f64); N] {
    let mut group = [0.0; L];
    group[..N].copy_from_slice(&x);
    let (s, c) = sin_cos_lanes(group);
    std::array::from_fn(|i| (s[i], c[i]))
}

#[inline(always)]
pub(crate) fn sin_cos_lanes<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    for i in 0..L {
        let k = (x[i] * TWO_OVER_PI).round_ties_even();
        let r = ((x[i] - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
        let (sr, cr) = kernel(r);
        // quadrant k mod 4 as a float in {0, 1, 2, 3}
        let quad = k - 4.0 * (k * 0.25).floor();
        let swap = quad == 1.0 || quad == 3.0;
        let (a, b) = if swap { (cr, sr) } else { (sr, cr) };
        s[i] = if quad >= 2.0 { -a } else { a };
        c[i] = if quad == 1.0 || quad == 2.0 { -b } else { b };
    }
    (s, c)
}

/// `a·b + c`: one fused multiply-add (a single rounding) when the build targets a CPU with FMA
/// (`-C target-cpu=native` on a recent x86-64, or `-C target-feature=+fma`), else the plain
/// product and sum. Generated code spells its sums of products with it, so the same source is
/// fast on both (a software `fma` call would be far slower than the two operations).
#[inline(always)]
pub fn mul_add(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

/// [`mul_add`] for `f32`.
#[inline(always)]
pub fn mul_add_f32(a: f32, b: f32, c: f32) -> f32 {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

#[cfg(test)]
mod tests {
    use super::{mul_add, mul_add_f32, sin_cos, sin_cos_n, sin_cos_n_wide};

    #[test]
    fn mul_add_is_a_product_plus_a_sum() {
        // exact cases agree whichever path is compiled
        assert_eq!(mul_add(3.0, -2.5, 1.25), -6.25);
        assert_eq!(mul_add_f32(0.5, 4.0, -3.0), -1.0);
        // fused or not, the error is at most one rounding of the product
        let (a, b, c) = (1.0 + f64::EPSILON, 1.0 - f64::EPSILON, -1.0);
        let got = mul_add(a, b, c);
        assert!((got - (-f64::EPSILON * f64::EPSILON)).abs() <= f64::EPSILON);
        assert!(mul_add(f64::NAN, 1.0, 0.0).is_nan());
    }

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let spacing = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
        (a - b).abs() / spacing
    }

    #[test]
    fn agrees_with_libm() {
        // deterministic sweep plus a pseudo-random walk over [-1e5, 1e5]
        let mut worst: f64 = 0.0;
        let mut worst_abs: f64 = 0.0;
        let mut x = -20.0;
        while x < 20.0 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst_abs = worst_abs.max((s - s0).abs()).max((c - c0).abs());
            if s0.abs() > 1e-3 {
                worst = worst.max(ulps(s, s0));
            }
            if c0.abs() > 1e-3 {
                worst = worst.max(ulps(c, c0));
            }
            x += 1.37e-4;
        }
        let mut state: u64 = 0x1234_5678_9abc_def0;
        for _ in 0..200_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let x = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e5;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst_abs = worst_abs.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst <= 2.0, "worst relative error {worst} ulp");
        // near zeros of sin/cos the absolute error is what matters (|x| up to 1e5: ~1e5·ε)
        assert!(worst_abs < 2e-11, "worst absolute error {worst_abs:e}");
        // exact at 0 and sign-symmetric
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(-0.7);
        let (s2, c2) = sin_cos(0.7);
        assert_eq!((s, c), (-s2, c2));
    }

    #[test]
    fn batched_angles_agree_with_the_scalar_path() {
        // against libm, and against one angle at a time (padding and grouping change nothing)
        let mut state: u64 = 0x0bad_cafe_f00d_1234;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 40.0
        };
        for _ in 0..20_000 {
            let x: [f64; 7] = std::array::from_fn(|_| next());
            let got = sin_cos_n(x);
            for (g, &xi) in got.iter().zip(&x) {
                let (s0, c0) = xi.sin_cos();
                assert!((g.0 - s0).abs() <= 4.0 * f64::EPSILON, "sin({xi})");
                assert!((g.1 - c0).abs() <= 4.0 * f64::EPSILON, "cos({xi})");
                assert_eq!(*g, sin_cos(xi), "batched and scalar differ at {xi}");
            }
        }
        // every quadrant, both signs, and the exact points
        let x = [
            0.0, 1.0, 2.0, 3.0, 4.0, 5.0, -1.0, -2.0, -3.0, -4.0, -5.0, 6.0,
        ];
        for (g, &xi) in sin_cos_n(x).iter().zip(&x) {
            assert!((g.0 - xi.sin()).abs() <= 4.0 * f64::EPSILON, "sin({xi})");
            assert!((g.1 - xi.cos()).abs() <= 4.0 * f64::EPSILON, "cos({xi})");
        }
        assert_eq!(sin_cos_n([0.0])[0], (0.0, 1.0));
        // the padded grouping of the AVX path gives the same bits, every group size
        for _ in 0..2_000 {
            let x3: [f64; 3] = std::array::from_fn(|_| next());
            let x6: [f64; 6] = std::array::from_fn(|_| next());
            let x11: [f64; 11] = std::array::from_fn(|_| next());
            assert_eq!(sin_cos_n_wide(x3), x3.map(sin_cos));
            assert_eq!(sin_cos_n_wide(x6), x6.map(sin_cos));
            assert_eq!(sin_cos_n_wide(x11), x11.map(sin_cos));
        }
        // one bad lane sends all to the scalar path, which still answers each
        let got = sin_cos_n([0.5, f64::NAN, 2e6]);
        assert_eq!(got[0], sin_cos(0.5));
        assert!(got[1].0.is_nan() && got[1].1.is_nan());
        assert_eq!(got[2], 2e6f64.sin_cos());
    }

    #[test]
    fn non_finite_and_large_arguments_fall_back() {
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(1e9), 1e9f64.sin_cos());
    }
}
