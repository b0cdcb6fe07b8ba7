//! `robodyn show` on invalid model files through the built binary: exit status 1, no panic, and
//! on stderr exactly the report that the library renders (the `.stderr` files that
//! codegen/tests/invalid_models.rs checks) (a located report carries its own `error:`; other errors get the `error: ` prefix).

use std::path::PathBuf;
use std::process::Command;

/// The crate directory of robodyn-codegen: the invalid cases are named relative to it.
fn codegen_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../codegen")
}

fn check(case: &str) {
    let rel = format!("tests/invalid/{case}.toml");
    let expected =
        std::fs::read_to_string(codegen_dir().join(format!("tests/invalid/{case}.stderr")))
            .expect("expected report exists");
    let out = Command::new(env!("CARGO_BIN_EXE_robodyn"))
        .current_dir(codegen_dir())
        .args(["show", &rel])
        .output()
        .expect("run robodyn");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{case}: stderr was\n{stderr}");
    assert!(!stderr.contains("panicked"), "{case}: panicked\n{stderr}");
    assert!(out.stdout.is_empty(), "{case}: wrote to stdout");
    assert_eq!(stderr, expected.to_string(), "{case}");
}

#[test]
fn show_reports_a_syntax_error() {
    check("syntax_error");
}

#[test]
fn show_reports_an_expression_error_at_its_column() {
    check("undefined_parameter");
}

#[test]
fn show_reports_every_problem_of_a_file() {
    check("several_problems");
}

#[test]
fn show_reports_a_missing_file() {
    let out = Command::new(env!("CARGO_BIN_EXE_robodyn"))
        .args(["show", "no/such/model.toml"])
        .output()
        .expect("run robodyn");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr.starts_with("error: no/such/model.toml: cannot read model file:"),
        "{stderr}"
    );
}
