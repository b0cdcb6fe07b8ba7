//! Records the optimization level this crate is compiled with, so that the `Builder` can tell a
//! user whose build script runs the generator unoptimized how to fix it (see `builder.rs`).
fn main() {
    // Cargo gives every build script the opt-level of the unit being built: for a
    // build-dependency that is the `build-override` profile (0 unless the user sets it).
    let level = std::env::var("OPT_LEVEL").unwrap_or_else(|_| "unknown".into());
    println!("cargo:rustc-env=ROBODYN_CODEGEN_OPT_LEVEL={level}");
    println!("cargo:rerun-if-changed=build.rs");
}
