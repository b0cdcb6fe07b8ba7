//! Run-time choice between the two compiled copies of every generated function: a portable copy
//! for the build's target (plain `a * b + c` on the default x86-64 target) and, on x86-64, a
//! copy compiled for AVX2 and FMA, taken when the CPU has both.
//!
//! Generated code writes each function once, generic over its arithmetic [`Arith`], and calls
//! [`dispatch_in`] with the two instances (the [`PortableIn`] and [`FusedIn`] of the function's
//! own [`copies!`](crate::copies) module, so that each copy is compiled in a codegen unit of its
//! own: see [`Copies`]; [`dispatch`] with [`Portable`] and [`Fused`] is the same without the
//! modules). The fused instance runs
//! inside a function compiled with `#[target_feature(enable = "avx2,fma")]`, so its
//! `mul_add` ([`Arith::mul_add`]) is one FMA instruction and its sines and cosines are computed four lanes at
//! a time with AVX intrinsics (the operations of [`crate::math::sin_cos_n`] in the same order,
//! so the same values bit for bit). The CPU is queried once per process; a call then costs a
//! relaxed atomic load, a thread-local read and a call.
//!
//! The two paths round differently where a product and a sum are fused (one rounding instead of
//! two); every other operation is the same in both, bit for bit.
//!
//! The portable path can be forced: for a whole process with the environment variable
//! `ROBODYN_PORTABLE=1` (read at the first call), or for the calls one thread makes inside
//! [`with_portable_path`]. When the build itself targets AVX2 and FMA (`-C target-cpu=native` on
//! a recent CPU) there is only one copy, and both paths are that copy.
//!
//! This is the only module of the workspace that uses `unsafe`: the AVX intrinsics, and the calls
//! of the `#[target_feature]` method [`Copies::run_avx2_fma`], each after the run-time check that
//! makes it sound. The code that [`copies!`](crate::copies) expands to has no `unsafe`.
#![allow(unsafe_code)]

use std::cell::Cell;
use std::marker::PhantomData;
use std::sync::atomic::{AtomicU8, Ordering};

/// The arithmetic of one compiled copy of a generated function.
pub trait Arith {
    /// `a·b + c` as this path computes it.
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
    /// `a·b + c` in `f32`.
    fn mul_add_f32(a: f32, b: f32, c: f32) -> f32;
    /// [`crate::math::sin_cos_n`] shaped for this path's vector registers (same values).
    fn sin_cos_n<const N: usize>(x: [f64; N]) -> [(f64, f64); N];
    /// Runs `f`, one piece of a long generated body, as a function of its own compiled for this
    /// path (pass an `#[inline(always)]` closure, so that its body is compiled there). Long
    /// bodies are cut into such pieces because the compiler's time on one function grows faster
    /// than its length; the pieces pass their values on through one scratch array.
    fn piece<F: FnOnce()>(f: F);
}

/// The build target's arithmetic: [`crate::math::mul_add`] (fused only when the build targets
/// FMA), its pieces compiled in this crate's codegen unit.
pub type Portable = PortableIn<Here>;

/// Fused multiply-adds (one rounding); fast only inside the AVX2+FMA copy that [`dispatch`] runs.
/// Its pieces are compiled in this crate's codegen unit.
pub type Fused = FusedIn<Here>;

/// True when the fused copy is known to be runnable: the build targets AVX2 and FMA, or the CPU
/// check has run and found them. Unlike [`fused_available`] it never runs the check itself, so
/// inside the fused copy (entered only after the check) it is one load and compare with nothing
/// else behind it; where it is false, [`Fused`] takes the portable spelling of its functions.
#[inline(always)]
fn fused_known() -> bool {
    if !RUNTIME_CHOICE {
        return cfg!(all(target_feature = "avx2", target_feature = "fma"));
    }
    CHOICE.load(Ordering::Relaxed) == FUSED
}

/// [`crate::math::sin_cos_n`] written with AVX intrinsics: the same operations in the same order
/// on four lanes at a time, so the same values bit for bit. Spelled out rather than left to the
/// compiler's vectorizer, whose choices inside a `#[target_feature]` function of a build for
/// the default target (generic tuning) were measurably slower than in a build for AVX2.
#[cfg(target_arch = "x86_64")]
mod avx {
    use crate::math::{
        C1, C2, C3, C4, C5, C6, PIO2_1, PIO2_2, PIO2_3, S1, S2, S3, S4, S5, S6, TWO_OVER_PI,
    };
    use std::arch::x86_64::{
        __m256d, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_NLE_UQ, _MM_FROUND_NO_EXC, _MM_FROUND_TO_NEAREST_INT,
        _mm256_add_pd, _mm256_and_pd, _mm256_andnot_pd, _mm256_blendv_pd, _mm256_cmp_pd,
        _mm256_floor_pd, _mm256_loadu_pd, _mm256_movemask_pd, _mm256_mul_pd, _mm256_or_pd,
        _mm256_round_pd, _mm256_set1_pd, _mm256_sub_pd, _mm256_xor_pd,
    };

    /// `(sin xᵢ, cos xᵢ)` as [`crate::math::sin_cos_n`] computes them, with AVX instructions
    /// when `avx`, else with the portable lanes; both give the same values bit for bit. Both
    /// spellings write the same result array (returning the portable function's own array from
    /// a second branch made the fused copy of the UR5's gravity 4 ns slower).
    ///
    /// # Safety
    /// `avx` only where the CPU supports AVX.
    #[inline(always)]
    pub(super) unsafe fn sin_cos_n<const N: usize>(x: [f64; N], avx: bool) -> [(f64, f64); N] {
        let mut out = [(0.0, 0.0); N];
        let group = |g: usize| -> [f64; 4] {
            // groups of four lanes, the last one padded with zeros
            std::array::from_fn(|l| x.get(4 * g + l).copied().unwrap_or(0.0))
        };
        let mut put = |g: usize, sl: [f64; 4], cl: [f64; 4]| {
            for (l, o) in out.iter_mut().skip(4 * g).take(4).enumerate() {
                *o = (sl[l], cl[l]);
            }
        };
        // a NaN or an angle beyond 1e5 sends every angle through the scalar path, as in
        // `sin_cos_n`
        if avx {
            // SAFETY: AVX, by the caller's contract (`avx`)
            let bad = unsafe {
                let limit = _mm256_set1_pd(1e5);
                let abs_mask = _mm256_set1_pd(-0.0);
                let mut bad = 0;
                for g in 0..N.div_ceil(4) {
                    let a = _mm256_andnot_pd(abs_mask, _mm256_loadu_pd(group(g).as_ptr()));
                    bad |= _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NLE_UQ>(a, limit));
                }
                bad
            };
            if bad != 0 {
                return crate::math::one_by_one(x);
            }
            for g in 0..N.div_ceil(4) {
                // SAFETY: AVX, by the caller's contract (`avx`); the transmutes reinterpret
                // four lanes as four numbers
                unsafe {
                    let (sv, cv) = lanes4(_mm256_loadu_pd(group(g).as_ptr()));
                    put(
                        g,
                        std::mem::transmute::<__m256d, [f64; 4]>(sv),
                        std::mem::transmute::<__m256d, [f64; 4]>(cv),
                    );
                }
            }
        } else {
            if crate::math::needs_scalar_path(&x) {
                return crate::math::one_by_one(x);
            }
            for g in 0..N.div_ceil(4) {
                let (sl, cl) = crate::math::sin_cos_lanes(group(g));
                put(g, sl, cl);
            }
        }
        out
    }

    /// Four lanes of `sin_cos_lanes` (reduction, kernel, quadrant), operation for operation.
    #[inline(always)]
    unsafe fn lanes4(x: __m256d) -> (__m256d, __m256d) {
        // SAFETY: AVX, by the caller's contract
        unsafe {
            let k1 = |v: f64| _mm256_set1_pd(v);
            let mul = |a, b| _mm256_mul_pd(a, b);
            let add = |a, b| _mm256_add_pd(a, b);
            let sub = |a, b| _mm256_sub_pd(a, b);
            let k = _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(mul(
                x,
                k1(TWO_OVER_PI),
            ));
            let r = sub(
                sub(sub(x, mul(k, k1(PIO2_1))), mul(k, k1(PIO2_2))),
                mul(k, k1(PIO2_3)),
            );
            // kernel(r)
            let z = mul(r, r);
            let w = mul(z, z);
            let sp = add(
                add(k1(S2), mul(z, k1(S3))),
                mul(w, add(add(k1(S4), mul(z, k1(S5))), mul(w, k1(S6)))),
            );
            let sr = add(r, mul(mul(r, z), add(k1(S1), mul(z, sp))));
            let cp = add(
                add(k1(C1), mul(z, k1(C2))),
                mul(
                    w,
                    add(
                        add(k1(C3), mul(z, k1(C4))),
                        mul(w, add(k1(C5), mul(z, k1(C6)))),
                    ),
                ),
            );
            let hz = mul(k1(0.5), z);
            let one_minus = sub(k1(1.0), hz);
            let cr = add(one_minus, add(sub(sub(k1(1.0), one_minus), hz), mul(w, cp)));
            // quadrant k mod 4 in {0, 1, 2, 3}
            let quad = sub(k, mul(k1(4.0), _mm256_floor_pd(mul(k, k1(0.25)))));
            let is = |v: f64| _mm256_cmp_pd::<_CMP_EQ_OQ>(quad, k1(v));
            let (q1, q2, q3) = (is(1.0), is(2.0), is(3.0));
            let swap = _mm256_or_pd(q1, q3);
            let a = _mm256_blendv_pd(sr, cr, swap);
            let b = _mm256_blendv_pd(cr, sr, swap);
            let sign = k1(-0.0);
            let neg_s = _mm256_cmp_pd::<_CMP_GE_OQ>(quad, k1(2.0));
            let neg_c = _mm256_or_pd(q1, q2);
            (
                _mm256_xor_pd(a, _mm256_and_pd(neg_s, sign)),
                _mm256_xor_pd(b, _mm256_and_pd(neg_c, sign)),
            )
        }
    }
}

/// Which copy of a generated function a call takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    /// The copy compiled for the build target.
    Portable,
    /// The AVX2+FMA copy.
    Fused,
}

/// Both copies compiled, the choice made at run time (default x86-64 builds).
const RUNTIME_CHOICE: bool = cfg!(all(
    target_arch = "x86_64",
    not(all(target_feature = "avx2", target_feature = "fma"))
));

const UNKNOWN: u8 = 0;
const PORTABLE: u8 = 1;
const FUSED: u8 = 2;

/// The process-wide choice: unknown until the first call.
static CHOICE: AtomicU8 = AtomicU8::new(UNKNOWN);

thread_local! {
    /// True inside [`with_portable_path`] on this thread.
    static FORCED_PORTABLE: Cell<bool> = const { Cell::new(false) };
}

/// True when this process runs the AVX2+FMA copy (a CPU with both features and no
/// `ROBODYN_PORTABLE` in the environment), or when the build targets them.
#[inline]
pub fn fused_available() -> bool {
    if !RUNTIME_CHOICE {
        return cfg!(all(target_feature = "avx2", target_feature = "fma"));
    }
    match CHOICE.load(Ordering::Relaxed) {
        UNKNOWN => detect(),
        c => c == FUSED,
    }
}

#[cold]
fn detect() -> bool {
    let forced = std::env::var_os("ROBODYN_PORTABLE").is_some_and(|v| !v.is_empty() && v != "0");
    let fused = !forced && cpu_has_avx2_fma();
    CHOICE.store(if fused { FUSED } else { PORTABLE }, Ordering::Relaxed);
    fused
}

#[cfg(target_arch = "x86_64")]
fn cpu_has_avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

#[cfg(not(target_arch = "x86_64"))]
fn cpu_has_avx2_fma() -> bool {
    false
}

/// The copy that a generated function called now, on this thread, runs.
pub fn active_path() -> Path {
    let portable = RUNTIME_CHOICE && FORCED_PORTABLE.with(Cell::get);
    if fused_available() && !portable {
        Path::Fused
    } else {
        Path::Portable
    }
}

/// Runs `f` with every generated function called by this thread taking the portable path (to
/// compare the two paths, or to get the same rounding on every machine); nests, and restores the
/// previous state even if `f` panics.
pub fn with_portable_path<R>(f: impl FnOnce() -> R) -> R {
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED_PORTABLE.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(FORCED_PORTABLE.with(|c| c.replace(true)));
    f()
}

/// Calls `fused` (compiled for AVX2 and FMA) where the CPU has them and the portable path is not
/// forced, else `portable`. Generated code passes the two instances of one generic function;
/// mark both closures `#[inline(always)]` so that their bodies are compiled inside the copy
/// that runs them.
#[inline(always)]
pub fn dispatch<R>(portable: impl FnOnce() -> R, fused: impl FnOnce() -> R) -> R {
    dispatch_in::<Here, Here, R>(portable, fused)
}

/// [`dispatch`] with the portable copy compiled as an instance of `P`'s [`Copies`] methods and
/// the fused one of `F`'s: each copy is compiled in the codegen unit of its type's module (see
/// [`crate::copies!`]), so that separate types in separate modules spread a generated module's
/// functions over separate units, which the compiler builds in parallel. Both copies are always
/// called out of line, so that the caller keeps only the check and two calls.
#[inline(always)]
pub fn dispatch_in<P: Copies, F: Copies, R>(
    portable: impl FnOnce() -> R,
    fused: impl FnOnce() -> R,
) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        if !RUNTIME_CHOICE {
            // the build targets AVX2 and FMA: the fused copy is the only one
            return F::run(fused);
        }
        if fused_available() && !FORCED_PORTABLE.with(Cell::get) {
            // SAFETY: `fused_available` is true only when the running CPU reports AVX2 and FMA
            // (`is_x86_feature_detected!`), the features `run_avx2_fma` is compiled for.
            return unsafe { F::run_avx2_fma(fused) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    drop(fused);
    P::run(portable)
}

/// The place where the compiler builds one copy of a generated function: each instance of these
/// two methods is compiled in the codegen unit of the module that defines the implementing type.
/// The compiler places every instance of a generic function of this crate (such as the
/// out-of-line call of a copy) in one unit, whatever its argument; an instance of a trait's
/// default method goes with its `Self` type instead. Generated code declares one type per copy
/// with [`crate::copies!`]; the methods keep their default bodies.
pub trait Copies {
    /// `f()` out of line, compiled for the build's target.
    #[inline(never)]
    fn run<R>(f: impl FnOnce() -> R) -> R {
        f()
    }

    /// `f()` out of line, compiled for AVX2 and FMA (an inlined `f` included).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline(never)]
    unsafe fn run_avx2_fma<R>(f: impl FnOnce() -> R) -> R {
        f()
    }
}

/// The unit of [`dispatch`], [`Portable`] and [`Fused`]: their copies are compiled in this
/// crate's codegen unit.
#[derive(Debug, Clone, Copy)]
pub struct Here;

impl Copies for Here {}

/// [`Arith::piece`] of the fused path: the piece inside `C`'s AVX2+FMA copy, where both are
/// compiled. Only that copy is compiled: the fused path runs inside the fused copy of its
/// function, entered after the CPU check, so a portable fallback would be dead code as long as
/// the piece itself. Called anywhere else on a CPU without AVX2 and FMA it panics rather than run
/// instructions the CPU does not have.
#[inline(always)]
fn fused_piece<C: Copies>(f: impl FnOnce()) {
    #[cfg(target_arch = "x86_64")]
    if RUNTIME_CHOICE {
        assert!(
            fused_known() || cpu_has_avx2_fma(),
            "robodyn::dispatch: a piece of the AVX2+FMA path called on a CPU without AVX2 and FMA"
        );
        // SAFETY: the assertion above holds only on a CPU with AVX2 and FMA
        return unsafe { C::run_avx2_fma(f) };
    }
    C::run(f);
}

/// The build target's arithmetic ([`crate::math::mul_add`], fused only when the build targets
/// FMA), with the pieces of long bodies compiled as instances of `C`'s [`Copies`] methods (in
/// `C`'s codegen unit); see [`dispatch_in`].
#[derive(Debug)]
pub struct PortableIn<C>(PhantomData<C>);

/// Fused multiply-adds (one rounding), fast only inside an AVX2+FMA copy, with the pieces of long
/// bodies compiled as instances of `C`'s [`Copies`] methods.
#[derive(Debug)]
pub struct FusedIn<C>(PhantomData<C>);

impl<C: Copies> Arith for PortableIn<C> {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        crate::math::mul_add(a, b, c)
    }
    #[inline(always)]
    fn mul_add_f32(a: f32, b: f32, c: f32) -> f32 {
        crate::math::mul_add_f32(a, b, c)
    }
    #[inline(always)]
    fn sin_cos_n<const N: usize>(x: [f64; N]) -> [(f64, f64); N] {
        crate::math::sin_cos_n(x)
    }
    #[inline(always)]
    fn piece<F: FnOnce()>(f: F) {
        C::run(f);
    }
}

impl<C: Copies> Arith for FusedIn<C> {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn mul_add_f32(a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn sin_cos_n<const N: usize>(x: [f64; N]) -> [(f64, f64); N] {
        #[cfg(target_arch = "x86_64")]
        if N >= 2 {
            // SAFETY: `fused_known` is true only after the CPU check found AVX2 (which includes
            // AVX), or in a build that targets it
            return unsafe { avx::sin_cos_n(x, fused_known()) };
        }
        crate::math::sin_cos_n_wide(x)
    }
    #[inline(always)]
    fn piece<F: FnOnce()>(f: F) {
        fused_piece::<C>(f);
    }
}

/// Declares, for each name, a module of that name holding the two compiled copies of one
/// generated function: `NAME::Portable` and `NAME::Fused` (the arithmetic of each copy, whose
/// pieces are compiled with it) and `NAME::dispatch(portable, fused)` ([`dispatch_in`] with the
/// two). Each copy has its own module, so its own codegen unit: the compiler builds the
/// functions of a long generated module in parallel instead of one after the other.
///
/// ```
/// mod copies {
///     robodyn::copies!(double);
/// }
/// use robodyn::dispatch::Arith;
/// fn double_with<K: Arith>(x: f64) -> f64 {
///     K::mul_add(x, 2.0, 0.0)
/// }
/// fn double(x: f64) -> f64 {
///     copies::double::dispatch(
///         #[inline(always)]
///         || double_with::<copies::double::Portable>(x),
///         #[inline(always)]
///         || double_with::<copies::double::Fused>(x),
///     )
/// }
/// assert_eq!(double(1.5), 3.0);
/// ```
#[macro_export]
macro_rules! copies {
    ($($name:ident),* $(,)?) => {
        $(
            #[doc = concat!("The compiled copies of `", stringify!($name), "`.")]
            pub mod $name {
                /// The portable copy's unit.
                pub mod portable {
                    /// Its instances are compiled in this module's codegen unit.
                    #[derive(Debug)]
                    pub struct Unit;
                    impl $crate::dispatch::Copies for Unit {}
                }
                /// The AVX2+FMA copy's unit.
                pub mod fused {
                    /// Its instances are compiled in this module's codegen unit.
                    #[derive(Debug)]
                    pub struct Unit;
                    impl $crate::dispatch::Copies for Unit {}
                }
                /// The portable arithmetic, pieces compiled in [`portable`].
                pub type Portable = $crate::dispatch::PortableIn<portable::Unit>;
                /// The fused arithmetic, pieces compiled in [`fused`].
                pub type Fused = $crate::dispatch::FusedIn<fused::Unit>;
                /// `robodyn::dispatch::dispatch_in` with the two copies of this function.
                #[inline(always)]
                pub fn dispatch<R>(
                    portable: impl FnOnce() -> R,
                    fused: impl FnOnce() -> R,
                ) -> R {
                    $crate::dispatch::dispatch_in::<portable::Unit, fused::Unit, R>(portable, fused)
                }
            }
        )*
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(1 + ε)(1 − ε) − 1 = −ε²`: exact with one rounding, 0 with two.
    fn probe<K: Arith>() -> f64 {
        K::mul_add(
            std::hint::black_box(1.0 + f64::EPSILON),
            1.0 - f64::EPSILON,
            -1.0,
        )
    }

    fn dispatched() -> f64 {
        dispatch(probe::<Portable>, probe::<Fused>)
    }

    #[test]
    fn fused_is_one_rounding_and_portable_follows_the_target() {
        assert_eq!(probe::<Fused>(), -f64::EPSILON * f64::EPSILON);
        let two_roundings = cfg!(not(target_feature = "fma"));
        assert_eq!(probe::<Portable>() == 0.0, two_roundings);
        let k = Fused::mul_add_f32(1.0 + f32::EPSILON, 1.0 - f32::EPSILON, -1.0);
        assert_eq!(k, -f32::EPSILON * f32::EPSILON);
    }

    /// Angles over the range the vector path takes, its quadrant boundaries, and beyond it.
    fn angles(seed: u64, n: usize) -> Vec<f64> {
        let mut state = seed;
        let mut out = Vec::new();
        for i in 0..n {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            out.push(match i % 4 {
                0 => u * 2e5,
                1 => u * 20.0,
                // near multiples of π/4, where the quadrant and the kernel's branch change
                2 => (u * 64.0).round() * std::f64::consts::FRAC_PI_4 + u * 1e-12,
                _ => u * 1e-3,
            });
        }
        out
    }

    #[cfg(target_arch = "x86_64")]
    fn same_as_portable<const N: usize>(seed: u64, poison: Option<f64>) {
        let mut x: [f64; N] = std::array::from_fn(|i| angles(seed, N)[i]);
        if let (Some(p), Some(first)) = (poison, x.first_mut()) {
            *first = p;
        }
        // SAFETY: the test checked that the CPU has AVX
        let got = unsafe { avx::sin_cos_n(x, true) };
        let want = crate::math::sin_cos_n_wide(x);
        // SAFETY: no AVX asked for
        let portable = unsafe { avx::sin_cos_n(x, false) };
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for (i, ((g, p), w)) in got.iter().zip(&portable).zip(&want).enumerate() {
            assert!(
                same(p.0, w.0) && same(p.1, w.1),
                "N = {N}, angle {i}: portable spelling {p:?}, sin_cos_n_wide {w:?}"
            );
            assert!(
                same(g.0, w.0) && same(g.1, w.1),
                "N = {N}, angle {i} = {:e}: AVX {g:?}, portable {w:?}",
                x[i]
            );
        }
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx_sines_and_cosines_are_the_portable_ones_bit_for_bit() {
        assert!(
            std::arch::is_x86_feature_detected!("avx"),
            "this test needs a CPU with AVX"
        );
        for seed in 0..400 {
            same_as_portable::<2>(seed, None);
            same_as_portable::<3>(seed, None);
            same_as_portable::<4>(seed, None);
            same_as_portable::<5>(seed, None);
            same_as_portable::<7>(seed, None);
            same_as_portable::<8>(seed, None);
            same_as_portable::<9>(seed, None);
            same_as_portable::<32>(seed, None);
            same_as_portable::<37>(seed, None);
        }
        // one argument the vector path does not take sends all of them through the scalar one
        for p in [f64::NAN, 2e5, -1e300, f64::INFINITY] {
            same_as_portable::<6>(7, Some(p));
            same_as_portable::<9>(8, Some(p));
        }
    }

    /// [`probe`] inside a piece.
    fn pieced<K: Arith>() -> f64 {
        let mut r = f64::NAN;
        K::piece(
            #[inline(always)]
            || r = probe::<K>(),
        );
        r
    }

    #[test]
    fn a_piece_computes_what_its_path_computes_in_line() {
        // one rounding in the fused path's piece, the target's rounding in the portable one
        assert_eq!(pieced::<Fused>(), -f64::EPSILON * f64::EPSILON);
        let two_roundings = cfg!(not(target_feature = "fma"));
        assert_eq!(pieced::<Portable>() == 0.0, two_roundings);
        assert_eq!(dispatch(pieced::<Portable>, pieced::<Fused>), dispatched());
        let forced = with_portable_path(|| dispatch(pieced::<Portable>, pieced::<Fused>));
        assert_eq!(forced, with_portable_path(dispatched));
    }

    mod copies {
        crate::copies!(probe);
    }

    #[test]
    fn the_copies_of_a_function_module_round_as_their_paths() {
        use copies::probe::{Fused as F, Portable as P, dispatch as dispatch_here};
        assert_eq!(probe::<F>(), -f64::EPSILON * f64::EPSILON);
        assert_eq!(pieced::<F>(), -f64::EPSILON * f64::EPSILON);
        let two_roundings = cfg!(not(target_feature = "fma"));
        assert_eq!(pieced::<P>() == 0.0, two_roundings);
        assert_eq!(dispatch_here(pieced::<P>, pieced::<F>), dispatched());
        let forced = with_portable_path(|| dispatch_here(pieced::<P>, pieced::<F>));
        assert_eq!(forced, with_portable_path(dispatched));
    }

    #[test]
    fn dispatch_takes_the_path_it_reports() {
        let expected = match active_path() {
            Path::Fused => probe::<Fused>(),
            Path::Portable => probe::<Portable>(),
        };
        assert_eq!(dispatched(), expected);
        assert_eq!(active_path() == Path::Fused, fused_available());
    }

    #[test]
    fn the_portable_path_can_be_forced_per_thread() {
        let outside = active_path();
        let inside = with_portable_path(|| {
            // nested and after a panic caught inside, still forced
            let nested = with_portable_path(active_path);
            let _ = std::panic::catch_unwind(|| with_portable_path(|| panic!("unwinds")));
            (active_path(), nested, dispatched())
        });
        assert_eq!(active_path(), outside, "restored on exit");
        if RUNTIME_CHOICE {
            assert_eq!(inside.0, Path::Portable);
            assert_eq!(inside.1, Path::Portable);
            assert_eq!(inside.2, probe::<Portable>());
            // another thread is not affected
            let other = with_portable_path(|| std::thread::spawn(active_path).join());
            assert_eq!(other.ok(), Some(outside));
        }
    }
}
