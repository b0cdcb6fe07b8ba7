//! The dynamic path reuses one set of working memory per thread: a solve on memory left by
//! earlier solves (of other sizes, methods and outcomes, errors included) gives bit for bit what
//! the same solve gives on a fresh thread, whose memory nothing has touched.
#![allow(clippy::unwrap_used)] // test code: unwraps of known-good values

mod common;

use common::{Kind, random_problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::sns::{Method, Options, SnsError, Solution, solve};

/// What a solve returns, as plain values: `u`, scale, task residual, rank, saturated joints.
type Outcome = (Vec<f64>, f64, f64, usize, Vec<usize>);

fn outcome(r: Result<Solution, SnsError>) -> Result<Outcome, SnsError> {
    r.map(|s| {
        let sat = s.saturated_joints();
        (
            s.u.as_slice().to_vec(),
            s.scale,
            s.task_residual,
            s.rank,
            sat,
        )
    })
}

#[test]
fn reused_working_memory_changes_nothing() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x2e05e);
    let mut problems = Vec::new();
    for case in 0..120 {
        let m = rng.gen_range(1..=6);
        let n = rng.gen_range(m..=9);
        let kind = [Kind::Plain, Kind::FeasibleDrift, Kind::Shifted][case % 3];
        let p = random_problem(&mut rng, m, n, kind);
        let problem = p.problem();
        let method = [Method::Basic, Method::Optimal, Method::ScaledPseudoinverse][case % 3];
        problems.push((problem, method));
    }
    // one thread, memory reused from problem to problem
    let reused: Vec<_> = problems
        .iter()
        .map(|(p, method)| outcome(solve(p, *method, &Options::default())))
        .collect();
    let mut errors = 0;
    for ((p, method), got) in problems.iter().zip(&reused) {
        let (p, method) = (p.clone(), *method);
        let fresh = std::thread::spawn(move || outcome(solve(&p, method, &Options::default())))
            .join()
            .unwrap();
        assert_eq!(got, &fresh, "{method:?}");
        errors += usize::from(fresh.is_err());
    }
    // the sequence mixes successes and failures
    assert!(errors > 0 && errors < problems.len(), "{errors} errors");
}
