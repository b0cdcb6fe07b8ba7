//! A seeded random chain of generic revolute joints (see `robodyn_tests::random_chain`):
//!
//! - `cargo run -p robodyn-tests --example random_chain -- urdf N SEED` prints its URDF;
//! - `... -- toml N SEED` prints it as a robodyn model file (as `robodyn import` writes it);
//! - `cargo run --release -p robodyn-tests --example random_chain -- time N SEED` generates its
//!   module and prints the generation time, the source size and the operation counts.
use robodyn_codegen::emit::module::EmitOptions;

/// Generation allocates and frees millions of small expression and syntax nodes: mimalloc does
/// that in a fraction of the system allocator's time (the README's Speed section).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: random_chain (urdf|toml|time) JOINTS SEED";
    let (Some(cmd), Some(n), Some(seed)) = (args.first(), args.get(1), args.get(2)) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let (Ok(n), Ok(seed)) = (n.parse::<usize>(), seed.parse::<u64>()) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    match cmd.as_str() {
        "urdf" => print!("{}", robodyn_tests::random_chain::urdf(n, seed)),
        "toml" => print!("{}", robodyn_tests::random_chain::toml(n, seed)),
        "time" => {
            let robot = robodyn_tests::random_chain::robot(n, seed);
            let t = std::time::Instant::now();
            match robodyn_codegen::builder::generate_robot(&robot, &EmitOptions::default()) {
                Ok(src) => println!(
                    "{} joints: generated in {:.3} s, {} bytes",
                    n,
                    t.elapsed().as_secs_f64(),
                    src.len()
                ),
                Err(e) => {
                    eprintln!("{e}");
                    std::process::exit(1);
                }
            }
        }
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    }
}
