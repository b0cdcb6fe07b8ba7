//! Generic geometry: what the generator emits when nothing folds away.
//!
//! - Every generated function of every model in `models/` and `tests/models/` and of seeded
//!   random chains costs at most what the numeric recursion it replaces costs on the same model
//!   (`robodyn_codegen::mechanics::reference`: the same algorithms over opaque numbers).
//! - Random chains (random origins, axes and inertias, through the URDF importer) agree with the
//!   independent multibody oracle: `M(q)` and `τ(q, q̇, q̈)`, and `C(q, q̇) q̇ = c(q, q̇)`.

use rand::Rng;
use robodyn_codegen::derivation::{CoefficientSet, Derivation};
use robodyn_codegen::emit::stats::OpCount;
use robodyn_codegen::expr::{Id, Var, eval::Program};
use robodyn_codegen::mechanics::reference;
use robodyn_codegen::model::Robot;
use robodyn_tests::oracle::Oracle;
use robodyn_tests::random_chain;
use robodyn_tests::sampling::rng;

fn model_files() -> Vec<std::path::PathBuf> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in ["../models", "models"] {
        let mut found: Vec<_> = std::fs::read_dir(root.join(dir))
            .expect("model directory")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        found.sort();
        out.extend(found);
    }
    out
}

fn total(c: OpCount) -> usize {
    c.mul + c.add
}

/// Generated count ≤ numeric recursion count, function by function (a floating base's functions
/// against the floating-base recursions).
fn check_counts(robot: &Robot) {
    let pairs = if robot.is_floating() {
        let d = robodyn_codegen::floating::FloatingDerivation::new(robot).expect("derives");
        reference::floating_side_by_side(&d)
    } else {
        reference::side_by_side(&Derivation::new(robot).expect("derives"))
    };
    for (name, generated, rec) in pairs {
        assert!(
            total(generated) <= total(rec),
            "{}: {name}: generated {generated:?} costs more than the numeric recursion {rec:?}",
            robot.name
        );
    }
}

#[test]
fn generated_functions_cost_at_most_the_numeric_recursion_on_every_model() {
    for path in model_files() {
        let robot = robodyn_codegen::model::load(&path).expect("model loads");
        check_counts(&robot);
    }
}

#[test]
fn generated_functions_cost_at_most_the_numeric_recursion_on_random_chains() {
    // (12, 7): the longer a generic chain, the more a rotated force expanded into the next
    // moment costs (`Chain::force_to_parent`); before it, this chain's `c` cost more
    for (n, seed) in [(3, 1), (6, 1), (6, 2), (9, 3), (12, 7)] {
        check_counts(&random_chain::robot(n, seed));
    }
}

/// Evaluates `outputs` at a state, coefficients from `set`.
fn eval(d: &Derivation, set: &CoefficientSet, outputs: &[Id], x: &[Vec<f64>; 3]) -> Vec<f64> {
    let coefs = d.coefficient_values(set, &[]);
    let prog = Program::new(&d.arena, outputs);
    prog.eval(&|v| match v {
        Var::Q(i) => x[0][i as usize],
        Var::Qd(i) => x[1][i as usize],
        Var::Qdd(i) => x[2][i as usize],
        Var::Coef(k) => set.position(k as usize).map_or(f64::NAN, |p| coefs[p]),
        _ => f64::NAN,
    })
}

fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let scale = want.iter().fold(1.0_f64, |s, x| s.max(x.abs()));
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * scale,
            "{what}[{k}]: {g} against {w} (scale {scale})"
        );
    }
}

#[test]
fn random_chains_agree_with_the_multibody_oracle() {
    let mut r = rng(17);
    for (n, seed) in [(4, 5), (7, 6), (10, 7)] {
        let robot = random_chain::robot(n, seed);
        let d = Derivation::new(&robot).expect("derives");
        let oracle = Oracle::new(&robot, &[]);
        for _ in 0..5 {
            let x: [Vec<f64>; 3] =
                std::array::from_fn(|_| (0..n).map(|_| r.gen_range(-2.0..2.0)).collect());
            let m = eval(&d, &d.inertial, &d.mass_matrix.concat(), &x);
            let want_m = oracle.mass_matrix(&x[0]);
            let want_m: Vec<f64> = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| want_m[(i, j)])
                .collect();
            close(&format!("{} M", robot.name), &m, &want_m, 1e-12);
            let tau = eval(&d, &d.dynamic, &d.inverse_dynamics, &x);
            let want_tau = oracle.inverse_dynamics(&x[0], &x[1], &x[2]);
            close(
                &format!("{} tau", robot.name),
                &tau,
                want_tau.as_slice(),
                1e-12,
            );
            // C q̇ = c
            let cm = eval(&d, &d.inertial, &d.coriolis_matrix.concat(), &x);
            let cqd: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| cm[i * n + j] * x[1][j]).sum())
                .collect();
            let want_c = oracle.coriolis(&x[0], &x[1]);
            close(
                &format!("{} C qd", robot.name),
                &cqd,
                want_c.as_slice(),
                1e-12,
            );
        }
    }
}
