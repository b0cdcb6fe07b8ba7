//! The `robodyn` command-line tool: one module per subcommand (`*_cmd.rs`).
//!
//! Exit status: 0 on success, 1 when the input is wrong (a model file, a value, an infeasible
//! request; the message says what and where), 2 for command-line usage errors.

mod consistent_fit;
mod elastic_cmd;
mod eval_cmd;
mod evaluated_model;
mod excite_cmd;
mod generate_cmd;
mod identify_cmd;
mod import_cmd;
mod interaction_cmd;
mod model_arg;
mod progress;
mod reduce_cmd;
mod show_cmd;
mod sns_cmd;
mod svg_plot;
mod symbolic_inertia;
mod urdf_inertials;

use clap::{Parser, Subcommand};

/// Generation allocates and frees millions of small expression and syntax nodes; mimalloc does
/// that in a fraction of the system allocator's time (the README's Speed section).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// `mi_option_purge_delay` in mimalloc v2's `mimalloc.h` (the feature the workspace selects).
const PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// Keeps freed memory in the process instead of returning it to the system 10 ms after it is
/// freed: generation frees and reallocates hundreds of megabytes, and each page returned had
/// to be faulted in and zeroed again (on TALOS 2 s of system time, 0.7 s with this). The option
/// is set only if it holds mimalloc v2's default purge delay (10 ms), so that a renumbered
/// option is left alone.
#[allow(unsafe_code)]
fn keep_freed_memory() {
    // SAFETY: `mi_option_get` and `mi_option_set` read and write one entry of mimalloc's option
    // table; they take plain integers, are thread-safe and may be called at any time.
    unsafe {
        if libmimalloc_sys::mi_option_get(PURGE_DELAY) == 10 {
            libmimalloc_sys::mi_option_set(PURGE_DELAY, -1);
        }
    }
}
use std::process::ExitCode;

/// robodyn: symbolic robot dynamics to specialized Rust code.
///
/// Without a subcommand, shows the bundled default model (the elastic-joint planar 2R of the
/// seed's Exercise 1): its coordinates, parameters, minimal coefficients and M(q).
#[derive(Parser, Debug)]
#[command(name = "robodyn", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
enum Command {
    /// Print a model's coordinates, parameters, coefficients and M(q) for people (text or LaTeX).
    Show(show_cmd::ShowArgs),
    /// Write the generated Rust module of a model.
    Generate(generate_cmd::GenerateArgs),
    /// Evaluate a model's dynamics at a state and print JSON.
    Eval(eval_cmd::EvalArgs),
    /// Convert the chain between two links of a URDF into a robodyn model file.
    Import(import_cmd::ImportArgs),
    /// Interaction matrices (image Jacobians) of point features for visual servoing, as JSON.
    Interaction(interaction_cmd::InteractionArgs),
    /// Reduced dynamics with some coordinates held fixed: accelerations, constraint forces, and
    /// the torque for which the constraint force vanishes, as JSON.
    Reduce(reduce_cmd::ReduceArgs),
    /// SNS redundancy resolution of one task under joint bounds (JSON, or --explain for the
    /// steps); J from --jacobian or from a MODEL's frame.
    Sns(sns_cmd::SnsArgs),
    /// Identify the minimal dynamic coefficients from a logged motion (CSV): estimates, standard
    /// deviations, condition number, residuals; JSON, a table and an optional plot.
    Identify(identify_cmd::IdentifyArgs),
    /// Write a periodic excitation trajectory (Fourier series, at rest at both ends) optimized
    /// for identification within the model's limits, as CSV.
    Excite(excite_cmd::ExciteArgs),
    /// Motor trajectory and motor torques that make the links of an elastic-joint robot follow a
    /// link trajectory exactly (CSV in, CSV out).
    Elastic(elastic_cmd::ElasticArgs),
}

fn main() -> ExitCode {
    keep_freed_memory();
    let cli = Cli::parse();
    let result = match &cli.command {
        None => show_cmd::run(&show_cmd::ShowArgs::default_model()),
        Some(Command::Show(args)) => show_cmd::run(args),
        Some(Command::Generate(args)) => generate_cmd::run(args),
        Some(Command::Elastic(args)) => elastic_cmd::run(args),
        Some(Command::Eval(args)) => eval_cmd::run(args),
        Some(Command::Import(args)) => import_cmd::run(args),
        Some(Command::Interaction(args)) => interaction_cmd::run(args),
        Some(Command::Reduce(args)) => reduce_cmd::run(args),
        Some(Command::Identify(args)) => identify_cmd::run(args),
        Some(Command::Excite(args)) => excite_cmd::run(args),
        Some(Command::Sns(args)) => sns_cmd::run(args)
            .map_err(|e| e.message)
            .and_then(|text| model_arg::emit(&format!("{text}\n"))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            if message.contains(": error: ") {
                eprintln!("{message}");
            } else {
                eprintln!("error: {message}");
            }
            ExitCode::FAILURE
        }
    }
}
