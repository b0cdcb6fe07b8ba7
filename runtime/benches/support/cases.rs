//! The seeded SNS problems of the benchmark, shared by `benches/sns.rs` and
//! `examples/sns_instructions.rs` (the instruction-count harness): 7 joints, random Jacobian,
//! bounds and reachable task, optionally with a drift term, picked by how basic SNS behaves on
//! them.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::nalgebra::{DMatrix, DVector};
use robodyn::sns::{Bounds, Method, Options, Problem, TraceStep, solve};

/// How many joints basic SNS saturates on `p`, and the task scale it reaches.
pub fn saturations(p: &Problem) -> (usize, f64) {
    let sol = solve(p, Method::Basic, &Options::traced()).expect("benchmark problem solvable");
    let steps = sol.trace.expect("trace").steps;
    let count = steps
        .iter()
        .filter(|s| matches!(s, TraceStep::Saturate { .. }))
        .count();
    (count, sol.scale)
}

/// The first seeded problem (m × 7) whose basic SNS run matches `want(saturations, scale)`.
pub fn find(m: usize, drift: bool, want: impl Fn(usize, f64) -> bool) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(42 + m as u64 + drift as u64);
    loop {
        let j = DMatrix::from_fn(m, 7, |_, _| rng.gen_range(-1.0..1.0));
        let hi: Vec<f64> = (0..7).map(|_| rng.gen_range(0.5..1.5)).collect();
        let dir = DVector::from_fn(7, |_, _| rng.gen_range(-1.0..1.0));
        let x = &j * dir * rng.gen_range(0.2..2.0);
        let mut p = Problem::new(j.clone(), x, Bounds::symmetric(&hi).unwrap()).unwrap();
        if drift {
            let ud = DVector::from_fn(7, |i, _| rng.gen_range(-0.3..0.3) * hi[i]);
            p = p.with_drift(-(&j * ud)).unwrap();
        }
        let (count, scale) = saturations(&p);
        if want(count, scale) {
            return p;
        }
    }
}
