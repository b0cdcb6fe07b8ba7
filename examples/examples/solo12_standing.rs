//! solo12 (floating base, `models/solo12.toml`) standing on its four feet: gravity compensation
//! through the contact Jacobians, checked by the constrained forward dynamics
//! (`robodyn::constrained::kkt_solve`), as the base moves 5 cm forward and back over fixed feet.
//! Writes `target/examples/solo12_standing.svg` (vertical contact forces, hip and knee torques,
//! the centre of mass against the feet).
//!
//! `cargo run -p robodyn-examples --example solo12_standing`

use robodyn_examples::plot::{Corner, PALETTE, Panel, Series, write_svg};
use robodyn_examples::solo12::Solo12;
use robodyn_examples::solo12_standing::{G, LEGS, Sample, nominal, sweep};
use robodyn_examples::{ExampleError, output_path};

fn main() {
    if let Err(e) = example() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn example() -> Result<(), ExampleError> {
    let robot = Solo12::default();
    let stance = nominal(&robot);
    let offsets: Vec<f64> = (0..=40).map(|k| -0.05 + 0.0025 * f64::from(k)).collect();
    let samples = sweep(&robot, &offsets)?;
    let weight = robot.total_mass() * G;
    let worst_a = samples
        .iter()
        .map(|s| s.support.acceleration)
        .fold(0.0, f64::max);
    let worst_gap = samples
        .iter()
        .map(|s| s.support.force_gap)
        .fold(0.0, f64::max);
    let worst_sum = samples
        .iter()
        .map(|s| (s.support.forces.iter().map(|f| f[2]).sum::<f64>() - weight).abs())
        .fold(0.0, f64::max);
    let mid = &samples[samples.len() / 2];
    println!("solo12 standing on four point contacts (floating base, 18 velocity coordinates)");
    println!(
        "  base height {:.4} m, mass {:.4} kg, weight {:.4} N",
        stance.q[2],
        robot.total_mass(),
        weight
    );
    println!(
        "  nominal stance: vertical forces {:.3?} N, joint torques {:.4?} N m",
        mid.support.forces.map(|f| f[2]),
        mid.support.tau.as_slice()
    );
    println!(
        "  over {} base offsets in [-5, 5] cm: |sum fz - m g| <= {worst_sum:.2e} N, constrained forward dynamics |a| <= {worst_a:.2e}, its contact forces within {worst_gap:.2e} N",
        samples.len()
    );
    let path = output_path("solo12_standing.svg")?;
    write_svg(
        &path,
        "solo12 standing: gravity compensation through the four contacts as the base moves over the feet",
        (1200, 900),
        (2, 2),
        &panels(&samples, weight, &stance.feet),
    )?;
    println!("wrote {}", path.display());
    Ok(())
}

fn panels(samples: &[Sample], weight: f64, feet: &[nalgebra::Vector3<f64>; 4]) -> Vec<Panel> {
    let cm = |s: &Sample| 100.0 * s.offset;
    let (x0, x1) = (cm(&samples[0]), cm(&samples[samples.len() - 1]));
    let per_leg = |f: &dyn Fn(&Sample, usize) -> f64| -> Vec<Series> {
        (0..4)
            .map(|k| {
                Series::solid(
                    LEGS[k],
                    samples.iter().map(|s| (cm(s), f(s, k))).collect(),
                    PALETTE[k],
                )
            })
            .collect()
    };
    let mut forces = per_leg(&|s, k| s.support.forces[k][2]);
    forces.push(Series::dashed(
        "m g / 4",
        vec![(x0, weight / 4.0), (x1, weight / 4.0)],
        (120, 120, 120),
    ));
    let front = 100.0 * feet[0][0];
    let hind = 100.0 * feet[2][0];
    vec![
        Panel {
            title: "vertical contact force per foot (minimum norm)".into(),
            x_label: "base offset [cm]".into(),
            y_label: "fz [N]".into(),
            series: forces,
            y_range: None,
            legend: Corner::UpperRight,
        },
        Panel {
            title: "hip flexion (HFE) torques".into(),
            x_label: "base offset [cm]".into(),
            y_label: "tau [N m]".into(),
            series: per_leg(&|s, k| s.support.tau[3 * k + 1]),
            y_range: None,
            legend: Corner::UpperRight,
        },
        Panel {
            title: "knee (KFE) torques".into(),
            x_label: "base offset [cm]".into(),
            y_label: "tau [N m]".into(),
            series: per_leg(&|s, k| s.support.tau[3 * k + 2]),
            y_range: None,
            legend: Corner::UpperRight,
        },
        Panel {
            title: "centre of mass between the front and hind feet".into(),
            x_label: "base offset [cm]".into(),
            y_label: "x [cm]".into(),
            series: vec![
                Series::solid(
                    "centre of mass",
                    samples.iter().map(|s| (cm(s), 100.0 * s.com[0])).collect(),
                    PALETTE[4],
                ),
                Series::dashed("front feet", vec![(x0, front), (x1, front)], PALETTE[0]),
                Series::dashed("hind feet", vec![(x0, hind), (x1, hind)], PALETTE[2]),
            ],
            y_range: None,
            legend: Corner::LowerRight,
        },
    ]
}
