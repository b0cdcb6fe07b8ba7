//! Identification of the Panda (7 dof, 43 coefficients, plus viscous, Coulomb and offset columns
//! per joint: 64) from 20 000 samples (1 kHz, 20 s) of positions and torques along a Fourier
//! trajectory, torques from the generated inverse dynamics:
//! - `pipeline`: reading the slices, 20 Hz zero-phase filtering, central differences, trimming,
//!   decimation (by 12) and WLS (OLS pass, weights, WLS pass, statistics);
//! - `fit_all_samples`: the same without filtering or decimation, derivatives given, so all
//!   20 000 samples (140 000 rows) enter the least squares.
//!
//! Run: `cargo bench -p robodyn-tests --bench identification`.

// criterion_group! defines an undocumented public function
#![allow(missing_docs)]

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use nalgebra::SVector;
use robodyn::identification::Generated;
use robodyn::identification::columns::Extra;
use robodyn::identification::dataset::Dataset;
use robodyn::identification::estimate::{Options, identify};
use robodyn::identification::preprocess::{Preprocess, preprocess};
use robodyn_tests::GeneratedModel;
use robodyn_tests::panda::{self, Panda};

const N: usize = panda::NQ;

fn log(robot: &Panda, with_derivatives: bool) -> Dataset {
    let w = 2.0 * std::f64::consts::PI * 0.1;
    let (mut t, mut q, mut qd, mut qdd, mut tau) = (vec![], vec![], vec![], vec![], vec![]);
    for i in 0..20_000 {
        let ti = i as f64 * 1e-3;
        let (mut p, mut v, mut a) = ([0.0; N], [0.0; N], [0.0; N]);
        for j in 0..N {
            for l in 1..=5 {
                let wl = w * l as f64;
                let amp = 0.3 / (l as f64 * (j + 1) as f64).sqrt();
                let ph = 0.7 * (j * 5 + l) as f64;
                p[j] += amp / wl * (wl * ti + ph).sin();
                v[j] += amp * (wl * ti + ph).cos();
                a[j] -= amp * wl * (wl * ti + ph).sin();
            }
        }
        let s = |x: &[f64; N]| SVector::<f64, N>::from_column_slice(x);
        let mut f: Vec<f64> = robot
            .inverse_dynamics(&s(&p), &s(&v), &s(&a))
            .iter()
            .copied()
            .collect();
        for j in 0..N {
            f[j] += 0.5 * v[j] + 0.8 * v[j].signum() + 0.1;
        }
        t.push(ti);
        q.push(p.to_vec());
        qd.push(v.to_vec());
        qdd.push(a.to_vec());
        tau.push(f);
    }
    let (qd, qdd) = if with_derivatives {
        (Some(qd), Some(qdd))
    } else {
        (None, None)
    };
    Dataset::new(t, q, qd, qdd, tau).expect("log")
}

fn bench(c: &mut Criterion) {
    let robot = Panda::from_values(&[]);
    let model = Generated::<_, N, { panda::P }>(robot.clone());
    let extra = Extra {
        viscous: (0..N).collect(),
        coulomb: (0..N).collect(),
        smooth_sign: None,
        offset: (0..N).collect(),
    };
    let positions = log(&robot, false);
    let full = log(&robot, true);
    let mut g = c.benchmark_group("identify_panda_20000");
    g.sample_size(10);
    g.bench_function("pipeline", |b| {
        b.iter(|| {
            let s = preprocess(black_box(&positions), &Preprocess::default()).expect("preprocess");
            identify(&model, &extra, &s, &Options::default()).expect("identify")
        })
    });
    g.bench_function("fit_all_samples", |b| {
        b.iter(|| {
            let s = preprocess(black_box(&full), &Preprocess::none()).expect("preprocess");
            identify(&model, &extra, &s, &Options::default()).expect("identify")
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
