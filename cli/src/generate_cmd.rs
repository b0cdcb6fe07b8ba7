//! `robodyn generate MODEL [-o FILE] [--quiet]`: writes the generated Rust module of a model,
//! with a progress bar on a terminal.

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
}

/// Runs the subcommand.
pub fn run(args: &GenerateArgs) -> Result<(), String> {
    let robot = model_arg::load(&args.model)?;
    let bar = progress::generation_bar(&robot.name, args.quiet);
    let mut report = |stage| {
        if let Some(bar) = &bar {
            progress::enter(bar, stage);
        }
    };
    let result = generate(&robot, &mut report);
    if let Some(bar) = &bar {
        // the bar goes before anything else reaches the terminal
        bar.finish_and_clear();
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
