//! Identification (`robodyn::identification`) against independent references:
//! - Pinocchio logs (tests/fixtures/identification, made by `make_identification.py`): torques
//!   from `pin.rnea` plus friction and offsets along Fourier trajectories of the Panda and the
//!   UR5. Noise free, the estimates equal the coefficients that the generated model computes
//!   from its parameters (the closed forms, an independent route from least squares) to 1e-9
//!   relative; from noisy positions only (filter and differentiate), within 3σ.
//! - Over many seeds of noise added in Rust to torques computed from the generated regressor,
//!   the normalized errors (estimate − truth)/σ are standard normal (≥ 90 % within ±2), which
//!   checks estimates and standard deviations together.
//! - The seed's elastic 2R simulated from its elastic-joint forward dynamics (link and motor
//!   measurements, zero link-side torques): the coefficients, stiffnesses included, to 1e-9.

use nalgebra::SVector;
use rand::Rng;
use robodyn::identification::columns::Extra;
use robodyn::identification::dataset::{Dataset, Layout};
use robodyn::identification::estimate::{Method, Options, identify, validate};
use robodyn::identification::preprocess::{Preprocess, preprocess};
use robodyn::identification::{Generated, RegressorModel};
use robodyn::model::Regressor;
use robodyn_tests::GeneratedModel;
use robodyn_tests::panda::{self, Panda};
use robodyn_tests::planar_2r_elastic::{Params, Planar2rElastic};
use robodyn_tests::sampling::rng;
use robodyn_tests::ur5::{self, Ur5};
use serde_json::Value;

/// A standard normal draw (Box–Muller).
fn normal(r: &mut impl Rng) -> f64 {
    let u: f64 = r.r#gen::<f64>().max(1e-300);
    let v: f64 = r.r#gen();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

fn fixture_path(name: &str) -> String {
    format!(
        "{}/fixtures/identification/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn read(name: &str, layout: &Layout) -> Dataset {
    let path = fixture_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    Dataset::from_csv(&text, &path, layout).unwrap_or_else(|e| panic!("{e}"))
}

fn friction_truth(robot: &str) -> Vec<f64> {
    let path = fixture_path("identification.json");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("fixture")).expect("json");
    let f = &v["friction"][robot];
    ["fv", "fc", "offset"]
        .iter()
        .flat_map(|k| {
            f[k].as_array()
                .expect("array")
                .iter()
                .map(|x| x.as_f64().expect("number"))
        })
        .collect()
}

fn all_friction(n: usize) -> Extra {
    Extra {
        viscous: (0..n).collect(),
        coulomb: (0..n).collect(),
        smooth_sign: None,
        offset: (0..n).collect(),
    }
}

fn truth<R: Regressor<N, P>, const N: usize, const P: usize>(robot: &R, name: &str) -> Vec<f64> {
    let mut t: Vec<f64> = robot.coefficients().iter().copied().collect();
    t.extend(friction_truth(name));
    t
}

#[test]
fn panda_noise_free_pinocchio_log_gives_the_closed_form_coefficients() {
    let robot = Panda::from_values(&[]);
    let model = Generated::<_, { panda::NQ }, { panda::P }>(robot.clone());
    let layout = Layout::rigid(model.coordinates());
    let train =
        preprocess(&read("panda_train.csv", &layout), &Preprocess::none()).expect("preprocess");
    let extra = all_friction(7);
    let want = truth(&robot, "panda");
    for method in [Method::Ols, Method::Wls] {
        let fit = identify(
            &model,
            &extra,
            &train,
            &Options {
                method,
                ..Options::default()
            },
        )
        .expect("identify");
        assert_eq!(fit.samples_used, 1000);
        let mut worst = 0.0f64;
        for (k, (got, want)) in fit.estimate.iter().zip(&want).enumerate() {
            let rel = (got - want).abs() / want.abs();
            worst = worst.max(rel);
            assert!(
                rel < 1e-9,
                "{method:?} {}: {got} vs {want} ({rel:.2e})",
                fit.names[k]
            );
        }
        eprintln!(
            "panda {method:?}: worst relative error {worst:.2e}, condition number {:.3e}",
            fit.condition_number
        );
        let holdout =
            preprocess(&read("panda_holdout.csv", &layout), &Preprocess::none()).expect("holdout");
        let v = validate(&model, &extra, &fit, &holdout).expect("validate");
        assert!(
            v.relative_rms.iter().all(|r| *r < 1e-9),
            "{:?}",
            v.relative_rms
        );
    }
}

#[test]
fn ur5_noisy_positions_only_log_is_recovered_within_three_sigma() {
    let robot = Ur5::from_values(&[]);
    let model = Generated::<_, { ur5::NQ }, { ur5::P }>(robot.clone());
    let layout = Layout::rigid(model.coordinates());
    let data = read("ur5_positions.csv", &layout);
    assert!(data.qd.is_none() && data.qdd.is_none());
    // 500 Hz log: 20 Hz zero-phase low-pass of the positions, central differences, the same
    // filter on observation rows and torques in parallel, decimation to 41.7 Hz (about twice the
    // cutoff, so that the residuals stay close to white)
    let opts = Preprocess {
        cutoff: Some(20.0),
        order: 4,
        trim: None,
        decimate: Some(12),
    };
    let samples = preprocess(&data, &opts).expect("preprocess");
    let fit = identify(&model, &all_friction(6), &samples, &Options::default()).expect("identify");
    let want = truth(&robot, "ur5");
    assert_eq!(want.len(), fit.names.len());
    let mut worst = 0.0f64;
    for (k, want) in want.iter().enumerate() {
        let z = (fit.estimate[k] - want) / fit.std[k];
        worst = worst.max(z.abs());
        assert!(
            z.abs() <= 3.0,
            "{}: {} vs {} (std {}, z = {z:.2})",
            fit.names[k],
            fit.estimate[k],
            want,
            fit.std[k]
        );
    }
    // the torque noise of the fixture is 0.05 N m; the filter keeps the band below 20 Hz
    eprintln!(
        "ur5 positions only: {} samples, worst |z| {worst:.2}, noise std {:?}",
        fit.samples_used, fit.noise_std
    );
}

#[test]
fn normalized_errors_over_seeds_are_standard_normal() {
    let robot = Panda::from_values(&[]);
    let model = Generated::<_, { panda::NQ }, { panda::P }>(robot.clone());
    let layout = Layout::rigid(model.coordinates());
    let mut base =
        preprocess(&read("panda_train.csv", &layout), &Preprocess::none()).expect("preprocess");
    // every 4th sample keeps the test quick
    let keep: Vec<usize> = (0..base.len()).step_by(4).collect();
    for v in [&mut base.q, &mut base.qd, &mut base.qdd, &mut base.tau] {
        *v = keep.iter().map(|&i| v[i].clone()).collect();
    }
    base.t = keep.iter().map(|&i| base.t[i]).collect();
    let a = robot.coefficients();
    let exact: Vec<SVector<f64, { panda::NQ }>> = (0..base.len())
        .map(|i| {
            let s = |v: &Vec<f64>| SVector::<f64, { panda::NQ }>::from_column_slice(v);
            robot.regressor(&s(&base.q[i]), &s(&base.qd[i]), &s(&base.qdd[i])) * a
        })
        .collect();
    let sigma = [0.3, 0.5, 0.2, 0.2, 0.05, 0.05, 0.02];
    let (mut inside, mut total) = (0usize, 0usize);
    for seed in 0..40u64 {
        let mut r = rng(0x1d_0000 + seed);
        let mut s = base.clone();
        for (tau, e) in s.tau.iter_mut().zip(&exact) {
            for j in 0..7 {
                tau[j] = e[j] + sigma[j] * normal(&mut r);
            }
        }
        let fit = identify(&model, &Extra::none(), &s, &Options::default()).expect("identify");
        for k in 0..panda::P {
            let z = (fit.estimate[k] - a[k]) / fit.std[k];
            total += 1;
            inside += usize::from(z.abs() <= 2.0);
        }
    }
    let fraction = inside as f64 / total as f64;
    eprintln!(
        "normalized errors within ±2: {:.2} % of {total}",
        100.0 * fraction
    );
    assert!(fraction >= 0.90, "{fraction}");
    // and not absurdly inside (σ overestimated would also pass ≥ 90 %): a standard normal has
    // 95.4 % within ±2 and 68.3 % within ±1
    assert!(fraction <= 0.99, "{fraction}");
}

/// The seed's elastic 2R under motor torques `τm(t)` (Fourier series), integrated with RK4 from
/// rest; every state logged with its exact acceleration from forward dynamics.
#[test]
fn elastic_2r_link_and_motor_measurements_give_the_coefficients() {
    let robot = Planar2rElastic::new(Params::default());
    let model = Generated::<_, 4, 7>(robot.clone());
    let layout = Layout {
        coordinates: model.coordinates(),
        actuated: vec![false, false, true, true],
        motor: vec![false, false, true, true],
    };
    let torque = |t: f64| {
        let w = 2.0 * std::f64::consts::PI * 0.5;
        SVector::<f64, 4>::new(
            0.0,
            0.0,
            0.8 * (w * t).sin() + 0.3 * (3.0 * w * t).cos() - 0.3,
            0.4 * (2.0 * w * t).sin() - 0.2 * (w * t).cos() + 0.2,
        )
    };
    let f = |t: f64, x: &SVector<f64, 8>| -> SVector<f64, 8> {
        let q = x.fixed_rows::<4>(0).into_owned();
        let qd = x.fixed_rows::<4>(4).into_owned();
        let qdd = robot
            .forward_dynamics(&q, &qd, &torque(t))
            .expect("forward dynamics");
        let mut d = SVector::<f64, 8>::zeros();
        d.fixed_rows_mut::<4>(0).copy_from(&qd);
        d.fixed_rows_mut::<4>(4).copy_from(&qdd);
        d
    };
    let h = 1e-3;
    let mut x = SVector::<f64, 8>::zeros();
    let (mut t, mut q, mut qd, mut qdd, mut tau) = (vec![], vec![], vec![], vec![], vec![]);
    for i in 0..4000 {
        let ti = i as f64 * h;
        if i % 5 == 0 {
            let dx = f(ti, &x);
            t.push(ti);
            q.push(x.fixed_rows::<4>(0).iter().copied().collect::<Vec<_>>());
            qd.push(x.fixed_rows::<4>(4).iter().copied().collect::<Vec<_>>());
            qdd.push(dx.fixed_rows::<4>(4).iter().copied().collect::<Vec<_>>());
            tau.push(torque(ti).iter().copied().collect::<Vec<_>>());
        }
        let k1 = f(ti, &x);
        let k2 = f(ti + h / 2.0, &(x + k1 * (h / 2.0)));
        let k3 = f(ti + h / 2.0, &(x + k2 * (h / 2.0)));
        let k4 = f(ti + h, &(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    // through CSV, as a user's log would come
    let mut csv = String::from("t");
    for prefix in ["q", "qd", "qdd"] {
        for c in &layout.coordinates {
            csv.push_str(&format!(",{prefix}.{c}"));
        }
    }
    csv.push_str(",tau.thetam1,tau.thetam2\n");
    for i in 0..t.len() {
        let mut row = vec![t[i]];
        row.extend(&q[i]);
        row.extend(&qd[i]);
        row.extend(&qdd[i]);
        row.extend(&tau[i][2..]);
        csv.push_str(
            &row.iter()
                .map(|v| format!("{v:e}"))
                .collect::<Vec<_>>()
                .join(","),
        );
        csv.push('\n');
    }
    let data = Dataset::from_csv(&csv, "elastic.csv", &layout).expect("csv");
    assert!(data.tau.iter().all(|r| r[0] == 0.0 && r[1] == 0.0));
    let samples = preprocess(&data, &Preprocess::none()).expect("preprocess");
    let fit = identify(
        &model,
        &Extra::none(),
        &samples,
        &Options {
            method: Method::Ols,
            ..Options::default()
        },
    )
    .expect("identify");
    let want = robot.coefficients();
    assert_eq!(
        fit.names,
        <Planar2rElastic as Regressor<4, 7>>::COEFFICIENTS.map(String::from)
    );
    for k in 0..7 {
        let rel = (fit.estimate[k] - want[k]).abs() / want[k].abs();
        assert!(
            rel < 1e-9,
            "{}: {} vs {} ({rel:.2e})",
            fit.names[k],
            fit.estimate[k],
            want[k]
        );
    }
    // without the motor-side columns the log is refused, naming them
    let link_only = "t,q.theta1,q.theta2,tau.thetam1,tau.thetam2\n0,0,0,0,0\n";
    let e = Dataset::from_csv(link_only, "link.csv", &layout)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("q.thetam1, q.thetam2") && e.contains("motor-side"),
        "{e}"
    );
}
