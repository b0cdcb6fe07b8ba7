//! Run-time choice between the two compiled copies of every generated function: a portable copy
//! for the build's target (plain `a * b + c` on the default x86-64 target) and, on x86-64, a
//! copy compiled for AVX2 and FMA, taken when the CPU has both.
//!
//! Generated code writes each function once, generic over its arithmetic [`Arith`], and calls
//! [`dispatch`] with the two instances ([`Portable`] and [`Fused`]). The fused instance runs
//! inside a function compiled with `#[target_feature(enable = "avx2,fma")]`, so its
//! [`Fused::mul_add`] is one FMA instruction and its sines and cosines use 4-lane vectors. The
//! CPU is queried once per process; a call then costs a relaxed atomic load, a thread-local read
//! and a call.
//!
//! The two paths round differently where a product and a sum are fused (one rounding instead of
//! two); every other operation is the same in both, bit for bit.
//!
//! The portable path can be forced: for a whole process with the environment variable
//! `ROBODYN_PORTABLE=1` (read at the first call), or for the calls one thread makes inside
//! [`with_portable_path`]. When the build itself targets AVX2 and FMA (`-C target-cpu=native` on
//! a recent CPU) there is only one copy, and both paths are that copy.
//!
//! This is the only module of the workspace that uses `unsafe`: one call of a
//! `#[target_feature]` function after the run-time check that makes it sound.
#![allow(unsafe_code)]

use std::cell::Cell;
use std::sync::atomic::{AtomicU8, Ordering};

/// The arithmetic of one compiled copy of a generated function.
pub trait Arith {
    /// `a·b + c` as this path computes it.
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
    /// `a·b + c` in `f32`.
    fn mul_add_f32(a: f32, b: f32, c: f32) -> f32;
    /// [`crate::math::sin_cos_n`] shaped for this path's vector registers (same values).
    fn sin_cos_n<const N: usize>(x: [f64; N]) -> [(f64, f64); N];
}

/// The build target's arithmetic: [`crate::math::mul_add`] (fused only when the build targets FMA).
#[derive(Debug, Clone, Copy)]
pub struct Portable;

/// Fused multiply-adds (one rounding); fast only inside the AVX2+FMA copy that [`dispatch`] runs.
#[derive(Debug, Clone, Copy)]
pub struct Fused;

impl Arith for Portable {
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
}

impl Arith for Fused {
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
        crate::math::sin_cos_n_wide(x)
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
    #[cfg(target_arch = "x86_64")]
    {
        if !RUNTIME_CHOICE {
            // the build targets AVX2 and FMA: the fused copy is the portable one
            return fused();
        }
        if fused_available() && !FORCED_PORTABLE.with(Cell::get) {
            // SAFETY: `fused_available` is true only when the running CPU reports AVX2 and FMA
            // (`is_x86_feature_detected!`), the features `run_avx2_fma` is compiled for.
            return unsafe { run_avx2_fma(fused) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    drop(fused);
    if RUNTIME_CHOICE {
        // out of line too, so that the caller keeps only the check and two calls (and can
        // inline that instead of carrying a whole copy, its stack frame and saved registers)
        return run_portable(portable);
    }
    portable()
}

/// `f()` out of line (the portable copy, when both are compiled).
#[inline(never)]
fn run_portable<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// `f()` compiled for AVX2 and FMA (an inlined `f` included).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
unsafe fn run_avx2_fma<R>(f: impl FnOnce() -> R) -> R {
    f()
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
