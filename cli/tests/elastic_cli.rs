//! `robodyn elastic`: the reference it writes satisfies the full dynamics (checked through
//! `robodyn eval`, which evaluates the complete inverse dynamics, a different program: at each
//! checked sample the link rows of τ vanish and the motor rows equal the written `u`); fitting
//! the derivatives from positions sampled at 1 kHz reproduces the reference computed from the
//! analytic derivatives; bad input gets messages that name the file, line or column.

use std::process::{Command, Output};

const MODEL: &str = "tests/models/planar_2r_elastic_simplified.toml";

fn robodyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robodyn"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("runs")
}

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("robodyn-elastic-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// q_i(t) = a_i sin(w_i t + p_i) + c_i and its derivatives.
fn jet(t: f64) -> [[f64; 2]; 5] {
    let (a, w, p, c) = ([0.4, 0.3], [2.0, 3.0], [0.2, 1.1], [0.3, -0.4]);
    let mut out = [[0.0; 2]; 5];
    for i in 0..2 {
        let (s, co) = (w[i] * t + p[i]).sin_cos();
        out[0][i] = c[i] + a[i] * s;
        out[1][i] = a[i] * w[i] * co;
        out[2][i] = -a[i] * w[i] * w[i] * s;
        out[3][i] = -a[i] * w[i].powi(3) * co;
        out[4][i] = a[i] * w[i].powi(4) * s;
    }
    out
}

fn write_trajectory(path: &std::path::Path, rows: usize, h: f64, derivatives: bool) {
    let mut s = String::from("t,q.theta1,q.theta2");
    if derivatives {
        s.push_str(
            ",qd.theta1,qd.theta2,qdd.theta1,qdd.theta2,q3.theta1,q3.theta2,q4.theta1,q4.theta2",
        );
    }
    s.push('\n');
    for r in 0..rows {
        let t = r as f64 * h;
        let j = jet(t);
        s.push_str(&format!("{t}"));
        for (k, d) in j.iter().enumerate() {
            if k == 0 || derivatives {
                s.push_str(&format!(",{:e},{:e}", d[0], d[1]));
            }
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
    let d = dir();
    let traj = d.join("full.csv");
    let out = d.join("ref.csv");
    write_trajectory(&traj, 50, 0.02, true);
    let o = robodyn(&[
        "elastic",
        MODEL,
        "--trajectory",
        traj.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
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
            MODEL,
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
    let d = dir();
    let (full, pos) = (d.join("a.csv"), d.join("p.csv"));
    let (ra, rp) = (d.join("ra.csv"), d.join("rp.csv"));
    write_trajectory(&full, 1000, 1e-3, true);
    write_trajectory(&pos, 1000, 1e-3, false);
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
    let d = dir();
    let out = d.join("bad-out.csv");
    let o_str = out.to_str().unwrap();
    let t = d.join("t.csv");
    write_trajectory(&t, 50, 0.01, true);
    let t_str = t.to_str().unwrap();
    let err = |args: &[&str]| -> String {
        let o = robodyn(args);
        assert!(!o.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = err(&[
        "elastic",
        "models/planar_2r_elastic.toml",
        "--trajectory",
        t_str,
        "-o",
        o_str,
    ]);
    assert!(e.contains("simplified_rotors"), "{e}");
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
    write_trajectory(&short, 5, 0.01, false);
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
