//! The `Builder`'s advice for slow unoptimized generation: silent when the generator is optimized
//! or quick, else the two `build-override` lines, and the README's quickstart carries the same
//! lines (so following the README is enough).

use robodyn_codegen::builder::{OPT_LEVEL, SLOW_GENERATION, speed_hint};
use std::time::Duration;

const FIX: [&str; 4] = [
    "[profile.dev.build-override]",
    "opt-level = 3",
    "[profile.release.build-override]",
    "opt-level = 3",
];

#[test]
fn slow_unoptimized_generation_gets_the_profile_lines() {
    let lines = speed_hint("0", Duration::from_millis(2300));
    assert_eq!(lines.len(), 5, "{lines:?}");
    assert!(lines[0].contains("opt-level 0"), "{}", lines[0]);
    assert!(lines[0].contains("2.3 s"), "{}", lines[0]);
    assert_eq!(lines[1..], FIX);
}

#[test]
fn optimized_or_quick_generation_is_silent() {
    for level in ["1", "2", "3", "s", "z"] {
        assert!(
            speed_hint(level, Duration::from_secs(10)).is_empty(),
            "{level}"
        );
    }
    assert!(speed_hint("0", SLOW_GENERATION).is_empty());
    assert!(speed_hint("0", Duration::from_millis(100)).is_empty());
    assert!(!speed_hint("0", SLOW_GENERATION + Duration::from_millis(1)).is_empty());
}

#[test]
fn the_build_script_records_cargos_opt_level() {
    assert!(
        ["0", "1", "2", "3", "s", "z"].contains(&OPT_LEVEL),
        "OPT_LEVEL = {OPT_LEVEL:?}"
    );
}

#[test]
fn the_readme_quickstart_carries_the_fix() {
    let readme = include_str!("../../README.md");
    let start = readme.find("## Quickstart").expect("a quickstart section");
    let end = start
        + readme[start..]
            .find("`build.rs`")
            .expect("build.rs after Cargo.toml");
    let cargo_toml: Vec<&str> = readme[start..end].lines().map(str::trim).collect();
    let at = cargo_toml
        .iter()
        .position(|l| *l == FIX[0])
        .expect("the dev build-override line in the quickstart's Cargo.toml");
    assert_eq!(cargo_toml[at..at + 4], FIX);
}
