//! Interaction matrices against central finite differences of the perspective projection of static
//! 3-D points seen by a moving camera, and a simulated IBVS loop.
//!
//! The reference never uses the crate: the camera pose `(R, p)` (camera-to-world) is moved along a
//! body-frame twist `(V, Ω)` as `R(ε) = R·Exp(εΩ)`, `p(ε) = p + ε R V`, the static world points are
//! re-expressed in the camera frame, `P_c = Rᵀ (P_w − p)`, and projected as `(λ X/Z, λ Y/Z)`.

#![allow(clippy::unwrap_used)]

use nalgebra::{DVector, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::visual::{
    IbvsLaw, ImagePlane, ImagePoint, InteractionEstimate, Twist, centroid_interaction_matrix,
    normalized_interaction_matrix, pixel_interaction_matrix, stacked_interaction_matrix,
};

/// Rodrigues' formula for the rotation `Exp(w)`.
fn so3_exp(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    let k = w.cross_matrix();
    if theta < 1e-12 {
        return Matrix3::identity() + k;
    }
    Matrix3::identity()
        + k * (theta.sin() / theta)
        + k * k * ((1.0 - theta.cos()) / (theta * theta))
}

#[derive(Clone, Copy)]
struct Pose {
    r: Matrix3<f64>,
    p: Vector3<f64>,
}

impl Pose {
    /// The pose reached by moving along the body-frame twist `(V, Ω)` for a (signed) time `eps`.
    fn moved(&self, xi: &Twist, eps: f64) -> Pose {
        let v = Vector3::new(xi[0], xi[1], xi[2]);
        let w = Vector3::new(xi[3], xi[4], xi[5]);
        Pose {
            r: self.r * so3_exp(&(w * eps)),
            p: self.p + self.r * v * eps,
        }
    }
    fn in_camera_frame(&self, world: &Vector3<f64>) -> Vector3<f64> {
        self.r.transpose() * (world - self.p)
    }
}

fn project(focal: f64, pc: &Vector3<f64>) -> [f64; 2] {
    [focal * pc.x / pc.z, focal * pc.y / pc.z]
}

fn random_pose(rng: &mut ChaCha8Rng) -> Pose {
    let w = Vector3::from_fn(|_, _| rng.gen_range(-2.0..2.0));
    let p = Vector3::from_fn(|_, _| rng.gen_range(-1.0..1.0));
    Pose { r: so3_exp(&w), p }
}

/// A random world point in front of `pose`, at depth 0.5..3 and within a ±30° field of view.
fn random_point_in_view(rng: &mut ChaCha8Rng, pose: &Pose) -> Vector3<f64> {
    let z = rng.gen_range(0.5..3.0);
    let pc = Vector3::new(
        rng.gen_range(-0.55..0.55) * z,
        rng.gen_range(-0.55..0.55) * z,
        z,
    );
    pose.r * pc + pose.p
}

fn random_twist(rng: &mut ChaCha8Rng) -> Twist {
    Twist::from_fn(|_, _| rng.gen_range(-1.0..1.0))
}

const EPS: f64 = 1e-5;

/// Central difference of the image coordinates of `world` points (stacked) along the twist.
fn fd_features(focal: f64, pose: &Pose, world: &[Vector3<f64>], xi: &Twist) -> DVector<f64> {
    let plus = pose.moved(xi, EPS);
    let minus = pose.moved(xi, -EPS);
    DVector::from_iterator(
        2 * world.len(),
        world.iter().flat_map(|pw| {
            let a = project(focal, &plus.in_camera_frame(pw));
            let b = project(focal, &minus.in_camera_frame(pw));
            [(a[0] - b[0]) / (2.0 * EPS), (a[1] - b[1]) / (2.0 * EPS)]
        }),
    )
}

fn image_point(focal: f64, pose: &Pose, pw: &Vector3<f64>) -> ImagePoint {
    let pc = pose.in_camera_frame(pw);
    let [u, v] = project(focal, &pc);
    ImagePoint::new(u, v, pc.z)
}

/// Largest |a − b| relative to 1 + ‖b‖∞.
fn rel_err(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / (1.0 + b.amax())
}

#[test]
fn single_point_pixel_matrix_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let focal = rng.gen_range(200.0..1500.0);
        let pose = random_pose(&mut rng);
        let pw = random_point_in_view(&mut rng, &pose);
        let s = image_point(focal, &pose, &pw);
        let j = pixel_interaction_matrix(s.u, s.v, s.depth, focal).unwrap();
        for _ in 0..3 {
            let xi = random_twist(&mut rng);
            let predicted = DVector::from_column_slice((j * xi).as_slice());
            let fd = fd_features(focal, &pose, &[pw], &xi);
            worst = worst.max(rel_err(&predicted, &fd));
        }
    }
    eprintln!("worst relative error {worst:e}");
    assert!(worst < 1e-8, "worst relative error {worst:e}");
}

#[test]
fn single_point_normalized_matrix_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let pose = random_pose(&mut rng);
        let pw = random_point_in_view(&mut rng, &pose);
        let s = image_point(1.0, &pose, &pw);
        let j = normalized_interaction_matrix(s.u, s.v, s.depth).unwrap();
        for _ in 0..3 {
            let xi = random_twist(&mut rng);
            let predicted = DVector::from_column_slice((j * xi).as_slice());
            let fd = fd_features(1.0, &pose, &[pw], &xi);
            worst = worst.max(rel_err(&predicted, &fd));
        }
    }
    eprintln!("worst relative error {worst:e}");
    assert!(worst < 1e-8, "worst relative error {worst:e}");
}

#[test]
fn each_column_matches_the_unit_twist_finite_difference() {
    // Column c of J is the image velocity under the unit twist e_c: checks the (V, Ω) ordering.
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let focal = 500.0;
    let pose = random_pose(&mut rng);
    let pw = random_point_in_view(&mut rng, &pose);
    let s = image_point(focal, &pose, &pw);
    let j = pixel_interaction_matrix(s.u, s.v, s.depth, focal).unwrap();
    for c in 0..6 {
        let xi = Twist::from_fn(|i, _| if i == c { 1.0 } else { 0.0 });
        let fd = fd_features(focal, &pose, &[pw], &xi);
        let col = DVector::from_column_slice(j.column(c).as_slice());
        assert!(rel_err(&col, &fd) < 1e-8, "column {c}: {col} vs {fd}");
    }
}

#[test]
fn stacked_matrix_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for plane in [ImagePlane::Normalized, ImagePlane::Pixels { focal: 800.0 }] {
        let focal = plane.focal();
        let pose = random_pose(&mut rng);
        let world: Vec<_> = (0..5)
            .map(|_| random_point_in_view(&mut rng, &pose))
            .collect();
        let points: Vec<_> = world
            .iter()
            .map(|pw| image_point(focal, &pose, pw))
            .collect();
        let j = stacked_interaction_matrix(&points, plane).unwrap();
        assert_eq!(j.shape(), (10, 6));
        for _ in 0..5 {
            let xi = random_twist(&mut rng);
            let predicted = &j * DVector::from_column_slice(xi.as_slice());
            let fd = fd_features(focal, &pose, &world, &xi);
            assert!(rel_err(&predicted, &fd) < 1e-8, "{predicted} vs {fd}");
        }
    }
}

/// Central difference of the image centroid of `world` points along the twist.
fn fd_centroid(focal: f64, pose: &Pose, world: &[Vector3<f64>], xi: &Twist) -> DVector<f64> {
    let all = fd_features(focal, pose, world, xi);
    let n = world.len() as f64;
    let du: f64 = all.iter().step_by(2).sum();
    let dv: f64 = all.iter().skip(1).step_by(2).sum();
    DVector::from_vec(vec![du / n, dv / n])
}

#[test]
fn centroid_matrix_matches_finite_differences_of_the_centroid() {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let mut worst: f64 = 0.0;
    for trial in 0..100 {
        let plane = if trial % 2 == 0 {
            ImagePlane::Pixels {
                focal: rng.gen_range(300.0..1000.0),
            }
        } else {
            ImagePlane::Normalized
        };
        let focal = plane.focal();
        let pose = random_pose(&mut rng);
        let n = rng.gen_range(1..8);
        let world: Vec<_> = (0..n)
            .map(|_| random_point_in_view(&mut rng, &pose))
            .collect();
        let points: Vec<_> = world
            .iter()
            .map(|pw| image_point(focal, &pose, pw))
            .collect();
        let j = centroid_interaction_matrix(&points, plane).unwrap();
        let xi = random_twist(&mut rng);
        let predicted = DVector::from_column_slice((j * xi).as_slice());
        worst = worst.max(rel_err(&predicted, &fd_centroid(focal, &pose, &world, &xi)));
    }
    eprintln!("worst relative error {worst:e}");
    assert!(worst < 1e-8, "worst relative error {worst:e}");
}

#[test]
fn centroid_matrix_is_not_the_matrix_at_the_averaged_point() {
    // Two points at very different depths and image positions. The true centroid rate (finite
    // differences) agrees with the mean of the matrices, and visibly disagrees with the
    // single-point matrix evaluated at (ū, v̄, Z̄).
    let focal = 600.0;
    let pose = Pose {
        r: Matrix3::identity(),
        p: Vector3::zeros(),
    };
    let world = [Vector3::new(-0.4, 0.3, 0.8), Vector3::new(0.9, -0.2, 3.0)];
    let points: Vec<_> = world
        .iter()
        .map(|pw| image_point(focal, &pose, pw))
        .collect();
    let plane = ImagePlane::Pixels { focal };
    let j_bar = centroid_interaction_matrix(&points, plane).unwrap();
    let (ub, vb, zb) = (
        (points[0].u + points[1].u) / 2.0,
        (points[0].v + points[1].v) / 2.0,
        (points[0].depth + points[1].depth) / 2.0,
    );
    let j_avg = pixel_interaction_matrix(ub, vb, zb, focal).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    for _ in 0..10 {
        let xi = random_twist(&mut rng);
        let fd = fd_centroid(focal, &pose, &world, &xi);
        let good = DVector::from_column_slice((j_bar * xi).as_slice());
        let naive = DVector::from_column_slice((j_avg * xi).as_slice());
        assert!(rel_err(&good, &fd) < 1e-8);
        assert!(
            (&naive - &fd).norm() > 0.05 * fd.norm(),
            "naive {naive} unexpectedly close to {fd}"
        );
    }
    // Entry by entry: the translation columns differ (mean of 1/Z is not 1/mean of Z).
    assert!((j_bar[(0, 0)] - j_avg[(0, 0)]).abs() > 100.0);
}

// ---------------------------------------------------------------------------------------------
// Simulated IBVS loop.

struct LoopResult {
    errors: Vec<f64>,
    final_pose: Pose,
}

fn run_ibvs(estimate: InteractionEstimate, gain: f64, dt: f64, steps: usize) -> LoopResult {
    let focal = 500.0;
    let plane = ImagePlane::Pixels { focal };
    // Target: a 0.3 m square in the world plane z = 0; the goal camera looks along +z from z = −1.
    let world = [(-0.15, -0.15), (0.15, -0.15), (0.15, 0.15), (-0.15, 0.15)]
        .map(|(x, y)| Vector3::new(x, y, 0.0));
    let goal = Pose {
        r: Matrix3::identity(),
        p: Vector3::new(0.0, 0.0, -1.0),
    };
    let desired: Vec<_> = world
        .iter()
        .map(|pw| image_point(focal, &goal, pw))
        .collect();
    let mut pose = Pose {
        r: so3_exp(&Vector3::new(0.06, -0.05, 0.25)),
        p: Vector3::new(0.08, -0.05, -1.2),
    };
    let law = IbvsLaw::new(gain, estimate);
    let mut errors = Vec::with_capacity(steps);
    for _ in 0..steps {
        let current: Vec<_> = world
            .iter()
            .map(|pw| image_point(focal, &pose, pw))
            .collect();
        let cmd = law.command(&current, &desired, plane).unwrap();
        errors.push(cmd.error.norm());
        pose = pose.moved(&cmd.twist, dt);
    }
    LoopResult {
        errors,
        final_pose: pose,
    }
}

#[test]
fn ibvs_loop_converges_exponentially_for_a_four_point_target() {
    let (gain, dt, steps): (f64, f64, usize) = (1.0, 0.01, 1500);
    // The discrete loop with a first-order pose update contracts the error by (1 − k dt) per step.
    let expected_rate = -(1.0 - gain * dt).ln() / dt;
    for estimate in [
        InteractionEstimate::Current,
        InteractionEstimate::Desired,
        InteractionEstimate::Mean,
    ] {
        let LoopResult { errors, final_pose } = run_ibvs(estimate, gain, dt, steps);
        let e0 = errors[0];
        assert!(e0 > 50.0, "initial error {e0} too small to be a test");
        assert!(
            errors.windows(2).all(|w| w[1] < w[0]),
            "{estimate:?}: error not monotonically decreasing"
        );
        // Exponential decay: the log-error slope over the second half matches the gain.
        let (a, b) = (steps / 2, steps - 1);
        let rate = (errors[a] / errors[b]).ln() / ((b - a) as f64 * dt);
        assert!(
            (rate - expected_rate).abs() < 1e-4 * expected_rate,
            "{estimate:?}: decay rate {rate} vs {expected_rate}"
        );
        let last = errors[b];
        eprintln!(
            "{estimate:?}: e0 {e0:.3}, rate {rate:.6} (expected {expected_rate:.6}), final {last:e}"
        );
        assert!(
            last < 1e-5 * e0,
            "{estimate:?}: final error {last} from {e0}"
        );
        // Four non-degenerate points fix the pose: the camera reached the goal.
        let dp = (final_pose.p - Vector3::new(0.0, 0.0, -1.0)).norm();
        let dr = (final_pose.r - Matrix3::identity()).norm();
        assert!(
            dp < 1e-6 && dr < 1e-6,
            "{estimate:?}: pose error {dp:e}, {dr:e}"
        );
    }
}
