//! From a [`Dataset`] to the uniformly sampled states and torques that identification fits:
//! zero-phase low-pass filtering of the logged motion (positions, and velocities and
//! accelerations when logged), central differences for the derivatives that were not logged,
//! and trimming of the ends.
//!
//! Parallel filtering and decimation: when a cutoff is set, the states keep the full rate and
//! [`Samples::parallel`] asks the estimator to low-pass every column of the observation matrix
//! and the torques with the same zero-phase filter before keeping every `k`-th sample. The
//! filter is linear, so `filt(τ) = filt(Y) a` holds exactly wherever `τ = Y a` does, including
//! terms that jump (Coulomb friction) and the ends of the log; filtering the torques alone
//! would bias such coefficients. Without a cutoff, decimation simply keeps every `k`-th sample.

use super::butterworth::Butterworth;
use super::dataset::Dataset;
use super::error::IdentificationError;

/// Preprocessing options.
#[derive(Debug, Clone, PartialEq)]
pub struct Preprocess {
    /// Low-pass cutoff [Hz] (`None`: no filtering).
    pub cutoff: Option<f64>,
    /// Butterworth order of one pass (the forward–backward filter has twice this order).
    pub order: usize,
    /// Samples dropped at each end (`None`: ten time constants of the filter's slowest pole when
    /// filtering (see [`settling_samples`]), one sample when a derivative is computed, else
    /// none).
    pub trim: Option<usize>,
    /// Keep every `k`-th sample, after the parallel filtering of observation rows and torques
    /// when a cutoff is set (`None`: the largest `k` that keeps the new Nyquist frequency at
    /// least twice the cutoff; 1 without filtering).
    pub decimate: Option<usize>,
}

impl Default for Preprocess {
    /// 20 Hz fourth-order Butterworth (forward–backward), automatic trimming and decimation:
    /// suits a 1 kHz log of an arm moving below a few Hz.
    fn default() -> Self {
        Preprocess {
            cutoff: Some(20.0),
            order: 4,
            trim: None,
            decimate: None,
        }
    }
}

impl Preprocess {
    /// No filtering, trimming or decimation (derivatives still computed when missing, with the
    /// two end samples dropped then).
    pub fn none() -> Self {
        Preprocess {
            cutoff: None,
            order: 4,
            trim: None,
            decimate: Some(1),
        }
    }
}

/// Preprocessed samples, ready for the observation matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Time of each sample [s].
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<Vec<f64>>,
    /// Velocities.
    pub qd: Vec<Vec<f64>>,
    /// Accelerations.
    pub qdd: Vec<Vec<f64>>,
    /// Generalized forces.
    pub tau: Vec<Vec<f64>>,
    /// What was done, for the report (filter, differences, trimming, decimation).
    pub steps: Vec<String>,
    /// Parallel low-pass filtering and decimation of the observation matrix and the torques,
    /// done by the estimator.
    pub parallel: Option<Parallel>,
}

/// Parallel filtering and decimation of observation rows and torques.
#[derive(Debug, Clone, PartialEq)]
pub struct Parallel {
    /// The zero-phase filter applied to every column and to the torques.
    pub filter: Butterworth,
    /// Every `factor`-th sample is kept afterwards.
    pub factor: usize,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

fn column(rows: &[Vec<f64>], j: usize) -> Vec<f64> {
    rows.iter().map(|r| r[j]).collect()
}

fn filter_rows(f: &Butterworth, rows: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, IdentificationError> {
    let n = rows.first().map_or(0, |r| r.len());
    let mut out = rows.to_vec();
    for j in 0..n {
        for (row, v) in out.iter_mut().zip(f.filtfilt(&column(rows, j))?) {
            row[j] = v;
        }
    }
    Ok(out)
}

/// Samples for the end transient of a forward–backward Butterworth filter to decay by `e⁻¹⁰`:
/// ten time constants of its slowest pole, `1 / (2π fc sin(π / 2n))`. The reflection padding
/// continues a signal's value and slope but flips its curvature, which excites that transient.
pub fn settling_samples(order: usize, cutoff: f64, rate: f64) -> usize {
    let slowest =
        2.0 * std::f64::consts::PI * cutoff * (std::f64::consts::PI / (2.0 * order as f64)).sin();
    (10.0 * rate / slowest).ceil() as usize
}

/// Central first difference `(x[i+1] − x[i−1]) / 2h` (ends: one-sided, trimmed later).
pub fn central_first(rows: &[Vec<f64>], h: f64) -> Vec<Vec<f64>> {
    let len = rows.len();
    (0..len)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(len - 1));
            let span = (b - a) as f64 * h;
            rows[b]
                .iter()
                .zip(&rows[a])
                .map(|(x, y)| (x - y) / span)
                .collect()
        })
        .collect()
}

/// Central second difference `(x[i+1] − 2x[i] + x[i−1]) / h²` (ends: copied from the neighbour,
/// trimmed later).
pub fn central_second(rows: &[Vec<f64>], h: f64) -> Vec<Vec<f64>> {
    let len = rows.len();
    (0..len)
        .map(|i| {
            let c = i.clamp(1, len.saturating_sub(2).max(1));
            if len < 3 {
                return vec![0.0; rows[i].len()];
            }
            (0..rows[c].len())
                .map(|j| (rows[c + 1][j] - 2.0 * rows[c][j] + rows[c - 1][j]) / (h * h))
                .collect()
        })
        .collect()
}

/// Runs the preprocessing chain.
pub fn preprocess(data: &Dataset, opts: &Preprocess) -> Result<Samples, IdentificationError> {
    let len = data.len();
    if len < 3 {
        return Err(IdentificationError::TooFewSamples {
            found: len,
            needed: 3,
            why: "in the log".into(),
        });
    }
    let h = (data.t[len - 1] - data.t[0]) / (len - 1) as f64;
    let rate = 1.0 / h;
    let mut steps = Vec::new();
    let (mut q, mut qd, mut qdd) = (data.q.clone(), data.qd.clone(), data.qdd.clone());
    let filter = opts
        .cutoff
        .map(|fc| Butterworth::low_pass(opts.order, fc, rate))
        .transpose()?;
    if let (Some(fc), Some(f)) = (opts.cutoff, &filter) {
        q = filter_rows(f, &q)?;
        if let Some(v) = &qd {
            qd = Some(filter_rows(f, v)?);
        }
        if let Some(v) = &qdd {
            qdd = Some(filter_rows(f, v)?);
        }
        steps.push(format!(
            "low-pass {fc} Hz, Butterworth order {} forward-backward, at {:.6} Hz",
            opts.order, rate
        ));
    }
    let mut derived = false;
    let qdd = match (qdd, &qd) {
        (Some(a), _) => a,
        (None, Some(v)) => {
            derived = true;
            steps.push("accelerations: central differences of the logged velocities".into());
            central_first(v, h)
        }
        (None, None) => {
            derived = true;
            steps.push("accelerations: central second differences of the positions".into());
            central_second(&q, h)
        }
    };
    let qd = qd.unwrap_or_else(|| {
        derived = true;
        steps.push("velocities: central differences of the positions".into());
        central_first(&q, h)
    });
    let trim = opts.trim.unwrap_or_else(|| {
        let filter = opts
            .cutoff
            .map_or(0, |fc| settling_samples(opts.order, fc, rate));
        filter.max(usize::from(derived))
    });
    let decimate = match opts.decimate {
        Some(0) => {
            return Err(IdentificationError::BadOption {
                option: "decimation".into(),
                value: 0.0,
                message: "keep every k-th sample needs k >= 1".into(),
            });
        }
        Some(k) => k,
        None => opts
            .cutoff
            .map_or(1, |fc| ((rate / (4.0 * fc)).floor() as usize).max(1)),
    };
    if 2 * trim >= len {
        return Err(IdentificationError::TooFewSamples {
            found: len,
            needed: 2 * trim + 1,
            why: format!("in the log with {trim} trimmed at each end"),
        });
    }
    if trim > 0 {
        steps.push(format!("trimmed {trim} samples at each end"));
    }
    let parallel = filter.map(|filter| Parallel {
        filter,
        factor: decimate,
    });
    match (&parallel, decimate) {
        (Some(_), _) => steps.push(format!(
            "observation matrix and torques low-pass filtered in parallel (the same filter), then decimated by {decimate}"
        )),
        (None, k) if k > 1 => steps.push(format!("decimated by {k} (every {k}th sample kept)")),
        _ => {}
    }
    let step = if parallel.is_some() { 1 } else { decimate };
    let keep: Vec<usize> = (trim..len - trim).step_by(step).collect();
    let pick = |rows: &[Vec<f64>]| keep.iter().map(|&i| rows[i].clone()).collect::<Vec<_>>();
    Ok(Samples {
        t: keep.iter().map(|&i| data.t[i]).collect(),
        q: pick(&q),
        qd: pick(&qd),
        qdd: pick(&qdd),
        tau: pick(&data.tau),
        steps,
        parallel,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_differences_are_exact_on_quadratics() {
        let h = 0.01;
        let rows: Vec<Vec<f64>> = (0..50)
            .map(|i| {
                let t = i as f64 * h;
                vec![3.0 * t * t - t + 2.0, -0.5 * t * t]
            })
            .collect();
        let d1 = central_first(&rows, h);
        let d2 = central_second(&rows, h);
        for i in 1..49 {
            let t = i as f64 * h;
            assert!((d1[i][0] - (6.0 * t - 1.0)).abs() < 1e-10);
            assert!((d1[i][1] + t).abs() < 1e-10);
            assert!((d2[i][0] - 6.0).abs() < 1e-8 && (d2[i][1] + 1.0).abs() < 1e-8);
        }
    }

    fn sine_log(len: usize, h: f64) -> Dataset {
        let t: Vec<f64> = (0..len).map(|i| i as f64 * h).collect();
        let q = t.iter().map(|t| vec![(1.5 * t).sin()]).collect();
        let tau = t.iter().map(|t| vec![(1.5 * t).cos()]).collect();
        Dataset::new(t, q, None, None, tau).unwrap()
    }

    #[test]
    fn positions_only_log_gets_derivatives_within_discretization_error() {
        let h = 1e-3;
        let s = preprocess(&sine_log(3000, h), &Preprocess::default()).unwrap();
        // trimmed at each end; full rate, decimation by 12 left to the estimator
        let trim = settling_samples(4, 20.0, 1000.0);
        assert_eq!(trim, 208);
        assert_eq!(s.t[0], trim as f64 * h);
        assert_eq!(s.len(), 3000 - 2 * trim);
        assert_eq!(s.parallel.as_ref().map(|p| p.factor), Some(12));
        for i in 0..s.len() {
            let t = s.t[i];
            let e = [
                (s.qd[i][0] - 1.5 * (1.5 * t).cos()).abs(),
                (s.qdd[i][0] + 2.25 * (1.5 * t).sin()).abs(),
                (s.tau[i][0] - (1.5 * t).cos()).abs(), // torques untouched here
            ];
            // The reflection flips the curvature (a jump of 2·|q̈| = 4.5 at the ends), a transient
            // decayed by e⁻¹⁰ after the trimmed samples, and by the slowest pole's rate λ more
            // in q̇; in the middle only the differences' O(h²) error remains.
            let lambda = 2.0 * std::f64::consts::PI * 20.0 * (std::f64::consts::PI / 8.0).sin();
            let end = 4.5 * (-10f64).exp();
            assert!(
                e[0] < end / lambda && e[1] < end && e[2] < 1e-6,
                "{i}: {e:?}"
            );
            if (1.0..2.0).contains(&t) {
                assert!(e[0] < 1e-6 && e[1] < 1e-6, "{i}: {e:?}");
            }
        }
        assert_eq!(s.steps.len(), 5);
        // without a cutoff, decimation keeps every k-th sample directly
        let opts = Preprocess {
            decimate: Some(10),
            ..Preprocess::none()
        };
        let s = preprocess(&sine_log(3000, h), &opts).unwrap();
        assert!(s.parallel.is_none() && (s.t[1] - s.t[0] - 10.0 * h).abs() < 1e-12);
    }

    #[test]
    fn no_preprocessing_keeps_logged_derivatives() {
        let mut d = sine_log(10, 0.1);
        d.qd = Some(vec![vec![7.0]; 10]);
        d.qdd = Some(vec![vec![8.0]; 10]);
        let s = preprocess(&d, &Preprocess::none()).unwrap();
        assert_eq!(s.len(), 10);
        assert_eq!(s.qd[3], vec![7.0]);
        assert!(s.steps.is_empty());
    }

    #[test]
    fn too_short_logs_are_errors() {
        let e = preprocess(&sine_log(40, 1e-3), &Preprocess::default()).unwrap_err();
        assert!(
            matches!(e, IdentificationError::TooFewSamples { .. }),
            "{e}"
        );
        let opts = Preprocess {
            decimate: Some(0),
            ..Preprocess::none()
        };
        assert!(preprocess(&sine_log(40, 1e-3), &opts).is_err());
    }
}
