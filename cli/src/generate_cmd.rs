//! `robodyn generate MODEL [-o FILE]`: writes the generated Rust module of a model.

use crate::model_arg;

/// Arguments of `robodyn generate`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  robodyn generate models/planar_4r.toml -o planar_4r.rs")]
pub struct GenerateArgs {
    /// Model file (`default` for the bundled seed model).
    pub model: String,
    /// Output file (default: standard output).
    #[arg(short = 'o', long = "output")]
    pub output: Option<std::path::PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: &GenerateArgs) -> Result<(), String> {
    let d = model_arg::derive(&args.model)?;
    for w in robodyn_codegen::builder::warnings(&d) {
        eprintln!("warning: {w}");
    }
    let src = robodyn_codegen::emit::module::module(&d, &Default::default())
        .map_err(|e| format!("internal error: {e}"))?;
    match &args.output {
        Some(p) => std::fs::write(p, src).map_err(|e| format!("{}: {e}", p.display())),
        None => crate::model_arg::emit(&src),
    }
}
