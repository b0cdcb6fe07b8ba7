//! The `robodyn sns` command as a user runs it: JSON for the seed exercise, --explain text,
//! negative values, and clear errors (non-zero exit, message on stderr, no panic) for bad input.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test code: unwraps of known-good values, index loops over parallel arrays

use std::process::{Command, Output};

use serde_json::Value;

const J: &str = "[[-0.4,-0.4,-0.2,0],[0,-0.2,-0.2,-0.2]]";

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robodyn"))
        .args(args)
        .output()
        .expect("run robodyn")
}

fn json(args: &[&str]) -> Value {
    let out = run(args);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol, "{a:?} vs {b:?}");
    }
}

#[test]
fn seed_exercise_basic_and_optimal() {
    for method in ["basic", "optimal"] {
        let v = json(&[
            "sns",
            "--jacobian",
            J,
            "--task",
            "5,0",
            "--bounds",
            "9,6,4,2",
            "--method",
            method,
        ]);
        assert_close(&numbers(&v["solution"]), &[-9.0, -5.0, 3.0, 2.0], 1e-12);
        assert_eq!(v["scale"].as_f64().unwrap(), 1.0);
        assert_eq!(v["saturated"], serde_json::json!([0, 3]));
        assert!((v["norm"].as_f64().unwrap() - 10.9087).abs() < 5e-5);
        assert_eq!(v["method"], method);
    }
}

#[test]
fn seed_exercise_scaled_pseudoinverse() {
    let v = json(&[
        "sns",
        "--jacobian",
        J,
        "--task",
        "5,0",
        "--bounds",
        "9,6,4,2",
        "--method",
        "scaled",
    ]);
    assert_close(&numbers(&v["solution"]), &[-4.0, -2.0, 0.0, 2.0], 1e-12);
    let s = v["scale"].as_f64().unwrap();
    assert!((s - 0.48).abs() < 1e-12 && (1.0 / s - 2.0833).abs() < 1e-4);
    assert_eq!(v["saturated"], serde_json::json!([3]));
}

#[test]
fn explain_prints_the_steps() {
    let out = run(&[
        "sns",
        "--jacobian",
        J,
        "--task",
        "5,0",
        "--bounds",
        "9,6,4,2",
        "--method",
        "basic",
        "--explain",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "Step 1: no joint saturated.",
        "u = u_N + (J W)⁺ (task − drift − J u_N) = (-8.3333, -4.1667, 0, 4.1667)",
        "joint 4 violates its upper bound 2",
        "saturate joint 4 at its upper bound 2",
        "(-9.7778, -3.4444, 1.4444, 2)",
        "saturate joint 1 at its lower bound -9",
        "all joints within their bounds: the task is executed with s = 1.",
        "Result: u = (-9, -5, 3, 2), s = 1, ‖u‖ = 10.9087.",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    let out = run(&[
        "sns",
        "--jacobian",
        J,
        "--task",
        "5,0",
        "--bounds",
        "9,6,4,2",
        "--explain",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("KKT multiplier of joint 1 (lower bound): 7"),
        "{text}"
    );
    assert!(
        text.contains("KKT multiplier of joint 4 (upper bound): 9"),
        "{text}"
    );
}

#[test]
fn negative_values_and_explicit_bounds() {
    // --task=-5,0 mirrors the seed: the solution flips sign.
    let v = json(&["sns", "--jacobian", J, "--task=-5,0", "--bounds", "9,6,4,2"]);
    assert_close(&numbers(&v["solution"]), &[9.0, 5.0, -3.0, -2.0], 1e-12);
    // The same with a separate argument and explicit lower/upper bounds.
    let v = json(&[
        "sns",
        "--jacobian",
        J,
        "--task",
        "-5,0",
        "--lower",
        "-9,-6,-4,-2",
        "--upper",
        "9,6,4,2",
    ]);
    assert_close(&numbers(&v["solution"]), &[9.0, 5.0, -3.0, -2.0], 1e-12);
    // Drift: J q̈ + drift = s ẍ.
    let v = json(&[
        "sns",
        "--jacobian",
        "[[1,1]]",
        "--task",
        "3",
        "--drift",
        "1",
        "--bounds",
        "0.5,0.5",
    ]);
    assert!((v["scale"].as_f64().unwrap() - 2.0 / 3.0).abs() < 1e-14);
}

fn failure(args: &[&str]) -> String {
    let out = run(args);
    assert!(!out.status.success(), "unexpected success for {args:?}");
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.stdout.is_empty());
    stderr
}

#[test]
fn bad_input_gives_a_clear_error() {
    let e = failure(&[
        "sns",
        "--jacobian",
        "[[1,2],[3]]",
        "--task",
        "1,1",
        "--bounds",
        "1,1",
    ]);
    assert!(e.contains("ragged"), "{e}");
    let e = failure(&["sns", "--jacobian", J, "--task", "5", "--bounds", "9,6,4,2"]);
    assert!(e.contains("--task: 1 values given, expected 2"), "{e}");
    let e = failure(&["sns", "--jacobian", J, "--task", "5,0", "--bounds", "9,6,4"]);
    assert!(e.contains("--bounds: 3 values given, expected 4"), "{e}");
    let e = failure(&[
        "sns",
        "--jacobian",
        J,
        "--task",
        "5,NaN",
        "--bounds",
        "9,6,4,2",
    ]);
    assert!(e.contains("NaN"), "{e}");
    let e = failure(&[
        "sns",
        "--jacobian",
        J,
        "--task",
        "5,0",
        "--lower",
        "0,0,5,0",
        "--upper",
        "1,1,1,1",
    ]);
    assert!(
        e.contains("joint 2: lower bound 5 is greater than upper bound 1"),
        "{e}"
    );
    let e = failure(&[
        "sns",
        "--jacobian",
        J,
        "--task",
        "5,0",
        "--bounds",
        "9,-6,4,2",
    ]);
    assert!(e.contains("negative"), "{e}");
    let e = failure(&[
        "sns",
        "--jacobian",
        "not json",
        "--task",
        "5,0",
        "--bounds",
        "9,6,4,2",
    ]);
    assert!(e.contains("--jacobian"), "{e}");
    let e = failure(&["sns", "--jacobian", J, "--task", "5,0"]);
    assert!(e.contains("--bounds"), "{e}");
    let e = failure(&[
        "sns",
        "--jacobian",
        "[[1,1],[1,0],[0,1]]",
        "--task",
        "1,1,1",
        "--bounds",
        "1,1",
    ]);
    assert!(e.contains("only 2 joints"), "{e}");
    // Infeasible: both joints bounded away from zero, J u ≥ 2 > s·1.
    let out = run(&[
        "sns",
        "--jacobian",
        "[[1,1]]",
        "--task",
        "1",
        "--lower",
        "1,1",
        "--upper",
        "2,2",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("infeasible")
    );
}
