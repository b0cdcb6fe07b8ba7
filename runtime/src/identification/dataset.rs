//! A motion log: timestamps, positions of every coordinate, optional velocities and
//! accelerations, torques; built from slices or parsed from CSV.
//!
//! CSV convention (header on the first line, comma-separated, `#` comment lines and blank lines
//! skipped): `t` in seconds; `q.<coord>` for every coordinate of the model (the motor
//! coordinates of elastic joints too); `tau.<coord>` for the actuated coordinates (a coordinate
//! that no actuator drives, such as the link side of an elastic joint, reads zero unless its
//! column is given); optionally `qd.<coord>` and `qdd.<coord>` for all coordinates. Other
//! columns are ignored and listed in [`Dataset::warnings`].

use super::error::IdentificationError;

/// Which coordinates a log must cover and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Coordinate names in model order.
    pub coordinates: Vec<String>,
    /// Whether an actuator drives the coordinate (its `tau.` column is required).
    pub actuated: Vec<bool>,
    /// Whether the coordinate is a motor coordinate of an elastic joint (for messages).
    pub motor: Vec<bool>,
}

impl Layout {
    /// Every coordinate actuated, none a motor coordinate.
    pub fn rigid(coordinates: Vec<String>) -> Self {
        let n = coordinates.len();
        Layout {
            coordinates,
            actuated: vec![true; n],
            motor: vec![false; n],
        }
    }
}

/// A log, one row per sample; `q[i][j]` is coordinate `j` at sample `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Timestamps [s], strictly increasing and uniformly spaced.
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<Vec<f64>>,
    /// Velocities, when logged.
    pub qd: Option<Vec<Vec<f64>>>,
    /// Accelerations, when logged.
    pub qdd: Option<Vec<Vec<f64>>>,
    /// Generalized forces (zero for coordinates no actuator drives, unless logged).
    pub tau: Vec<Vec<f64>>,
    /// Things worth telling the user that do not stop identification (constant columns,
    /// ignored columns).
    pub warnings: Vec<String>,
}

/// Largest relative deviation of a time step from the median step.
const STEP_TOLERANCE: f64 = 0.01;

fn check_rows(
    what: &str,
    rows: &[Vec<f64>],
    len: usize,
    n: usize,
) -> Result<(), IdentificationError> {
    if rows.len() != len {
        return Err(IdentificationError::Dimension {
            what: what.to_string(),
            found: rows.len(),
            expected: len,
        });
    }
    for (i, r) in rows.iter().enumerate() {
        if r.len() != n {
            return Err(IdentificationError::Dimension {
                what: format!("{what}[{i}]"),
                found: r.len(),
                expected: n,
            });
        }
        if let Some(j) = r.iter().position(|x| !x.is_finite()) {
            return Err(IdentificationError::BadValue {
                source_name: "data".into(),
                line: i + 1,
                column: format!("{what}[{j}]"),
                text: r[j].to_string(),
            });
        }
    }
    Ok(())
}

/// Checks that `t` increases with a uniform step; `line(i)` numbers sample `i` in messages.
fn check_time(
    source_name: &str,
    t: &[f64],
    line: &dyn Fn(usize) -> usize,
    uniform: bool,
) -> Result<(), IdentificationError> {
    let err = |i: usize, message: String| IdentificationError::Timestamps {
        source_name: source_name.to_string(),
        line: line(i),
        message,
    };
    if let Some(i) = t.iter().position(|x| !x.is_finite()) {
        return Err(err(i, format!("{} is not a finite number", t[i])));
    }
    for i in 1..t.len() {
        if t[i] == t[i - 1] {
            return Err(err(
                i,
                format!(
                    "time {} repeats the previous row's (line {})",
                    t[i],
                    line(i - 1)
                ),
            ));
        }
        if t[i] < t[i - 1] {
            return Err(err(
                i,
                format!(
                    "time {} is before the previous row's {} (line {})",
                    t[i],
                    t[i - 1],
                    line(i - 1)
                ),
            ));
        }
    }
    if t.len() < 3 || !uniform {
        return Ok(());
    }
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mut sorted = steps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    for (i, s) in steps.drain(..).enumerate() {
        if (s - median).abs() > STEP_TOLERANCE * median {
            return Err(err(
                i + 1,
                format!(
                    "time step {s} s differs from the median step {median} s by {:.1} %: filtering and \
                     differentiation need uniform sampling (resample the log, e.g. with \
                     `Dataset::from_csv_resampled` or `robodyn identify --resample`)",
                    100.0 * (s - median).abs() / median
                ),
            ));
        }
    }
    Ok(())
}

fn constant_columns(
    prefix: &str,
    rows: &[Vec<f64>],
    names: &[String],
    skip: &[bool],
) -> Vec<String> {
    let mut out = Vec::new();
    for (j, name) in names.iter().enumerate() {
        if skip.get(j).copied().unwrap_or(false) || rows.is_empty() {
            continue;
        }
        let first = rows[0][j];
        if rows.iter().all(|r| r[j] == first) {
            out.push(format!("column `{prefix}.{name}` is constant ({first})"));
        }
    }
    out
}

impl Dataset {
    /// A log from slices (`n` values per sample for each of `q`, `qd`, `qdd`, `tau`).
    pub fn new(
        t: Vec<f64>,
        q: Vec<Vec<f64>>,
        qd: Option<Vec<Vec<f64>>>,
        qdd: Option<Vec<Vec<f64>>>,
        tau: Vec<Vec<f64>>,
    ) -> Result<Self, IdentificationError> {
        let len = t.len();
        let n = q.first().map_or(0, |r| r.len());
        check_rows("q", &q, len, n)?;
        if let Some(v) = &qd {
            check_rows("qd", v, len, n)?;
        }
        if let Some(v) = &qdd {
            check_rows("qdd", v, len, n)?;
        }
        check_rows("tau", &tau, len, n)?;
        check_time("data", &t, &|i| i + 1, true)?;
        Ok(Dataset {
            t,
            q,
            qd,
            qdd,
            tau,
            warnings: Vec::new(),
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Number of coordinates.
    pub fn coordinates(&self) -> usize {
        self.q.first().map_or(0, |r| r.len())
    }

    /// Parses CSV text (see the module documentation); `source_name` labels messages.
    /// Non-uniform timestamps are an error naming the line.
    pub fn from_csv(
        text: &str,
        source_name: &str,
        layout: &Layout,
    ) -> Result<Self, IdentificationError> {
        Self::parse(text, source_name, layout, false)
    }

    /// Like [`Dataset::from_csv`], but a log whose time steps vary by more than 1 % is linearly
    /// interpolated onto a uniform grid at its median step (reported in
    /// [`Dataset::warnings`]); repeated or decreasing timestamps are still errors.
    pub fn from_csv_resampled(
        text: &str,
        source_name: &str,
        layout: &Layout,
    ) -> Result<Self, IdentificationError> {
        Self::parse(text, source_name, layout, true)
    }

    fn parse(
        text: &str,
        source_name: &str,
        layout: &Layout,
        resample: bool,
    ) -> Result<Self, IdentificationError> {
        let src = source_name.to_string();
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (header_line, header) = lines.next().ok_or_else(|| IdentificationError::Empty {
            source_name: src.clone(),
            what: "no header line".into(),
        })?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let bad_column = |column: &str, message: &str| IdentificationError::BadColumn {
            source_name: src.clone(),
            column: column.to_string(),
            message: message.to_string(),
        };
        for (k, name) in names.iter().enumerate() {
            if names[..k].contains(name) {
                return Err(bad_column(name, "appears twice in the header"));
            }
        }
        let find = |name: &str| names.iter().position(|c| c == name);
        let coords = &layout.coordinates;
        let n = coords.len();
        let t_col = find("t");
        let q_cols: Vec<Option<usize>> = coords.iter().map(|c| find(&format!("q.{c}"))).collect();
        let qd_cols: Vec<Option<usize>> = coords.iter().map(|c| find(&format!("qd.{c}"))).collect();
        let qdd_cols: Vec<Option<usize>> =
            coords.iter().map(|c| find(&format!("qdd.{c}"))).collect();
        let tau_cols: Vec<Option<usize>> =
            coords.iter().map(|c| find(&format!("tau.{c}"))).collect();

        let mut missing = Vec::new();
        if t_col.is_none() {
            missing.push("t".to_string());
        }
        let mut motor_missing = false;
        for j in 0..n {
            if q_cols[j].is_none() {
                missing.push(format!("q.{}", coords[j]));
                motor_missing |= layout.motor[j];
            }
        }
        for j in 0..n {
            if layout.actuated[j] && tau_cols[j].is_none() {
                missing.push(format!("tau.{}", coords[j]));
            }
        }
        let partial = |cols: &[Option<usize>], prefix: &str, missing: &mut Vec<String>| {
            if cols.iter().any(|c| c.is_some()) {
                for (j, c) in cols.iter().enumerate() {
                    if c.is_none() {
                        missing.push(format!("{prefix}.{}", coords[j]));
                    }
                }
            }
        };
        partial(&qd_cols, "qd", &mut missing);
        partial(&qdd_cols, "qdd", &mut missing);
        if !missing.is_empty() {
            let hint = if motor_missing {
                Some(
                    "the model has elastic joints: log the motor-side positions as well as the link-side ones"
                        .to_string(),
                )
            } else if missing
                .iter()
                .any(|m| m.starts_with("qd") || m.starts_with("qdd"))
            {
                Some(
                    "velocity and acceleration columns are optional, but then for every coordinate"
                        .into(),
                )
            } else {
                None
            };
            return Err(IdentificationError::MissingColumns {
                source_name: src,
                columns: missing,
                hint,
            });
        }
        let used: Vec<usize> = std::iter::once(t_col)
            .chain(q_cols.iter().copied())
            .chain(qd_cols.iter().copied())
            .chain(qdd_cols.iter().copied())
            .chain(tau_cols.iter().copied())
            .flatten()
            .collect();
        let mut warnings = Vec::new();
        let ignored: Vec<&str> = (0..names.len())
            .filter(|k| !used.contains(k))
            .map(|k| names[k].as_str())
            .collect();
        if !ignored.is_empty() {
            warnings.push(format!("{src}: ignored column(s) {}", ignored.join(", ")));
        }

        let mut t = Vec::new();
        let mut lines_of = Vec::new();
        let (mut q, mut qd, mut qdd, mut tau) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (line, row) in lines {
            let fields: Vec<&str> = row.split(',').map(|s| s.trim()).collect();
            if fields.len() != names.len() {
                return Err(IdentificationError::RowLength {
                    source_name: src,
                    line,
                    found: fields.len(),
                    expected: names.len(),
                });
            }
            let value = |k: usize| -> Result<f64, IdentificationError> {
                match fields[k].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(IdentificationError::BadValue {
                        source_name: src.clone(),
                        line,
                        column: names[k].clone(),
                        text: fields[k].to_string(),
                    }),
                }
            };
            let vector = |cols: &[Option<usize>]| -> Result<Vec<f64>, IdentificationError> {
                cols.iter().map(|c| c.map_or(Ok(0.0), value)).collect()
            };
            // t_col is Some: checked above
            t.push(t_col.map_or(Ok(0.0), value)?);
            q.push(vector(&q_cols)?);
            qd.push(vector(&qd_cols)?);
            qdd.push(vector(&qdd_cols)?);
            tau.push(vector(&tau_cols)?);
            lines_of.push(line);
        }
        if t.is_empty() {
            return Err(IdentificationError::Empty {
                source_name: src,
                what: format!("no data row after the header (line {header_line})"),
            });
        }
        check_time(&src, &t, &|i| lines_of[i], !resample)?;
        let no = vec![false; n];
        let unactuated: Vec<bool> = (0..n).map(|j| tau_cols[j].is_none()).collect();
        for w in constant_columns("q", &q, coords, &no)
            .into_iter()
            .chain(constant_columns("tau", &tau, coords, &unactuated))
        {
            warnings.push(format!("{src}: {w}"));
        }
        let has = |cols: &[Option<usize>]| cols.iter().all(|c| c.is_some()) && n > 0;
        let mut d = Dataset {
            t,
            q,
            qd: has(&qd_cols).then_some(qd),
            qdd: has(&qdd_cols).then_some(qdd),
            tau,
            warnings,
        };
        if resample && check_time(&src, &d.t, &|i| lines_of[i], true).is_err() {
            let before = d.len();
            d = d.resampled();
            let step = d.t.get(1).map_or(0.0, |t1| t1 - d.t[0]);
            d.warnings.push(format!(
                "{src}: non-uniform timestamps: {before} rows linearly interpolated to {} at the median step {step} s",
                d.len()
            ));
        }
        Ok(d)
    }
}

impl Dataset {
    /// The log linearly interpolated onto a uniform grid from its first time at its median step
    /// (the timestamps must increase).
    pub fn resampled(&self) -> Dataset {
        let len = self.len();
        if len < 3 {
            return self.clone();
        }
        let mut steps: Vec<f64> = self.t.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        let h = steps[steps.len() / 2];
        let (t0, t1) = (self.t[0], self.t[len - 1]);
        let count = ((t1 - t0) / h + 1e-9).floor() as usize + 1;
        let grid: Vec<f64> = (0..count).map(|k| t0 + k as f64 * h).collect();
        let mut seg = 0;
        let weights: Vec<(usize, f64)> = grid
            .iter()
            .map(|&t| {
                while seg + 2 < len && self.t[seg + 1] < t {
                    seg += 1;
                }
                let w = ((t - self.t[seg]) / (self.t[seg + 1] - self.t[seg])).clamp(0.0, 1.0);
                (seg, w)
            })
            .collect();
        let interp = |rows: &[Vec<f64>]| -> Vec<Vec<f64>> {
            weights
                .iter()
                .map(|&(i, w)| {
                    rows[i]
                        .iter()
                        .zip(&rows[i + 1])
                        .map(|(a, b)| a + w * (b - a))
                        .collect()
                })
                .collect()
        };
        Dataset {
            t: grid,
            q: interp(&self.q),
            qd: self.qd.as_deref().map(interp),
            qdd: self.qdd.as_deref().map(interp),
            tau: interp(&self.tau),
            warnings: self.warnings.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> Layout {
        Layout {
            coordinates: vec!["a".into(), "b".into()],
            actuated: vec![false, true],
            motor: vec![false, true],
        }
    }

    #[test]
    fn parses_columns_in_any_order_with_comments() {
        let text = "# log\nt,tau.b,q.b,q.a,extra\n0,1,2,3,9\n\n0.5,4,5,6,9\n1.0,7,8,9,9\n";
        let d = Dataset::from_csv(text, "log.csv", &layout()).unwrap();
        assert_eq!(d.t, vec![0.0, 0.5, 1.0]);
        assert_eq!(d.q[1], vec![6.0, 5.0]);
        assert_eq!(d.tau[2], vec![0.0, 7.0]);
        assert!(d.qd.is_none() && d.qdd.is_none());
        assert_eq!(
            d.warnings,
            vec!["log.csv: ignored column(s) extra".to_string()]
        );
    }

    #[test]
    fn missing_motor_columns_are_named_with_a_hint() {
        let e = Dataset::from_csv("t,q.a,tau.a\n0,1,2\n", "log.csv", &layout()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("missing column(s) q.b, tau.b"), "{msg}");
        assert!(msg.contains("motor-side"), "{msg}");
    }

    #[test]
    fn partial_velocity_columns_are_refused() {
        let e = Dataset::from_csv("t,q.a,q.b,tau.b,qd.a\n0,1,2,3,4\n", "x", &layout()).unwrap_err();
        assert!(e.to_string().contains("missing column(s) qd.b"), "{e}");
    }

    #[test]
    fn bad_fields_name_line_and_column() {
        let text = "t,q.a,q.b,tau.b\n0,1,2,3\n0.1,1,NaN,3\n";
        let e = Dataset::from_csv(text, "log.csv", &layout()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "log.csv:3: column `q.b`: `NaN` is not a finite number"
        );
        let e = Dataset::from_csv("t,q.a,q.b,tau.b\n0,1,2\n", "log.csv", &layout()).unwrap_err();
        assert_eq!(e.to_string(), "log.csv:2: 3 fields, the header has 4");
        let e = Dataset::from_csv("t,q.a,q.b,tau.b,q.a\n", "log.csv", &layout()).unwrap_err();
        assert!(e.to_string().contains("`q.a`: appears twice"), "{e}");
        let e = Dataset::from_csv("t,q.a,q.b,tau.b\n", "log.csv", &layout()).unwrap_err();
        assert!(e.to_string().contains("no data row"), "{e}");
    }

    #[test]
    fn timestamps_must_increase_uniformly() {
        let rows = |ts: &[&str]| {
            let mut s = String::from("t,q.a,q.b,tau.b\n");
            for t in ts {
                s.push_str(&format!("{t},1,2,3\n"));
            }
            s
        };
        let e = Dataset::from_csv(&rows(&["0", "0.1", "0.1", "0.2"]), "l", &layout()).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("l:4: column `t`: time 0.1 repeats"),
            "{e}"
        );
        let e = Dataset::from_csv(&rows(&["0", "0.1", "0.05"]), "l", &layout()).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("l:4: column `t`: time 0.05 is before"),
            "{e}"
        );
        let e = Dataset::from_csv(&rows(&["0", "0.1", "0.2", "0.35", "0.45"]), "l", &layout())
            .unwrap_err();
        assert!(
            e.to_string().starts_with("l:5: column `t`: time step"),
            "{e}"
        );
    }

    #[test]
    fn non_uniform_logs_can_be_resampled_linearly() {
        // a ramp q = 2t, tau = 1 − t sampled with jitter: interpolation is exact on it
        let ts = [0.0, 0.1, 0.2, 0.33, 0.4, 0.52, 0.6, 0.7];
        let mut text = String::from("t,q.a,q.b,tau.b\n");
        for t in ts {
            text.push_str(&format!("{t},{},{},{}\n", 2.0 * t, -t, 1.0 - t));
        }
        assert!(Dataset::from_csv(&text, "j", &layout()).is_err());
        let d = Dataset::from_csv_resampled(&text, "j", &layout()).unwrap();
        assert_eq!(d.len(), 8);
        for (i, t) in d.t.iter().enumerate() {
            assert!((t - 0.1 * i as f64).abs() < 1e-12);
            assert!((d.q[i][0] - 2.0 * t).abs() < 1e-12 && (d.q[i][1] + t).abs() < 1e-12);
            assert!((d.tau[i][1] - (1.0 - t)).abs() < 1e-12);
        }
        assert!(
            d.warnings
                .iter()
                .any(|w| w.contains("8 rows linearly interpolated to 8 at the median step 0.1")),
            "{:?}",
            d.warnings
        );
        // uniform logs are left alone
        let d = Dataset::from_csv_resampled(
            "t,q.a,q.b,tau.b\n0,1,2,3\n1,1,3,3\n2,0,0,0\n",
            "u",
            &layout(),
        )
        .unwrap();
        assert_eq!(d.t, vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn constant_columns_are_reported() {
        let text = "t,q.a,q.b,tau.b\n0,1,2,3\n1,1,3,3\n";
        let d = Dataset::from_csv(text, "l", &layout()).unwrap();
        assert_eq!(
            d.warnings,
            vec![
                "l: column `q.a` is constant (1)".to_string(),
                "l: column `tau.b` is constant (3)".to_string()
            ]
        );
    }

    #[test]
    fn slices_are_checked() {
        let e = Dataset::new(
            vec![0.0, 1.0],
            vec![vec![0.0]; 2],
            None,
            None,
            vec![vec![0.0]; 3],
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "tau has 3 entries, expected 2");
        let e = Dataset::new(
            vec![0.0, 1.0],
            vec![vec![0.0], vec![f64::NAN]],
            None,
            None,
            vec![vec![0.0]; 2],
        )
        .unwrap_err();
        assert!(e.to_string().contains("q[0]"), "{e}");
    }
}
