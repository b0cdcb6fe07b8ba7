//! The fixed-size path runs the same kernel as the dynamic one: identical results, bit for bit,
//! on random problems of several sizes, for every method, including errors.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test code: unwraps of known-good values, index loops over parallel arrays

mod common;

use common::{Kind, random_problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::nalgebra::{SMatrix, SVector};
use robodyn::sns::{FixedSolver, Method, Options, solve};

fn compare<const M: usize, const N: usize>(rng: &mut ChaCha8Rng, cases: usize) -> usize {
    let mut solver = FixedSolver::<M, N>::new(Options::default());
    let mut compared = 0;
    for case in 0..cases {
        let kind = [Kind::Plain, Kind::FeasibleDrift, Kind::Shifted][case % 3];
        let p = random_problem(rng, M, N, kind);
        let problem = p.problem();
        let j = SMatrix::<f64, M, N>::from_iterator(p.j.iter().copied());
        let x = SVector::<f64, M>::from_iterator(p.x.iter().copied());
        let d =
            p.d.as_ref()
                .map(|d| SVector::<f64, M>::from_iterator(d.iter().copied()));
        let lo = SVector::<f64, N>::from_column_slice(&p.lo);
        let hi = SVector::<f64, N>::from_column_slice(&p.hi);
        for method in [Method::Basic, Method::Optimal, Method::ScaledPseudoinverse] {
            let dynamic = solve(&problem, method, &Options::default());
            let fixed = solver.solve(&j, &x, d.as_ref(), &lo, &hi, method);
            match (dynamic, fixed) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a.u.as_slice(), b.u.as_slice(), "{method:?} {M}x{N}");
                    assert_eq!(a.scale, b.scale);
                    assert_eq!(a.norm, b.norm);
                    assert_eq!(a.rank, b.rank);
                    assert_eq!(a.task_residual, b.task_residual);
                    let fixed_sat: Vec<usize> =
                        (0..N).filter(|&i| b.status[i].bound().is_some()).collect();
                    assert_eq!(a.saturated_joints(), fixed_sat);
                    compared += 1;
                }
                (Err(a), Err(b)) => assert_eq!(a, b),
                (a, b) => panic!(
                    "dynamic {:?} vs fixed {:?}",
                    a.map(|s| s.scale),
                    b.map(|s| s.scale)
                ),
            }
        }
    }
    compared
}

#[test]
fn fixed_and_dynamic_paths_agree_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(1234);
    let mut compared = 0;
    compared += compare::<6, 7>(&mut rng, 200);
    compared += compare::<3, 7>(&mut rng, 100);
    compared += compare::<2, 4>(&mut rng, 100);
    compared += compare::<4, 4>(&mut rng, 100);
    compared += compare::<1, 1>(&mut rng, 50);
    compared += compare::<1, 3>(&mut rng, 50);
    assert!(compared > 1000, "{compared}");
    let _ = rng.r#gen::<u8>();
}
