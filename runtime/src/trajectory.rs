//! A sampled link trajectory and its time derivatives up to a given order: parsed from CSV, with
//! the derivatives that the file does not give computed from a local polynomial fit.
//!
//! CSV convention (header on the first line, comma-separated, `#` comment lines and blank lines
//! skipped): `t` in seconds, strictly increasing; `q.<joint>` for every joint; optionally the
//! derivatives `qd.<joint>`, `qdd.<joint>` and, from the third on, `q<k>.<joint>` (`q3.`, `q4.`,
//! ...). A derivative is either given for every joint or for none.
//!
//! Missing derivatives: at each sample, a least-squares polynomial of degree `order + 2` in
//! `t − t_i` over the `2 (order + 2) + 1` nearest samples (shifted inwards at the ends), whose
//! coefficients give every derivative up to `order`. The fit is exact for polynomial
//! trajectories of that degree and accurate to about `h^3 |q^(order+3)|` for smooth ones. A jump
//! in the highest derivative the caller needs shows up as a spike in its fitted values; a spike
//! larger than [`JUMP_RATIO`] of their range between consecutive samples is refused with the row.

use nalgebra::{DMatrix, DVector};

/// The largest change of the highest fitted derivative between consecutive samples, relative to
/// its largest magnitude, that still counts as smooth (smooth motions sampled at 100 Hz or more
/// stay far below it).
pub const JUMP_RATIO: f64 = 0.25;

/// A trajectory: `derivatives[k][i][j]` is the `k`-th time derivative of joint `j` at sample `i`
/// (`k = 0` the positions).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Timestamps [s].
    pub t: Vec<f64>,
    /// Joint names, in the caller's order.
    pub joints: Vec<String>,
    /// Positions and derivatives up to the requested order.
    pub derivatives: Vec<Vec<Vec<f64>>>,
    /// Orders that were fitted (not read from the file).
    pub fitted: Vec<usize>,
}

/// Why a trajectory could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// No header line.
    #[error("{source_name}: no header line (expected `t,q.<joint>,...`)")]
    Empty {
        /// File name.
        source_name: String,
    },
    /// A column the trajectory needs is missing.
    #[error("{source_name}: line 1: missing column `{column}`{detail}")]
    MissingColumn {
        /// File name.
        source_name: String,
        /// Its name.
        column: String,
        /// What is missing around it (for a derivative given for some joints only).
        detail: String,
    },
    /// A cell is not a finite number, or a row has the wrong number of cells.
    #[error("{source_name}: line {line}, column `{column}`: `{text}` is not a finite number")]
    BadValue {
        /// File name.
        source_name: String,
        /// 1-based line.
        line: usize,
        /// Column name.
        column: String,
        /// The cell's text.
        text: String,
    },
    /// Timestamps that do not increase.
    #[error("{source_name}: line {line}: {message}")]
    Time {
        /// File name.
        source_name: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Fewer samples than the fit needs.
    #[error(
        "{source_name}: {samples} samples; fitting the missing derivatives needs at least {needed}"
    )]
    TooShort {
        /// File name.
        source_name: String,
        /// Samples found.
        samples: usize,
        /// Samples needed.
        needed: usize,
    },
    /// A derivative jumps: the trajectory is not smooth enough for the order needed.
    #[error(
        "{source_name}: line {line}: the derivative of order {order} of `{joint}` jumps here; the model needs the trajectory smooth up to that order (sample it finer or smooth it)"
    )]
    NotSmooth {
        /// File name.
        source_name: String,
        /// 1-based line of the sample where the jump shows.
        line: usize,
        /// Joint.
        joint: String,
        /// The derivative order that jumps.
        order: usize,
    },
}

/// Column prefix of the `k`-th derivative.
pub fn prefix(k: usize) -> String {
    match k {
        0 => "q".into(),
        1 => "qd".into(),
        2 => "qdd".into(),
        k => format!("q{k}"),
    }
}

impl Trajectory {
    /// Parses `text` (named `source_name` in messages) for `joints`, with derivatives up to
    /// `order`.
    pub fn from_csv(
        source_name: &str,
        text: &str,
        joints: &[String],
        order: usize,
    ) -> Result<Trajectory, TrajectoryError> {
        let src = || source_name.to_string();
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((_, header)) = lines.next() else {
            return Err(TrajectoryError::Empty { source_name: src() });
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let find = |c: &str| names.iter().position(|n| *n == c);
        let t_col = find("t").ok_or_else(|| TrajectoryError::MissingColumn {
            source_name: src(),
            column: "t".into(),
            detail: String::new(),
        })?;
        // columns per derivative order: Some(columns) when given for every joint
        let mut cols: Vec<Option<Vec<usize>>> = Vec::new();
        for k in 0..=order {
            let wanted: Vec<String> = joints
                .iter()
                .map(|j| format!("{}.{j}", prefix(k)))
                .collect();
            let found: Vec<Option<usize>> = wanted.iter().map(|w| find(w)).collect();
            if found.iter().all(Option::is_some) {
                cols.push(Some(found.into_iter().flatten().collect()));
            } else if k == 0 || found.iter().any(Option::is_some) {
                let missing = wanted[found.iter().position(Option::is_none).unwrap_or(0)].clone();
                let detail = if k == 0 {
                    String::new()
                } else {
                    format!(
                        " (the {} derivative is given for some joints only: give it for all or for none)",
                        prefix(k)
                    )
                };
                return Err(TrajectoryError::MissingColumn {
                    source_name: src(),
                    column: missing,
                    detail,
                });
            } else {
                cols.push(None);
            }
        }
        let mut t = Vec::new();
        let mut lines_of = Vec::new();
        let mut given: Vec<Vec<Vec<f64>>> = vec![Vec::new(); order + 1];
        for (idx, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let cell = |c: usize| -> Result<f64, TrajectoryError> {
                let text = cells.get(c).copied().unwrap_or("");
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(TrajectoryError::BadValue {
                        source_name: src(),
                        line: idx + 1,
                        column: names[c].to_string(),
                        text: text.to_string(),
                    }),
                }
            };
            t.push(cell(t_col)?);
            lines_of.push(idx + 1);
            for (k, c) in cols.iter().enumerate() {
                if let Some(c) = c {
                    given[k].push(c.iter().map(|&c| cell(c)).collect::<Result<_, _>>()?);
                }
            }
        }
        for i in 1..t.len() {
            if t[i] <= t[i - 1] {
                return Err(TrajectoryError::Time {
                    source_name: src(),
                    line: lines_of[i],
                    message: format!(
                        "time {} does not increase (previous row: {})",
                        t[i],
                        t[i - 1]
                    ),
                });
            }
        }
        let fitted: Vec<usize> = (0..=order).filter(|&k| cols[k].is_none()).collect();
        let degree = order + 2;
        let needed = 2 * degree + 1;
        if !fitted.is_empty() && t.len() < needed {
            return Err(TrajectoryError::TooShort {
                source_name: src(),
                samples: t.len(),
                needed,
            });
        }
        if t.is_empty() {
            return Err(TrajectoryError::TooShort {
                source_name: src(),
                samples: 0,
                needed: 1,
            });
        }
        let fit = if fitted.is_empty() {
            Vec::new()
        } else {
            fit_derivatives(&t, &given[0], order, degree)
        };
        let mut derivatives = Vec::new();
        for k in 0..=order {
            derivatives.push(if cols[k].is_some() {
                std::mem::take(&mut given[k])
            } else {
                fit[k].clone()
            });
        }
        // a jump in the highest fitted derivative; below the round-off floor of the fit
        // (ε |q| / h^k times the stencil's gain) a series counts as zero
        if let Some(&k) = fitted.last() {
            let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
            steps.sort_by(f64::total_cmp);
            let h = steps[steps.len() / 2];
            for (j, joint) in joints.iter().enumerate() {
                let series: Vec<f64> = derivatives[k].iter().map(|r| r[j]).collect();
                let qmax = derivatives[0].iter().fold(1.0f64, |m, r| m.max(r[j].abs()));
                let floor = 1e-12 * qmax / h.powi(k as i32);
                let top = series.iter().fold(floor, |m, x| m.max(x.abs()));
                if let Some(i) = (1..series.len())
                    .max_by(|&a, &b| {
                        let da = (series[a] - series[a - 1]).abs();
                        let db = (series[b] - series[b - 1]).abs();
                        da.total_cmp(&db)
                    })
                    .filter(|&i| (series[i] - series[i - 1]).abs() > JUMP_RATIO * top)
                {
                    return Err(TrajectoryError::NotSmooth {
                        source_name: src(),
                        line: lines_of[i],
                        joint: joint.clone(),
                        order: k,
                    });
                }
            }
        }
        Ok(Trajectory {
            t,
            joints: joints.to_vec(),
            derivatives,
            fitted,
        })
    }
}

/// Derivatives `0..=order` of each column of `q` by local least-squares polynomials of
/// `degree` over `2 degree + 1` samples.
fn fit_derivatives(t: &[f64], q: &[Vec<f64>], order: usize, degree: usize) -> Vec<Vec<Vec<f64>>> {
    let n = t.len();
    let w = 2 * degree + 1;
    let joints = q.first().map_or(0, Vec::len);
    let mut out = vec![vec![vec![0.0; joints]; n]; order + 1];
    for i in 0..n {
        let start = i.saturating_sub(degree).min(n - w);
        let idx: Vec<usize> = (start..start + w).collect();
        // scaled abscissae for conditioning
        let scale = idx
            .iter()
            .map(|&k| (t[k] - t[i]).abs())
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let a = DMatrix::from_fn(w, degree + 1, |r, c| {
            ((t[idx[r]] - t[i]) / scale).powi(c as i32)
        });
        let svd = a.svd(true, true);
        for j in 0..joints {
            let b = DVector::from_iterator(w, idx.iter().map(|&k| q[k][j]));
            let Ok(c) = svd.solve(&b, 1e-13) else {
                continue;
            };
            let mut fact = 1.0;
            for k in 0..=order {
                if k > 0 {
                    fact *= k as f64;
                }
                out[k][i][j] = c[k] * fact / scale.powi(k as i32);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(rows: usize, h: f64, f: impl Fn(f64) -> f64) -> String {
        let mut s = String::from("t,q.a\n");
        for i in 0..rows {
            let t = i as f64 * h;
            s.push_str(&format!("{t},{}\n", f(t)));
        }
        s
    }

    #[test]
    fn fitted_derivatives_of_a_smooth_motion() {
        let text = csv(400, 1e-3, |t| (2.0 * t).sin());
        let tr = Trajectory::from_csv("x.csv", &text, &["a".into()], 4).expect("reads");
        assert_eq!(tr.fitted, vec![1, 2, 3, 4]);
        for (i, &t) in tr.t.iter().enumerate() {
            let want = [
                (2.0 * t).sin(),
                2.0 * (2.0 * t).cos(),
                -4.0 * (2.0 * t).sin(),
                -8.0 * (2.0 * t).cos(),
                16.0 * (2.0 * t).sin(),
            ];
            for k in 0..=4 {
                let tol = [1e-12, 1e-9, 1e-6, 1e-3, 0.3][k];
                let got = tr.derivatives[k][i][0];
                assert!(
                    (got - want[k]).abs() < tol,
                    "order {k} at t = {t}: {got} vs {}",
                    want[k]
                );
            }
        }
    }

    #[test]
    fn a_motion_without_fourth_derivative_is_smooth() {
        let text = csv(300, 1e-3, |t| 0.3 + 0.5 * t - 0.2 * t * t * t);
        let tr = Trajectory::from_csv("x.csv", &text, &["a".into()], 4).expect("smooth");
        assert!(tr.derivatives[3].iter().all(|r| (r[0] + 1.2).abs() < 1e-3));
    }

    #[test]
    fn a_jump_in_the_acceleration_is_refused_with_its_line() {
        // q = t² / 2 for t < 0.2, then a straight line: q̈ jumps from 1 to 0 at line 202
        let text = csv(400, 1e-3, |t| {
            if t < 0.2 {
                0.5 * t * t
            } else {
                0.02 + 0.2 * (t - 0.2)
            }
        });
        match Trajectory::from_csv("x.csv", &text, &["a".into()], 4) {
            Err(TrajectoryError::NotSmooth { line, order: 4, .. }) => {
                assert!((195..=210).contains(&line), "line {line}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_files_are_named() {
        let j = ["a".to_string()];
        assert!(matches!(
            Trajectory::from_csv("x.csv", "t,q.b\n0,1\n", &j, 2),
            Err(TrajectoryError::MissingColumn { column, .. }) if column == "q.a"
        ));
        assert!(matches!(
            Trajectory::from_csv("x.csv", "t,q.a\n0,1\n1,2\n", &j, 2),
            Err(TrajectoryError::TooShort { needed: 9, .. })
        ));
        assert!(matches!(
            Trajectory::from_csv("x.csv", "t,q.a\n0,1\n0,2\n", &j, 0),
            Err(TrajectoryError::Time { line: 3, .. })
        ));
        assert!(matches!(
            Trajectory::from_csv("x.csv", "t,q.a\n0,nan\n", &j, 0),
            Err(TrajectoryError::BadValue { line: 2, .. })
        ));
        let two = ["a".to_string(), "b".to_string()];
        let e = Trajectory::from_csv("x.csv", "t,q.a,q.b,qd.a\n0,1,2,3\n", &two, 1).unwrap_err();
        assert!(
            e.to_string().contains("qd.b") && e.to_string().contains("some joints only"),
            "{e}"
        );
    }
}
