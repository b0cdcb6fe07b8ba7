//! The builder's output is reproducible: generating twice gives byte-identical sources, no
//! absolute path or timestamp reaches them, `compile` does not rewrite unchanged files (so cargo
//! sees nothing new and does not rebuild), and it reports only the model files for
//! `rerun-if-changed` (never anything under OUT_DIR, which would make every build dirty).

use std::path::PathBuf;

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models")
}

#[test]
fn generation_is_deterministic_and_path_free() {
    let b = robodyn_codegen::Builder::new()
        .model("../models/planar_2r_elastic.toml")
        .model("../models/panda.toml")
        .model("../models/solo12.toml");
    let here = std::env::current_dir().expect("cwd");
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("cd");
    let first = b.generate().expect("generates");
    let second = b.generate().expect("generates");
    std::env::set_current_dir(here).expect("cd back");
    assert_eq!(first, second);
    for g in &first {
        assert!(
            g.source.contains("from ../models/"),
            "header names the relative model path"
        );
        for forbidden in [
            "/work/",
            "/home/",
            "/tmp/",
            "/root/",
            env!("CARGO_MANIFEST_DIR"),
        ] {
            assert!(
                !g.source.contains(forbidden),
                "{}: contains {forbidden}",
                g.name
            );
        }
        // rustfmt-style formatting by prettyplease: no line longer than a formatted file allows
        assert!(
            g.source.lines().all(|l| l.len() < 200),
            "{}: unformatted long line",
            g.name
        );
    }
}

#[test]
fn compile_writes_only_changed_files() {
    let dir = std::env::temp_dir().join(format!("robodyn-builder-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let b = robodyn_codegen::Builder::new()
        .model(models().join("planar_4r.toml"))
        .out_dir(&dir)
        .index("all.rs");
    b.compile().expect("compiles");
    let file = dir.join("planar_4r.rs");
    let t1 = std::fs::metadata(&file)
        .and_then(|m| m.modified())
        .expect("mtime");
    let content = std::fs::read_to_string(&file).expect("read");
    std::thread::sleep(std::time::Duration::from_millis(20));
    b.compile().expect("compiles again");
    let t2 = std::fs::metadata(&file)
        .and_then(|m| m.modified())
        .expect("mtime");
    assert_eq!(t1, t2, "unchanged output must not be rewritten");
    assert_eq!(std::fs::read_to_string(&file).expect("read"), content);
    let index = std::fs::read_to_string(dir.join("all.rs")).expect("index");
    assert!(index.contains("/robodyn/planar_4r.rs"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_out_dir_is_an_error_not_a_panic() {
    // SAFETY of the test: OUT_DIR is not set for integration tests of this crate.
    if std::env::var_os("OUT_DIR").is_none() {
        let err = robodyn_codegen::Builder::new()
            .model(models().join("planar_4r.toml"))
            .compile()
            .expect_err("no OUT_DIR");
        assert!(err.to_string().contains("OUT_DIR"), "{err}");
    }
}

#[test]
fn floating_base_limits_are_errors_naming_the_model() {
    // a reduction of a floating-base model naming a coordinate it does not have
    let err = robodyn_codegen::Builder::new()
        .model(models().join("solo12.toml"))
        .reduced_of("solo12", "solo12_locked", &["fl_hip"])
        .generate()
        .expect_err("unknown coordinate");
    let msg = err.to_string();
    assert!(
        msg.contains("solo12_locked") && msg.contains("`fl_hip`") && msg.contains("fl_haa"),
        "{msg}"
    );
    // no_std code of a floating-base model
    let err = robodyn_codegen::Builder::new()
        .model(models().join("solo12.toml"))
        .no_std()
        .generate()
        .expect_err("not supported");
    let msg = err.to_string();
    assert!(msg.contains("`solo12`") && msg.contains("no_std"), "{msg}");
}
