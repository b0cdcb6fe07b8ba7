//! The `robodyn` command-line tool.

mod interaction_cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// robodyn: symbolic robot dynamics to specialized Rust code.
#[derive(Parser, Debug)]
#[command(name = "robodyn", version, about)]
struct Cli {
    /// Without a subcommand the tool keeps the skeleton's default behaviour (the main job).
    #[command(subcommand)]
    command: Option<Command>,
}

/// The subcommands; each lives in its own `*_cmd.rs` module.
#[derive(Subcommand, Debug)]
enum Command {
    /// Interaction matrices (image Jacobians) of point features for visual servoing, as JSON.
    Interaction(interaction_cmd::InteractionArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        None => {
            println!("robodyn");
            Ok(())
        }
        Some(Command::Interaction(args)) => interaction_cmd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
