//! `robodyn elastic`: the reference it writes satisfies the full dynamics (checked through
//! `robodyn eval`, which evaluates the complete inverse dynamics, a different program: at each
//! checked sample the link rows of τ vanish and the motor rows equal the written `u`); fitting
//! the derivatives from positions sampled at 1 kHz reproduces the reference computed from the
//! analytic derivatives; bad input gets messages that name the file, line or column.

use robodyn::trajectory::prefix;
use std::process::{Command, Output};

const MODEL: &str = "tests/models/planar_2r_elastic_simplified.toml";

fn robodyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robodyn"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("runs")
}

/// A scratch directory of one test's own, removed when the returned guard is dropped (also
/// when the test fails).
fn dir() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("robodyn-elastic-cli-")
        .tempdir()
        .expect("temp dir")
}

/// q_i(t) = a_i sin(w_i t + p_i) + c_i and its derivatives up to the sixth.
fn jet(t: f64) -> [[f64; 2]; 7] {
    let (a, w, p, c) = ([0.4, 0.3], [2.0, 3.0], [0.2, 1.1], [0.3, -0.4]);
    let mut out = [[0.0; 2]; 7];
    for (k, o) in out.iter_mut().enumerate() {
        for i in 0..2 {
            let arg = w[i] * t + p[i] + k as f64 * std::f64::consts::FRAC_PI_2;
            o[i] = a[i] * w[i].powi(k as i32) * arg.sin() + if k == 0 { c[i] } else { 0.0 };
        }
    }
    out
}

/// Writes `rows` samples at step `h` with the derivatives up to `order` (0: positions only).
fn write_trajectory(path: &std::path::Path, rows: usize, h: f64, order: usize) {
    let mut s = String::from("t");
    for k in 0..=order {
        s.push_str(&format!(",{p}.theta1,{p}.theta2", p = prefix(k)));
    }
    s.push('\n');
    for r in 0..rows {
        let t = r as f64 * h;
        let j = jet(t);
        s.push_str(&format!("{t}"));
        for d in &j[..=order] {
            s.push_str(&format!(",{:e},{:e}", d[0], d[1]));
        }
        s.push('\n');
    }
    std::fs::write(path, s).expect("write");
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("read");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn the_reference_satisfies_the_full_dynamics() {
    reference_satisfies_the_full_dynamics(MODEL, 4, "reduced");
}

/// The seed's 2R under the complete rotor model needs the jet up to `q⁽⁶⁾`.
#[test]
fn the_complete_rotor_reference_satisfies_the_full_dynamics() {
    reference_satisfies_the_full_dynamics("models/planar_2r_elastic.toml", 6, "complete");
}

fn reference_satisfies_the_full_dynamics(model: &str, order: usize, tag: &str) {
    let tmp = dir();
    let d = tmp.path();
    let traj = d.join(format!("full-{tag}.csv"));
    let out = d.join(format!("ref-{tag}.csv"));
    write_trajectory(&traj, 50, 0.02, order);
    let o = robodyn(&[
        "elastic",
        model,
        "--trajectory",
        traj.to_str().expect("utf-8 path"),
        "-o",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = read_csv(&out);
    assert_eq!(
        h,
        [
            "t",
            "theta.theta1",
            "theta.theta2",
            "theta_dot.theta1",
            "theta_dot.theta2",
            "theta_ddot.theta1",
            "theta_ddot.theta2",
            "u.theta1",
            "u.theta2"
        ]
    );
    for r in [0, 17, 49] {
        let row = &rows[r];
        let j = jet(row[0]);
        let v = |k: usize, name: &str| -> String {
            let m = [
                row[col(&h, &format!("{name}.theta1"))],
                row[col(&h, &format!("{name}.theta2"))],
            ];
            format!("{},{},{},{}", j[k][0], j[k][1], m[0], m[1])
        };
        let o = robodyn(&[
            "eval",
            model,
            &format!("--q={}", v(0, "theta")),
            &format!("--qd={}", v(1, "theta_dot")),
            &format!("--qdd={}", v(2, "theta_ddot")),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        let tau: Vec<f64> = json["tau"]
            .as_array()
            .expect("tau")
            .iter()
            .map(|x| x.as_f64().expect("f64"))
            .collect();
        let u = [row[col(&h, "u.theta1")], row[col(&h, "u.theta2")]];
        let scale = 1.0 + u[0].abs() + u[1].abs();
        assert!(
            tau[0].abs() < 1e-9 * scale && tau[1].abs() < 1e-9 * scale,
            "row {r}: link rows {tau:?}"
        );
        assert!(
            (tau[2] - u[0]).abs() < 1e-9 * scale && (tau[3] - u[1]).abs() < 1e-9 * scale,
            "row {r}: {tau:?} vs {u:?}"
        );
    }
}

#[test]
fn fitted_derivatives_reproduce_the_analytic_reference() {
    let tmp = dir();
    let d = tmp.path();
    let (full, pos) = (d.join("a.csv"), d.join("p.csv"));
    let (ra, rp) = (d.join("ra.csv"), d.join("rp.csv"));
    write_trajectory(&full, 1000, 1e-3, 4);
    write_trajectory(&pos, 1000, 1e-3, 0);
    for (t, r) in [(&full, &ra), (&pos, &rp)] {
        let o = robodyn(&[
            "elastic",
            MODEL,
            "--trajectory",
            t.to_str().unwrap(),
            "-o",
            r.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (h, a) = read_csv(&ra);
    let (_, p) = read_csv(&rp);
    for (c, name) in h.iter().enumerate().skip(1) {
        let scale = a.iter().fold(1e-3f64, |m, r| m.max(r[c].abs()));
        let err = a
            .iter()
            .zip(&p)
            .fold(0.0f64, |m, (x, y)| m.max((x[c] - y[c]).abs()));
        assert!(
            err < 1e-3 * scale,
            "{name}: fitted vs analytic {err:e} (scale {scale:e})"
        );
    }
}

#[test]
fn bad_input_is_named() {
    let tmp = dir();
    let d = tmp.path();
    let out = d.join("bad-out.csv");
    let o_str = out.to_str().unwrap();
    let t = d.join("t.csv");
    write_trajectory(&t, 50, 0.01, 4);
    let t_str = t.to_str().unwrap();
    let err = |args: &[&str]| -> String {
        let o = robodyn(args);
        assert!(!o.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = err(&[
        "elastic",
        "models/planar_4r.toml",
        "--trajectory",
        t_str,
        "-o",
        o_str,
    ]);
    assert!(e.contains("no elastic joints"), "{e}");
    let missing = d.join("missing.csv");
    std::fs::write(&missing, "t,q.theta1\n0,1\n").expect("write");
    let e = err(&[
        "elastic",
        MODEL,
        "--trajectory",
        missing.to_str().unwrap(),
        "-o",
        o_str,
    ]);
    assert!(
        e.contains("missing column `q.theta2`") && e.contains("missing.csv"),
        "{e}"
    );
    let short = d.join("short.csv");
    write_trajectory(&short, 5, 0.01, 0);
    let e = err(&[
        "elastic",
        MODEL,
        "--trajectory",
        short.to_str().unwrap(),
        "-o",
        o_str,
    ]);
    assert!(e.contains("5 samples"), "{e}");
    let jump = d.join("jump.csv");
    let mut s = String::from("t,q.theta1,q.theta2\n");
    for r in 0..400 {
        let t = r as f64 * 1e-3;
        let q = if t < 0.2 {
            0.5 * t * t
        } else {
            0.02 + 0.2 * (t - 0.2)
        };
        s.push_str(&format!("{t},{q},0.1\n"));
    }
    std::fs::write(&jump, s).expect("write");
    let e = err(&[
        "elastic",
        MODEL,
        "--trajectory",
        jump.to_str().unwrap(),
        "-o",
        o_str,
    ]);
    assert!(e.contains("jumps") && e.contains("theta1"), "{e}");
}
