//! Checks of the oracle against itself by routes that share no formula, so that agreement of the
//! generated code with the oracle means something: the projected Newton–Euler forces against
//! Lagrange's equations built from finite differences of the oracle's kinetic and potential
//! energies, the inertia matrix from the energy Hessian against Newton–Euler at rest, and the
//! standard regressor times the standard parameter values against the body-by-body forces, on
//! every model file at six parameter draws and states. The checks are
//! `robodyn_tests::oracle::checks::self_check` (shared with `oracle_trees.rs`).
//!
//! Tolerances: the exact routes (energy Hessian, Newton–Euler, regressor) agree to round-off
//! (1e-12 of the size of the terms); the finite-difference routes use fourth-order central
//! differences with h = 1e-3 (truncation ~ h⁴ |f⁽⁵⁾| / 30 ≈ 1e-13 relative, round-off ~ ε/h ≈ 1e-13,
//! both amplified by the sums over coordinates), checked at 1e-8.

use robodyn_tests::GeneratedModel;
use robodyn_tests::oracle::checks::self_check;
use robodyn_tests::oracle::{Oracle, load_robot};
use robodyn_tests::sampling::{draw_parameters, draw_state, rng};

fn check_model(file: &str, seed: u64) {
    let robot = load_robot(file);
    let mut rng = rng(seed);
    for trial in 0..6 {
        let values = draw_parameters(&robot, &mut rng);
        let oracle = Oracle::new(&robot, &values);
        let s = draw_state(&robot, &mut rng);
        self_check(&oracle, &s, &format!("model {}, trial {trial}", robot.name));
    }
}

macro_rules! self_checks {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                let seed = stringify!($name).bytes().map(u64::from).sum::<u64>();
                check_model(<$ty as GeneratedModel<$n, $p, $pm>>::MODEL_FILE, seed);
            }
        )*
    };
}

robodyn_tests::for_each_model!(self_checks);
