//! solo12 (a floating-base quadruped, `models/solo12.toml`) standing on its four feet: gravity
//! compensation through the contact Jacobians.
//!
//! With point contacts at the feet (no slip), the dynamics of the floating base is
//! `M(q) a + c(q, v) + g(q) = Sᵀ τ + J_cᵀ λ`, `J_c a + J̇_c v = 0`, where `J_c` (12 × 18) stacks
//! the linear rows of the four foot Jacobians, `λ` the four contact forces (world axes) and
//! `S = [0 I]` selects the twelve actuated joints: the base itself has no actuator. At rest
//! (`v = 0`) and holding still (`a = 0`):
//! - the base rows `g_b(q) = J_c,bᵀ λ` (net force and moment on the base) take any `λ` of a
//!   six-dimensional equation in twelve unknowns: [`support`] takes the minimum-norm one;
//! - the joint rows give the torques `τ = g_j(q) − J_c,jᵀ λ`;
//! - the check: the constrained forward dynamics of `robodyn::constrained::kkt_solve` under
//!   `τ` gives `a = 0` and returns the same `λ`, and the vertical forces add up to the weight.
//!
//! [`sweep`] moves the base forward and back over fixed feet (the joints by Newton's method on
//! the foot positions, [`place_feet`]): the load moves between the front and the hind legs.

use nalgebra::{DMatrix, DVector, SVector, Vector3};
use robodyn::constrained::{ConstrainedTerms, kkt_solve};

use crate::ExampleError;
use crate::solo12::{Frame, NQ, NV, Solo12};

/// The four feet, in the order of the legs (front left, front right, hind left, hind right).
pub const FEET: [Frame; 4] = [Frame::FlFoot, Frame::FrFoot, Frame::HlFoot, Frame::HrFoot];
/// Names of the legs, in [`FEET`] order.
pub const LEGS: [&str; 4] = ["FL", "FR", "HL", "HR"];
/// Gravity [m/s²] (the model's is `(0, 0, −9.81)`).
pub const G: f64 = 9.81;

/// A configuration with the positions of its four feet in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Stance {
    /// Configuration (base position, quaternion, joints).
    pub q: SVector<f64, NQ>,
    /// Foot positions in the world [m].
    pub feet: [Vector3<f64>; 4],
}

/// The foot positions of configuration `q`.
pub fn feet_of(robot: &Solo12, q: &SVector<f64, NQ>) -> [Vector3<f64>; 4] {
    FEET.map(|f| robot.pose(f, q).position)
}

/// The usual standing posture (hips 0, thighs ±0.8 rad, knees ∓1.6 rad, knees pointing
/// backwards on the front legs and forwards on the hind ones), base level with its origin
/// above the world origin at the height that puts the lowest foot on the ground `z = 0`.
pub fn nominal(robot: &Solo12) -> Stance {
    let mut q = robot.neutral();
    let joints = [
        0.0, 0.8, -1.6, 0.0, 0.8, -1.6, 0.0, -0.8, 1.6, 0.0, -0.8, 1.6,
    ];
    for (i, x) in joints.iter().enumerate() {
        q[7 + i] = *x;
    }
    let lowest = feet_of(robot, &q)
        .iter()
        .map(|p| p[2])
        .fold(f64::INFINITY, f64::min);
    q[2] = -lowest;
    Stance {
        feet: feet_of(robot, &q),
        q,
    }
}

/// The stacked linear rows of the four foot Jacobians (12 × 18).
pub fn contact_jacobian(robot: &Solo12, q: &SVector<f64, NQ>) -> DMatrix<f64> {
    let mut jc = DMatrix::zeros(12, NV);
    for (k, f) in FEET.iter().enumerate() {
        let j = robot.jacobian(*f, q);
        jc.view_mut((3 * k, 0), (3, NV))
            .copy_from(&j.fixed_view::<3, NV>(0, 0));
    }
    jc
}

/// The configuration with the base at `base` (level) and the feet at `feet`, from `start`:
/// Newton's method on the twelve foot coordinates with the joint columns of
/// [`contact_jacobian`], to 1e-12 m.
pub fn place_feet(
    robot: &Solo12,
    start: &SVector<f64, NQ>,
    base: &Vector3<f64>,
    feet: &[Vector3<f64>; 4],
) -> Result<SVector<f64, NQ>, ExampleError> {
    let mut q = *start;
    for i in 0..3 {
        q[i] = base[i];
    }
    for _ in 0..50 {
        let now = feet_of(robot, &q);
        let r = DVector::from_iterator(
            12,
            (0..4).flat_map(|k| (feet[k] - now[k]).into_iter().copied().collect::<Vec<_>>()),
        );
        if r.amax() < 1e-12 {
            return Ok(q);
        }
        let jc = contact_jacobian(robot, &q);
        let jj = jc.columns(6, 12).into_owned();
        let step = jj.lu().solve(&r).ok_or(ExampleError::InvalidSetting {
            what: "base offset (the legs cannot reach the feet)",
            value: base[0],
        })?;
        for i in 0..12 {
            q[7 + i] += step[i];
        }
    }
    Err(ExampleError::InvalidSetting {
        what: "base offset (no joint solution reaches the feet)",
        value: base[0],
    })
}

/// Gravity compensation of one stance.
#[derive(Debug, Clone, PartialEq)]
pub struct Support {
    /// Contact force at each foot, world axes [N].
    pub forces: [Vector3<f64>; 4],
    /// Joint torques [N·m].
    pub tau: SVector<f64, 12>,
    /// Largest `|a|` of the constrained forward dynamics under `τ` (zero up to round-off).
    pub acceleration: f64,
    /// Largest difference between the contact forces of the constrained forward dynamics and
    /// [`Support::forces`] [N].
    pub force_gap: f64,
}

/// Minimum-norm contact forces and joint torques that hold configuration `q` still (see the
/// module documentation), checked by the constrained forward dynamics.
pub fn support(robot: &Solo12, q: &SVector<f64, NQ>) -> Result<Support, ExampleError> {
    let g = robot.gravity(q);
    let jc = contact_jacobian(robot, q);
    // base rows: J_c,bᵀ λ = g_b (6 × 12, full row rank): λ = J_c,b (J_c,bᵀ J_c,b)⁻¹ g_b
    let jb = jc.columns(0, 6).into_owned();
    let gb = DVector::from_iterator(6, g.iter().take(6).copied());
    let gram = jb.transpose() * &jb;
    let y = gram
        .cholesky()
        .ok_or(ExampleError::InvalidSetting {
            what: "stance (the contacts do not hold the base)",
            value: q[0],
        })?
        .solve(&gb);
    let lambda = &jb * y;
    let jj = jc.columns(6, 12).into_owned();
    let gj = DVector::from_iterator(12, g.iter().skip(6).copied());
    let tau_j = gj - jj.transpose() * &lambda;
    let tau = SVector::<f64, 12>::from_iterator(tau_j.iter().copied());
    // the check: constrained forward dynamics under [0; τ]
    let m = robot.mass_matrix(q);
    let m = DMatrix::from_column_slice(NV, NV, m.as_slice());
    let bias = DVector::from_column_slice(g.as_slice());
    let drift = DVector::zeros(12);
    let terms = ConstrainedTerms::new(&m, &bias, &jc, &drift).map_err(ExampleError::constraint)?;
    let mut full = DVector::zeros(NV);
    full.rows_mut(6, 12).copy_from(&tau_j);
    let motion = kkt_solve(&terms, &full).map_err(ExampleError::constraint)?;
    Ok(Support {
        forces: std::array::from_fn(|k| {
            Vector3::new(lambda[3 * k], lambda[3 * k + 1], lambda[3 * k + 2])
        }),
        tau,
        acceleration: motion.qdd.amax(),
        force_gap: (motion.lambda - lambda).amax(),
    })
}

/// One sample of [`sweep`].
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Forward offset of the base from its nominal position [m].
    pub offset: f64,
    /// Configuration.
    pub q: SVector<f64, NQ>,
    /// Centre of mass in the world [m].
    pub com: Vector3<f64>,
    /// The gravity compensation.
    pub support: Support,
}

/// The base moved forward by each of `offsets` over the feet of the nominal stance, with the
/// gravity compensation of each configuration.
pub fn sweep(robot: &Solo12, offsets: &[f64]) -> Result<Vec<Sample>, ExampleError> {
    let stance = nominal(robot);
    let base0 = Vector3::new(stance.q[0], stance.q[1], stance.q[2]);
    let mut start = stance.q;
    let mut out = Vec::with_capacity(offsets.len());
    for &offset in offsets {
        let base = base0 + Vector3::new(offset, 0.0, 0.0);
        let q = place_feet(robot, &start, &base, &stance.feet)?;
        start = q;
        let support = support(robot, &q)?;
        out.push(Sample {
            offset,
            q,
            com: Vector3::from_iterator(robot.center_of_mass(&q).iter().copied()),
            support,
        });
    }
    Ok(out)
}
