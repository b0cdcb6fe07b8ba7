//! `robodyn identify` and `robodyn excite` through the built binary: the Pinocchio logs of
//! tests/fixtures/identification give the coefficient values that `robodyn eval` computes from
//! the model's parameters (closed forms, an independent route from least squares) and the
//! fixture's friction; the JSON keys are the contract; bad logs fail with messages that
//! name the file, line and column; excitation trajectories start and end at rest within the
//! model's limits.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn robodyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robodyn"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run robodyn")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn failure(o: &Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(1),
        "stdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A scratch directory of one test's own, removed when the returned guard is dropped (also
/// when the test fails).
fn scratch_dir() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("robodyn-identify-")
        .tempdir()
        .expect("scratch dir")
}

fn s(p: &std::path::Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

const FIX: &str = "tests/fixtures/identification";

fn fixture(name: &str) -> String {
    let path = format!("{}/../{FIX}/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn panda_pinocchio_log_gives_the_model_coefficients_and_the_friction() {
    let tmp = scratch_dir();
    let (fit, svg) = (
        tmp.path().join("panda_fit.json"),
        tmp.path().join("panda_fit.svg"),
    );
    let train = format!("{FIX}/panda_train.csv");
    let holdout = format!("{FIX}/panda_holdout.csv");
    let table = ok(&robodyn(&[
        "identify",
        "models/panda.toml",
        "--data",
        &train,
        "--holdout",
        &holdout,
        "--no-filter",
        "--viscous",
        "--coulomb",
        "--offset",
        "-o",
        s(&fit),
        "--plot",
        s(&svg),
        "--quiet",
    ]));
    assert!(
        table.contains("identified 64 coefficients of panda"),
        "{table}"
    );
    assert!(table.contains("holdout rms"), "{table}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(&fit).expect("fit.json")).expect("JSON");
    // the model's own coefficient values, from `robodyn eval`
    let e: Value = serde_json::from_slice(&ok_bytes(&robodyn(&["eval", "models/panda.toml"])))
        .expect("eval JSON");
    let mut want: Vec<f64> = e["dynamic"]["values"]
        .as_array()
        .expect("values")
        .iter()
        .map(num)
        .collect();
    let names: Vec<String> = e["dynamic"]["names"]
        .as_array()
        .expect("names")
        .iter()
        .map(|n| n.as_str().expect("name").to_string())
        .collect();
    let fx: Value = serde_json::from_str(&fixture("identification.json")).expect("fixture JSON");
    for k in ["fv", "fc", "offset"] {
        want.extend(
            fx["friction"]["panda"][k]
                .as_array()
                .expect("friction")
                .iter()
                .map(num),
        );
    }
    let coefs = v["coefficients"].as_array().expect("coefficients");
    assert_eq!(coefs.len(), want.len());
    for (k, c) in coefs.iter().enumerate() {
        let obj = c.as_object().expect("object");
        for key in [
            "name",
            "closed_form",
            "estimate",
            "std",
            "rel_std_percent",
            "poorly_identified",
        ] {
            assert!(obj.contains_key(key), "{key} missing in {c}");
        }
        if k < names.len() {
            assert_eq!(c["name"], names[k].as_str());
        }
        let rel = (num(&c["estimate"]) - want[k]).abs() / want[k].abs();
        assert!(
            rel < 1e-9,
            "{}: {} vs {} ({rel:.2e})",
            c["name"],
            c["estimate"],
            want[k]
        );
    }
    assert_eq!(coefs[43]["name"], "fv.panda_joint1");
    assert_eq!(coefs[63]["name"], "offset.panda_joint7");
    assert_eq!(v["samples_used"], 1000);
    assert!(num(&v["condition_number"]) >= 1.0);
    for set in ["training", "holdout"] {
        for key in ["rms", "relative_rms"] {
            let m = v[set][key].as_object().expect("map");
            assert_eq!(m.len(), 7);
            assert!(m.values().all(|x| num(x) < 1e-9), "{set}.{key}: {m:?}");
        }
    }
    let plot = std::fs::read_to_string(&svg).expect("svg");
    assert!(
        plot.starts_with("<svg") && plot.contains("hold-out"),
        "{}",
        &plot[..200.min(plot.len())]
    );
}

fn ok_bytes(o: &Output) -> Vec<u8> {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o.stdout.clone()
}

#[test]
fn elastic_model_without_motor_columns_is_refused_naming_them() {
    let tmp = scratch_dir();
    let log = tmp.path().join("link_only.csv");
    std::fs::write(
        &log,
        "t,q.theta1,q.theta2,tau.thetam1,tau.thetam2\n0,0,0,0,0\n0.01,0,0,0,0\n",
    )
    .expect("write");
    let err = failure(&robodyn(&[
        "identify",
        "default",
        "--data",
        s(&log),
        "-o",
        s(&tmp.path().join("x.json")),
    ]));
    assert!(
        err.contains("missing column(s) q.thetam1, q.thetam2"),
        "{err}"
    );
    assert!(err.contains("motor-side"), "{err}");
}

#[test]
fn bad_logs_name_file_line_and_column() {
    let tmp = scratch_dir();
    let out = tmp.path().join("bad.json");
    let header = "t,q.theta1,q.theta2,q.thetam1,q.thetam2,tau.thetam1,tau.thetam2\n";
    let cases = [
        (
            "nan.csv",
            format!("{header}0,0,0,0,0,0,0\n0.01,0,nan,0,0,0,0\n"),
            ":3: column `q.theta2`: `nan` is not a finite number",
        ),
        (
            "repeat.csv",
            format!("{header}0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n"),
            ":3: column `t`: time 0 repeats",
        ),
        (
            "short.csv",
            format!("{header}0,0,0,0,0,0\n"),
            ":2: 6 fields, the header has 7",
        ),
        (
            "few.csv",
            format!("{header}0,0,0,0,0,0,0\n0.01,1,0,0,0,0,0\n0.02,0,0,0,0,0,0\n"),
            "samples",
        ),
    ];
    for (name, text, want) in cases {
        let log = tmp.path().join(name);
        std::fs::write(&log, text).expect("write");
        let err = failure(&robodyn(&[
            "identify",
            "default",
            "--data",
            s(&log),
            "-o",
            s(&out),
            "--no-filter",
        ]));
        assert!(err.contains(s(&log)) && err.contains(want), "{name}: {err}");
    }
}

#[test]
fn unexcited_coefficients_are_named_with_the_joints_to_move() {
    let tmp = scratch_dir();
    // the panda log with joint 7 frozen: its coefficients and friction cannot be identified
    let text = fixture("panda_train.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let frozen: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| ["q.panda_joint7", "qd.panda_joint7", "qdd.panda_joint7"].contains(h))
        .map(|(i, _)| i)
        .collect();
    let mut out = header.join(",") + "\n";
    for l in lines {
        let mut f: Vec<String> = l.split(',').map(String::from).collect();
        for &i in &frozen {
            f[i] = if header[i].starts_with("q.") {
                "0.3".into()
            } else {
                "0".into()
            };
        }
        out.push_str(&f.join(","));
        out.push('\n');
    }
    let log = tmp.path().join("frozen.csv");
    std::fs::write(&log, out).expect("write");
    let err = failure(&robodyn(&[
        "identify",
        "models/panda.toml",
        "--data",
        s(&log),
        "-o",
        s(&tmp.path().join("f.json")),
        "--no-filter",
        "--viscous",
    ]));
    assert!(err.contains("the data does not excite"), "{err}");
    assert!(err.contains("fv.panda_joint7 (move panda_joint7)"), "{err}");
}

#[test]
fn excite_writes_a_trajectory_at_rest_at_both_ends_within_the_limits() {
    let tmp = scratch_dir();
    let (csv, svg) = (
        tmp.path().join("ur5_traj.csv"),
        tmp.path().join("ur5_traj.svg"),
    );
    let report = ok(&robodyn(&[
        "excite",
        "models/ur5.toml",
        "-o",
        s(&csv),
        "--iterations",
        "20",
        "--harmonics",
        "3",
        "--base-frequency",
        "0.2",
        "--rate",
        "50",
        "--periods",
        "2",
        "--plot",
        s(&svg),
        "--quiet",
    ]));
    assert!(report.contains("condition number"), "{report}");
    assert!(report.contains("shoulder_pan_joint"), "{report}");
    let text = std::fs::read_to_string(&csv).expect("traj.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(header.len(), 1 + 3 * 6);
    assert_eq!(header[1], "q.shoulder_pan_joint");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), 2 * 5 * 50 + 1);
    for row in [&rows[0], &rows[rows.len() - 1]] {
        assert!(
            row[7..].iter().all(|v| v.abs() < 1e-9),
            "not at rest: {row:?}"
        );
    }
    // UR5 velocity limits 3.15 (first three) and 3.2 rad/s, 10 % margin
    for row in &rows {
        for j in 0..6 {
            let vmax = if j < 3 { 3.15 } else { 3.2 };
            assert!(row[7 + j].abs() <= 0.9 * vmax + 1e-9, "{row:?}");
        }
    }
    assert!(
        std::fs::read_to_string(&svg)
            .expect("svg")
            .starts_with("<svg")
    );
}

/// Elastic robots: the series prescribes the links, the motor columns follow. Checked through
/// `robodyn eval`'s inverse dynamics (another program than the elastic inverse dynamics that
/// wrote them): at sampled rows the link rows of τ vanish, so the written motor motion is the
/// one that makes the links move so without link-side torque; the whole robot (motors too)
/// starts and ends at rest. Both rotor models of the seed's 2R (jets up to q⁽⁴⁾ and q⁽⁶⁾).
#[test]
fn excite_elastic_models_prescribes_links_and_moves_motors_exactly() {
    let tmp = scratch_dir();
    for (model, tag) in [
        ("tests/models/planar_2r_elastic_simplified.toml", "reduced"),
        ("models/planar_2r_elastic.toml", "complete"),
    ] {
        let csv = tmp.path().join(format!("elastic_{tag}.csv"));
        ok(&robodyn(&[
            "excite",
            model,
            "-o",
            s(&csv),
            "--iterations",
            "30",
            "--rate",
            "20",
            "--quiet",
        ]));
        let text = std::fs::read_to_string(&csv).expect("traj.csv");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        assert_eq!(
            header[1..5],
            ["q.theta1", "q.theta2", "q.thetam1", "q.thetam2"],
            "{tag}"
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
            .collect();
        for row in [&rows[0], &rows[rows.len() - 1]] {
            assert!(
                row[5..].iter().all(|v| v.abs() < 1e-9),
                "{tag}: not at rest: {row:?}"
            );
        }
        for r in [3, rows.len() / 3, rows.len() / 2 + 7] {
            let row = &rows[r];
            let join = |k: usize| {
                row[1 + 4 * k..5 + 4 * k]
                    .iter()
                    .map(|v| format!("{v:e}"))
                    .collect::<Vec<_>>()
                    .join(",")
            };
            let out = ok(&robodyn(&[
                "eval",
                model,
                &format!("--q={}", join(0)),
                &format!("--qd={}", join(1)),
                &format!("--qdd={}", join(2)),
            ]));
            let v: Value = serde_json::from_str(&out).expect("eval JSON");
            let tau: Vec<f64> = v["tau"].as_array().expect("tau").iter().map(num).collect();
            let scale = 1.0 + tau[2].abs() + tau[3].abs();
            assert!(
                tau[0].abs() < 1e-9 * scale && tau[1].abs() < 1e-9 * scale,
                "{tag} row {r}: link rows of tau {tau:?}"
            );
            assert!(tau[2].abs() + tau[3].abs() > 1e-6, "{tag} row {r}: {tau:?}");
        }
    }
}

#[test]
fn non_uniform_timestamps_are_refused_or_resampled_on_request() {
    let tmp = scratch_dir();
    let text = fixture("panda_train.csv");
    let mut out = String::new();
    for (i, l) in text.lines().enumerate() {
        if i == 501 {
            // line 502 of the file: t = 0.5 s logged 3 ms late
            let (t, rest) = l.split_once(',').expect("row");
            let t: f64 = t.parse().expect("time");
            out.push_str(&format!("{},{rest}\n", t + 0.003));
        } else {
            out.push_str(l);
            out.push('\n');
        }
    }
    let log = tmp.path().join("jitter.csv");
    std::fs::write(&log, out).expect("write");
    let fit = tmp.path().join("jitter.json");
    let args = [
        "identify",
        "models/panda.toml",
        "--data",
        s(&log),
        "-o",
        s(&fit),
        "--no-filter",
    ];
    let err = failure(&robodyn(&args));
    assert!(
        err.contains(":502: column `t`: time step") && err.contains("--resample"),
        "{err}"
    );
    let o = robodyn(&[&args[..], &["--resample", "--quiet"]].concat());
    ok(&o);
    let warn = String::from_utf8_lossy(&o.stderr);
    assert!(
        warn.contains("1000 rows linearly interpolated to 1000 at the median step"),
        "{warn}"
    );
}

#[test]
fn elastic_2r_from_link_and_motor_measurements() {
    let tmp = scratch_dir();
    // 40 states (any order: derivatives are logged, nothing is filtered), torques of all four
    // coordinates from `robodyn eval` (link-side torques logged as if an external torque acted)
    let names = ["theta1", "theta2", "thetam1", "thetam2"];
    let mut csv = String::from("t");
    for p in ["q", "qd", "qdd", "tau"] {
        for n in names {
            csv.push_str(&format!(",{p}.{n}"));
        }
    }
    csv.push('\n');
    let mut values = Vec::new();
    for i in 0..40 {
        let x = |k: usize| ((i * 4 + k) as f64 * 0.754_877_666_2).fract() * 2.0 - 1.0;
        let q: Vec<f64> = (0..4).map(|k| 1.5 * x(k)).collect();
        let qd: Vec<f64> = (0..4).map(|k| 2.0 * x(k + 40)).collect();
        let qdd: Vec<f64> = (0..4).map(|k| 3.0 * x(k + 80)).collect();
        let arg = |name: &str, v: &[f64]| {
            format!(
                "--{name}={}",
                v.iter()
                    .map(|x| format!("{x:e}"))
                    .collect::<Vec<_>>()
                    .join(",")
            )
        };
        let e: Value = serde_json::from_slice(&ok_bytes(&robodyn(&[
            "eval",
            "default",
            &arg("q", &q),
            &arg("qd", &qd),
            &arg("qdd", &qdd),
        ])))
        .expect("eval JSON");
        if values.is_empty() {
            values = e["dynamic"]["values"]
                .as_array()
                .expect("values")
                .iter()
                .map(num)
                .collect();
        }
        let tau: Vec<f64> = e["tau"].as_array().expect("tau").iter().map(num).collect();
        let row: Vec<String> = std::iter::once(0.01 * i as f64)
            .chain(q)
            .chain(qd)
            .chain(qdd)
            .chain(tau)
            .map(|v| format!("{v:e}"))
            .collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    let (log, fit) = (
        tmp.path().join("elastic.csv"),
        tmp.path().join("elastic.json"),
    );
    std::fs::write(&log, csv).expect("write");
    ok(&robodyn(&[
        "identify",
        "default",
        "--data",
        s(&log),
        "-o",
        s(&fit),
        "--no-filter",
        "--quiet",
    ]));
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(&fit).expect("fit.json")).expect("JSON");
    let coefs = v["coefficients"].as_array().expect("coefficients");
    assert_eq!(coefs.len(), values.len());
    for (c, want) in coefs.iter().zip(&values) {
        let rel = (num(&c["estimate"]) - want).abs() / want.abs();
        assert!(rel < 1e-9, "{}: {} vs {want}", c["name"], c["estimate"]);
    }
    assert_eq!(coefs[5]["name"], "K1");
    assert_eq!(v["training"]["rms"].as_object().expect("rms").len(), 4);

    // the seed model's links become bare parameters (`import MODEL.toml --symbolic-inertia`):
    // the rewritten model has the same dynamics, and --consistent estimates its links; the
    // truth is consistent, so the constrained fit is the unconstrained one
    let sym = tmp.path().join("elastic_sym.toml");
    ok(&robodyn(&[
        "import",
        "models/planar_2r_elastic.toml",
        "--symbolic-inertia",
        "-o",
        s(&sym),
    ]));
    let eval = |model: &str| -> Value {
        serde_json::from_slice(&ok_bytes(&robodyn(&[
            "eval",
            model,
            "--q=0.3,-0.7,0.2,0.1",
            "--qd=0.5,0.4,-0.3,0.2",
            "--qdd=1,2,3,4",
        ])))
        .expect("eval JSON")
    };
    let (a, b) = (eval("default"), eval(s(&sym)));
    for key in ["tau", "M"] {
        let flat = |v: &Value| -> Vec<f64> {
            let mut out = Vec::new();
            let mut stack = vec![v.clone()];
            while let Some(x) = stack.pop() {
                match x {
                    Value::Array(items) => stack.extend(items.into_iter().rev()),
                    other => out.push(num(&other)),
                }
            }
            out
        };
        let (x, y) = (flat(&a[key]), flat(&b[key]));
        assert_eq!(x.len(), y.len(), "{key}");
        for (p, q) in x.iter().zip(&y) {
            assert!(
                (p - q).abs() <= 1e-12 * (1.0 + p.abs()),
                "{key}: {p} vs {q}"
            );
        }
    }
    let cfit = tmp.path().join("elastic_consistent.json");
    let table = ok(&robodyn(&[
        "identify",
        s(&sym),
        "--data",
        s(&log),
        "-o",
        s(&cfit),
        "--no-filter",
        "--consistent",
        "--quiet",
    ]));
    assert!(
        table.contains("consistent parameters of 2 link(s)"),
        "{table}"
    );
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(&cfit).expect("fit")).expect("JSON");
    for (a, b) in v["coefficients"].as_array().expect("free").iter().zip(
        v["consistent"]["coefficients"]
            .as_array()
            .expect("consistent"),
    ) {
        let (x, y) = (num(&a["estimate"]), num(&b["estimate"]));
        assert!(
            (x - y).abs() <= 1e-6 * x.abs().max(1e-9),
            "{}: {x} vs {y}",
            a["name"]
        );
    }
    assert!(
        v["consistent"]["min_eigenvalue"]
            .as_object()
            .expect("links")
            .values()
            .all(|e| num(e) >= -1e-9)
    );
}

/// `robodyn import --symbolic-inertia` of an arm (`import` arguments), and a prior with every
/// link's mass ×1.3, inertia ×0.7 and centre of mass moved (physical, but far from the truth).
fn symbolic_model_and_prior(
    dir: &std::path::Path,
    name: &str,
    import: &[&str],
) -> (PathBuf, PathBuf) {
    let (model, prior) = (
        dir.join(format!("{name}_sym.toml")),
        dir.join(format!("{name}_prior.toml")),
    );
    ok(&robodyn(
        &[
            &["import"],
            import,
            &["--symbolic-inertia", "-o", s(&model)],
        ]
        .concat(),
    ));
    let mut t: toml::Table = std::fs::read_to_string(&model)
        .expect("model")
        .parse()
        .expect("TOML");
    let params = t
        .get_mut("parameters")
        .and_then(|p| p.as_table_mut())
        .expect("parameters");
    for (name, p) in params.iter_mut() {
        let v = p
            .get("nominal")
            .and_then(|v| v.as_float())
            .expect("nominal");
        let new = if name.ends_with("_m") {
            1.3 * v
        } else if name.contains("_i") {
            0.7 * v
        } else {
            0.9 * v + 0.01
        };
        p.as_table_mut()
            .expect("table")
            .insert("nominal".into(), toml::Value::Float(new));
    }
    std::fs::write(&prior, toml::to_string(&t).expect("TOML")).expect("write");
    (model, prior)
}

fn symbolic_ur5_and_prior(dir: &std::path::Path) -> (PathBuf, PathBuf) {
    symbolic_model_and_prior(
        dir,
        "ur5",
        &[
            "tests/fixtures/urdf/ur5.urdf",
            "--base",
            "base_link",
            "--tip",
            "tool0",
        ],
    )
}

/// `robodyn identify MODEL --data DATA --viscous --coulomb --offset --consistent --prior PRIOR`
/// (and `extra` flags) into the file `out` of the scratch directory `dir`; its JSON.
fn identify_consistent(
    dir: &std::path::Path,
    model: &std::path::Path,
    data: &str,
    prior: &std::path::Path,
    out: &str,
    extra: &[&str],
) -> Value {
    let fit = dir.join(out);
    let mut args = vec!["identify", s(model), "--data", data];
    args.extend_from_slice(extra);
    args.extend([
        "--viscous",
        "--coulomb",
        "--offset",
        "-o",
        s(&fit),
        "--consistent",
        "--prior",
        s(prior),
        "--quiet",
    ]);
    ok(&robodyn(&args));
    serde_json::from_str(&std::fs::read_to_string(&fit).expect("fit")).expect("JSON")
}

const PANDA_IMPORT: [&str; 9] = [
    "tests/fixtures/urdf/panda.urdf",
    "--base",
    "panda_link0",
    "--tip",
    "panda_hand",
    "--lock",
    "panda_finger_joint1=0",
    "--lock",
    "panda_finger_joint2=0",
];

#[test]
fn noise_free_data_of_a_consistent_truth_gives_the_unconstrained_fit() {
    let tmp = scratch_dir();
    let (model, prior) = symbolic_model_and_prior(tmp.path(), "panda", &PANDA_IMPORT);
    let v = identify_consistent(
        tmp.path(),
        &model,
        &format!("{FIX}/panda_train.csv"),
        &prior,
        "panda_consistent.json",
        &["--no-filter"],
    );
    let (free, constrained) = (
        v["coefficients"].as_array().expect("free"),
        v["consistent"]["coefficients"]
            .as_array()
            .expect("consistent"),
    );
    for (a, b) in free.iter().zip(constrained) {
        let name = a["name"].clone();
        let (a, b) = (num(&a["estimate"]), num(&b["estimate"]));
        assert!((a - b).abs() <= 1e-6 * a.abs(), "{name}: {a} vs {b}");
    }
    assert!(
        v["consistent"]["min_eigenvalue"]
            .as_object()
            .expect("links")
            .values()
            .all(|e| num(e) >= -1e-9)
    );
}

#[test]
fn consistent_parameters_fit_the_data_with_positive_semidefinite_pseudo_inertias() {
    let tmp = scratch_dir();
    let (model, prior) = symbolic_ur5_and_prior(tmp.path());
    let (fit, out) = (
        tmp.path().join("ur5_consistent.json"),
        tmp.path().join("ur5_consistent.toml"),
    );
    let data = format!("{FIX}/ur5_positions.csv");
    let table = ok(&robodyn(&[
        "identify",
        s(&model),
        "--data",
        &data,
        "--viscous",
        "--coulomb",
        "--offset",
        "-o",
        s(&fit),
        "--consistent",
        "--prior",
        s(&prior),
        "--write-model",
        s(&out),
        "--quiet",
    ]));
    assert!(
        table.contains("consistent parameters of 6 link(s)"),
        "{table}"
    );
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(&fit).expect("fit")).expect("JSON");
    let c = &v["consistent"];
    // the truth is consistent: the constraint costs far less than one noise variance and the
    // residuals stay those of the unconstrained fit
    assert!(num(&c["cost"]) < 1.0, "{}", c["cost"]);
    for (coord, rms) in v["training"]["rms"].as_object().expect("rms") {
        let crms = num(&c["training"]["rms"][coord]);
        assert!(
            (crms / num(rms) - 1.0).abs() < 1e-3,
            "{coord}: {crms} vs {rms}"
        );
    }
    // every link of the written model: pseudo-inertia from its nominal values, J ⪰ 0
    let written: toml::Table = std::fs::read_to_string(&out)
        .expect("written model")
        .parse()
        .expect("TOML");
    let p = |name: &str| {
        written["parameters"][name]["nominal"]
            .as_float()
            .expect("nominal")
    };
    for joint in [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ] {
        let g = |k: &str| p(&format!("{joint}_{k}"));
        let m = g("m");
        let cvec = nalgebra::Vector3::new(g("cx"), g("cy"), g("cz"));
        let ic = nalgebra::Matrix3::new(
            g("ixx"),
            g("ixy"),
            g("ixz"),
            g("ixy"),
            g("iyy"),
            g("iyz"),
            g("ixz"),
            g("iyz"),
            g("izz"),
        );
        let io = ic + nalgebra::Matrix3::identity() * (m * cvec.norm_squared())
            - cvec * cvec.transpose() * m;
        let sigma = nalgebra::Matrix3::identity() * (0.5 * io.trace()) - io;
        let mut j = nalgebra::Matrix4::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
        j.fixed_view_mut::<3, 1>(0, 3).copy_from(&(cvec * m));
        j.fixed_view_mut::<1, 3>(3, 0)
            .copy_from(&(cvec * m).transpose());
        j[(3, 3)] = m;
        let min = j.symmetric_eigenvalues().min();
        assert!(min >= -1e-9, "{joint}: {min}");
    }
    // the written model is the estimate: its coefficients (robodyn eval) are the consistent ones
    let e: Value =
        serde_json::from_slice(&ok_bytes(&robodyn(&["eval", s(&out)]))).expect("eval JSON");
    for (k, want) in e["dynamic"]["values"]
        .as_array()
        .expect("values")
        .iter()
        .enumerate()
    {
        let got = num(&c["coefficients"][k]["estimate"]);
        assert!(
            (got - num(want)).abs() <= 1e-9 * num(want).abs().max(1e-9),
            "{k}: {got} vs {want}"
        );
    }
}

/// Friction is non-negative in the consistent set: with the torque of wrist 2 lowered by twice
/// its Coulomb friction (so that the data look like negative friction), the unconstrained
/// `fc.wrist_2_joint` comes out negative and the consistent one is held at zero; every other
/// friction coefficient stays non-negative.
#[test]
fn consistent_friction_is_not_negative() {
    let tmp = scratch_dir();
    let (model, prior) = symbolic_ur5_and_prior(tmp.path());
    let text = fixture("ur5_positions.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect("column");
    let (q, tau) = (col("q.wrist_2_joint"), col("tau.wrist_2_joint"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().expect("number")).collect())
        .collect();
    let mut out = header.join(",") + "\n";
    for (i, r) in rows.iter().enumerate() {
        let (a, b) = (
            rows[i.saturating_sub(1)][q],
            rows[(i + 1).min(rows.len() - 1)][q],
        );
        let mut r = r.clone();
        r[tau] -= 2.0 * 1.11 * (b - a).signum();
        out.push_str(
            &r.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
    }
    let data = tmp.path().join("ur5_negative_friction.csv");
    std::fs::write(&data, out).expect("write");
    let v = identify_consistent(
        tmp.path(),
        &model,
        s(&data),
        &prior,
        "ur5_negative_friction.json",
        &[],
    );
    let get = |list: &Value, name: &str| {
        num(&list
            .as_array()
            .expect("coefficients")
            .iter()
            .find(|c| c["name"] == name)
            .expect("coefficient")["estimate"])
    };
    let free = get(&v["coefficients"], "fc.wrist_2_joint");
    let held = get(&v["consistent"]["coefficients"], "fc.wrist_2_joint");
    assert!(free < -0.5, "unconstrained fc.wrist_2_joint {free}");
    assert!(
        (0.0..1e-6).contains(&held),
        "consistent fc.wrist_2_joint {held}"
    );
    for c in v["consistent"]["coefficients"].as_array().expect("list") {
        let name = c["name"].as_str().expect("name");
        if name.starts_with("fv.") || name.starts_with("fc.") {
            assert!(num(&c["estimate"]) >= 0.0, "{name}: {}", c["estimate"]);
        }
    }
    assert!(
        num(&v["consistent"]["cost"]) > 1.0,
        "{}",
        v["consistent"]["cost"]
    );
}

/// `--write-urdf`: the Panda's URDF (hand and fingers folded into link 7 on import) with the
/// consistent mass properties; importing it again the same way gives back exactly the model
/// that `--write-model` writes, parameter by parameter.
#[test]
fn the_written_urdf_imports_to_the_written_model() {
    let tmp = scratch_dir();
    let (model, prior) = symbolic_model_and_prior(tmp.path(), "panda_urdf", &PANDA_IMPORT);
    let (urdf, written, again) = (
        tmp.path().join("panda_consistent.urdf"),
        tmp.path().join("panda_consistent_model.toml"),
        tmp.path().join("panda_reimported.toml"),
    );
    identify_consistent(
        tmp.path(),
        &model,
        &format!("{FIX}/panda_train.csv"),
        &prior,
        "panda_consistent_urdf.json",
        &[
            "--no-filter",
            "--write-urdf",
            s(&urdf),
            "--write-model",
            s(&written),
        ],
    );
    let mut import: Vec<&str> = vec!["import", s(&urdf)];
    import.extend_from_slice(&PANDA_IMPORT[1..]);
    import.extend(["--symbolic-inertia", "-o", s(&again)]);
    ok(&robodyn(&import));
    let nominals = |path: &std::path::Path| -> toml::Table {
        let t: toml::Table = std::fs::read_to_string(path)
            .expect("model")
            .parse()
            .expect("TOML");
        t["parameters"].as_table().expect("parameters").clone()
    };
    let (a, b) = (nominals(&written), nominals(&again));
    assert_eq!(a.len(), b.len());
    for (name, pa) in &a {
        let x = pa["nominal"].as_float().expect("nominal");
        let y = b[name]["nominal"].as_float().expect("nominal");
        assert!(
            (x - y).abs() <= 1e-9 * (1.0 + x.abs()),
            "{name}: {x} vs {y}"
        );
    }
    // the folded links lost their own inertials
    let text = std::fs::read_to_string(&urdf).expect("urdf");
    let doc = roxmltree::Document::parse(&text).expect("XML");
    let hand = doc
        .descendants()
        .find(|n| n.has_tag_name("link") && n.attribute("name") == Some("panda_hand"))
        .expect("hand");
    assert!(!hand.children().any(|c| c.has_tag_name("inertial")));
}

/// The consistent optimum against a convex solver (cvxpy with Clarabel,
/// `make_consistent_reference.py`): on a UR5 log whose last link is physically impossible (so
/// the constraint binds), the residual RMS of every coordinate at robodyn's consistent fit
/// equals that of the semidefinite program's optimum (a basis-free comparison: the optimal
/// torque prediction is unique), and the total cost is not below the solver's (it is the
/// optimum).
#[test]
fn the_consistent_optimum_matches_a_convex_solver() {
    let tmp = scratch_dir();
    let (model, _) = symbolic_ur5_and_prior(tmp.path());
    let reference: Value =
        serde_json::from_str(&fixture("consistent_reference.json")).expect("reference JSON");
    let fit = tmp.path().join("ur5_inconsistent.json");
    ok(&robodyn(&[
        "identify",
        s(&model),
        "--data",
        &format!("{FIX}/ur5_inconsistent.csv"),
        "--no-filter",
        "--method",
        "ols",
        "--viscous",
        "--coulomb",
        "--offset",
        "--consistent",
        "--regularization",
        "1e-12",
        "-o",
        s(&fit),
        "--quiet",
    ]));
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(&fit).expect("fit")).expect("JSON");
    let total = |m: &Value| -> f64 {
        m.as_object()
            .expect("rms")
            .values()
            .map(|x| num(x).powi(2))
            .sum()
    };
    let (ours, best, free) = (
        total(&v["consistent"]["training"]["rms"]),
        total(&reference["optimal_rms"]),
        total(&reference["unconstrained_rms"]),
    );
    // the constraint binds: the optimum costs visibly more than the unconstrained fit
    assert!(best > 1.01 * free, "{best} vs {free}");
    assert!(
        (total(&v["training"]["rms"]) / free - 1.0).abs() < 1e-9,
        "unconstrained fits differ"
    );
    assert!(
        ours >= best * (1.0 - 1e-9),
        "below the optimum: {ours} vs {best}"
    );
    for (coord, want) in reference["optimal_rms"].as_object().expect("rms") {
        let got = num(&v["consistent"]["training"]["rms"][coord]);
        let want = num(want);
        assert!(
            (got / want - 1.0).abs() < 1e-6,
            "{coord}: {got} vs the solver's {want}"
        );
    }
}
