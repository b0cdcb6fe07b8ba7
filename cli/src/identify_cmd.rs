//! `robodyn identify MODEL --data log.csv [--holdout val.csv] -o fit.json [--plot fit.svg]`:
//! the minimal coefficients of a model from a logged motion (see `robodyn::identification`),
//! written as JSON and printed as a table.
//!
//! JSON keys: `coefficients` (`{name, closed_form, estimate, std, rel_std_percent,
//! poorly_identified, nominal}`), `condition_number`, `samples_used`, `training` and `holdout`
//! (`{rms, relative_rms}`, each mapping a coordinate to a number; `null` for a relative RMS of a
//! coordinate whose measured force is zero), and `method`, `noise_std`, `correlated`,
//! `preprocessing`, `warnings`.

use crate::consistent_fit;
use crate::evaluated_model::EvaluatedModel;
use crate::model_arg;
use crate::svg_plot::{self, Curve, Panel};
use crate::urdf_inertials;
use indicatif::{ProgressBar, ProgressStyle};
use robodyn::identification::columns::Extra;
use robodyn::identification::dataset::{Dataset, Layout};
use robodyn::identification::estimate::{self, Fit, Method, Options, Prediction, Residuals};
use robodyn::identification::preprocess::{Preprocess, preprocess};
use serde_json::{Map, Value, json};
use std::io::IsTerminal;
use std::path::Path;

/// Estimator choice on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Ordinary least squares.
    Ols,
    /// Weighted least squares (per-coordinate noise from the OLS residuals).
    Wls,
}

/// Arguments of `robodyn identify`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  robodyn identify models/panda.toml --data log.csv --holdout val.csv -o fit.json --plot fit.svg\n\n\
CSV columns: t, q.<coord> for every coordinate (motor coordinates of elastic joints too), tau.<coord> for the \
actuated ones, optional qd.<coord> and qdd.<coord> (else central differences)."
)]
pub struct IdentifyArgs {
    /// Model file (`default` for the bundled seed model).
    pub model: String,
    /// The training log (CSV).
    #[arg(long)]
    pub data: String,
    /// A hold-out log (CSV) for validation.
    #[arg(long)]
    pub holdout: Option<String>,
    /// Where to write the fit (JSON).
    #[arg(short = 'o', long = "output")]
    pub output: String,
    /// Measured against predicted torque per coordinate on the hold-out log (else the training
    /// log), as SVG.
    #[arg(long)]
    pub plot: Option<String>,
    /// Low-pass cutoff [Hz] of the zero-phase Butterworth filter.
    #[arg(long, default_value_t = 20.0)]
    pub cutoff: f64,
    /// Order of one filter pass.
    #[arg(long, default_value_t = 4)]
    pub order: usize,
    /// No filtering (and no automatic decimation).
    #[arg(long)]
    pub no_filter: bool,
    /// Samples dropped at each end (default: the filter's settling time, or 1 for differences).
    #[arg(long)]
    pub trim: Option<usize>,
    /// Keep every K-th sample (default: keeps the Nyquist frequency at twice the cutoff).
    #[arg(long, value_name = "K")]
    pub decimate: Option<usize>,
    /// Estimator.
    #[arg(long, value_enum, default_value_t = MethodArg::Wls)]
    pub method: MethodArg,
    /// Add a viscous-friction column per actuated coordinate.
    #[arg(long)]
    pub viscous: bool,
    /// Add a Coulomb-friction column per actuated coordinate.
    #[arg(long)]
    pub coulomb: bool,
    /// Smooth sign tanh(qd/EPS) for the Coulomb columns.
    #[arg(long, value_name = "EPS")]
    pub smooth_sign: Option<f64>,
    /// Add a constant torque offset per actuated coordinate.
    #[arg(long)]
    pub offset: bool,
    /// Relative standard deviation [%] above which a coefficient is poorly identified.
    #[arg(long, default_value_t = 10.0)]
    pub poorly_identified: f64,
    /// Overrides a symbolic parameter's nominal value (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Interpolate a log with non-uniform timestamps onto a uniform grid (else an error).
    #[arg(long)]
    pub resample: bool,
    /// Also estimate physically consistent link parameters (pseudo-inertia positive
    /// semi-definite) whose coefficients fit the data, regularized towards the prior.
    #[arg(long)]
    pub consistent: bool,
    /// Model file whose nominal values are the prior of --consistent (default: MODEL's).
    #[arg(long, value_name = "MODEL")]
    pub prior: Option<String>,
    /// Weight of the regularization towards the prior (--consistent).
    #[arg(long, default_value_t = 1e-4)]
    pub regularization: f64,
    /// Write MODEL with the consistent parameter values as a new model file (--consistent).
    #[arg(long, value_name = "OUT.toml")]
    pub write_model: Option<String>,
    /// Write the URDF the model was imported from with the consistent mass properties in its
    /// `<inertial>` elements (--consistent; a model from `robodyn import --symbolic-inertia`).
    #[arg(long, value_name = "OUT.urdf")]
    pub write_urdf: Option<String>,
    /// The URDF that --write-urdf edits (default: the one the model's `source` names).
    #[arg(long, value_name = "URDF")]
    pub urdf: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn read_log(path: &str, layout: &Layout, resample: bool) -> Result<Dataset, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let parsed = if resample {
        Dataset::from_csv_resampled(&text, path, layout)
    } else {
        Dataset::from_csv(&text, path, layout)
    };
    parsed.map_err(|e| e.to_string())
}

/// A progress bar on a terminal only.
fn progress(quiet: bool, len: u64, what: &str) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() || !std::io::stdout().is_terminal() {
        return None;
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    Some(bar)
}

fn per_coordinate(names: &[String], values: &[f64]) -> Value {
    Value::Object(
        names
            .iter()
            .cloned()
            .zip(values.iter().map(|v| json!(v)))
            .collect::<Map<_, _>>(),
    )
}

fn residuals_json(names: &[String], r: &Residuals) -> Value {
    json!({ "rms": per_coordinate(names, &r.rms), "relative_rms": per_coordinate(names, &r.relative_rms) })
}

/// RMS over all coordinates, as text.
fn rms_total(r: &Residuals) -> String {
    let n = r.rms.len().max(1) as f64;
    format!(
        "{:.4e}",
        (r.rms.iter().map(|x| x * x).sum::<f64>() / n).sqrt()
    )
}

fn options(args: &IdentifyArgs) -> Result<(Preprocess, Options), String> {
    for (flag, v) in [
        ("--cutoff", args.cutoff),
        ("--poorly-identified", args.poorly_identified),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{flag} {v}: must be a positive number"));
        }
    }
    if !(args.regularization.is_finite() && args.regularization >= 0.0) {
        return Err(format!(
            "--regularization {}: must be a number >= 0",
            args.regularization
        ));
    }
    if let Some(eps) = args.smooth_sign {
        if !(eps.is_finite() && eps > 0.0) {
            return Err(format!("--smooth-sign {eps}: must be a positive velocity"));
        }
    }
    let pre = Preprocess {
        cutoff: (!args.no_filter).then_some(args.cutoff),
        order: args.order,
        trim: args.trim,
        decimate: if args.no_filter {
            Some(args.decimate.unwrap_or(1))
        } else {
            args.decimate
        },
    };
    let opts = Options {
        method: match args.method {
            MethodArg::Ols => Method::Ols,
            MethodArg::Wls => Method::Wls,
        },
        poorly_identified_percent: args.poorly_identified,
        ..Options::default()
    };
    Ok((pre, opts))
}

fn table(fit: &Fit, closed: &[String], holdout: Option<&Residuals>, header: &str) -> String {
    let mut s = format!("{header}\n");
    let w = fit.names.iter().map(|n| n.len()).max().unwrap_or(4).max(11);
    s.push_str(&format!(
        "  {:>3}  {:<w$}  {:>14}  {:>11}  {:>8}  closed form\n",
        "#", "coefficient", "estimate", "std", "%σ"
    ));
    for k in 0..fit.names.len() {
        let flag = if fit.poorly_identified[k] { " *" } else { "" };
        let form = closed.get(k).map_or("", |c| c.as_str());
        s.push_str(&format!(
            "  {:>3}  {:<w$}  {:>14.6e}  {:>11.3e}  {:>8.2}{flag:2}  {form}\n",
            k + 1,
            fit.names[k],
            fit.estimate[k],
            fit.std[k],
            fit.rel_std_percent[k]
        ));
    }
    let poor = fit.poorly_identified.iter().filter(|p| **p).count();
    if poor > 0 {
        s.push_str(&format!(
            "  * poorly identified ({poor}): relative std above the threshold\n"
        ));
    }
    if !fit.correlated.is_empty() {
        s.push_str("strongly correlated pairs:\n");
        for c in &fit.correlated {
            s.push_str(&format!(
                "  {} ~ {}: {:+.4}\n",
                fit.names[c.first], fit.names[c.second], c.correlation
            ));
        }
    }
    let cw = fit
        .coordinates
        .iter()
        .map(|n| n.len())
        .max()
        .unwrap_or(5)
        .max(10);
    s.push_str(&format!(
        "residuals per coordinate:\n  {:<cw$}  {:>12}  {:>9}",
        "coordinate", "rms", "relative"
    ));
    if holdout.is_some() {
        s.push_str(&format!("  {:>12}  {:>9}", "holdout rms", "relative"));
    }
    s.push('\n');
    for (j, c) in fit.coordinates.iter().enumerate() {
        s.push_str(&format!(
            "  {c:<cw$}  {:>12.4e}  {:>9.3e}",
            fit.training.rms[j], fit.training.relative_rms[j]
        ));
        if let Some(h) = holdout {
            s.push_str(&format!(
                "  {:>12.4e}  {:>9.3e}",
                h.rms[j], h.relative_rms[j]
            ));
        }
        s.push('\n');
    }
    s
}

fn plot(path: &str, model: &str, fit: &Fit, pr: &Prediction, which: &str) -> Result<(), String> {
    let panels: Vec<Panel> = fit
        .coordinates
        .iter()
        .enumerate()
        .map(|(j, c)| {
            let e: f64 = pr
                .measured
                .iter()
                .zip(&pr.predicted)
                .map(|(m, p)| (m[j] - p[j]).powi(2))
                .sum();
            let m: f64 = pr.measured.iter().map(|m| m[j] * m[j]).sum();
            let series =
                |rows: &[Vec<f64>]| pr.t.iter().zip(rows).map(|(t, v)| (*t, v[j])).collect();
            Panel {
                title: format!("{c}: relative RMS error {:.4}", (e / m).sqrt()),
                y_label: format!("tau.{c}"),
                curves: vec![
                    Curve {
                        label: "measured".into(),
                        color: (40, 40, 40),
                        points: series(&pr.measured),
                    },
                    Curve {
                        label: "predicted".into(),
                        color: (214, 39, 40),
                        points: series(&pr.predicted),
                    },
                ],
            }
        })
        .collect();
    svg_plot::write(
        Path::new(path),
        &format!("{model}: measured and predicted forces ({which})"),
        &panels,
    )
}

/// Runs the subcommand.
pub fn run(args: &IdentifyArgs) -> Result<(), String> {
    let (pre, opts) = options(args)?;
    let d = model_arg::derive(&args.model)?;
    let params = model_arg::parameter_values(&d.robot, &args.set)?;
    let base = EvaluatedModel::new(&d, params.clone());
    let layout = base.layout();
    let data = read_log(&args.data, &layout, args.resample)?;
    let holdout = args
        .holdout
        .as_deref()
        .map(|h| read_log(h, &layout, args.resample))
        .transpose()?;
    let mut warnings: Vec<String> = data.warnings.clone();
    if let Some(h) = &holdout {
        warnings.extend(h.warnings.iter().cloned());
    }
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let train = preprocess(&data, &pre).map_err(|e| format!("{}: {e}", args.data))?;
    let test = match (&holdout, &args.holdout) {
        (Some(h), Some(path)) => Some(preprocess(h, &pre).map_err(|e| format!("{path}: {e}"))?),
        _ => None,
    };
    let actuated: Vec<usize> = (0..layout.coordinates.len())
        .filter(|&j| layout.actuated[j])
        .collect();
    let pick = |on: bool| if on { actuated.clone() } else { Vec::new() };
    let extra = Extra {
        viscous: pick(args.viscous),
        coulomb: pick(args.coulomb),
        smooth_sign: args.smooth_sign,
        offset: pick(args.offset),
    };
    let total = train.len() + test.as_ref().map_or(0, |t| t.len());
    let bar = progress(args.quiet, total as u64, "regressor");
    let model = EvaluatedModel::new(&d, params.clone()).with_progress(bar.clone());
    let fit = estimate::identify(&model, &extra, &train, &opts)
        .map_err(|e| format!("{}: {e}", args.data))?;
    let validation = match &test {
        Some(t) => Some(estimate::validate(&model, &extra, &fit, t).map_err(|e| e.to_string())?),
        None => None,
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let coords = &fit.coordinates;
    let mut closed = base.closed_forms();
    let nominal = base.coefficient_values().to_vec();
    for name in extra.names(coords) {
        let (kind, c) = name.split_once('.').unwrap_or(("", name.as_str()));
        closed.push(match kind {
            "fv" => format!("viscous friction of {c} (tau += fv qd)"),
            "fc" => format!("Coulomb friction of {c} (tau += fc sign(qd))"),
            _ => format!("constant torque offset of {c}"),
        });
    }
    let coefficients: Vec<Value> = (0..fit.names.len())
        .map(|k| {
            json!({
                "name": fit.names[k],
                "closed_form": closed[k],
                "estimate": fit.estimate[k],
                "std": fit.std[k],
                "rel_std_percent": fit.rel_std_percent[k],
                "poorly_identified": fit.poorly_identified[k],
                "nominal": nominal.get(k),
            })
        })
        .collect();
    let mut out = json!({
        "model": d.robot.name,
        "data": args.data,
        "method": match fit.method { Method::Ols => "ols", Method::Wls => "wls" },
        "coefficients": coefficients,
        "condition_number": fit.condition_number,
        "samples_used": fit.samples_used,
        "noise_std": per_coordinate(coords, &fit.noise_std),
        "correlated": fit.correlated.iter().map(|c| json!({"first": fit.names[c.first], "second": fit.names[c.second], "correlation": c.correlation})).collect::<Vec<_>>(),
        "training": residuals_json(coords, &fit.training),
        "preprocessing": train.steps,
        "warnings": warnings,
    });
    if let Some(v) = &validation {
        out["holdout"] = residuals_json(coords, v);
    }
    let mut summary = String::new();
    if args.consistent {
        let prior = consistent_fit::prior_values(&d, &params, args.prior.as_deref())?;
        let o = consistent_fit::solve(&d, &fit, &extra, prior, args.regularization)?;
        let mut cfit = fit.clone();
        cfit.estimate = o.solution.coefficients.clone();
        let ctrain =
            estimate::validate(&model, &extra, &cfit, &train).map_err(|e| e.to_string())?;
        let names: Vec<String> = d.robot.symbols.iter().map(|s| s.name.clone()).collect();
        let mut c = json!({
            "parameters": o.estimated.iter().map(|&i| (names[i].clone(), json!(o.solution.parameters[i]))).collect::<Map<_, _>>(),
            "coefficients": fit.names.iter().zip(&o.solution.coefficients).map(|(n, v)| json!({"name": n, "estimate": v})).collect::<Vec<_>>(),
            "cost": o.solution.cost,
            "min_eigenvalue": o.links.iter().map(|l| l.name.clone()).zip(o.solution.min_eigenvalue.iter().map(|v| json!(v))).collect::<Map<_, _>>(),
            "iterations": o.solution.iterations,
            "training": residuals_json(coords, &ctrain),
        });
        let mut hold_rms = None;
        if let Some(t) = &test {
            let h = estimate::validate(&model, &extra, &cfit, t).map_err(|e| e.to_string())?;
            c["holdout"] = residuals_json(coords, &h);
            hold_rms = Some(h);
        }
        out["consistent"] = c;
        summary.push_str(&format!(
            "consistent parameters of {} link(s) ({} iterations): the constraint costs {:.4e} in units of the noise variance (training RMS {} -> {}{})\n",
            o.links.len(),
            o.solution.iterations,
            o.solution.cost,
            rms_total(&fit.training),
            rms_total(&ctrain),
            hold_rms.map_or(String::new(), |h| format!(", hold-out RMS {}", rms_total(&h))),
        ));
        for (l, e) in o
            .links
            .iter()
            .map(|l| &l.name)
            .zip(&o.solution.min_eigenvalue)
        {
            summary.push_str(&format!(
                "  {l:<24} min eigenvalue of the pseudo-inertia {e:.3e}\n"
            ));
        }
        if let Some(path) = &args.write_model {
            let text = if args.model == "default" {
                model_arg::DEFAULT_MODEL.to_string()
            } else {
                std::fs::read_to_string(&args.model).map_err(|e| format!("{}: {e}", args.model))?
            };
            let values: Vec<(String, f64)> = o
                .estimated
                .iter()
                .map(|&i| (names[i].clone(), o.solution.parameters[i]))
                .collect();
            let new = consistent_fit::rewrite_nominals(&text, &values)
                .map_err(|e| format!("{}: {e}", args.model))?;
            // the generator must accept the written model
            robodyn_codegen::model::parse_str(&new, path, &d.robot.name)
                .map_err(|e| format!("the written model does not parse: {e}"))?;
            std::fs::write(path, new).map_err(|e| format!("{path}: {e}"))?;
            summary.push_str(&format!(
                "wrote the model with the consistent parameters to {path}\n"
            ));
        }
        if let Some(path) = &args.write_urdf {
            let (src, text) = urdf_source(&d.robot, args.urdf.as_deref())?;
            let mut links = Vec::new();
            for l in &o.links {
                let doc = d.robot.symbols[l.mass].doc.as_deref().unwrap_or_default();
                let names = robodyn_codegen::model::urdf::folded_links(doc).ok_or_else(|| {
                    format!(
                        "{}: parameter `{}` does not name its URDF links (a model from `robodyn import --symbolic-inertia` does)",
                        args.model, d.robot.symbols[l.mass].name
                    )
                })?;
                let p = &o.solution.parameters;
                links.push(urdf_inertials::LinkInertial {
                    links: names,
                    mass: p[l.mass],
                    com: l.com.map(|i| p[i]),
                    inertia: l.inertia.map(|i| p[i]),
                });
            }
            let new = urdf_inertials::rewrite(&text, &src, &links)?;
            std::fs::write(path, new).map_err(|e| format!("{path}: {e}"))?;
            summary.push_str(&format!(
                "wrote {src} with the consistent mass properties to {path}\n"
            ));
        }
    } else if args.write_model.is_some() || args.prior.is_some() || args.write_urdf.is_some() {
        return Err("--write-model, --write-urdf and --prior need --consistent".into());
    }
    let text = serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?;
    std::fs::write(&args.output, format!("{text}\n"))
        .map_err(|e| format!("{}: {e}", args.output))?;
    if let Some(path) = &args.plot {
        let (samples, which) = match &test {
            Some(t) => (t, "hold-out"),
            None => (&train, "training"),
        };
        let pr = estimate::predict(&model, &extra, &fit, samples).map_err(|e| e.to_string())?;
        plot(path, &d.robot.name, &fit, &pr, which)?;
    }
    let header = format!(
        "identified {} coefficients of {} from {} ({} samples, {}), condition number {:.4e}",
        fit.names.len(),
        d.robot.name,
        args.data,
        fit.samples_used,
        if fit.method == Method::Wls {
            "WLS"
        } else {
            "OLS"
        },
        fit.condition_number
    );
    model_arg::emit(&(table(&fit, &closed, validation.as_ref(), &header) + &summary))?;
    Ok(())
}

/// The URDF that `--write-urdf` edits: `--urdf`, or the file the model's `source` names
/// (`URDF <path> (robot ...)`, as `robodyn import` writes it), as given or next to the model.
fn urdf_source(
    robot: &robodyn_codegen::model::Robot,
    given: Option<&str>,
) -> Result<(String, String), String> {
    let path = match given {
        Some(p) => p.to_string(),
        None => robot
            .source
            .as_deref()
            .and_then(robodyn_codegen::model::urdf::source_file)
            .map(str::to_string)
            .ok_or_else(|| {
                format!(
                    "{}: the model does not name the URDF it was imported from; give it with --urdf",
                    robot.path
                )
            })?,
    };
    let beside = std::path::Path::new(&robot.path)
        .parent()
        .map(|d| d.join(&path));
    for p in std::iter::once(std::path::PathBuf::from(&path)).chain(beside) {
        if let Ok(text) = std::fs::read_to_string(&p) {
            return Ok((p.display().to_string(), text));
        }
    }
    Err(format!(
        "{path}: cannot read the URDF (give it with --urdf)"
    ))
}
