//! The seed's elastic 2R (`models/planar_2r_elastic.toml`) under PD control of the motor angles,
//! to a step reference, in the horizontal plane; RK4 with a 0.1 ms step for 4 s. Writes
//! `target/examples/elastic_2r.svg` (link and motor angles, deflections, energy balance) and
//! prints the final deflection and the energy bookkeeping.
//!
//! `cargo run -p robodyn-examples --example elastic_2r`

use nalgebra::Vector4;
use robodyn_examples::elastic_2r::{Control, MotorPd, Sample, Settings, simulate};
use robodyn_examples::planar_2r_elastic::Planar2rElastic;
use robodyn_examples::plot::{Corner, PALETTE, Panel, Series, write_svg};
use robodyn_examples::{ExampleError, output_path};

fn main() {
    if let Err(e) = example() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn example() -> Result<(), ExampleError> {
    let robot = Planar2rElastic::default();
    let pd = MotorPd {
        reference: [0.8, -0.5],
        kp: [40.0, 20.0],
        kd: [2.0, 1.0],
    };
    let control = Control::MotorPd(pd);
    let settings = Settings {
        dt: 1e-4,
        duration: 4.0,
        record_every: 20,
    };
    let zero = Vector4::zeros();
    let run = simulate(&robot, &zero, &zero, &control, &settings)?;
    let (first, last) = (run[0], run[run.len() - 1]);

    println!(
        "elastic 2R, PD on the motor angles to r = {:?} rad",
        pd.reference
    );
    println!(
        "  Kp = {:?} N m/rad, Kd = {:?} N m s/rad, RK4 dt = {} s, {} s",
        pd.kp, pd.kd, settings.dt, settings.duration
    );
    println!(
        "final t = {:.3} s: theta = ({:.6}, {:.6}) rad, theta_m = ({:.6}, {:.6}) rad",
        last.t, last.q[0], last.q[1], last.q[2], last.q[3]
    );
    let d = last.deflection();
    let peak = run
        .iter()
        .map(|s| s.deflection())
        .fold([0.0f64; 2], |m, d| {
            [m[0].max(d[0].abs()), m[1].max(d[1].abs())]
        });
    println!(
        "  final deflection theta - theta_m = ({:.3e}, {:.3e}) rad",
        d[0], d[1]
    );
    println!(
        "  peak |deflection| over the run    = ({:.4}, {:.4}) rad",
        peak[0], peak[1]
    );
    println!("energy bookkeeping [J]:");
    println!(
        "  E(0) = T + U_e = {:.9}, U_c(0) = {:.9}",
        first.energy(),
        first.controller_spring
    );
    println!(
        "  E(T) = {:.9} (T = {:.3e}, U_e = {:.3e}), U_c(T) = {:.3e}",
        last.energy(),
        last.kinetic,
        last.elastic,
        last.controller_spring
    );
    println!(
        "  work of the inputs W = {:.9}, dissipated by Kd: D = {:.9}",
        last.input_work, last.dissipated
    );
    println!(
        "  first law E(T) - E(0) - W           = {:.3e}",
        last.energy() - first.energy() - last.input_work
    );
    println!(
        "  E + U_c + D, final minus initial    = {:.3e}",
        last.energy() + last.controller_spring + last.dissipated
            - first.energy()
            - first.controller_spring
    );

    let path = output_path("elastic_2r.svg")?;
    write_svg(
        &path,
        "Elastic 2R: PD on the motor angles, step reference",
        (1000, 1000),
        (3, 1),
        &panels(&run, &pd),
    )?;
    println!("wrote {}", path.display());
    Ok(())
}

fn panels(run: &[Sample], pd: &MotorPd) -> Vec<Panel> {
    let curve = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        run.iter().map(|s| (s.t, f(s))).collect()
    };
    let t_end = run[run.len() - 1].t;
    let angles = Panel {
        title: "link angles theta (solid) and motor angles theta_m (dashed)".into(),
        x_label: "t [s]".into(),
        y_label: "angle [rad]".into(),
        series: vec![
            Series::solid("theta1", curve(&|s| s.q[0]), PALETTE[0]),
            Series::dashed("theta_m1", curve(&|s| s.q[2]), PALETTE[1]),
            Series::solid("theta2", curve(&|s| s.q[1]), PALETTE[2]),
            Series::dashed("theta_m2", curve(&|s| s.q[3]), PALETTE[3]),
            Series::dashed(
                "references r1, r2",
                vec![(0.0, pd.reference[0]), (t_end, pd.reference[0])],
                (120, 120, 120),
            ),
            Series::dashed(
                "",
                vec![(0.0, pd.reference[1]), (t_end, pd.reference[1])],
                (120, 120, 120),
            ),
        ],
        y_range: None,
        legend: Corner::MiddleRight,
    };
    let deflection = Panel {
        title: "elastic deflection theta - theta_m".into(),
        x_label: "t [s]".into(),
        y_label: "deflection [rad]".into(),
        series: vec![
            Series::solid("joint 1", curve(&|s| s.deflection()[0]), PALETTE[0]),
            Series::solid("joint 2", curve(&|s| s.deflection()[1]), PALETTE[2]),
        ],
        y_range: None,
        legend: Corner::UpperRight,
    };
    let e0 = run[0].energy() + run[0].controller_spring;
    let energy = Panel {
        title: "energy: robot E = T + U_e, controller springs U_c, dissipated D".into(),
        x_label: "t [s]".into(),
        y_label: "energy [J]".into(),
        series: vec![
            Series::solid("E = T + U_e", curve(&|s| s.energy()), PALETTE[0]),
            Series::solid("U_c", curve(&|s| s.controller_spring), PALETTE[1]),
            Series::solid("D", curve(&|s| s.dissipated), PALETTE[3]),
            Series::solid(
                "E(0) + U_c(0)",
                vec![(0.0, e0), (t_end, e0)],
                (170, 170, 170),
            ),
            Series::dashed(
                "E + U_c + D (stays at E(0) + U_c(0))",
                curve(&|s| s.energy() + s.controller_spring + s.dissipated),
                PALETTE[4],
            ),
        ],
        y_range: None,
        legend: Corner::MiddleRight,
    };
    vec![angles, deflection, energy]
}
