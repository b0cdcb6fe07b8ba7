//! Least-squares estimation of the coefficients and its statistics.
//!
//! The observation matrix `W` (one row per sample and coordinate) is never stored: one pass over
//! the samples folds each row by Givens rotations into a triangular factor `R_j` per coordinate
//! `j` (with the rotated torques `z_j` and the left-over residual). Since weights are per
//! coordinate, `Wᵀ Σ⁻¹ W = Σ_j R_jᵀ R_j / σ_j²`, so ordinary and weighted least squares, the
//! per-coordinate residuals and the covariance all follow from the `n` small factors.
//!
//! - Columns are scaled to unit norm (a rotation-invariant operation, `R D⁻¹`); the condition
//!   number reported is that of the column-scaled, unweighted `W`.
//! - Weighted least squares takes `σ_j² = RSS_j / (N − p/n)` from the ordinary fit's residuals
//!   of coordinate `j` (`N` samples; the `p` degrees of freedom spread over the `n` coordinates),
//!   then twice more from the weighted fit's residuals (the ordinary fit spreads the noise of
//!   the noisiest coordinates into the others' residuals).
//! - Covariance: `(Wᵀ Σ⁻¹ W)⁻¹` (WLS) or `σ² (Wᵀ W)⁻¹` with `σ² = RSS / (nN − p)` (OLS).
//! - A scaled singular value below `rank_tolerance · σ_max` is a rank deficiency: the error names
//!   the coefficients of the singular vector and the coordinates whose motion changes their
//!   columns.

use super::RegressorModel;
use super::columns::{Extra, Observation};
use super::error::{IdentificationError, Unexcited};
use super::preprocess::Samples;
use nalgebra::{DMatrix, DVector};

/// Weighted fits: the weights come from the OLS residuals, then from each weighted fit's.
const WLS_ITERATIONS: usize = 3;

/// Ordinary or weighted least squares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Ordinary least squares.
    Ols,
    /// Weighted least squares, weights `1/σ_j` from the ordinary fit's residuals.
    Wls,
}

/// Estimation options.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The estimator.
    pub method: Method,
    /// A coefficient whose relative standard deviation exceeds this (percent) is flagged as
    /// poorly identified.
    pub poorly_identified_percent: f64,
    /// Pairs whose estimates correlate beyond this (absolute value) are listed.
    pub correlation: f64,
    /// Relative scaled singular value under which the observation matrix counts as rank
    /// deficient.
    pub rank_tolerance: f64,
}

impl Default for Options {
    /// WLS, 10 % for poorly identified, correlation 0.95, rank tolerance 1e-10.
    fn default() -> Self {
        Options {
            method: Method::Wls,
            poorly_identified_percent: 10.0,
            correlation: 0.95,
            rank_tolerance: 1e-10,
        }
    }
}

/// Residuals of a fit on a data set, per coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct Residuals {
    /// RMS of measured minus predicted force.
    pub rms: Vec<f64>,
    /// `rms` divided by the RMS of the measured force (NaN when that is zero).
    pub relative_rms: Vec<f64>,
}

impl Residuals {
    fn new(rss: &[f64], measured_ss: &[f64], samples: usize) -> Self {
        let m = samples.max(1) as f64;
        let rms: Vec<f64> = rss.iter().map(|r| (r.max(0.0) / m).sqrt()).collect();
        let relative_rms = rms
            .iter()
            .zip(measured_ss)
            .map(|(r, s)| {
                if *s > 0.0 {
                    r / (s / m).sqrt()
                } else {
                    f64::NAN
                }
            })
            .collect();
        Residuals { rms, relative_rms }
    }
}

/// A pair of strongly correlated estimates.
#[derive(Debug, Clone, PartialEq)]
pub struct Correlated {
    /// First coefficient's index.
    pub first: usize,
    /// Second coefficient's index.
    pub second: usize,
    /// Their correlation coefficient.
    pub correlation: f64,
}

/// The result of [`identify`].
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// Coordinate names.
    pub coordinates: Vec<String>,
    /// Coefficient names (the model's, then the extra columns').
    pub names: Vec<String>,
    /// Estimates.
    pub estimate: Vec<f64>,
    /// Standard deviations.
    pub std: Vec<f64>,
    /// `100 · std / |estimate|` (infinite for a zero estimate).
    pub rel_std_percent: Vec<f64>,
    /// `rel_std_percent` above the threshold of [`Options`].
    pub poorly_identified: Vec<bool>,
    /// Covariance of the estimates.
    pub covariance: DMatrix<f64>,
    /// Condition number of the column-scaled observation matrix.
    pub condition_number: f64,
    /// Samples used (each gives `n` rows).
    pub samples_used: usize,
    /// Noise standard deviation per coordinate (the weights' `σ_j`; for OLS the common `σ`).
    pub noise_std: Vec<f64>,
    /// Strongly correlated pairs.
    pub correlated: Vec<Correlated>,
    /// Residuals on the training samples.
    pub training: Residuals,
    /// The estimator used.
    pub method: Method,
}

/// Triangular factor of the rows of one coordinate.
#[derive(Debug, Clone)]
struct Factor {
    r: DMatrix<f64>,
    z: DVector<f64>,
    /// Squared residual not representable in `R` (the rotated-out part of the torques).
    left: f64,
    /// Sum of squared measured forces.
    measured: f64,
}

impl Factor {
    fn new(p: usize) -> Self {
        Factor {
            r: DMatrix::zeros(p, p),
            z: DVector::zeros(p),
            left: 0.0,
            measured: 0.0,
        }
    }

    /// Folds the row `(w, b)` in by Givens rotations (`w` is overwritten).
    fn add(&mut self, w: &mut [f64], mut b: f64) {
        let p = w.len();
        for k in 0..p {
            let x = w[k];
            if x == 0.0 {
                continue;
            }
            let rkk = self.r[(k, k)];
            let h = rkk.hypot(x);
            let (c, s) = (rkk / h, x / h);
            self.r[(k, k)] = h;
            w[k] = 0.0;
            for (l, wl) in w.iter_mut().enumerate().skip(k + 1) {
                let (ra, wa) = (self.r[(k, l)], *wl);
                self.r[(k, l)] = c * ra + s * wa;
                *wl = c * wa - s * ra;
            }
            let za = self.z[k];
            self.z[k] = c * za + s * b;
            b = c * b - s * za;
        }
        self.left += b * b;
    }

    /// `‖b − W a‖²` of this coordinate's rows.
    fn rss(&self, a: &DVector<f64>) -> f64 {
        (&self.z - &self.r * a).norm_squared() + self.left
    }
}

/// Stacks weighted factors `R_j / σ_j` into one triangular factor.
fn combine(factors: &[Factor], weights: &[f64], p: usize) -> Factor {
    let mut all = Factor::new(p);
    let mut row = vec![0.0; p];
    for (f, w) in factors.iter().zip(weights) {
        for i in 0..p {
            for (l, v) in row.iter_mut().enumerate() {
                *v = f.r[(i, l)] * w;
            }
            all.add(&mut row, f.z[i] * w);
        }
        all.left += f.left * w * w;
    }
    all
}

/// Solves the scaled triangular system; returns the estimate, the scaled `R` and the column
/// scales.
fn solve(f: &Factor) -> (DVector<f64>, DMatrix<f64>, DVector<f64>) {
    let p = f.r.ncols();
    let d = DVector::from_fn(p, |k, _| {
        let n = f.r.column(k).norm();
        if n > 0.0 { n } else { 1.0 }
    });
    let rs = DMatrix::from_fn(p, p, |i, k| f.r[(i, k)] / d[k]);
    let x = rs
        .solve_upper_triangular(&f.z)
        .unwrap_or_else(|| DVector::from_element(p, f64::NAN));
    (x.component_div(&d), rs, d)
}

/// Coordinates whose position, velocity or acceleration changes column `k` of the rows.
fn exciting_coordinates(obs: &Observation, k: usize) -> Vec<String> {
    let (n, p) = (obs.n(), obs.p());
    let mut rows = vec![0.0; n * p];
    let mut moved = vec![0.0; n * p];
    let mut scratch = Vec::new();
    // a few fixed, generic states
    let state = |s: usize, i: usize| ((s * 7 + i * 13) as f64 * 0.6180339887).fract() * 2.0 - 1.0;
    let mut out = Vec::new();
    for j in 0..n {
        let mut found = false;
        for s in 0..3 {
            let q: Vec<f64> = (0..n).map(|i| state(s, i)).collect();
            let qd: Vec<f64> = (0..n).map(|i| state(s + 3, i)).collect();
            let qdd: Vec<f64> = (0..n).map(|i| state(s + 6, i)).collect();
            obs.rows(&q, &qd, &qdd, &mut rows, &mut scratch);
            for which in 0..3 {
                let (mut q2, mut qd2, mut qdd2) = (q.clone(), qd.clone(), qdd.clone());
                [&mut q2, &mut qd2, &mut qdd2][which][j] += 0.37;
                obs.rows(&q2, &qd2, &qdd2, &mut moved, &mut scratch);
                let scale = (0..n).map(|i| rows[i * p + k].abs()).fold(1e-300, f64::max);
                if (0..n)
                    .any(|i| (moved[i * p + k] - rows[i * p + k]).abs() > 1e-9 * scale.max(1e-9))
                {
                    found = true;
                }
            }
        }
        if found {
            out.push(obs.coordinates[j].clone());
        }
    }
    out
}

fn rank_check(obs: &Observation, rs: &DMatrix<f64>, tol: f64) -> Result<f64, IdentificationError> {
    let p = rs.ncols();
    let svd = rs.clone().svd(false, true);
    let sv = &svd.singular_values;
    let (max, min) = sv
        .iter()
        .fold((0.0f64, f64::INFINITY), |(a, b), &s| (a.max(s), b.min(s)));
    if p == 0 {
        return Ok(1.0);
    }
    let zero_columns: Vec<usize> = (0..p)
        .filter(|&k| rs.column(k).norm() == 0.0 || !rs.column(k).norm().is_finite())
        .collect();
    let mut bad: Vec<usize> = zero_columns;
    if min <= tol * max || !(min.is_finite() && max > 0.0) {
        if let Some(vt) = &svd.v_t {
            for (i, &s) in sv.iter().enumerate() {
                if s <= tol * max {
                    let v = vt.row(i);
                    let big = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                    for k in 0..p {
                        if v[k].abs() >= 0.3 * big && !bad.contains(&k) {
                            bad.push(k);
                        }
                    }
                }
            }
        }
    }
    if bad.is_empty() {
        return Ok(max / min);
    }
    bad.sort_unstable();
    Err(IdentificationError::RankDeficient {
        unexcited: bad
            .into_iter()
            .map(|k| Unexcited {
                name: obs.names[k].clone(),
                excited_by: exciting_coordinates(obs, k),
            })
            .collect(),
    })
}

/// Identifies the coefficients of `model` (with `extra` columns) from `samples`.
pub fn identify(
    model: &dyn RegressorModel,
    extra: &Extra,
    samples: &Samples,
    opts: &Options,
) -> Result<Fit, IdentificationError> {
    let obs = Observation::new(model, extra);
    let (n, p) = (obs.n(), obs.p());
    if let Some(r) = samples.q.first() {
        if r.len() != n {
            return Err(IdentificationError::Dimension {
                what: "samples' coordinates".into(),
                found: r.len(),
                expected: n,
            });
        }
    }
    let mut o = observations(&obs, samples)?;
    let len = o.t.len();
    if len * n <= p {
        return Err(IdentificationError::TooFewSamples {
            found: len,
            needed: p / n.max(1) + 1,
            why: format!("for {p} coefficients and {n} coordinates"),
        });
    }
    let mut factors: Vec<Factor> = (0..n).map(|_| Factor::new(p)).collect();
    for i in 0..len {
        for (j, f) in factors.iter_mut().enumerate() {
            let b = o.tau[i][j];
            f.measured += b * b;
            let start = (i * n + j) * p;
            f.add(&mut o.rows[start..start + p], b);
        }
    }
    let ones = vec![1.0; n];
    let ols = combine(&factors, &ones, p);
    let (a_ols, rs, _) = solve(&ols);
    let condition_number = rank_check(&obs, &rs, opts.rank_tolerance)?;
    let rss: Vec<f64> = factors.iter().map(|f| f.rss(&a_ols)).collect();
    let (a, cov, noise_std) = match opts.method {
        Method::Ols => {
            let s2 = rss.iter().sum::<f64>() / (n * len - p) as f64;
            let (_, rs, d) = solve(&ols);
            (a_ols, covariance(&rs, &d) * s2, vec![s2.sqrt(); n])
        }
        Method::Wls => {
            let dof = len as f64 - p as f64 / n as f64;
            let scale = factors
                .iter()
                .map(|f| (f.measured / len as f64).sqrt())
                .fold(0.0, f64::max);
            let floor = (1e-12 * scale).max(f64::MIN_POSITIVE);
            let sigma_of = |rss: &[f64]| -> Vec<f64> {
                rss.iter().map(|r| (r / dof).sqrt().max(floor)).collect()
            };
            // σ_j from the OLS residuals, then re-estimated from the weighted fit's residuals:
            // the OLS fit spreads the noise of the noisiest coordinates into the others'
            // residuals, which would overstate their σ_j
            let weights = |s: &[f64]| s.iter().map(|s| 1.0 / s).collect::<Vec<_>>();
            let mut sigma = sigma_of(&rss);
            let mut sol = solve(&combine(&factors, &weights(&sigma), p));
            for _ in 1..WLS_ITERATIONS {
                sigma = sigma_of(&factors.iter().map(|f| f.rss(&sol.0)).collect::<Vec<_>>());
                sol = solve(&combine(&factors, &weights(&sigma), p));
            }
            let (a, rs, d) = sol;
            (a, covariance(&rs, &d), sigma)
        }
    };
    let rss: Vec<f64> = factors.iter().map(|f| f.rss(&a)).collect();
    let measured: Vec<f64> = factors.iter().map(|f| f.measured).collect();
    let std: Vec<f64> = (0..p).map(|k| cov[(k, k)].max(0.0).sqrt()).collect();
    let rel: Vec<f64> = (0..p).map(|k| 100.0 * std[k] / a[k].abs()).collect();
    let mut correlated = Vec::new();
    for k in 0..p {
        for l in k + 1..p {
            let c = cov[(k, l)] / (std[k] * std[l]);
            if c.abs() > opts.correlation {
                correlated.push(Correlated {
                    first: k,
                    second: l,
                    correlation: c,
                });
            }
        }
    }
    Ok(Fit {
        coordinates: obs.coordinates.clone(),
        names: obs.names.clone(),
        poorly_identified: rel
            .iter()
            .map(|r| r.is_nan() || *r > opts.poorly_identified_percent)
            .collect(),
        estimate: a.iter().copied().collect(),
        std,
        rel_std_percent: rel,
        covariance: cov,
        condition_number,
        samples_used: len,
        noise_std,
        correlated,
        training: Residuals::new(&rss, &measured, len),
        method: opts.method,
    })
}

/// `(Rᵀ R)⁻¹` of the unscaled problem from the scaled factor `R D⁻¹`.
fn covariance(rs: &DMatrix<f64>, d: &DVector<f64>) -> DMatrix<f64> {
    let p = rs.ncols();
    let rinv = rs
        .solve_upper_triangular(&DMatrix::identity(p, p))
        .unwrap_or_else(|| DMatrix::from_element(p, p, f64::NAN));
    let c = &rinv * rinv.transpose();
    DMatrix::from_fn(p, p, |i, k| c[(i, k)] / (d[i] * d[k]))
}

/// The rows and forces that enter a fit: per kept sample, `n × p` observation rows (row-major)
/// and `n` forces, after the parallel filtering and decimation that the samples ask for.
#[derive(Debug, Clone, PartialEq)]
pub struct Observations {
    /// Time of each kept sample.
    pub t: Vec<f64>,
    /// Rows, `[(sample · n + coordinate) · p + column]`.
    pub rows: Vec<f64>,
    /// Forces, `[sample][coordinate]`.
    pub tau: Vec<Vec<f64>>,
}

/// Evaluates the observation rows of every sample, then filters and decimates them with the
/// torques when [`Samples::parallel`] says so.
pub fn observations(
    obs: &Observation,
    samples: &Samples,
) -> Result<Observations, IdentificationError> {
    let (n, p) = (obs.n(), obs.p());
    let len = samples.len();
    let mut rows = vec![0.0; len * n * p];
    let mut scratch = Vec::new();
    for i in 0..len {
        let block = &mut rows[i * n * p..(i + 1) * n * p];
        obs.rows(
            &samples.q[i],
            &samples.qd[i],
            &samples.qdd[i],
            block,
            &mut scratch,
        );
    }
    let Some(par) = &samples.parallel else {
        return Ok(Observations {
            t: samples.t.clone(),
            rows,
            tau: samples.tau.clone(),
        });
    };
    let np = n * p;
    let mut series = vec![0.0; len];
    for c in 0..np {
        for (i, v) in series.iter_mut().enumerate() {
            *v = rows[i * np + c];
        }
        if series.iter().all(|v| *v == series[0]) {
            continue; // constant (often zero) columns pass unchanged
        }
        for (i, v) in par.filter.filtfilt(&series)?.into_iter().enumerate() {
            rows[i * np + c] = v;
        }
    }
    let mut tau = samples.tau.clone();
    for j in 0..n {
        let col: Vec<f64> = samples.tau.iter().map(|r| r[j]).collect();
        for (r, v) in tau.iter_mut().zip(par.filter.filtfilt(&col)?) {
            r[j] = v;
        }
    }
    let keep: Vec<usize> = (0..len).step_by(par.factor.max(1)).collect();
    let mut kept = Vec::with_capacity(keep.len() * np);
    for &i in &keep {
        kept.extend_from_slice(&rows[i * np..(i + 1) * np]);
    }
    Ok(Observations {
        t: keep.iter().map(|&i| samples.t[i]).collect(),
        rows: kept,
        tau: keep.iter().map(|&i| tau[i].clone()).collect(),
    })
}

/// Measured and predicted forces of a fit on some samples (after the same filtering and
/// decimation as in the fit).
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Time of each kept sample.
    pub t: Vec<f64>,
    /// Measured forces, `[sample][coordinate]`.
    pub measured: Vec<Vec<f64>>,
    /// Predicted forces `Y a`.
    pub predicted: Vec<Vec<f64>>,
}

/// Predicted against measured forces of `fit` on `samples`.
pub fn predict(
    model: &dyn RegressorModel,
    extra: &Extra,
    fit: &Fit,
    samples: &Samples,
) -> Result<Prediction, IdentificationError> {
    let obs = Observation::new(model, extra);
    if obs.names != fit.names || obs.coordinates != fit.coordinates {
        return Err(IdentificationError::Mismatch(
            "the model and extra columns differ from the fit's".into(),
        ));
    }
    let (n, p) = (obs.n(), obs.p());
    let o = observations(&obs, samples)?;
    let predicted = (0..o.t.len())
        .map(|i| {
            (0..n)
                .map(|j| {
                    let start = (i * n + j) * p;
                    o.rows[start..start + p]
                        .iter()
                        .zip(&fit.estimate)
                        .map(|(y, a)| y * a)
                        .sum()
                })
                .collect()
        })
        .collect();
    Ok(Prediction {
        t: o.t,
        measured: o.tau,
        predicted,
    })
}

/// Residuals of `fit` on other samples (hold-out validation).
pub fn validate(
    model: &dyn RegressorModel,
    extra: &Extra,
    fit: &Fit,
    samples: &Samples,
) -> Result<Residuals, IdentificationError> {
    let pr = predict(model, extra, fit, samples)?;
    let n = fit.coordinates.len();
    let (mut rss, mut measured) = (vec![0.0; n], vec![0.0; n]);
    for (pred, meas) in pr.predicted.iter().zip(&pr.measured) {
        for j in 0..n {
            rss[j] += (meas[j] - pred[j]).powi(2);
            measured[j] += meas[j] * meas[j];
        }
    }
    Ok(Residuals::new(&rss, &measured, pr.t.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// τ = [q̈1 + q̈2, q̈2 + sin q1] a with a = (ZZ, I, MX): a small model with a known
    /// least-squares answer.
    struct Toy;
    impl RegressorModel for Toy {
        fn coordinates(&self) -> Vec<String> {
            vec!["q1".into(), "q2".into()]
        }
        fn coefficient_names(&self) -> Vec<String> {
            vec!["ZZ".into(), "I".into(), "MX".into()]
        }
        fn regressor(&self, q: &[f64], _qd: &[f64], qdd: &[f64], out: &mut [f64]) {
            out.copy_from_slice(&[qdd[0], qdd[1], 0.0, 0.0, qdd[1], q[0].sin()]);
        }
    }

    fn samples(len: usize, noise: &dyn Fn(usize) -> [f64; 2]) -> Samples {
        let a = [0.7, 0.2, 1.3];
        let mut s = Samples {
            t: vec![],
            q: vec![],
            qd: vec![],
            qdd: vec![],
            tau: vec![],
            steps: vec![],
            parallel: None,
        };
        for i in 0..len {
            let t = i as f64 * 0.01;
            let q = vec![(1.3 * t).sin(), (0.7 * t).cos()];
            let qdd = vec![(2.1 * t).cos(), (3.3 * t).sin()];
            let e = noise(i);
            s.tau.push(vec![
                a[0] * qdd[0] + a[1] * qdd[1] + e[0],
                a[1] * qdd[1] + a[2] * q[0].sin() + e[1],
            ]);
            s.t.push(t);
            s.qd.push(vec![0.0, 0.0]);
            s.q.push(q);
            s.qdd.push(qdd);
        }
        s
    }

    /// Brute force: normal equations solved with nalgebra's LU on the explicitly stacked matrix.
    fn normal_equations(s: &Samples, w: [f64; 2]) -> (DVector<f64>, DMatrix<f64>) {
        let mut rows = Vec::new();
        let mut b = Vec::new();
        let mut y = [0.0; 6];
        for i in 0..s.len() {
            Toy.regressor(&s.q[i], &s.qd[i], &s.qdd[i], &mut y);
            for j in 0..2 {
                rows.extend(y[3 * j..3 * j + 3].iter().map(|v| v * w[j]));
                b.push(s.tau[i][j] * w[j]);
            }
        }
        let wm = DMatrix::from_row_slice(b.len(), 3, &rows);
        let n = wm.transpose() * &wm;
        let x = n
            .clone()
            .lu()
            .solve(&(wm.transpose() * DVector::from_vec(b)))
            .unwrap();
        (x, n.try_inverse().unwrap())
    }

    fn noise(i: usize) -> [f64; 2] {
        // deterministic, zero-mean-ish, different scales per coordinate
        let u = (
            (i as f64 * 0.754877666).fract() - 0.5,
            (i as f64 * 0.569840291).fract() - 0.5,
        );
        [0.01 * u.0, 0.1 * u.1]
    }

    #[test]
    fn ols_and_wls_match_the_normal_equations() {
        let s = samples(500, &noise);
        let ols = identify(
            &Toy,
            &Extra::none(),
            &s,
            &Options {
                method: Method::Ols,
                ..Options::default()
            },
        )
        .unwrap();
        let (x, inv) = normal_equations(&s, [1.0, 1.0]);
        let rss: f64 = ols.training.rms.iter().map(|r| r * r * 500.0).sum();
        let s2 = rss / (1000.0 - 3.0);
        for k in 0..3 {
            assert!((ols.estimate[k] - x[k]).abs() < 1e-12, "{k}");
            assert!((ols.std[k] - (s2 * inv[(k, k)]).sqrt()).abs() < 1e-9 * ols.std[k]);
        }
        let wls = identify(&Toy, &Extra::none(), &s, &Options::default()).unwrap();
        let w = [1.0 / wls.noise_std[0], 1.0 / wls.noise_std[1]];
        // the noise is uniform with widths 0.01 and 0.1: standard deviations width/√12
        for (j, width) in [0.01f64, 0.1].iter().enumerate() {
            let want = width / 12f64.sqrt();
            assert!(
                (wls.noise_std[j] / want - 1.0).abs() < 0.1,
                "{j}: {}",
                wls.noise_std[j]
            );
        }
        let (x, inv) = normal_equations(&s, w);
        for k in 0..3 {
            assert!((wls.estimate[k] - x[k]).abs() < 1e-12, "{k}");
            assert!((wls.std[k] - inv[(k, k)].sqrt()).abs() < 1e-9 * wls.std[k]);
            assert!(
                (wls.rel_std_percent[k] - 100.0 * wls.std[k] / wls.estimate[k].abs()).abs() < 1e-12
            );
        }
        assert_eq!(wls.samples_used, 500);
        assert!(wls.condition_number >= 1.0 && wls.condition_number.is_finite());
    }

    #[test]
    fn noise_free_data_is_fitted_exactly() {
        let s = samples(100, &|_| [0.0, 0.0]);
        let fit = identify(&Toy, &Extra::none(), &s, &Options::default()).unwrap();
        for (got, want) in fit.estimate.iter().zip([0.7, 0.2, 1.3]) {
            assert!((got - want).abs() < 1e-13, "{got} vs {want}");
        }
        assert!(fit.training.rms.iter().all(|r| *r < 1e-12));
        let holdout = validate(&Toy, &Extra::none(), &fit, &samples(50, &|_| [0.0, 0.0])).unwrap();
        assert!(holdout.rms.iter().all(|r| *r < 1e-12));
        assert!(holdout.relative_rms.iter().all(|r| *r < 1e-12));
    }

    #[test]
    fn condition_number_is_that_of_the_scaled_matrix() {
        let s = samples(200, &|_| [0.0, 0.0]);
        let fit = identify(&Toy, &Extra::none(), &s, &Options::default()).unwrap();
        let mut rows = Vec::new();
        let mut y = [0.0; 6];
        for i in 0..s.len() {
            Toy.regressor(&s.q[i], &s.qd[i], &s.qdd[i], &mut y);
            rows.extend_from_slice(&y);
        }
        let mut w = DMatrix::from_row_slice(400, 3, &rows);
        for mut c in w.column_iter_mut() {
            let n = c.norm();
            c /= n;
        }
        let sv = w.singular_values();
        let want = sv.max() / sv.min();
        assert!((fit.condition_number - want).abs() < 1e-9 * want);
    }

    #[test]
    fn unexcited_coefficients_are_named_with_the_coordinates_to_move() {
        // q1 never moves: MX (sin q1 constant) is excited only as an offset... make q1 = 0
        let mut s = samples(100, &|_| [0.0, 0.0]);
        for q in &mut s.q {
            q[0] = 0.0;
        }
        let e = identify(&Toy, &Extra::none(), &s, &Options::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the data does not excite 1 coefficient(s): MX (move q1)"
        );
        // an offset column duplicating a constant column: both named
        let mut s = samples(100, &|_| [0.0, 0.0]);
        for q in &mut s.q {
            q[0] = 0.4;
        }
        let extra = Extra {
            offset: vec![1],
            ..Extra::none()
        };
        let e = identify(&Toy, &extra, &s, &Options::default()).unwrap_err();
        match e {
            IdentificationError::RankDeficient { unexcited } => {
                let names: Vec<&str> = unexcited.iter().map(|u| u.name.as_str()).collect();
                assert_eq!(names, ["MX", "offset.q2"]);
                assert!(unexcited[1].excited_by.is_empty());
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn parallel_filtering_keeps_coulomb_friction_exact() {
        use crate::identification::butterworth::Butterworth;
        use crate::identification::preprocess::Parallel;
        // τ = Y a + fc sign(q̇1) with q̇1 crossing zero: the jumps are filtered alike on both sides
        let mut s = samples(2000, &|_| [0.0, 0.0]);
        for (i, (qd, tau)) in s.qd.iter_mut().zip(&mut s.tau).enumerate() {
            qd[0] = (0.9 * i as f64 * 0.01).cos();
            tau[0] += 0.4 * crate::model::sign(qd[0]);
        }
        s.parallel = Some(Parallel {
            filter: Butterworth::low_pass(4, 5.0, 100.0).unwrap(),
            factor: 5,
        });
        let extra = Extra {
            coulomb: vec![0],
            ..Extra::none()
        };
        let fit = identify(&Toy, &extra, &s, &Options::default()).unwrap();
        assert_eq!(fit.samples_used, 400);
        for (got, want) in fit.estimate.iter().zip([0.7, 0.2, 1.3, 0.4]) {
            assert!((got - want).abs() < 1e-10, "{got} vs {want}");
        }
    }

    #[test]
    fn too_few_samples_is_an_error() {
        let s = samples(1, &|_| [0.0, 0.0]);
        let e = identify(&Toy, &Extra::none(), &s, &Options::default()).unwrap_err();
        assert!(matches!(e, IdentificationError::TooFewSamples { .. }));
    }
}
