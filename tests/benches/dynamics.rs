//! Cost of every generated function of `panda`, `ur5` and the seed's robots (`planar_2r_elastic`,
//! `planar_4r`) at nominal parameters: `mass_matrix`, `inverse_dynamics`, `gravity`, `coriolis`,
//! `coriolis_matrix`, `joint_forces`, `forward_dynamics`, `regressor`, `inertial_regressor`, and
//! the derivatives (`inverse_dynamics_derivatives`, `gravity_derivative`, `mass_matrix_inverse`,
//! `forward_dynamics_derivatives`, `inverse_dynamics_jvp`, `mass_matrix_dot`,
//! `inverse_dynamics_jet`), the generic Cholesky forward dynamics that the generated one
//! replaced, the pose, Jacobian, `J̇q̇`, `J̇` and acceleration derivatives of the first named
//! frame, and the elastic Panda's `elastic_inverse_dynamics` beside its `inverse_dynamics`,
//! cycling through a fixed set of 64 seeded random states (inputs behind `black_box`).
//! Criterion reports the time per call.
//!
//! Run: `cargo bench -p robodyn-tests --bench dynamics` (add `RUSTFLAGS="-C target-cpu=native"`
//! for FMA and wide vectors, as in `benches/pinocchio/run.sh`).

// criterion_group! defines an undocumented public function
#![allow(missing_docs)]

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use nalgebra::SVector;
use robodyn::model::Kinematics;
use robodyn_tests::oracle::load_robot;
use robodyn_tests::sampling::{draw_state, nominal_parameters, rng};
use robodyn_tests::{
    GeneratedModel, panda, panda_elastic, planar_2r_elastic, planar_4r, ur5, ur5_articulated,
};

type States<const N: usize> = Vec<(SVector<f64, N>, SVector<f64, N>, SVector<f64, N>)>;

/// Indices 1, 2, …, 63, 0, 1, … into the 64 recorded states.
fn cycle() -> impl FnMut() -> usize {
    let mut k = 0usize;
    move || {
        k = (k + 1) & 63;
        k
    }
}

fn states<R: GeneratedModel<N, P, PM>, const N: usize, const P: usize, const PM: usize>()
-> (R, States<N>) {
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(64);
    let states = (0..64)
        .map(|_| {
            let s = draw_state(&robot, &mut rng);
            (
                SVector::from_column_slice(&s.q),
                SVector::from_column_slice(&s.qd),
                SVector::from_column_slice(&s.qdd),
            )
        })
        .collect();
    (R::from_values(&nominal_parameters(&robot)), states)
}

fn bench_model<R: GeneratedModel<N, P, PM>, const N: usize, const P: usize, const PM: usize>(
    c: &mut Criterion,
) {
    let (r, s) = states::<R, N, P, PM>();
    let mut group = c.benchmark_group(R::NAME);
    let mut next = cycle();
    group.bench_function("mass_matrix", |b| {
        b.iter(|| r.mass_matrix(black_box(&s[next()].0)))
    });
    group.bench_function("inverse_dynamics", |b| {
        b.iter(|| {
            let (q, qd, qdd) = &s[next()];
            r.inverse_dynamics(black_box(q), black_box(qd), black_box(qdd))
        })
    });
    group.bench_function("gravity", |b| b.iter(|| r.gravity(black_box(&s[next()].0))));
    group.bench_function("regressor", |b| {
        b.iter(|| {
            let (q, qd, qdd) = &s[next()];
            r.regressor(black_box(q), black_box(qd), black_box(qdd))
        })
    });
    group.bench_function("inertial_regressor", |b| {
        b.iter(|| {
            let (q, _, qdd) = &s[next()];
            r.inertial_regressor(black_box(q), black_box(qdd))
        })
    });
    group.bench_function("coriolis", |b| {
        b.iter(|| {
            let (q, qd, _) = &s[next()];
            r.coriolis(black_box(q), black_box(qd))
        })
    });
    group.bench_function("coriolis_matrix", |b| {
        b.iter(|| {
            let (q, qd, _) = &s[next()];
            r.coriolis_matrix(black_box(q), black_box(qd))
        })
    });
    group.bench_function("joint_forces", |b| {
        b.iter(|| {
            let (q, qd, _) = &s[next()];
            r.joint_forces(black_box(q), black_box(qd))
        })
    });
    group.bench_function("forward_dynamics", |b| {
        b.iter(|| {
            let (q, qd, tau) = &s[next()];
            r.forward_dynamics(black_box(q), black_box(qd), black_box(tau))
        })
    });
    // the generic path that the generated forward dynamics replaced: M, c, g, τ_j and a
    // run-time Cholesky solve
    group.bench_function("forward_dynamics_generic_cholesky", |b| {
        b.iter(|| {
            let (q, qd, tau) = &s[next()];
            let (q, qd) = (black_box(q), black_box(qd));
            let rhs = black_box(tau) - r.coriolis(q, qd) - r.gravity(q) - r.joint_forces(q, qd);
            robodyn::model::solve_forward(r.mass_matrix(q), rhs)
        })
    });
    group.bench_function("inverse_dynamics_derivatives", |b| {
        b.iter(|| {
            let (q, qd, qdd) = &s[next()];
            r.inverse_dynamics_derivatives(black_box(q), black_box(qd), black_box(qdd))
        })
    });
    group.bench_function("gravity_derivative", |b| {
        b.iter(|| r.gravity_derivative(black_box(&s[next()].0)))
    });
    group.bench_function("mass_matrix_inverse", |b| {
        b.iter(|| r.mass_matrix_inverse(black_box(&s[next()].0)))
    });
    group.bench_function("forward_dynamics_derivatives", |b| {
        b.iter(|| {
            let (q, qd, tau) = &s[next()];
            r.forward_dynamics_derivatives(black_box(q), black_box(qd), black_box(tau))
        })
    });
    group.bench_function("inverse_dynamics_jvp", |b| {
        b.iter(|| {
            let (q, qd, qdd) = &s[next()];
            let (dq, dqd, dqdd) = &s[next()];
            r.inverse_dynamics_jvp(
                black_box(q),
                black_box(qd),
                black_box(qdd),
                black_box(dq),
                black_box(dqd),
                black_box(dqdd),
            )
        })
    });
    group.bench_function("mass_matrix_dot", |b| {
        b.iter(|| {
            let (q, qd, _) = &s[next()];
            r.mass_matrix_dot(black_box(q), black_box(qd))
        })
    });
    group.bench_function("inverse_dynamics_jet", |b| {
        b.iter(|| {
            let (q, qd, qdd) = &s[next()];
            let (_, q3, q4) = &s[next()];
            r.inverse_dynamics_jet(
                black_box(q),
                black_box(qd),
                black_box(qdd),
                black_box(q3),
                black_box(q4),
            )
        })
    });
    group.finish();
}

/// `elastic_inverse_dynamics` of an elastic model beside its `inverse_dynamics`.
fn bench_elastic<
    R,
    const N: usize,
    const P: usize,
    const PM: usize,
    const L: usize,
    const E: usize,
>(
    c: &mut Criterion,
) where
    R: GeneratedModel<N, P, PM> + robodyn::elastic::ElasticInverseDynamics<L, E>,
{
    let (r, s) = states::<R, N, P, PM>();
    let link = |v: &SVector<f64, N>| SVector::<f64, L>::from_fn(|i, _| v[i]);
    let l: Vec<[SVector<f64, L>; 3]> = s
        .iter()
        .map(|(q, qd, qdd)| [link(q), link(qd), link(qdd)])
        .collect();
    let mut group = c.benchmark_group(format!("{}/elastic", R::NAME));
    let mut next = cycle();
    group.bench_function("inverse_dynamics", |b| {
        b.iter(|| {
            let (q, qd, qdd) = &s[next()];
            r.inverse_dynamics(black_box(q), black_box(qd), black_box(qdd))
        })
    });
    group.bench_function("elastic_inverse_dynamics", |b| {
        b.iter(|| {
            let [q, qd, qdd] = &l[next()];
            let [_, q3, q4] = &l[next()];
            r.elastic_inverse_dynamics(
                black_box(q),
                black_box(qd),
                black_box(qdd),
                black_box(q3),
                black_box(q4),
            )
        })
    });
    group.finish();
}

/// Pose, Jacobian and `J̇q̇` of `frame`.
fn bench_frame<R, const N: usize, const P: usize, const PM: usize>(
    c: &mut Criterion,
    frame: <R as Kinematics<N>>::Frame,
) where
    R: GeneratedModel<N, P, PM> + Kinematics<N>,
    <R as Kinematics<N>>::Frame: Copy,
{
    let (r, s) = states::<R, N, P, PM>();
    let mut group = c.benchmark_group(format!("{}/frame", R::NAME));
    let mut next = cycle();
    group.bench_function("pose", |b| {
        b.iter(|| r.pose(frame, black_box(&s[next()].0)))
    });
    group.bench_function("jacobian", |b| {
        b.iter(|| r.jacobian(frame, black_box(&s[next()].0)))
    });
    group.bench_function("jacobian_dot_qdot", |b| {
        b.iter(|| {
            let (q, qd, _) = &s[next()];
            r.jacobian_dot_qdot(frame, black_box(q), black_box(qd))
        })
    });
    group.bench_function("jacobian_dot", |b| {
        b.iter(|| {
            let (q, qd, _) = &s[next()];
            r.jacobian_dot(frame, black_box(q), black_box(qd))
        })
    });
    group.bench_function("acceleration_derivatives", |b| {
        b.iter(|| {
            let (q, qd, qdd) = &s[next()];
            r.acceleration_derivatives(frame, black_box(q), black_box(qd), black_box(qdd))
        })
    });
    group.finish();
}

/// The UR5's forward dynamics in both formulations, side by side: the `LᵀDL` factorization the
/// generator keeps by default and the articulated-body recursion (`ur5_articulated`,
/// `forward_dynamics = "articulated_body"`).
fn bench_forward_formulations(c: &mut Criterion) {
    let (r, s) = states::<ur5::Ur5, { ur5::NQ }, { ur5::P }, { ur5::P_INERTIAL }>();
    let ra = ur5_articulated::Ur5Articulated::default();
    let mut group = c.benchmark_group("ur5/forward_dynamics_formulation");
    let mut next = cycle();
    group.bench_function("factorization", |b| {
        b.iter(|| {
            let (q, qd, tau) = &s[next()];
            r.forward_dynamics(black_box(q), black_box(qd), black_box(tau))
        })
    });
    group.bench_function("articulated_body", |b| {
        b.iter(|| {
            let (q, qd, tau) = &s[next()];
            ra.forward_dynamics(black_box(q), black_box(qd), black_box(tau))
        })
    });
    group.finish();
}

fn dynamics(c: &mut Criterion) {
    bench_forward_formulations(c);
    bench_model::<panda::Panda, { panda::NQ }, { panda::P }, { panda::P_INERTIAL }>(c);
    bench_model::<ur5::Ur5, { ur5::NQ }, { ur5::P }, { ur5::P_INERTIAL }>(c);
    bench_model::<
        planar_2r_elastic::Planar2rElastic,
        { planar_2r_elastic::NQ },
        { planar_2r_elastic::P },
        { planar_2r_elastic::P_INERTIAL },
    >(c);
    bench_model::<
        planar_4r::Planar4r,
        { planar_4r::NQ },
        { planar_4r::P },
        { planar_4r::P_INERTIAL },
    >(c);
    bench_frame::<panda::Panda, { panda::NQ }, { panda::P }, { panda::P_INERTIAL }>(
        c,
        panda::Frame::ALL[0],
    );
    bench_frame::<ur5::Ur5, { ur5::NQ }, { ur5::P }, { ur5::P_INERTIAL }>(c, ur5::Frame::ALL[0]);
    bench_frame::<
        planar_2r_elastic::Planar2rElastic,
        { planar_2r_elastic::NQ },
        { planar_2r_elastic::P },
        { planar_2r_elastic::P_INERTIAL },
    >(c, planar_2r_elastic::Frame::ALL[0]);
    bench_frame::<
        planar_4r::Planar4r,
        { planar_4r::NQ },
        { planar_4r::P },
        { planar_4r::P_INERTIAL },
    >(c, planar_4r::Frame::ALL[0]);
    bench_elastic::<
        panda_elastic::PandaElastic,
        { panda_elastic::NQ },
        { panda_elastic::P },
        { panda_elastic::P_INERTIAL },
        { panda_elastic::NL },
        { panda_elastic::NE },
    >(c);
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
