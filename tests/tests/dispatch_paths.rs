//! The two compiled copies of every generated function (`robodyn::dispatch`: portable, and
//! AVX2+FMA chosen at run time) agree to round-off on every model, at random states and
//! parameters; on a CPU with FMA they are really different code (some output of the Panda
//! differs in its last bits, the fused path rounding once per multiply-add) and the portable path
//! is reached through `with_portable_path` even there.

use nalgebra::{DMatrix, SMatrix, SVector};
use robodyn::dispatch::{Path, active_path, fused_available, with_portable_path};
use robodyn::prelude::*;
use robodyn_tests::oracle::load_robot;
use robodyn_tests::sampling::{draw_parameters, draw_state, rng, seed_for};
use robodyn_tests::*;

/// Every output of a model at one state, flattened function by function (name, values).
type Outputs = Vec<(String, DMatrix<f64>)>;

fn outputs<const N: usize, const P: usize, const PM: usize, R>(
    r: &R,
    frames: &[R::Frame],
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
) -> Outputs
where
    R: GeneratedModel<N, P, PM> + Kinematics<N>,
    R::Frame: std::fmt::Debug,
{
    fn d<const A: usize, const B: usize>(m: SMatrix<f64, A, B>) -> DMatrix<f64> {
        DMatrix::from_column_slice(A, B, m.as_slice())
    }
    let mut out = vec![
        ("mass_matrix".to_string(), d(r.mass_matrix(q))),
        ("inverse_dynamics".into(), d(r.inverse_dynamics(q, qd, qdd))),
        ("gravity".into(), d(r.gravity(q))),
        ("coriolis".into(), d(r.coriolis(q, qd))),
        ("coriolis_matrix".into(), d(r.coriolis_matrix(q, qd))),
        ("joint_forces".into(), d(r.joint_forces(q, qd))),
        ("regressor".into(), d(r.regressor(q, qd, qdd))),
        ("inertial_regressor".into(), d(r.inertial_regressor(q, qdd))),
    ];
    for &f in frames {
        let pose = r.pose(f, q);
        out.push((format!("{f:?} position"), d(pose.position)));
        out.push((format!("{f:?} rotation"), d(pose.rotation)));
        out.push((format!("{f:?} jacobian"), d(r.jacobian(f, q))));
        out.push((
            format!("{f:?} jacobian_dot_qdot"),
            d(r.jacobian_dot_qdot(f, q, qd)),
        ));
    }
    out
}

/// Compares the paths on 20 random states and parameter sets; returns how many outputs differ
/// in any bit.
fn compare<const N: usize, const P: usize, const PM: usize, R>(frames: &[R::Frame]) -> usize
where
    R: GeneratedModel<N, P, PM> + Kinematics<N>,
    R::Frame: std::fmt::Debug,
{
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(seed_for(R::NAME, 18));
    let mut differing = 0;
    for _ in 0..20 {
        let r = R::from_values(&draw_parameters(&robot, &mut rng));
        let s = draw_state(&robot, &mut rng);
        let (q, qd, qdd) = (
            SVector::from_column_slice(&s.q),
            SVector::from_column_slice(&s.qd),
            SVector::from_column_slice(&s.qdd),
        );
        let default = outputs::<N, P, PM, R>(&r, frames, &q, &qd, &qdd);
        let portable = with_portable_path(|| {
            assert_eq!(active_path(), Path::Portable);
            outputs::<N, P, PM, R>(&r, frames, &q, &qd, &qdd)
        });
        for ((name, a), (_, b)) in default.iter().zip(&portable) {
            // round-off of sums of many products: relative to the largest entry of the output
            let scale = a.amax().max(b.amax()).max(1.0);
            let diff = (a - b).amax();
            assert!(
                diff <= 1e-11 * scale,
                "{}: {name} differs by {diff:e} (scale {scale:e}) between the paths",
                R::NAME
            );
            if a.iter()
                .zip(b.iter())
                .any(|(x, y)| x.to_bits() != y.to_bits())
            {
                differing += 1;
            }
        }
    }
    differing
}

macro_rules! instantiate {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                let differing = compare::<$n, $p, $pm, $ty>(&robodyn_tests::$name::Frame::ALL);
                if stringify!($name) == "panda" && fused_available() {
                    assert!(differing > 0, "panda: the fused path rounds exactly like the portable one: no FMA?");
                }
            }
        )*
    };
}

robodyn_tests::for_each_model!(instantiate);

/// The reduced model's functions are dispatched too.
#[test]
fn reduced_planar_4r() {
    use robodyn_tests::planar_4r_fixed::{Params, Planar4rFixed};
    let r = Planar4rFixed::new(Params {
        q3: 0.4,
        q4: -1.1,
        ..Params::default()
    });
    let mut rng = rng(18);
    for _ in 0..20 {
        use rand::Rng;
        let q = SVector::<f64, 2>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
        let qd = SVector::<f64, 2>::from_fn(|_, _| rng.gen_range(-2.0..2.0));
        let both = |f: &dyn Fn() -> DMatrix<f64>| (f(), with_portable_path(f));
        for (a, b) in [
            both(&|| DMatrix::from_column_slice(2, 2, r.mass_matrix(&q).as_slice())),
            both(&|| DMatrix::from_column_slice(2, 2, r.coupling_matrix(&q).as_slice())),
            both(&|| DMatrix::from_column_slice(2, 1, r.bias(&q, &qd).as_slice())),
            both(&|| DMatrix::from_column_slice(2, 1, r.constraint_bias(&q, &qd).as_slice())),
        ] {
            let scale = a.amax().max(1.0);
            assert!((&a - &b).amax() <= 1e-11 * scale, "{a} vs {b}");
        }
    }
}
