//! Central finite differences of fourth order, for derivatives the tests need numerically
//! (time derivatives of the inertia matrix, gradients of energies, Lagrange's equations).
//!
//! `f'(0) ≈ [8 (f(h) − f(−h)) − (f(2h) − f(−2h))] / (12 h)`, truncation error
//! `h⁴ f⁽⁵⁾ / 30`, round-off about `ε |f| / h`: with `h = 1e-3` both stay near 1e-12 relative
//! for the smooth (trigonometric) functions of robot dynamics.

use std::ops::{Mul, Sub};

/// Fourth-order central difference of `f` at 0 with step `h`.
pub fn derivative<T, F>(f: F, h: f64) -> T
where
    F: Fn(f64) -> T,
    T: Sub<Output = T> + Mul<f64, Output = T>,
{
    let d1 = f(h) - f(-h);
    let d2 = f(2.0 * h) - f(-2.0 * h);
    (d1 * 8.0 - d2) * (1.0 / (12.0 * h))
}
