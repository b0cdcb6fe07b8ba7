//! `robodyn excite MODEL -o traj.csv [--plot traj.svg]`: a periodic excitation trajectory
//! (finite Fourier series per joint, starting and ending at rest) optimized for a
//! well-conditioned observation matrix of the model's minimal coefficients within its position,
//! velocity and acceleration `limits` (see `robodyn::identification::excitation`). Writes the
//! trajectory as CSV (`t`, `q.`, `qd.`, `qdd.` columns, the convention of `robodyn identify`) and
//! prints the achieved condition number and the largest fraction of each limit used. For an
//! elastic robot the series prescribes the links; the motor columns are the exact motor motion
//! that makes the links follow it (the generated `elastic_inverse_dynamics`), and the
//! observation matrix has the rows of every coordinate.

use crate::evaluated_model::EvaluatedModel;
use crate::model_arg;
use crate::svg_plot::{self, Curve, Panel};
use indicatif::{ProgressBar, ProgressStyle};
use robodyn::identification::RegressorModel as _;
use robodyn::identification::excitation::{self, Criterion, Limits};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::Path;

/// Criterion on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CriterionArg {
    /// Condition number of the column-scaled observation matrix.
    Condition,
    /// log det of the information matrix.
    Logdet,
}

/// Arguments of `robodyn excite`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  robodyn excite models/panda.toml -o traj.csv --harmonics 5 --base-frequency 0.1 --plot traj.svg"
)]
pub struct ExciteArgs {
    /// Model file (`default` for the bundled seed model).
    pub model: String,
    /// Where to write the trajectory (CSV).
    #[arg(short = 'o', long = "output")]
    pub output: String,
    /// Harmonics per joint.
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// Base frequency [Hz].
    #[arg(long, default_value_t = 0.1)]
    pub base_frequency: f64,
    /// Periods written.
    #[arg(long, default_value_t = 1)]
    pub periods: usize,
    /// Sample rate [Hz] of the written trajectory (and of the limit checks).
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Fraction of each limit kept free.
    #[arg(long, default_value_t = 0.1)]
    pub margin: f64,
    /// Criterion.
    #[arg(long, value_enum, default_value_t = CriterionArg::Condition)]
    pub criterion: CriterionArg,
    /// Candidate trajectories evaluated.
    #[arg(long, default_value_t = 2000)]
    pub iterations: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Speed limit [rad/s or m/s] for joints whose model gives none.
    #[arg(long, default_value_t = 1.0)]
    pub default_velocity: f64,
    /// Joint trajectories as SVG.
    #[arg(long)]
    pub plot: Option<String>,
    /// Overrides a symbolic parameter's nominal value (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn fraction(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1} %", 100.0 * x)
    } else {
        "-".into()
    }
}

/// Runs the subcommand.
pub fn run(args: &ExciteArgs) -> Result<(), String> {
    let d = model_arg::derive(&args.model)?;
    if let Some(why) = d.jets.elastic.as_ref().and_then(|e| e.unsupported.as_ref()) {
        return Err(format!(
            "{}: excite prescribes the link motion of an elastic robot and takes the motors' from its exact inverse dynamics, which this model lacks: {why}",
            d.robot.path
        ));
    }
    if args.periods == 0 {
        return Err("--periods 0: at least one period".into());
    }
    if !(args.default_velocity.is_finite() && args.default_velocity > 0.0) {
        return Err(format!(
            "--default-velocity {}: must be positive",
            args.default_velocity
        ));
    }
    let params = model_arg::parameter_values(&d.robot, &args.set)?;
    let model = EvaluatedModel::new(&d, params);
    let names = d.robot.coordinate_names();
    let mut notes = Vec::new();
    let limits: Vec<Limits> = d
        .robot
        .joints
        .iter()
        .map(|j| {
            let l = &j.limits;
            let velocity = l.velocity.or_else(|| {
                notes.push(format!(
                    "{}: no velocity limit in the model, using {} (--default-velocity)",
                    j.name, args.default_velocity
                ));
                Some(args.default_velocity)
            });
            Limits {
                lower: l.lower,
                upper: l.upper,
                velocity,
                acceleration: l.acceleration,
            }
        })
        .collect();
    for n in &notes {
        eprintln!("note: {n}");
    }
    let opts = excitation::Options {
        harmonics: args.harmonics,
        base_frequency: args.base_frequency,
        rate: args.rate,
        margin: args.margin,
        criterion: match args.criterion {
            CriterionArg::Condition => Criterion::Condition,
            CriterionArg::Logdet => Criterion::LogDet,
        },
        iterations: args.iterations,
        seed: args.seed,
        ..excitation::Options::default()
    };
    let bar = (!args.quiet && std::io::stderr().is_terminal() && std::io::stdout().is_terminal())
        .then(|| {
            let b = ProgressBar::new(args.iterations as u64);
            if let Ok(s) = ProgressStyle::with_template("optimizing [{bar:40}] {pos}/{len} ({eta})")
            {
                b.set_style(s);
            }
            b
        });
    let e = excitation::optimize(&model, &limits, &opts, &|_| {
        if let Some(b) = &bar {
            b.inc(1);
        }
    })
    .map_err(|e| format!("{}: {e}", d.robot.path))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let rows = (args.periods as f64 * args.rate / args.base_frequency).round() as usize;
    let mut csv = String::from("t");
    for prefix in ["q", "qd", "qdd"] {
        for c in &names {
            let _ = write!(csv, ",{prefix}.{c}");
        }
    }
    csv.push('\n');
    let mut series = vec![Vec::new(); names.len()];
    for i in 0..=rows {
        let t = i as f64 / args.rate;
        let [q, qd, qdd] = model.full_motion(&e.trajectory.jet(t, model.jet_order().max(2)));
        let _ = write!(csv, "{t}");
        for v in q.iter().chain(&qd).chain(&qdd) {
            let _ = write!(csv, ",{v:e}");
        }
        csv.push('\n');
        for (s, v) in series.iter_mut().zip(&q) {
            s.push((t, *v));
        }
    }
    std::fs::write(&args.output, csv).map_err(|e| format!("{}: {e}", args.output))?;
    if let Some(path) = &args.plot {
        let panels: Vec<Panel> = names
            .iter()
            .zip(series)
            .map(|(c, points)| Panel {
                title: c.clone(),
                y_label: format!("q.{c}"),
                curves: vec![Curve {
                    label: "position".into(),
                    color: (31, 119, 180),
                    points,
                }],
            })
            .collect();
        svg_plot::write(
            Path::new(path),
            &format!("{}: excitation trajectory", d.robot.name),
            &panels,
        )?;
    }
    let mut out = format!(
        "excitation of {} ({} harmonics of {} Hz, {} period(s), {} rows at {} Hz) -> {}\ncondition number {:.4e}, log det {:.4}\nlargest fraction of each limit used:\n  {:<20} {:>10} {:>10} {:>12}\n",
        d.robot.name,
        args.harmonics,
        args.base_frequency,
        args.periods,
        rows + 1,
        args.rate,
        args.output,
        e.condition_number,
        e.log_det,
        "joint",
        "position",
        "velocity",
        "acceleration"
    );
    for (c, f) in names.iter().zip(&e.limit_fraction) {
        let _ = writeln!(
            out,
            "  {c:<20} {:>10} {:>10} {:>12}",
            fraction(f[0]),
            fraction(f[1]),
            fraction(f[2])
        );
    }
    model_arg::emit(&out)
}
