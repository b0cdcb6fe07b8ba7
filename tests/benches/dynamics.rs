//! Cost of the generated dynamics: `mass_matrix`, `inverse_dynamics`, `gravity`, `regressor` and
//! `inertial_regressor` of `panda`, `ur5` and `planar_2r_elastic` at nominal parameters, cycling
//! through a fixed set of 64 seeded random states (inputs behind `black_box`). Criterion reports
//! the time per call.

// criterion_group! defines an undocumented public function
#![allow(missing_docs)]

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use nalgebra::SVector;
use robodyn_tests::oracle::load_robot;
use robodyn_tests::sampling::{draw_state, nominal_parameters, rng};
use robodyn_tests::{GeneratedModel, panda, planar_2r_elastic, ur5};

type States<const N: usize> = Vec<(SVector<f64, N>, SVector<f64, N>, SVector<f64, N>)>;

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
    let mut k = 0usize;
    let mut next = move || {
        k = (k + 1) & 63;
        k
    };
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
    group.finish();
}

fn dynamics(c: &mut Criterion) {
    bench_model::<panda::Panda, { panda::NQ }, { panda::P }, { panda::P_INERTIAL }>(c);
    bench_model::<ur5::Ur5, { ur5::NQ }, { ur5::P }, { ur5::P_INERTIAL }>(c);
    bench_model::<
        planar_2r_elastic::Planar2rElastic,
        { planar_2r_elastic::NQ },
        { planar_2r_elastic::P },
        { planar_2r_elastic::P_INERTIAL },
    >(c);
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
