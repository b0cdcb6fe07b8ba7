//! `robodyn generate MODEL [-o FILE] [--quiet] [--timings]`: writes the generated Rust module of a
//! model, with a progress bar on a terminal and, on request, the time each stage took.

use crate::model_arg;
use crate::progress;
use robodyn_codegen::derivation::Derivation;
use robodyn_codegen::emit::module;
use robodyn_codegen::floating::FloatingDerivation;

/// Arguments of `robodyn generate`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  robodyn generate models/planar_4r.toml -o planar_4r.rs")]
pub struct GenerateArgs {
    /// Model file (`default` for the bundled seed model).
    pub model: String,
    /// Output file (default: standard output).
    #[arg(short = 'o', long = "output")]
    pub output: Option<std::path::PathBuf>,
    /// No progress bar (it is drawn only when standard error is a terminal anyway).
    #[arg(short = 'q', long = "quiet")]
    pub quiet: bool,
    /// Print the wall-clock time of each stage of generation to standard error.
    #[arg(long = "timings")]
    pub timings: bool,
}

/// Runs the subcommand.
pub fn run(args: &GenerateArgs) -> Result<(), String> {
    let robot = model_arg::load(&args.model)?;
    let bar = progress::generation_bar(&robot.name, args.quiet);
    let start = std::time::Instant::now();
    let mut entered: Vec<(robodyn_codegen::progress::Stage, std::time::Duration)> = Vec::new();
    let mut report = |stage| {
        entered.push((stage, start.elapsed()));
        if let Some(bar) = &bar {
            progress::enter(bar, stage);
        }
    };
    let result = generate(&robot, &mut report);
    let total = start.elapsed();
    if let Some(bar) = &bar {
        // the bar goes before anything else reaches the terminal
        bar.finish_and_clear();
    }
    if args.timings {
        eprint!("{}", stage_timings(&entered, total));
    }
    let (warnings, src) = result?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    match &args.output {
        Some(p) => std::fs::write(p, src).map_err(|e| format!("{}: {e}", p.display())),
        None => crate::model_arg::emit(&src),
    }
}

/// The warnings of the derivation and the module source, reporting each stage.
fn generate(
    robot: &robodyn_codegen::model::Robot,
    report: &mut dyn FnMut(robodyn_codegen::progress::Stage),
) -> Result<(Vec<String>, String), String> {
    if robot.is_floating() {
        let d = FloatingDerivation::with_progress(robot, report).map_err(|e| e.to_string())?;
        let src = robodyn_codegen::emit::floating::module(&d, &Default::default(), report)
            .map_err(|e| format!("internal error: {e}"))?;
        return Ok((robodyn_codegen::builder::floating_warnings(&d), src));
    }
    let d = Derivation::with_progress(robot, report).map_err(|e| e.to_string())?;
    let src = module::module_with_progress(&d, &Default::default(), report)
        .map_err(|e| format!("internal error: {e}"))?;
    Ok((robodyn_codegen::builder::warnings(&d), src))
}

/// One line per stage (its label and the seconds until the next stage began), then the total.
fn stage_timings(
    entered: &[(robodyn_codegen::progress::Stage, std::time::Duration)],
    total: std::time::Duration,
) -> String {
    let mut out = String::new();
    for (k, (stage, at)) in entered.iter().enumerate() {
        let end = entered.get(k + 1).map_or(total, |next| next.1);
        let secs = end.saturating_sub(*at).as_secs_f64();
        out.push_str(&format!("{:>36}  {secs:8.3} s\n", stage.label()));
    }
    out.push_str(&format!("{:>36}  {:8.3} s\n", "total", total.as_secs_f64()));
    out
}

#[cfg(test)]
mod tests {
    use super::stage_timings;
    use robodyn_codegen::progress::Stage;
    use std::time::Duration;

    #[test]
    fn each_stage_lasts_until_the_next_one_starts() {
        let entered = [
            (Stage::Mechanics, Duration::from_millis(0)),
            (Stage::Coefficients, Duration::from_millis(250)),
        ];
        let text = stage_timings(&entered, Duration::from_millis(1000));
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].trim_start().starts_with("mechanics") && lines[0].ends_with("0.250 s"));
        assert!(lines[1].ends_with("0.750 s"), "{}", lines[1]);
        assert!(lines[2].trim_start().starts_with("total") && lines[2].ends_with("1.000 s"));
    }
}
