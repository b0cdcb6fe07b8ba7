//! SNS at the acceleration level on the seed's planar 4R (`models/planar_4r.toml`) along a
//! Cartesian circle: starts at rest in the seed's configuration q = (0, π/2, 0, π/2), tracks one
//! turn of a 0.06 m circle in 2 s (quintic time law) with a PD tracking law, under the seed's
//! acceleration limits A = (9, 6, 4, 2) rad/s² shaped with position and velocity limits over the
//! 1 ms control period. Writes `target/examples/sns_4r.svg` (joint accelerations against their
//! bounds, the task scale, the tool path).
//!
//! `cargo run -p robodyn-examples --example sns_4r_path`

use nalgebra::SVector;
use robodyn_examples::planar_4r::Planar4r;
use robodyn_examples::plot::{Corner, PALETTE, Panel, Series, write_svg};
use robodyn_examples::sns_path::{
    EXAMPLE_POSITION_LIMITS, EXAMPLE_VELOCITY_LIMITS, SEED_ACCELERATION_LIMITS as A, Sample, run,
    seed_scenario,
};
use robodyn_examples::{ExampleError, output_path};

fn main() {
    if let Err(e) = example() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn example() -> Result<(), ExampleError> {
    let robot = Planar4r::default();
    let (q0, path, settings) = seed_scenario(&robot, 2.6)?;
    let samples = run(&robot, &q0, &SVector::zeros(), &path, &settings)?;

    let p0 = robot.tool_pose(&q0).position;
    let scaled: Vec<&Sample> = samples.iter().filter(|s| s.scale < 1.0).collect();
    let (min_scale, t_min) =
        samples.iter().fold(
            (1.0, 0.0),
            |m, s| if s.scale < m.0 { (s.scale, s.t) } else { m },
        );
    let err = |s: &Sample| (s.x - s.x_des).norm();
    let max_err = samples.iter().map(err).fold(0.0, f64::max);
    let last = &samples[samples.len() - 1];
    let at_bound: [usize; 4] = std::array::from_fn(|i| {
        samples
            .iter()
            .filter(|s| s.qdd[i] == s.upper[i] || s.qdd[i] == s.lower[i])
            .count()
    });
    let peak_v: [f64; 4] =
        std::array::from_fn(|i| samples.iter().map(|s| s.qd[i].abs()).fold(0.0, f64::max));
    let (q_min, q_max) = EXAMPLE_POSITION_LIMITS;
    let violation = samples
        .iter()
        .flat_map(|s| (0..4).map(move |i| (s.q[i] - q_max[i]).max(q_min[i] - s.q[i])))
        .fold(f64::NEG_INFINITY, f64::max);
    println!("SNS (optimal) at the acceleration level, planar 4R, circle of radius 0.06 m in 2 s");
    println!(
        "  start q = (0, pi/2, 0, pi/2), tool at ({:.3}, {:.3}) m; {} periods of {} s",
        p0[0],
        p0[1],
        samples.len(),
        settings.dt
    );
    println!(
        "  limits: |qdd| <= {A:?} rad/s^2, |qd| <= {EXAMPLE_VELOCITY_LIMITS:?} rad/s, |q| <= 2.8 rad"
    );
    match (scaled.first(), scaled.last()) {
        (Some(a), Some(b)) => println!(
            "  task scaled (s < 1) in {} periods, from t = {:.3} s to t = {:.3} s; min s = {:.4} at t = {:.3} s",
            scaled.len(),
            a.t,
            b.t,
            min_scale,
            t_min
        ),
        _ => println!("  the task was never scaled"),
    }
    println!("  periods with a joint at a bound of its box, per joint: {at_bound:?}");
    println!(
        "  periods with relaxed (inconsistent) shaping: {}",
        samples.iter().filter(|s| s.relaxed).count()
    );
    println!("  peak |qd| = {peak_v:.3?} rad/s");
    println!("  largest position-limit excursion {violation:.3} rad (negative: never reached)");
    println!(
        "  tracking error: max {:.3e} m, final {:.3e} m",
        max_err,
        err(last)
    );

    let path_svg = output_path("sns_4r.svg")?;
    write_svg(
        &path_svg,
        "SNS on the 4R along a circle: joint accelerations and task scale",
        (1200, 1150),
        (3, 2),
        &panels(&samples),
    )?;
    println!("wrote {}", path_svg.display());
    Ok(())
}

fn panels(samples: &[Sample]) -> Vec<Panel> {
    let curve = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        samples.iter().map(|s| (s.t, f(s))).collect()
    };
    let t_end = samples[samples.len() - 1].t;
    let mut out: Vec<Panel> = (0..4)
        .map(|i| Panel {
            title: format!("joint {}: acceleration and its bounds", i + 1),
            x_label: "t [s]".into(),
            y_label: format!("qdd{} [rad/s^2]", i + 1),
            series: vec![
                Series::solid(
                    format!("actuator limit +/-A{} = {}", i + 1, A[i]),
                    vec![(0.0, A[i]), (t_end, A[i])],
                    (185, 185, 185),
                ),
                Series::solid("", vec![(0.0, -A[i]), (t_end, -A[i])], (185, 185, 185)),
                Series::dashed(
                    "shaped bounds (pos., vel., acc.)",
                    curve(&|s| s.upper[i]),
                    PALETTE[3],
                ),
                Series::dashed("", curve(&|s| s.lower[i]), PALETTE[3]),
                Series::solid(
                    format!("qdd{} (SNS)", i + 1),
                    curve(&|s| s.qdd[i]),
                    PALETTE[0],
                ),
            ],
            // room below −A for the legend
            y_range: Some((-2.2 * A[i], 1.3 * A[i])),
            legend: Corner::LowerRight,
        })
        .collect();
    out.push(Panel {
        title: "task scaling factor s (J qdd + Jdot qd = s xdd)".into(),
        x_label: "t [s]".into(),
        y_label: "s [-]".into(),
        series: vec![Series::solid("s", curve(&|s| s.scale), PALETTE[4])],
        y_range: Some((0.0, 1.1)),
        legend: Corner::LowerLeft,
    });
    out.push(Panel {
        title: "tool path (axes not to scale)".into(),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        series: vec![
            Series::dashed(
                "desired",
                samples.iter().map(|s| (s.x_des[0], s.x_des[1])).collect(),
                (90, 90, 90),
            ),
            Series::solid(
                "executed",
                samples.iter().map(|s| (s.x[0], s.x[1])).collect(),
                PALETTE[0],
            ),
        ],
        y_range: None,
        legend: Corner::UpperRight,
    });
    out
}
