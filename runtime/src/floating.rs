//! The configuration space of a floating-base robot, in Pinocchio's convention so that results
//! compare entry by entry: `q = (p, x, y, z, w, q_joints)` with `p` the base position in the
//! world and `(x, y, z, w)` the unit quaternion of the base orientation `R` (world from base);
//! `v = (v_base, ω_base, q̇_joints)` with the linear velocity of the base origin and the angular
//! velocity both in the base frame. So `q` has one entry more than `v`.
//!
//! The base moves on SE(3): [`integrate`] applies the body twist `v dt` as `M · exp(v dt)`
//! (the SE(3) exponential, the motion at constant body twist for `dt`), [`difference`] is its
//! inverse (the logarithm of `M₀⁻¹ M₁`), and joints add and subtract. [`neutral`] is the
//! identity pose with every joint at zero.
//!
//! These are the building blocks of the floating-base support of issue 15; the generator does
//! not emit floating-base models yet.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Why a configuration or velocity was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FloatingBaseError {
    /// `q` must have 7 entries for the base plus one per joint, `v` 6 plus one per joint.
    #[error(
        "a floating-base configuration has {nq} entries and its velocity {nv}: expected nq = nv + 1 and nv >= 6"
    )]
    Sizes {
        /// Entries of `q`.
        nq: usize,
        /// Entries of `v`.
        nv: usize,
    },
    /// The two configurations of a difference differ in length or lack the base's 7 entries.
    #[error(
        "configurations of {q0} and {q1} entries: a difference needs two of the same length, 7 or more"
    )]
    Lengths {
        /// Entries of `q0`.
        q0: usize,
        /// Entries of `q1`.
        q1: usize,
    },
    /// The quaternion `(x, y, z, w)` of `q[3..7]` has zero or non-finite norm.
    #[error(
        "the base orientation quaternion (x, y, z, w) = {quaternion:?} has norm {norm}: it must be a finite, non-zero quaternion (unit, ideally)"
    )]
    Quaternion {
        /// The offending entries.
        quaternion: [f64; 4],
        /// Their norm.
        norm: f64,
    },
    /// An entry of `q`, `v` or `dt` is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NotFinite {
        /// `q`, `v`, `q0`, `q1` or `dt`.
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
}

fn finite(what: &'static str, x: &[f64]) -> Result<(), FloatingBaseError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(FloatingBaseError::NotFinite {
            what,
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

/// The base orientation of `q` (normalized; a quaternion of zero norm is an error).
pub fn orientation(q: &[f64]) -> Result<UnitQuaternion<f64>, FloatingBaseError> {
    let quaternion = [q[3], q[4], q[5], q[6]];
    let norm = quaternion.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !norm.is_finite() || norm == 0.0 {
        return Err(FloatingBaseError::Quaternion { quaternion, norm });
    }
    Ok(UnitQuaternion::from_quaternion(Quaternion::new(
        q[6], q[3], q[4], q[5],
    )))
}

fn check(q: &[f64], v: &[f64]) -> Result<(), FloatingBaseError> {
    if q.len() != v.len() + 1 || v.len() < 6 {
        return Err(FloatingBaseError::Sizes {
            nq: q.len(),
            nv: v.len(),
        });
    }
    Ok(())
}

fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// `V(ω) = I + (1 − cos θ)/θ² [ω]× + (θ − sin θ)/θ³ [ω]×²`, the left Jacobian of SO(3) that maps
/// a body twist's linear part to the translation of its exponential (series near θ = 0).
fn v_matrix(w: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = w.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let t = t2.sqrt();
        // 1 − cos θ = 2 sin²(θ/2): no cancellation for small θ
        let h = (0.5 * t).sin();
        (2.0 * h * h / t2, (t - t.sin()) / (t2 * t))
    };
    let s = skew(w);
    Matrix3::identity() + s * a + s * s * b
}

/// `V(ω)⁻¹ = I − ½ [ω]× + (1 − (θ/2) cot(θ/2))/θ² [ω]×²`, defined for θ < 2π (the
/// logarithm's angles are at most π; series near θ = 0).
fn v_inverse(w: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = w.norm_squared();
    let c = if t2 < 1e-8 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        // θ sin θ / (2 (1 − cos θ)) = (θ/2) cot(θ/2), without the cancellation of 1 − cos θ
        let h = 0.5 * t2.sqrt();
        (1.0 - h * h.cos() / h.sin()) / t2
    };
    let s = skew(w);
    Matrix3::identity() - s * 0.5 + s * s * c
}

/// The identity base pose with every joint at zero (`nv` velocity coordinates, `nv + 1`
/// configuration entries).
pub fn neutral(nv: usize) -> Vec<f64> {
    let mut q = vec![0.0; nv + 1];
    if q.len() >= 7 {
        q[6] = 1.0;
    }
    q
}

/// `q ⊕ v dt`: the base moved by the constant body twist `v[0..6]` for `dt`
/// (`M · exp(v dt)`, quaternion returned normalized), joints by `q̇ dt`.
pub fn integrate(q: &[f64], v: &[f64], dt: f64) -> Result<Vec<f64>, FloatingBaseError> {
    check(q, v)?;
    finite("q", q)?;
    finite("v", v)?;
    finite("dt", &[dt])?;
    let r = orientation(q)?;
    let lin = Vector3::new(v[0], v[1], v[2]) * dt;
    let ang = Vector3::new(v[3], v[4], v[5]) * dt;
    let p = Vector3::new(q[0], q[1], q[2]) + r * (v_matrix(&ang) * lin);
    let r1 = r * UnitQuaternion::from_scaled_axis(ang);
    let c = r1.quaternion().coords; // (x, y, z, w)
    let mut out = Vec::with_capacity(q.len());
    out.extend_from_slice(&[p.x, p.y, p.z, c.x, c.y, c.z, c.w]);
    out.extend(q[7..].iter().zip(&v[6..]).map(|(x, d)| x + d * dt));
    Ok(out)
}

/// `q1 ⊖ q0`: the velocity `v` with `integrate(q0, v, 1) = q1` (the base's body twist
/// `log(M₀⁻¹ M₁)`, rotation angle in `[0, π]`), joints `q1 − q0`.
pub fn difference(q0: &[f64], q1: &[f64]) -> Result<Vec<f64>, FloatingBaseError> {
    if q0.len() != q1.len() || q0.len() < 7 {
        return Err(FloatingBaseError::Lengths {
            q0: q0.len(),
            q1: q1.len(),
        });
    }
    finite("q0", q0)?;
    finite("q1", q1)?;
    let (r0, r1) = (orientation(q0)?, orientation(q1)?);
    let rel = r0.inverse() * r1;
    let w = rel.scaled_axis();
    let dp = r0.inverse() * (Vector3::new(q1[0], q1[1], q1[2]) - Vector3::new(q0[0], q0[1], q0[2]));
    let lin = v_inverse(&w) * dp;
    let mut out = vec![lin.x, lin.y, lin.z, w.x, w.y, w.z];
    out.extend(q1[7..].iter().zip(&q0[7..]).map(|(a, b)| a - b));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `difference(q, integrate(q, v, dt)) = v dt` (also for a rotation angle near π, where the
    /// inverse of `V` matters most), and integrating a pure rotation about a base axis moves no
    /// point of that axis; `V⁻¹ V = I` on the series branch, the closed-form branch and between.
    #[test]
    fn difference_inverts_integrate() {
        let q = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.87, 0.7, -1.1];
        let v = [0.5, -1.0, 0.3, 2.0, -0.7, 1.1, 0.4, -2.0];
        let q1 = integrate(&q, &v, 0.3).expect("valid");
        let d = difference(&q, &q1).expect("valid");
        for i in 0..8 {
            assert!(
                (d[i] - 0.3 * v[i]).abs() < 1e-13,
                "{i}: {} vs {}",
                d[i],
                0.3 * v[i]
            );
        }
        let big = [0.4, 0.2, -0.9, 2.0, -1.6, 1.5];
        let q3 = integrate(&neutral(6), &big, 1.0).expect("valid");
        let d3 = difference(&neutral(6), &q3).expect("valid");
        for i in 0..6 {
            assert!(
                (d3[i] - big[i]).abs() < 1e-12,
                "{i}: {} vs {}",
                d3[i],
                big[i]
            );
        }
        for w in [[1e-6, -2e-6, 3e-6], [1e-4, 0.0, 0.0], [0.3, -1.2, 2.5]] {
            let w = Vector3::from(w);
            let e = (v_inverse(&w) * v_matrix(&w) - Matrix3::identity()).amax();
            assert!(e < 1e-14, "{w:?}: {e:e}");
        }
        let spin = [0.0, 0.0, 0.0, 0.0, 0.0, 2.0];
        let q2 = integrate(&neutral(6), &spin, 0.5).expect("valid");
        assert!(q2[..3].iter().all(|x| x.abs() < 1e-15));
        assert!((q2[5] - 0.5f64.sin()).abs() < 1e-15 && (q2[6] - 0.5f64.cos()).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_named() {
        let mut q = neutral(6);
        q[6] = 0.0;
        let e = integrate(&q, &[0.0; 6], 0.1).expect_err("zero quaternion");
        assert_eq!(
            e.to_string(),
            "the base orientation quaternion (x, y, z, w) = [0.0, 0.0, 0.0, 0.0] has norm 0: it must be a finite, non-zero quaternion (unit, ideally)"
        );
        let e = integrate(&neutral(6), &[0.0; 7], 0.1).expect_err("sizes");
        assert!(e.to_string().contains("expected nq = nv + 1"), "{e}");
        let e = integrate(&neutral(6), &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0], 0.1).expect_err("nan");
        assert_eq!(e.to_string(), "v[1] = NaN is not finite");
        let e = difference(&neutral(6), &neutral(7)).expect_err("lengths");
        assert_eq!(
            e.to_string(),
            "configurations of 7 and 8 entries: a difference needs two of the same length, 7 or more"
        );
    }
}
