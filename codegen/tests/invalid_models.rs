//! Bad model files under test: every `tests/invalid/*.toml` must fail to load, and the rendered
//! report (`file:line:column: error: …`, source line, caret, help) must equal the neighbouring
//! `.stderr` file byte for byte. The expected files are written by hand and reviewed; after an
//! intended change of wording, `ROBODYN_BLESS=1 cargo test -p robodyn-codegen --test
//! invalid_models` rewrites them (review the diff before committing).
//!
//! Each case is loaded with [`robodyn_codegen::model::load`] from the path
//! `tests/invalid/<name>.toml` relative to the crate directory (the working directory of
//! integration tests), so the reports name the file the way a user would type it.

use std::path::{Path, PathBuf};

use robodyn_codegen::model;

/// The cases, sorted by file name.
fn cases() -> Vec<PathBuf> {
    let dir = Path::new("tests/invalid");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("tests/invalid exists")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| dir.join(p.file_name().expect("file name")))
        .collect();
    v.sort();
    v
}

/// What loading `path` reports: the rendered error, or a description of the unexpected outcome.
fn outcome(path: &Path) -> String {
    let loaded = std::panic::catch_unwind(|| model::load(path));
    match loaded {
        Err(_) => "PANIC while loading the model\n".to_string(),
        Ok(Ok(_)) => "the model loaded without error\n".to_string(),
        Ok(Err(e)) => format!("{e}\n"),
    }
}

#[test]
fn every_invalid_model_is_reported_as_expected() {
    let bless = std::env::var("ROBODYN_BLESS").is_ok_and(|v| v == "1");
    let cases = cases();
    assert!(
        cases.len() >= 30,
        "expected the full set of invalid cases, found {}",
        cases.len()
    );
    let mut failures = Vec::new();
    for path in &cases {
        let got = outcome(path);
        let expected_path = path.with_extension("stderr");
        if bless {
            std::fs::write(&expected_path, &got).expect("write expected file");
            continue;
        }
        match std::fs::read_to_string(&expected_path) {
            Ok(expected) if expected == got => {}
            Ok(expected) => failures.push(format!(
                "{}: report differs\n--- expected\n{expected}--- got\n{got}",
                path.display()
            )),
            Err(_) => failures.push(format!(
                "{}: no {} (run with ROBODYN_BLESS=1 to create it)\n--- got\n{got}",
                path.display(),
                expected_path.display()
            )),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn no_expected_file_without_a_case() {
    let dir = Path::new("tests/invalid");
    for e in std::fs::read_dir(dir).expect("tests/invalid exists") {
        let p = e.expect("directory entry").path();
        if p.extension().is_some_and(|x| x == "stderr") {
            assert!(
                p.with_extension("toml").exists(),
                "{} has no matching .toml case",
                p.display()
            );
        }
    }
}

#[test]
fn reports_never_panic_and_never_mention_internal_types() {
    // A report is for people: it must not leak Rust type names or serde internals.
    for path in cases() {
        let got = outcome(&path);
        assert!(!got.starts_with("PANIC"), "{}: panicked", path.display());
        assert!(
            got.starts_with(&format!("{}:", path.display())),
            "{}: report does not start with the file name:\n{got}",
            path.display()
        );
        for leak in ["Spanned", "SScalar", "untagged", "ParamSpec", "Scalar::"] {
            assert!(
                !got.contains(leak),
                "{}: report mentions `{leak}`:\n{got}",
                path.display()
            );
        }
    }
}

/// Deterministic small mutations of valid models (a character deleted, replaced or inserted)
/// must give a model or a report, never a panic.
#[test]
fn mutated_models_never_panic() {
    let sources = [
        "../docs/example-arm.toml",
        "../models/planar_2r_elastic.toml",
        "../models/planar_4r.toml",
    ];
    let alphabet: Vec<char> = "\"'=[]{},.-+*/^()#\n 0123456789eEpiaxlmqnf_\\×"
        .chars()
        .collect();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = |n: usize| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 33) as usize) % n
    };
    let mut reports = 0;
    for src in sources {
        let text = std::fs::read_to_string(src).expect("model file");
        let chars: Vec<char> = text.chars().collect();
        for _ in 0..700 {
            let mut c = chars.clone();
            let at = next(c.len());
            match next(3) {
                0 => {
                    c.remove(at);
                }
                1 => c[at] = alphabet[next(alphabet.len())],
                _ => c.insert(at, alphabet[next(alphabet.len())]),
            }
            let mutated: String = c.into_iter().collect();
            let result = std::panic::catch_unwind(|| {
                model::parse_str(&mutated, "mutated.toml", "mutated").map_err(|e| e.to_string())
            });
            match result {
                Err(_) => panic!("panic on this input:\n{mutated}"),
                Ok(Err(report)) => {
                    assert!(report.starts_with("mutated.toml:"), "{report}");
                    reports += 1;
                }
                Ok(Ok(_)) => {}
            }
        }
    }
    assert!(reports > 100, "only {reports} mutations were rejected");
}
