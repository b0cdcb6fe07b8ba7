//! The `robodyn` command-line tool.

mod import_cmd;

use clap::{Parser, Subcommand};

/// robodyn: symbolic robot dynamics to specialized Rust code.
#[derive(Parser, Debug)]
#[command(name = "robodyn", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
enum Command {
    /// Convert the chain between two links of a URDF into a robodyn model file.
    Import(import_cmd::ImportArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Import(args) => import_cmd::run(args),
    };
    if let Err(message) = result {
        eprintln!("error: {message}");
        std::process::exit(2);
    }
}
