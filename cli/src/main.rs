//! The `robodyn` command-line tool.

mod sns_cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// robodyn: symbolic robot dynamics to specialized Rust code.
#[derive(Parser, Debug)]
#[command(name = "robodyn", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
enum Command {
    /// SNS redundancy resolution of one task under joint bounds (JSON, or --explain for the steps).
    Sns(sns_cmd::SnsArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        None => {
            println!("robodyn");
            ExitCode::SUCCESS
        }
        Some(Command::Sns(args)) => match sns_cmd::run(&args) {
            Ok(text) => {
                println!("{text}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {}", e.message);
                ExitCode::from(e.code)
            }
        },
    }
}
