//! The seed's elastic 2R (reduced rotor model) with its tip on a Cartesian circle (centre
//! (0.5, 0.2) m, radius 0.15 m, 2 rad/s), starting 0.05 rad off the path: feedback linearization
//! with a tracking controller (error poles −10 … −13) against a PD on the motor angles with
//! gravity compensation that treats the joints as rigid. RK4, 0.1 ms, 4 s. Writes
//! `target/examples/elastic_2r_circle.svg` (link errors, tip error, motor torques) and prints the
//! final errors.
//!
//! `cargo run -p robodyn-examples --example elastic_2r_circle`

use robodyn::elastic::Tracking;
use robodyn_examples::elastic_circle::{Circle, Controller, Sample, simulate};
use robodyn_examples::planar_2r_elastic_simplified::Planar2rElasticSimplified;
use robodyn_examples::plot::{Corner, PALETTE, Panel, Series, write_svg};
use robodyn_examples::{ExampleError, output_path};

fn main() {
    if let Err(e) = example() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn example() -> Result<(), ExampleError> {
    let robot = Planar2rElasticSimplified::default();
    let p = robot.params();
    let circle = Circle {
        center: [0.5, 0.2],
        radius: 0.15,
        omega: 2.0,
        links: [p.l1, p.l2],
    };
    let poles = [-10.0, -11.0, -12.0, -13.0];
    let tracking = Tracking::from_poles(poles).map_err(|e| ExampleError::Plot(e.to_string()))?;
    let fl = Controller::Linearizing(tracking);
    let (kp, kd) = ([200.0, 150.0], [20.0, 15.0]);
    let pd = Controller::MotorPd { kp, kd };
    let offset = [0.05, -0.05];
    let (dt, duration) = (1e-4, 4.0);
    let a = simulate(&robot, &circle, &fl, offset, dt, duration, 20)?;
    let b = simulate(&robot, &circle, &pd, offset, dt, duration, 20)?;
    let worst_after = |r: &[Sample], t0: f64| {
        r.iter()
            .filter(|s| s.t >= t0)
            .fold(0.0f64, |m, s| m.max(s.tip_error))
    };
    println!(
        "elastic 2R (reduced rotor model), tip on a circle: R = 0.15 m, 2 rad/s, start 0.05 rad off"
    );
    println!(
        "  feedback linearization, poles {poles:?}: worst tip error over the last 2 s {:.3e} m",
        worst_after(&a, 2.0)
    );
    println!(
        "  motor PD (Kp = {kp:?}, Kd = {kd:?}) + gravity compensation: worst tip error over the last 2 s {:.3e} m",
        worst_after(&b, 2.0)
    );
    let path = output_path("elastic_2r_circle.svg")?;
    write_svg(
        &path,
        "Elastic 2R on a circle: feedback linearization vs motor PD",
        (1000, 1000),
        (3, 1),
        &panels(&a, &b),
    )?;
    println!("wrote {}", path.display());
    Ok(())
}

fn panels(a: &[Sample], b: &[Sample]) -> Vec<Panel> {
    let curve = |r: &[Sample], f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        r.iter().map(|s| (s.t, f(s))).collect()
    };
    let errors = Panel {
        title: "link errors q_d - q: feedback linearization (solid), motor PD (dashed)".into(),
        x_label: "t [s]".into(),
        y_label: "error [rad]".into(),
        series: vec![
            Series::solid("joint 1, FL", curve(a, &|s| s.error[0]), PALETTE[0]),
            Series::solid("joint 2, FL", curve(a, &|s| s.error[1]), PALETTE[2]),
            Series::dashed("joint 1, PD", curve(b, &|s| s.error[0]), PALETTE[1]),
            Series::dashed("joint 2, PD", curve(b, &|s| s.error[1]), PALETTE[3]),
        ],
        y_range: None,
        legend: Corner::UpperRight,
    };
    let tip = Panel {
        title: "tip distance to the desired point (log10)".into(),
        x_label: "t [s]".into(),
        y_label: "log10 error [m]".into(),
        series: vec![
            Series::solid(
                "feedback linearization",
                curve(a, &|s| s.tip_error.max(1e-16).log10()),
                PALETTE[0],
            ),
            Series::dashed(
                "motor PD",
                curve(b, &|s| s.tip_error.max(1e-16).log10()),
                PALETTE[1],
            ),
        ],
        y_range: None,
        legend: Corner::UpperRight,
    };
    let torques = Panel {
        title: "motor torques u".into(),
        x_label: "t [s]".into(),
        y_label: "torque [N m]".into(),
        series: vec![
            Series::solid("motor 1, FL", curve(a, &|s| s.torque[0]), PALETTE[0]),
            Series::solid("motor 2, FL", curve(a, &|s| s.torque[1]), PALETTE[2]),
            Series::dashed("motor 1, PD", curve(b, &|s| s.torque[0]), PALETTE[1]),
            Series::dashed("motor 2, PD", curve(b, &|s| s.torque[1]), PALETTE[3]),
        ],
        y_range: None,
        legend: Corner::UpperRight,
    };
    vec![errors, tip, torques]
}
