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
    // a reduced model of a floating base needs the runtime crate, as a fixed base's does
    let err = robodyn_codegen::Builder::new()
        .model(models().join("solo12.toml"))
        .reduced_of("solo12", "solo12_locked", &["fl_haa"])
        .no_std()
        .generate()
        .expect_err("reduced models need the runtime");
    assert!(err.to_string().contains("no_std"), "{err}");
}

/// no_std code of a floating-base model names neither the runtime crate nor `std`, and keeps
/// the plain functions (its numbers are checked in `tests/embedded`).
#[test]
fn floating_base_no_std_code_needs_no_runtime() {
    let out = robodyn_codegen::Builder::new()
        .model(models().join("solo12.toml"))
        .no_std()
        .scalar_f32()
        .generate()
        .expect("no_std floating base");
    let src = &out[0].source;
    assert!(
        !src.contains("robodyn::") && !src.contains("std::"),
        "runtime or std named"
    );
    for f in [
        "pub fn mass_matrix(",
        "pub fn inverse_dynamics(",
        "pub fn centroidal_map(",
        "pub fn inverse_dynamics_derivatives(",
        "pub fn neutral(",
        "-> (::nalgebra::Vector3<f32>, ::nalgebra::Matrix3<f32>)",
    ] {
        assert!(src.contains(f), "no `{f}`");
    }
    assert!(!src.contains("pub fn integrate(") && !src.contains("pub fn forward_dynamics("));
}
