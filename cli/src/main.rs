//! The `robodyn` command-line tool.

use clap::Parser;

/// robodyn: symbolic robot dynamics to specialized Rust code.
#[derive(Parser, Debug)]
#[command(name = "robodyn", version, about)]
struct Cli {}

fn main() {
    let _cli = Cli::parse();
    println!("robodyn");
}
