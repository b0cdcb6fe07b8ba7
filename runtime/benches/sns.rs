//! SNS solve times: 7 joints, 6-D task (velocity level, and acceleration level with drift),
//! feasible and saturating cases, basic and optimal, dynamic and fixed-size paths; plus a 3-D
//! task on 7 joints where basic SNS saturates 3 joints and still executes the task fully, at both
//! levels. Each case is labelled with the number of joints basic SNS saturates.
//!
//! What a 6-D task on 7 joints can saturate: executed in full (`s = 1`) the free joints must span
//! the 6 task rows, so at most one joint is saturated; basic SNS may saturate a second one, after
//! which the 5 free joints lose rank and the task must be scaled (`2-saturated-scaled`). At the
//! maximum scale the optimal solution is (generically) a vertex of the LP with 2 joints at bounds
//! (6 equations, 8 unknowns `u, s`). Three saturated joints with a 6-D task happen only by
//! coincidence (a degenerate vertex), so the 3-saturated cases use a 3-D task.
//!
//! Run: `cargo bench -p robodyn --bench sns`.
#![allow(missing_docs, clippy::unwrap_used)] // criterion_group! emits an undocumented fn; setup unwraps known-good data

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
#[path = "support/cases.rs"]
mod support;
use robodyn::nalgebra::{SMatrix, SVector};
use robodyn::sns::{FixedSolver, Method, Options, Problem, solve};
use support::find;

struct Case {
    name: &'static str,
    problem: Problem,
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "6x7/velocity/feasible",
            problem: find(6, false, |c, s| c == 0 && s == 1.0),
        },
        Case {
            name: "6x7/velocity/1-saturated",
            problem: find(6, false, |c, s| c == 1 && s == 1.0),
        },
        Case {
            name: "6x7/velocity/2-saturated-scaled",
            problem: find(6, false, |c, s| c == 2 && s < 1.0),
        },
        Case {
            name: "6x7/acceleration/feasible",
            problem: find(6, true, |c, s| c == 0 && s == 1.0),
        },
        Case {
            name: "6x7/acceleration/1-saturated",
            problem: find(6, true, |c, s| c == 1 && s == 1.0),
        },
        Case {
            name: "6x7/acceleration/2-saturated-scaled",
            problem: find(6, true, |c, s| c == 2 && s < 1.0),
        },
        Case {
            name: "3x7/velocity/3-saturated",
            problem: find(3, false, |c, s| c == 3 && s == 1.0),
        },
        Case {
            name: "3x7/acceleration/3-saturated",
            problem: find(3, true, |c, s| c == 3 && s == 1.0),
        },
    ]
}

struct FixedInputs<const M: usize> {
    j: SMatrix<f64, M, 7>,
    x: SVector<f64, M>,
    drift: Option<SVector<f64, M>>,
    lo: SVector<f64, 7>,
    hi: SVector<f64, 7>,
}

fn fixed_inputs<const M: usize>(p: &Problem) -> FixedInputs<M> {
    FixedInputs {
        j: SMatrix::<f64, M, 7>::from_column_slice(p.jacobian().as_slice()),
        x: SVector::<f64, M>::from_column_slice(p.task().as_slice()),
        drift: p
            .drift()
            .map(|d| SVector::<f64, M>::from_column_slice(d.as_slice())),
        lo: SVector::<f64, 7>::from_column_slice(p.bounds().lower().as_slice()),
        hi: SVector::<f64, 7>::from_column_slice(p.bounds().upper().as_slice()),
    }
}

fn bench_fixed<const M: usize>(c: &mut Criterion, case: &Case, method: Method) {
    let FixedInputs {
        j,
        x,
        drift: d,
        lo,
        hi,
    } = fixed_inputs::<M>(&case.problem);
    let mut solver = FixedSolver::<M, 7>::new(Options::default());
    let name = format!("fixed/{}/{}", case.name, method.name());
    c.bench_function(&name, |b| {
        b.iter(|| {
            black_box(
                solver
                    .solve(black_box(&j), black_box(&x), d.as_ref(), &lo, &hi, method)
                    .expect("solvable"),
            )
        })
    });
}

fn benches(c: &mut Criterion) {
    let opts = Options::default();
    for case in cases() {
        for method in [Method::Basic, Method::Optimal] {
            let name = format!("dynamic/{}/{}", case.name, method.name());
            c.bench_function(&name, |b| {
                b.iter(|| {
                    black_box(solve(black_box(&case.problem), method, &opts).expect("solvable"))
                })
            });
            match case.problem.rows() {
                6 => bench_fixed::<6>(c, &case, method),
                3 => bench_fixed::<3>(c, &case, method),
                _ => unreachable!("benchmark sizes are 6x7 and 3x7"),
            }
        }
    }
}

criterion_group! {
    name = sns;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(700))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40);
    targets = benches
}
criterion_main!(sns);
