//! Short-horizon runs of the examples' simulation functions, checked against physics and against
//! references written here, not by the code under test:
//! - the elastic 2R in free motion conserves the energy computed with the seed's closed-form
//!   inertia matrix (Exercise 1), and under PD control its energy balance closes;
//! - SNS along the 4R path keeps every joint acceleration inside its shaped box (itself inside the
//!   seed's ±A), executes `J q̈ + J̇ q̇ = s ẍ` with `J̇ q̇` from finite differences of `J`, and its
//!   scale `s` is the largest feasible one (checked by enumerating the vertices of the box);
//! - the user's robot matches its hand-derived closed forms and `Y a = τ`.

use nalgebra::{Matrix2, SMatrix, SVector, Vector2, Vector4};
use robodyn_examples::elastic_2r::{self, Control, MotorPd, Sample};
use robodyn_examples::planar_2r_elastic::{Params, Planar2rElastic};
use robodyn_examples::planar_4r::Planar4r;
use robodyn_examples::scara_elastic::ScaraElastic;
use robodyn_examples::sns_path::{self, SEED_ACCELERATION_LIMITS as A};
use robodyn_examples::user_robot;

/// The seed's 4 × 4 inertia matrix of Exercise 1, element by element (complete model).
fn seed_mass_matrix(p: &Params, q: &Vector4<f64>) -> SMatrix<f64, 4, 4> {
    let c2 = q[1].cos();
    let m11 = p.I1
        + p.m1 * p.dc1 * p.dc1
        + p.I2
        + p.m2 * p.dc2 * p.dc2
        + p.m2 * p.l1 * p.l1
        + p.Im2
        + p.mm2 * p.l1 * p.l1
        + 2.0 * p.m2 * p.l1 * p.dc2 * c2;
    let m12 = p.I2 + p.m2 * p.dc2 * p.dc2 + p.m2 * p.l1 * p.dc2 * c2;
    let m22 = p.I2 + p.m2 * p.dc2 * p.dc2;
    SMatrix::<f64, 4, 4>::from_row_slice(&[
        m11, m12, 0.0, p.Im2, //
        m12, m22, 0.0, 0.0, //
        0.0, 0.0, p.Im1, 0.0, //
        p.Im2, 0.0, 0.0, p.Im2,
    ])
}

fn seed_energy(p: &Params, s: &Sample) -> f64 {
    let t = 0.5 * s.qd.dot(&(seed_mass_matrix(p, &s.q) * s.qd));
    let u = 0.5 * (p.k1 * (s.q[0] - s.q[2]).powi(2) + p.k2 * (s.q[1] - s.q[3]).powi(2));
    t + u
}

#[test]
fn free_elastic_2r_conserves_the_seed_energy() {
    let robot = Planar2rElastic::default();
    let p = *robot.params();
    let q0 = Vector4::new(0.3, -0.5, 0.1, -0.2);
    let qd0 = Vector4::new(0.5, -1.0, 2.0, 0.0);
    let settings = elastic_2r::Settings {
        dt: 1e-4,
        duration: 0.5,
        record_every: 50,
    };
    let run =
        elastic_2r::simulate(&robot, &q0, &qd0, &Control::Free, &settings).expect("simulates");
    assert_eq!(run.len(), 101);
    let e0 = seed_energy(&p, &run[0]);
    assert!(e0 > 1.0, "a non-trivial initial energy: {e0}");
    let mut moved = 0.0f64;
    for s in &run {
        let e = seed_energy(&p, s);
        assert!(
            (e - e0).abs() <= 1e-9 * e0,
            "t = {}: E = {e}, E(0) = {e0}",
            s.t
        );
        assert_eq!(s.input_work, 0.0);
        moved = moved.max((s.q - q0).amax());
    }
    assert!(moved > 0.1, "the robot moved ({moved} rad)");
}

fn pd_run(dt: f64, duration: f64) -> Vec<Sample> {
    let robot = Planar2rElastic::default();
    let control = Control::MotorPd(MotorPd {
        reference: [0.8, -0.5],
        kp: [40.0, 20.0],
        kd: [2.0, 1.0],
    });
    let settings = elastic_2r::Settings {
        dt,
        duration,
        record_every: 1,
    };
    let zero = Vector4::zeros();
    elastic_2r::simulate(&robot, &zero, &zero, &control, &settings).expect("simulates")
}

/// Largest `|E(t) − E(0) − W(t)|` (seed energy) and `|E + U_c + D − (E(0) + U_c(0))|` of a run.
fn balance_errors(p: &Params, run: &[Sample]) -> (f64, f64) {
    let first = run[0];
    let (e0, total0) = (
        seed_energy(p, &first),
        seed_energy(p, &first) + first.controller_spring,
    );
    run.iter().fold((0.0f64, 0.0f64), |(a, b), s| {
        let e = seed_energy(p, s);
        (
            a.max((e - e0 - s.input_work).abs()),
            b.max((e + s.controller_spring + s.dissipated - total0).abs()),
        )
    })
}

#[test]
fn pd_controlled_elastic_2r_closes_its_energy_balance() {
    let p = Params::default();
    let run = pd_run(2.5e-5, 0.3);
    let first = run[0];
    let total0 = seed_energy(&p, &first) + first.controller_spring;
    assert!((first.controller_spring - 0.5 * (40.0 * 0.64 + 20.0 * 0.25)).abs() < 1e-12);
    // first law (the robot's energy changes by the work of the inputs) and the PD law (virtual
    // springs plus dampers account for that work)
    let (first_law, pd_law) = balance_errors(&p, &run);
    assert!(first_law <= 1e-9 * total0, "first law off by {first_law} J");
    assert!(pd_law <= 1e-9 * total0, "PD balance off by {pd_law} J");
    let last = run[run.len() - 1];
    assert!(
        last.dissipated > 0.1 * total0,
        "the dampers dissipated energy"
    );
    let peak = run
        .iter()
        .map(|s| s.deflection()[0].abs())
        .fold(0.0, f64::max);
    assert!(
        peak > 1e-2,
        "the step deflects the first transmission ({peak} rad)"
    );
}

#[test]
fn energy_balance_error_is_rk4_truncation() {
    // Halving the step divides the balance error by about 2⁴ = 16: it is the integrator's
    // truncation error, not a modelling error.
    let p = Params::default();
    let (coarse, _) = balance_errors(&p, &pd_run(2e-4, 0.3));
    let (fine, _) = balance_errors(&p, &pd_run(1e-4, 0.3));
    let ratio = coarse / fine;
    assert!(
        (12.0..=20.0).contains(&ratio),
        "error ratio {ratio} ({coarse} / {fine})"
    );
}

fn sns_run(duration: f64) -> (Planar4r, Vec<sns_path::Sample>) {
    let robot = Planar4r::default();
    let (q0, path, settings) = sns_path::seed_scenario(&robot, duration).expect("valid scenario");
    let samples =
        sns_path::run(&robot, &q0, &SVector::zeros(), &path, &settings).expect("SNS runs");
    (robot, samples)
}

/// Is there `u` with `lower ≤ u ≤ upper` and `J u = b` (up to `tol`)? A non-empty box slice has a
/// vertex with at least two joints at a bound: try every pair of free joints and every bound
/// combination of the other two.
fn box_reaches(
    j: &SMatrix<f64, 2, 4>,
    b: &Vector2<f64>,
    lower: &Vector4<f64>,
    upper: &Vector4<f64>,
    tol: f64,
) -> bool {
    for f0 in 0..4 {
        for f1 in f0 + 1..4 {
            let fixed: Vec<usize> = (0..4).filter(|&k| k != f0 && k != f1).collect();
            for combo in 0..4 {
                let mut u = Vector4::zeros();
                for (bit, &k) in fixed.iter().enumerate() {
                    u[k] = if combo >> bit & 1 == 0 {
                        lower[k]
                    } else {
                        upper[k]
                    };
                }
                let rest = b - j * u;
                let m = Matrix2::new(j[(0, f0)], j[(0, f1)], j[(1, f0)], j[(1, f1)]);
                let Some(inv) = m.try_inverse() else { continue };
                let free = inv * rest;
                u[f0] = free[0];
                u[f1] = free[1];
                let inside = (0..4).all(|k| u[k] >= lower[k] - tol && u[k] <= upper[k] + tol);
                if inside && (j * u - b).norm() <= tol {
                    return true;
                }
            }
        }
    }
    false
}

#[test]
fn sns_along_the_path_respects_bounds_executes_the_scaled_task_with_the_largest_scale() {
    // the task is scaled between t = 0.97 s and 1.13 s in the example
    let (robot, samples) = sns_run(1.3);
    assert_eq!(samples.len(), 1300);
    let mut scaled = 0;
    let mut at_bound = 0;
    for s in &samples {
        for (i, &a) in A.iter().enumerate() {
            assert!(
                s.lower[i] >= -a && s.upper[i] <= a,
                "t = {}: box within ±A",
                s.t
            );
            assert!(
                s.lower[i] <= s.qdd[i] && s.qdd[i] <= s.upper[i],
                "t = {}: joint {i} outside its box",
                s.t
            );
            if s.qdd[i] == s.lower[i] || s.qdd[i] == s.upper[i] {
                at_bound += 1;
            }
        }
        // J and J̇q̇ recomputed here: J from the generated Jacobian at the sample's q, the drift
        // from central differences of J along q̇.
        let j6 = robot.tool_jacobian(&s.q);
        let j = SMatrix::<f64, 2, 4>::from_fn(|r, c| j6[(r, c)]);
        let h = 1e-6;
        let (jp, jm) = (
            robot.tool_jacobian(&(s.q + s.qd * h)),
            robot.tool_jacobian(&(s.q - s.qd * h)),
        );
        let jdot = SMatrix::<f64, 2, 4>::from_fn(|r, c| (jp[(r, c)] - jm[(r, c)]) / (2.0 * h));
        let drift = jdot * s.qd;
        assert!(
            (drift - s.drift).norm() <= 1e-6 * (1.0 + drift.norm()),
            "t = {}: drift {drift} vs {}",
            s.t,
            s.drift
        );
        let executed = j * s.qdd + drift;
        assert!(
            (executed - s.task * s.scale).norm() <= 1e-6 * (1.0 + s.task.norm()),
            "t = {}: J qdd + Jdot qd = {executed} vs s xdd = {}",
            s.t,
            s.task * s.scale
        );
        assert!((0.0..=1.0).contains(&s.scale));
        // the largest scale: s is reachable, a slightly larger one is not
        let tol = 1e-9 * (1.0 + s.task.norm());
        assert!(
            box_reaches(&j, &(s.task * s.scale - s.drift), &s.lower, &s.upper, tol),
            "t = {}",
            s.t
        );
        if s.scale < 1.0 {
            scaled += 1;
            let bigger = s.scale + 1e-6;
            assert!(
                !box_reaches(&j, &(s.task * bigger - s.drift), &s.lower, &s.upper, 1e-12),
                "t = {}: scale {} is not the largest",
                s.t,
                s.scale
            );
        }
    }
    assert!(
        scaled > 0,
        "the path asks for more than the bounds allow somewhere"
    );
    assert!(at_bound > 0, "some joint saturates");
}

#[test]
fn user_robot_matches_its_closed_forms() {
    let robot = ScaraElastic::default();
    let states = user_robot::sample_states(100);
    assert!(user_robot::regressor_residual(&robot, &states) < 1e-12);
    assert!(user_robot::mass_matrix_deviation(&robot, &states) < 1e-12);
    assert!(user_robot::gravity_deviation(&robot, &states) < 1e-12);
}
