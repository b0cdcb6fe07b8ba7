//! The classical fourth-order Runge–Kutta step for `ẋ = f(t, x)` on fixed-size state vectors.

use nalgebra::SVector;

/// One RK4 step of size `h` from `(t, x)`:
///
/// `k1 = f(t, x)`, `k2 = f(t + h/2, x + h/2 k1)`, `k3 = f(t + h/2, x + h/2 k2)`,
/// `k4 = f(t + h, x + h k3)`, `x(t + h) ≈ x + h/6 (k1 + 2 k2 + 2 k3 + k4)`.
///
/// Local error `O(h⁵)`, global `O(h⁴)`. The first error of `f` is returned as is.
///
/// ```
/// use robodyn_examples::integrate::rk4_step;
/// use nalgebra::SVector;
/// // ẋ = −x from x = 1: one step of 0.1 matches e^−0.1 to about 1e-7
/// let x = rk4_step(|_, x: &SVector<f64, 1>| Ok::<_, ()>(-x), 0.0, &SVector::from([1.0]), 0.1);
/// assert!((x.unwrap()[0] - (-0.1f64).exp()).abs() < 1e-7);
/// ```
pub fn rk4_step<const D: usize, E>(
    mut f: impl FnMut(f64, &SVector<f64, D>) -> Result<SVector<f64, D>, E>,
    t: f64,
    x: &SVector<f64, D>,
    h: f64,
) -> Result<SVector<f64, D>, E> {
    let k1 = f(t, x)?;
    let k2 = f(t + 0.5 * h, &(x + k1 * (0.5 * h)))?;
    let k3 = f(t + 0.5 * h, &(x + k2 * (0.5 * h)))?;
    let k4 = f(t + h, &(x + k3 * h))?;
    Ok(x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0))
}
