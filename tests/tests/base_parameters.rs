//! The number of coefficients of the generated parametrizations against the numerical rank of
//! the oracle's standard-parameter regressor, for every model:
//! - `P` = rank of `Y_std(q, q̇, q̈)` (links, rotor inertias, stiffness, friction), with gravity;
//! - `P_INERTIAL` = rank of the inertial part (`q̇ = 0`, no gravity, link and rotor columns);
//! - the generated regressors have full column rank and lie in the span of the standard one
//!   (`rank [Y_std | Y] = rank Y_std`): they are reparametrizations, nothing more or less.
//!
//! Columns whose standard parameter value is structurally zero (exactly zero at two random
//! parameter draws) are removed first, as the generator removes them. Regressors are stacked over enough random states for at least four rows per
//! column; columns with a norm below 1e-9 of the largest are round-off and dropped; the others are
//! scaled to unit norm; singular values above 1e-9 of the largest are counted. That threshold sits
//! in the gap between round-off (≲ 1e-13) and the smallest genuine singular values (≳ 1e-7; the
//! xarm7 URDF's rounded angles 1.5708 create near-dependencies at ~1e-6 that the generator keeps on
//! purpose); the count at the usual 1e-4 is printed as well.

use nalgebra::DMatrix;
use robodyn::model::{InertialRegressor, Regressor};
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{dmat, svec};
use robodyn_tests::oracle::{Oracle, load_robot};
use robodyn_tests::rank::{numerical_rank, stack};
use robodyn_tests::sampling::{draw_parameters, draw_state, rng, seed_for};

const COLUMN_ZERO_TOL: f64 = 1e-9;
const RANK_RTOL: f64 = 1e-9;

/// Indices of the standard columns whose value is not structurally zero: not exactly zero at
/// one of two parameter draws. (Exact: a model file may hold tiny literal values, such as the
/// round-off `-1.05e-19` of an imported centre of mass, and the generator keeps those.)
fn nonzero_columns(a: &Oracle, b: &Oracle) -> Vec<usize> {
    let (va, vb) = (a.standard_values(), b.standard_values());
    (0..va.len())
        .filter(|&c| va[c] != 0.0 || vb[c] != 0.0)
        .collect()
}

fn select(y: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(y.nrows(), cols.len(), |i, k| y[(i, cols[k])])
}

fn hcat(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(a.nrows(), a.ncols() + b.ncols());
    out.view_mut((0, 0), a.shape()).copy_from(a);
    out.view_mut((0, a.ncols()), b.shape()).copy_from(b);
    out
}

fn check<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(seed_for(R::NAME, 0xba5e));
    let (v1, v2) = (
        draw_parameters(&robot, &mut rng),
        draw_parameters(&robot, &mut rng),
    );
    let (o1, o2) = (Oracle::new(&robot, &v1), Oracle::new(&robot, &v2));
    let generated = R::from_values(&v1);
    let cols = o1.standard_columns();
    let kept = nonzero_columns(&o1, &o2);
    let inertial: Vec<usize> = kept
        .iter()
        .copied()
        .filter(|&c| cols[c].kind.is_inertial())
        .collect();
    let states = (4 * cols.len()).div_ceil(N).max(40);
    let (mut ys, mut yms, mut gs, mut gms) = (vec![], vec![], vec![], vec![]);
    for _ in 0..states {
        let s = draw_state(&robot, &mut rng);
        let zeros = vec![0.0; N];
        ys.push(select(
            &o1.standard_regressor(&s.q, &s.qd, &s.qdd, true),
            &kept,
        ));
        yms.push(select(
            &o1.standard_regressor(&s.q, &zeros, &s.qdd, false),
            &inertial,
        ));
        let (q, qd, qdd) = (svec::<N>(&s.q), svec::<N>(&s.qd), svec::<N>(&s.qdd));
        gs.push(dmat(&generated.regressor(&q, &qd, &qdd)));
        gms.push(dmat(&generated.inertial_regressor(&q, &qdd)));
    }
    let (y, ym, g, gm) = (stack(&ys), stack(&yms), stack(&gs), stack(&gms));
    let mut failures = Vec::new();
    for (label, std, gen_y, p) in [("full", &y, &g, P), ("inertial", &ym, &gm, PM)] {
        let r = numerical_rank(std, COLUMN_ZERO_TOL, RANK_RTOL);
        let loose = numerical_rank(std, COLUMN_ZERO_TOL, 1e-4);
        let rg = numerical_rank(gen_y, COLUMN_ZERO_TOL, RANK_RTOL);
        let both = numerical_rank(&hcat(std, gen_y), COLUMN_ZERO_TOL, RANK_RTOL);
        eprintln!(
            "{} {label}: generated {p}; oracle rank {} of {} columns ({} at rtol 1e-4; smallest counted {:.2e}, largest dropped {:.2e}); generated regressor rank {}, joint rank {}",
            R::NAME,
            r.rank,
            std.ncols(),
            loose.rank,
            r.smallest_counted(),
            r.largest_dropped(),
            rg.rank,
            both.rank
        );
        if p != r.rank {
            failures.push(format!(
                "{label}: {p} coefficients but the standard regressor has rank {}",
                r.rank
            ));
        }
        if rg.rank != p {
            failures.push(format!(
                "{label}: the generated regressor has rank {} < {p}",
                rg.rank
            ));
        }
        if both.rank != r.rank {
            failures.push(format!("{label}: the generated regressor leaves the span of the standard one (joint rank {} > {})", both.rank, r.rank));
        }
    }
    assert!(failures.is_empty(), "{}: {}", R::NAME, failures.join("; "));
    assert_eq!(<R as Regressor<N, P>>::COEFFICIENTS.len(), P);
    assert_eq!(
        <R as InertialRegressor<N, PM>>::INERTIAL_COEFFICIENTS.len(),
        PM
    );
}

macro_rules! instantiate {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                robodyn_tests::known::run_check(stringify!($name), "base_parameters", check::<$ty, $n, $p, $pm>);
            }
        )*
    };
}

robodyn_tests::for_each_model!(instantiate);
