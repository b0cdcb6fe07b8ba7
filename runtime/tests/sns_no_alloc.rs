//! The fixed-size path never touches the heap: a counting global allocator sees no allocation,
//! reallocation or deallocation during thousands of solves (feasible, saturating, scaled,
//! infeasible; with and without drift; every method). This file holds a single test so that no
//! other test thread allocates meanwhile.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test code: unwraps of known-good values, index loops over parallel arrays

use std::alloc::System;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::nalgebra::{SMatrix, SVector};
use robodyn::sns::{FixedSolver, Method, Options};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn fixed_solver_does_not_allocate() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    // Inputs are prepared (and may allocate) before the measured region.
    let cases: Vec<_> = (0..500)
        .map(|i| {
            let j = SMatrix::<f64, 6, 7>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
            let x = SVector::<f64, 6>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
            let hi = SVector::<f64, 7>::from_fn(|_, _| rng.gen_range(0.2..2.0));
            let mut lo = -hi;
            if i % 5 == 0 {
                lo[0] = 0.1; // bounds excluding zero
            }
            let drift =
                (i % 2 == 0).then(|| SVector::<f64, 6>::from_fn(|_, _| rng.gen_range(-0.5..0.5)));
            (j, x, drift, lo, hi)
        })
        .collect();
    let mut solver = FixedSolver::<6, 7>::new(Options::default());
    let mut outcomes = [0usize; 2];
    let region = Region::new(GLOBAL);
    for (j, x, drift, lo, hi) in &cases {
        for method in [Method::Basic, Method::Optimal, Method::ScaledPseudoinverse] {
            match solver.solve(j, x, drift.as_ref(), lo, hi, method) {
                Ok(sol) => {
                    outcomes[0] += 1;
                    std::hint::black_box(sol);
                }
                Err(e) => {
                    outcomes[1] += 1;
                    std::hint::black_box(e);
                }
            }
        }
    }
    let stats = region.change();
    assert_eq!(stats.allocations, 0, "{stats:?}");
    assert_eq!(stats.reallocations, 0, "{stats:?}");
    assert_eq!(stats.deallocations, 0, "{stats:?}");
    assert!(outcomes[0] > 500 && outcomes[1] > 0, "{outcomes:?}");
    // The instrument itself works: the dynamic path, which allocates, is seen.
    let control = Region::new(GLOBAL);
    let v: Vec<f64> = std::hint::black_box(vec![1.0; 16]);
    drop(v);
    assert!(control.change().allocations >= 1);
}
