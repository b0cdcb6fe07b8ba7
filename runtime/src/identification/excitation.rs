//! Periodic excitation trajectories for identification: a finite Fourier series per coordinate,
//!
//! `q_j(t) = c_j + Σ_{l=1..L} a_jl/(ωl) sin(ωlt) − b_jl/(ωl) cos(ωlt)`, `ω = 2π f₀`,
//!
//! starting and ending at rest (`Σ_l a_jl = 0` gives `q̇(0) = 0`, `Σ_l l b_jl = 0` gives
//! `q̈(0) = 0`; the series is periodic, so every period ends as it starts). The free
//! coefficients are `a_jl, b_jl` for `l ≥ 2`; `a_j1` and `b_j1` follow from the rest conditions.
//! A model whose regressor needs a longer jet (an elastic robot) also gets `q⁽ᵏ⁾(0) = 0` up to
//! that order, from as many of the first harmonics.
//!
//! Limits hold by construction: each coordinate's series is scaled so that its range of motion,
//! its largest speed and its largest acceleration (on the sampling grid) use at most
//! `1 − margin` of the position range, velocity and acceleration limits, and `c_j` centres the
//! motion in the position range. An adaptive random search (a (1+1) evolution strategy with the
//! 1/5 success rule, seeded) then improves the chosen criterion of the observation matrix
//! stacked over one period: the condition number of its column-scaled form, or the
//! log-determinant of `WᵀW/m`.
//!
//! For an elastic robot the series prescribes the link coordinates only
//! ([`RegressorModel::prescribed`]); the motors follow from the dynamics along the link jet,
//! and the observation matrix has the rows of every coordinate.

use super::RegressorModel;
use super::error::IdentificationError;
use nalgebra::DMatrix;

/// Motion limits of one coordinate (`None`: unlimited).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Limits {
    /// Lower position limit.
    pub lower: Option<f64>,
    /// Upper position limit.
    pub upper: Option<f64>,
    /// Largest speed.
    pub velocity: Option<f64>,
    /// Largest acceleration.
    pub acceleration: Option<f64>,
}

/// What the optimization improves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criterion {
    /// Minimize the condition number of the column-scaled observation matrix.
    Condition,
    /// Maximize `log det(WᵀW/m)`.
    LogDet,
}

/// Options of [`optimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Harmonics `L` per coordinate (at least 2 for the rest conditions to leave motion).
    pub harmonics: usize,
    /// Base frequency `f₀` [Hz] (the period is `1/f₀`).
    pub base_frequency: f64,
    /// Sampling rate [Hz] of the limit checks (and of the written trajectory).
    pub rate: f64,
    /// Fraction of every limit kept free.
    pub margin: f64,
    /// The criterion.
    pub criterion: Criterion,
    /// Candidate trajectories evaluated.
    pub iterations: usize,
    /// Samples per period in the observation matrix of the criterion.
    pub points: usize,
    /// Seed of the search.
    pub seed: u64,
}

impl Default for Options {
    /// 5 harmonics of 0.1 Hz, 100 Hz, 10 % margin, condition number, 2000 candidates, 100
    /// points per period, seed 1.
    fn default() -> Self {
        Options {
            harmonics: 5,
            base_frequency: 0.1,
            rate: 100.0,
            margin: 0.1,
            criterion: Criterion::Condition,
            iterations: 2000,
            points: 100,
            seed: 1,
        }
    }
}

/// A Fourier-series trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Base frequency [Hz].
    pub base_frequency: f64,
    /// Offsets `c_j`.
    pub offset: Vec<f64>,
    /// Sine coefficients `a_jl` (velocity amplitudes), `[coordinate][harmonic − 1]`.
    pub a: Vec<Vec<f64>>,
    /// Cosine coefficients `b_jl`.
    pub b: Vec<Vec<f64>>,
}

impl Trajectory {
    /// The derivatives `0..=order` at time `t` (`[k][coordinate]`).
    pub fn jet(&self, t: f64, order: usize) -> Vec<Vec<f64>> {
        let w = 2.0 * std::f64::consts::PI * self.base_frequency;
        let n = self.offset.len();
        let mut out = vec![vec![0.0; n]; order + 1];
        out[0].clone_from(&self.offset);
        for j in 0..n {
            for (l, (a, b)) in self.a[j].iter().zip(&self.b[j]).enumerate() {
                let wl = w * (l + 1) as f64;
                // q = (a sin − b cos)/ωl: the k-th derivative shifts the phase by k π/2
                let mut f = 1.0 / wl;
                for (k, o) in out.iter_mut().enumerate() {
                    let (s, c) = (wl * t + k as f64 * std::f64::consts::FRAC_PI_2).sin_cos();
                    o[j] += f * (a * s - b * c);
                    f *= wl;
                }
            }
        }
        out
    }

    /// Position, velocity and acceleration at time `t` (the jet up to `q̈`).
    pub fn at(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let [q, qd, qdd]: [Vec<f64>; 3] = self.jet(t, 2).try_into().unwrap_or_default();
        (q, qd, qdd)
    }
}

/// An optimized excitation.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// The trajectory.
    pub trajectory: Trajectory,
    /// Condition number of the column-scaled observation matrix over one period.
    pub condition_number: f64,
    /// `log det(WᵀW/m)` over one period.
    pub log_det: f64,
    /// Largest fraction used of each coordinate's position range, velocity and acceleration
    /// limits (`NaN` where unlimited), `[coordinate] = [position, velocity, acceleration]`.
    pub limit_fraction: Vec<[f64; 3]>,
}

/// A deterministic generator (SplitMix64) for the search.
struct Mix(u64);
impl Mix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let u = self.next().max(1e-300);
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * self.next()).cos()
    }
}

struct Problem<'a> {
    model: &'a dyn RegressorModel,
    limits: &'a [Limits],
    opts: &'a Options,
    n: usize,
    grid: Vec<f64>,
    points: Vec<f64>,
}

impl Problem<'_> {
    /// Rest conditions on the sine and the cosine coefficients: `q⁽ᵏ⁾(0) = 0` for
    /// `k = 1 … order` (`order` the model's [`RegressorModel::jet_order`]: 2 for a rigid robot,
    /// more for an elastic one, whose motors are at rest only when the links' higher
    /// derivatives vanish too). The `k`-th derivative at 0 is `±Σ_l (ωl)^(k−1) a_l` for odd
    /// `k` and `±Σ_l (ωl)^(k−1) b_l` for even `k`.
    fn rest_conditions(&self) -> (usize, usize) {
        let order = self.model.jet_order().max(2);
        (order.div_ceil(2), order / 2)
    }

    /// The trajectory of free coefficients `x` (`n (2L − c_a − c_b)`, see
    /// [`rest_conditions`](Self::rest_conditions)), scaled into the limits.
    fn trajectory(&self, x: &[f64]) -> Trajectory {
        let l = self.opts.harmonics;
        let (ca, cb) = self.rest_conditions();
        let per = 2 * l - ca - cb;
        // the first `c` coefficients from Σ_l c_l l^(2m + odd) = 0, m < c
        let complete = |free: &[f64], c: usize, odd: i32| -> Vec<f64> {
            let mut all = vec![0.0; c];
            all.extend_from_slice(free);
            if c == 0 {
                return all;
            }
            let pow = |h: usize, m: usize| (h as f64).powi(2 * m as i32 + odd);
            let a = nalgebra::DMatrix::from_fn(c, c, |m, k| pow(k + 1, m));
            let rhs = nalgebra::DVector::from_fn(c, |m, _| {
                -free
                    .iter()
                    .enumerate()
                    .map(|(k, v)| v * pow(c + k + 1, m))
                    .sum::<f64>()
            });
            if let Some(sol) = a.lu().solve(&rhs) {
                all[..c].copy_from_slice(sol.as_slice());
            }
            all
        };
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for j in 0..self.n {
            let xj = &x[j * per..(j + 1) * per];
            a.push(complete(&xj[..l - ca], ca, 0));
            b.push(complete(&xj[l - ca..], cb, 1));
        }
        let mut traj = Trajectory {
            base_frequency: self.opts.base_frequency,
            offset: vec![0.0; self.n],
            a,
            b,
        };
        let (lo, hi, vmax, amax) = self.extremes(&traj);
        let keep = 1.0 - self.opts.margin;
        for j in 0..self.n {
            let lim = &self.limits[j];
            let mut s = f64::INFINITY;
            if let (Some(l), Some(u)) = (lim.lower, lim.upper) {
                s = s.min(keep * (u - l) / (hi[j] - lo[j]));
            }
            if let Some(v) = lim.velocity {
                s = s.min(keep * v / vmax[j]);
            }
            if let Some(acc) = lim.acceleration {
                s = s.min(keep * acc / amax[j]);
            }
            if !s.is_finite() {
                s = 1.0;
            }
            for v in traj.a[j].iter_mut().chain(traj.b[j].iter_mut()) {
                *v *= s;
            }
            let centre = match (lim.lower, lim.upper) {
                (Some(l), Some(u)) => 0.5 * (l + u),
                (Some(l), None) => l + s * (hi[j] - lo[j]) / keep * 0.5,
                (None, Some(u)) => u - s * (hi[j] - lo[j]) / keep * 0.5,
                (None, None) => 0.0,
            };
            traj.offset[j] = centre - s * 0.5 * (hi[j] + lo[j]);
        }
        traj
    }

    /// Per coordinate: smallest and largest position, largest speed and acceleration on the grid.
    fn extremes(&self, traj: &Trajectory) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.n;
        let (mut lo, mut hi) = (vec![f64::INFINITY; n], vec![f64::NEG_INFINITY; n]);
        let (mut v, mut a) = (vec![0.0f64; n], vec![0.0f64; n]);
        for &t in &self.grid {
            let (q, qd, qdd) = traj.at(t);
            for j in 0..n {
                lo[j] = lo[j].min(q[j]);
                hi[j] = hi[j].max(q[j]);
                v[j] = v[j].max(qd[j].abs());
                a[j] = a[j].max(qdd[j].abs());
            }
        }
        (lo, hi, v, a)
    }

    /// Condition number of the scaled observation matrix and `log det(WᵀW/m)`.
    fn criteria(&self, traj: &Trajectory) -> (f64, f64) {
        let n = self.model.coordinates().len();
        let p = self.model.coefficient_names().len();
        let m = self.points.len() * n;
        let mut w = DMatrix::<f64>::zeros(m, p);
        let mut y = vec![0.0; n * p];
        let order = self.model.jet_order().max(2);
        for (i, &t) in self.points.iter().enumerate() {
            self.model.regressor_along(&traj.jet(t, order), &mut y);
            for r in 0..n {
                for k in 0..p {
                    w[(i * n + r, k)] = y[r * p + k];
                }
            }
        }
        let info = w.transpose() * &w / m as f64;
        let log_det = match info.clone().cholesky() {
            Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
            None => f64::NEG_INFINITY,
        };
        for mut c in w.column_iter_mut() {
            let norm = c.norm();
            if norm > 0.0 {
                c /= norm;
            }
        }
        let sv = w.singular_values();
        let cond = if sv.min() > 0.0 {
            sv.max() / sv.min()
        } else {
            f64::INFINITY
        };
        (cond, log_det)
    }

    fn cost(&self, traj: &Trajectory) -> f64 {
        let (cond, log_det) = self.criteria(traj);
        match self.opts.criterion {
            Criterion::Condition => cond,
            Criterion::LogDet => -log_det,
        }
    }
}

fn bad(option: &str, value: f64, message: &str) -> IdentificationError {
    IdentificationError::BadOption {
        option: option.into(),
        value,
        message: message.into(),
    }
}

/// Optimizes an excitation trajectory for `model` within `limits` (one per coordinate).
/// `progress` is called after every candidate with its index.
pub fn optimize(
    model: &dyn RegressorModel,
    limits: &[Limits],
    opts: &Options,
    progress: &dyn Fn(usize),
) -> Result<Excitation, IdentificationError> {
    let n = model.prescribed();
    if limits.len() != n {
        return Err(IdentificationError::Dimension {
            what: "limits".into(),
            found: limits.len(),
            expected: n,
        });
    }
    let rest = model.jet_order().max(2).div_ceil(2);
    if opts.harmonics <= rest {
        return Err(bad(
            "harmonics",
            opts.harmonics as f64,
            &format!(
                "at least {} (starting and ending at rest up to the derivative of order {} removes {rest})",
                rest + 1,
                model.jet_order().max(2)
            ),
        ));
    }
    if !(opts.base_frequency.is_finite() && opts.base_frequency > 0.0) {
        return Err(bad(
            "base frequency",
            opts.base_frequency,
            "must be a positive number of Hz",
        ));
    }
    let top = opts.base_frequency * opts.harmonics as f64;
    if !(opts.rate.is_finite() && opts.rate > 4.0 * top) {
        return Err(bad(
            "sample rate",
            opts.rate,
            &format!("must exceed 4 times the highest harmonic ({top} Hz)"),
        ));
    }
    if !(0.0..1.0).contains(&opts.margin) {
        return Err(bad("margin", opts.margin, "must be in [0, 1)"));
    }
    for (j, l) in limits.iter().enumerate() {
        if let (Some(lo), Some(hi)) = (l.lower, l.upper) {
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(bad(
                    &format!("position limits of coordinate {j}"),
                    lo,
                    "lower must be below upper",
                ));
            }
        }
        for v in [l.velocity, l.acceleration].into_iter().flatten() {
            if v.is_nan() || v <= 0.0 {
                return Err(bad(
                    &format!("limits of coordinate {j}"),
                    v,
                    "velocity and acceleration limits must be positive",
                ));
            }
        }
    }
    let period = 1.0 / opts.base_frequency;
    let steps = (period * opts.rate).round().max(1.0) as usize;
    let points = opts.points.max(1);
    let problem = Problem {
        model,
        limits,
        opts,
        n,
        grid: (0..steps).map(|i| i as f64 / opts.rate).collect(),
        points: (0..points)
            .map(|i| (i as f64 + 0.5) * period / points as f64)
            .collect(),
    };
    let (ca, cb) = problem.rest_conditions();
    let dim = n * (2 * opts.harmonics - ca - cb);
    let mut rng = Mix(opts.seed);
    let mut x: Vec<f64> = (0..dim).map(|_| rng.next() * 2.0 - 1.0).collect();
    let mut best = problem.cost(&problem.trajectory(&x));
    let mut step = 0.3;
    for it in 0..opts.iterations {
        let cand: Vec<f64> = x.iter().map(|v| v + step * rng.normal()).collect();
        let c = problem.cost(&problem.trajectory(&cand));
        if c < best {
            best = c;
            x = cand;
            step *= 1.5;
        } else {
            step *= 1.5f64.powf(-0.25);
        }
        step = step.clamp(1e-4, 2.0);
        progress(it);
    }
    let trajectory = problem.trajectory(&x);
    let (condition_number, log_det) = problem.criteria(&trajectory);
    let (lo, hi, v, a) = problem.extremes(&trajectory);
    let limit_fraction = (0..n)
        .map(|j| {
            let l = &limits[j];
            // the motion is centred: the fraction of the position range it spans
            let pos = match (l.lower, l.upper) {
                (Some(lower), Some(upper)) => (hi[j] - lo[j]) / (upper - lower),
                _ => f64::NAN,
            };
            [
                pos,
                l.velocity.map_or(f64::NAN, |m| v[j] / m),
                l.acceleration.map_or(f64::NAN, |m| a[j] / m),
            ]
        })
        .collect();
    if !condition_number.is_finite() {
        return Err(IdentificationError::BadOption {
            option: "excitation".into(),
            value: condition_number,
            message: "no trajectory excites every coefficient (more harmonics or wider limits)"
                .into(),
        });
    }
    Ok(Excitation {
        trajectory,
        condition_number,
        log_det,
        limit_fraction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy whose regressor asks for the jet up to `q⁽⁴⁾` (as an elastic robot's does).
    struct LongJet;
    impl RegressorModel for LongJet {
        fn coordinates(&self) -> Vec<String> {
            vec!["a".into()]
        }
        fn coefficient_names(&self) -> Vec<String> {
            vec!["k1".into(), "k2".into()]
        }
        fn regressor(&self, _: &[f64], _: &[f64], qdd: &[f64], out: &mut [f64]) {
            out[0] = qdd[0];
            out[1] = 1.0;
        }
        fn jet_order(&self) -> usize {
            4
        }
        fn regressor_along(&self, jet: &[Vec<f64>], out: &mut [f64]) {
            out[0] = jet[2][0];
            out[1] = jet[4][0];
        }
    }

    #[test]
    fn the_jet_is_the_derivative_of_the_series_and_rests_to_the_model_order() {
        let opts = Options {
            harmonics: 4,
            iterations: 30,
            rate: 20.0,
            ..Options::default()
        };
        let e = optimize(&LongJet, &[Limits::default()], &opts, &|_| {}).expect("excitation");
        let tr = &e.trajectory;
        let h = 1e-4;
        for t in [0.7, 3.3, 8.1] {
            let (jp, jm, j0) = (tr.jet(t + h, 5), tr.jet(t - h, 5), tr.jet(t, 5));
            for k in 1..=5 {
                let fd = (jp[k - 1][0] - jm[k - 1][0]) / (2.0 * h);
                let scale = 1.0 + j0[k][0].abs();
                assert!(
                    (fd - j0[k][0]).abs() < 1e-5 * scale,
                    "k = {k}: {fd} vs {}",
                    j0[k][0]
                );
            }
        }
        // at rest up to the fourth derivative at both ends of the period
        for t in [0.0, 10.0] {
            let j = tr.jet(t, 4);
            for (k, d) in j.iter().enumerate().skip(1) {
                assert!(d[0].abs() < 1e-9, "t = {t}: derivative {k} is {}", d[0]);
            }
        }
        // with two harmonics the fourth-order rest (two conditions per series) leaves nothing free
        let short = Options {
            harmonics: 2,
            ..opts
        };
        assert!(optimize(&LongJet, &[Limits::default()], &short, &|_| {}).is_err());
    }

    /// τ = [q̈1, q̈2 + q̇2, sin q1] style toy: three coefficients on two coordinates.
    struct Toy;
    impl RegressorModel for Toy {
        fn coordinates(&self) -> Vec<String> {
            vec!["a".into(), "b".into()]
        }
        fn coefficient_names(&self) -> Vec<String> {
            vec!["I1".into(), "I2".into(), "fv2".into(), "g1".into()]
        }
        fn regressor(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
            out.copy_from_slice(&[qdd[0], 0.0, 0.0, q[0].sin(), 0.0, qdd[1], qd[1], 0.0]);
        }
    }

    fn limits() -> Vec<Limits> {
        vec![
            Limits {
                lower: Some(-1.0),
                upper: Some(2.0),
                velocity: Some(1.5),
                acceleration: Some(3.0),
            },
            Limits {
                lower: Some(-0.5),
                upper: Some(0.5),
                velocity: Some(0.8),
                acceleration: None,
            },
        ]
    }

    #[test]
    fn trajectory_starts_and_ends_at_rest_within_the_limits() {
        let opts = Options {
            iterations: 200,
            ..Options::default()
        };
        let e = optimize(&Toy, &limits(), &opts, &|_| ()).unwrap();
        let period = 1.0 / opts.base_frequency;
        for t in [0.0, period, 3.0 * period] {
            let (_, qd, qdd) = e.trajectory.at(t);
            assert!(
                qd.iter().chain(&qdd).all(|v| v.abs() < 1e-12),
                "{t}: {qd:?} {qdd:?}"
            );
        }
        // velocities and accelerations are the derivatives of the positions
        let h = 1e-5;
        let (q1, qd1, _) = e.trajectory.at(3.3 + h);
        let (q0, qd0, _) = e.trajectory.at(3.3 - h);
        let (_, qd, qdd) = e.trajectory.at(3.3);
        for j in 0..2 {
            assert!(((q1[j] - q0[j]) / (2.0 * h) - qd[j]).abs() < 1e-8);
            assert!(((qd1[j] - qd0[j]) / (2.0 * h) - qdd[j]).abs() < 1e-7);
        }
        // limits with the margin: exact on the sampling grid, within 1e-3 of the range between
        for fine in [false, true] {
            let (count, tol) = if fine { (20000, 1e-3) } else { (1000, 1e-9) };
            for i in 0..count {
                let (q, qd, qdd) = e.trajectory.at(i as f64 * period / count as f64);
                for (j, l) in limits().iter().enumerate() {
                    let (lo, hi) = (l.lower.unwrap(), l.upper.unwrap());
                    let (slack, tol) = (0.05 * (hi - lo), tol * (hi - lo));
                    assert!(
                        q[j] >= lo + slack - tol && q[j] <= hi - slack + tol,
                        "{j}: {}",
                        q[j]
                    );
                    assert!(qd[j].abs() <= 0.9 * l.velocity.unwrap() * (1.0 + tol));
                    if let Some(a) = l.acceleration {
                        assert!(qdd[j].abs() <= 0.9 * a * (1.0 + tol));
                    }
                }
            }
        }
        // the largest fraction of a limit that a coordinate uses is the margin's complement
        assert!(
            e.limit_fraction
                .iter()
                .all(|f| f.iter().filter(|x| x.is_finite()).all(|x| *x <= 0.9 + 1e-3))
        );
        assert!(e.limit_fraction.iter().all(|f| {
            f.iter()
                .filter(|x| x.is_finite())
                .any(|x| (*x - 0.9).abs() < 1e-9)
        }));
        assert!(e.limit_fraction[1][2].is_nan());
    }

    #[test]
    fn the_search_improves_the_criterion() {
        let few = optimize(
            &Toy,
            &limits(),
            &Options {
                iterations: 0,
                ..Options::default()
            },
            &|_| (),
        )
        .unwrap();
        let many = optimize(
            &Toy,
            &limits(),
            &Options {
                iterations: 300,
                ..Options::default()
            },
            &|_| (),
        )
        .unwrap();
        assert!(many.condition_number < few.condition_number);
        let d0 = optimize(
            &Toy,
            &limits(),
            &Options {
                iterations: 0,
                criterion: Criterion::LogDet,
                ..Options::default()
            },
            &|_| (),
        )
        .unwrap();
        let d1 = optimize(
            &Toy,
            &limits(),
            &Options {
                iterations: 300,
                criterion: Criterion::LogDet,
                ..Options::default()
            },
            &|_| (),
        )
        .unwrap();
        assert!(d1.log_det > d0.log_det);
    }

    #[test]
    fn bad_options_are_errors() {
        let e = optimize(
            &Toy,
            &limits(),
            &Options {
                harmonics: 1,
                ..Options::default()
            },
            &|_| (),
        )
        .unwrap_err();
        assert!(e.to_string().contains("at least 2"), "{e}");
        let e = optimize(
            &Toy,
            &limits(),
            &Options {
                rate: 1.0,
                ..Options::default()
            },
            &|_| (),
        )
        .unwrap_err();
        assert!(e.to_string().contains("4 times"), "{e}");
        assert!(optimize(&Toy, &limits()[..1], &Options::default(), &|_| ()).is_err());
    }
}
