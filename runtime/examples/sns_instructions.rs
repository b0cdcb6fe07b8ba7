//! Instruction-count harness for the SNS benchmark's scaled cases (timing on a shared machine is
//! noisy; instruction counts are not). Builds the same `6x7/{velocity,acceleration}/
//! 2-saturated-scaled` problem as `benches/sns.rs` and solves it `REPS` times:
//!
//! `sns_instructions {vel|acc} {dyn|fix} {basic|optimal} REPS`
//!
//! Per-solve count: run under `valgrind --tool=callgrind` with `REPS` = 1 and 201 and divide the
//! difference of the collected instructions by 200.
#![allow(clippy::unwrap_used)] // a measurement harness on known-good data
use robodyn::nalgebra::{SMatrix, SVector};
use robodyn::sns::{FixedSolver, Method, Options, solve};
use std::hint::black_box;

#[path = "../benches/support/cases.rs"]
mod support;
use support::find;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let which = args[1].as_str(); // vel|acc
    let path = args[2].as_str(); // dyn|fix
    let method = match args[3].as_str() {
        "basic" => Method::Basic,
        _ => Method::Optimal,
    };
    let reps: usize = args[4].parse().unwrap();
    let p = find(6, which == "acc", |c, s| c == 2 && s < 1.0);
    let opts = Options::default();
    let mut acc = 0.0;
    if path == "dyn" {
        for _ in 0..reps {
            acc += black_box(solve(black_box(&p), method, &opts).unwrap()).scale;
        }
    } else {
        let j = SMatrix::<f64, 6, 7>::from_column_slice(p.jacobian().as_slice());
        let x = SVector::<f64, 6>::from_column_slice(p.task().as_slice());
        let d = p
            .drift()
            .map(|d| SVector::<f64, 6>::from_column_slice(d.as_slice()));
        let lo = SVector::<f64, 7>::from_column_slice(p.bounds().lower().as_slice());
        let hi = SVector::<f64, 7>::from_column_slice(p.bounds().upper().as_slice());
        let mut solver = FixedSolver::<6, 7>::new(opts);
        for _ in 0..reps {
            acc += black_box(
                solver
                    .solve(black_box(&j), black_box(&x), d.as_ref(), &lo, &hi, method)
                    .unwrap(),
            )
            .scale;
        }
    }
    println!("{acc}");
}
