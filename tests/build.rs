//! Generates every model of `models/` (the shipped models) and of `tests/models/` (test-only
//! models) with the real build-script API, as a user crate would, then writes a small registry
//! that the tests use to drive every model generically: for each model an implementation of
//! `robodyn_tests::GeneratedModel` (the model file's path and a constructor from the symbolic
//! parameter values in file order) and the `for_each_model!` macro listing them all. It also
//! generates the reduced model of the seed's 4R with its last two joints held fixed, and of the
//! Panda with free fingers (a tree) with its left finger held fixed, and of solo12 (a floating
//! base) with its front-left leg held fixed.
//!
//! With `ROBODYN_BENCH_RANDOM_CHAINS=1` in the environment (set by `benches/pinocchio/run.sh`
//! when it times the random chains) it also generates the seeded random chains of 6, 12 and 24
//! generic revolute joints of `random_chain::BENCH` (`robodyn_tests::random_6_1`, ...) and sets the
//! cfg `robodyn_random_chains` for the `compare` bench. They stay out of the registry (no test
//! runs them), and without the variable they are not generated: the 24-joint chain alone is
//! 37 MB of source.
//!
//! The registry reads only the model files (`robodyn_codegen::model::load`: names and parameter
//! order), never the derivation.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Generation allocates and frees millions of small expression and syntax nodes: mimalloc does
/// that in a fraction of the system allocator's time (the README's Speed section).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

const DIRS: [&str; 2] = ["../models", "models"];

/// The seeded chains for the Pinocchio harness: `src/random_chain.rs`, compiled into this build
/// script too, so that the chain generated here is the URDF the harness gives Pinocchio.
#[path = "src/random_chain.rs"]
#[allow(dead_code)]
mod random_chain;

/// The environment variable that adds the chains of `random_chain::BENCH` to the generated models.
const RANDOM_ENV: &str = "ROBODYN_BENCH_RANDOM_CHAINS";

/// Variants of shipped models with other generator choices: (model file, its name, the
/// variant's name, the `[model]` keys added). The UR5 with the articulated-body forward
/// dynamics puts the formulation the generator does not pick by default through every generic
/// test, and beside the default one in the benches; the UR5 with composed forward-dynamics
/// derivatives does the same for the form that only very large models get by default.
const VARIANTS: [(&str, &str, &str, &str); 2] = [
    (
        "../models/ur5.toml",
        "ur5",
        "ur5_articulated",
        "forward_dynamics = \"articulated_body\"",
    ),
    (
        "../models/ur5.toml",
        "ur5",
        "ur5_composed",
        "forward_dynamics_derivatives = \"composed\"",
    ),
];

fn main() {
    let variants = match write_variants() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    println!("cargo::rustc-check-cfg=cfg(robodyn_random_chains)");
    println!("cargo::rerun-if-env-changed={RANDOM_ENV}");
    let random = match std::env::var_os(RANDOM_ENV) {
        Some(v) if !v.is_empty() && v != "0" => match write_random_chains() {
            Ok(paths) => {
                println!("cargo::rustc-cfg=robodyn_random_chains");
                paths
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        },
        _ => Vec::new(),
    };
    let mut builder = robodyn_codegen::Builder::new()
        .model_dir(DIRS[0])
        .model_dir(DIRS[1]);
    for v in variants.iter().chain(&random) {
        builder = builder.model(v);
    }
    builder
        .reduced_of("planar_4r", "planar_4r_fixed", &["q3", "q4"])
        .reduced_of(
            "panda_fingers",
            "panda_left_finger_locked",
            &["panda_finger_joint1"],
        )
        .reduced_of(
            "solo12",
            "solo12_leg_locked",
            &["fl_haa", "fl_hfe", "fl_kfe"],
        )
        .index("models.rs")
        .compile_or_exit();
    if let Err(e) = write_registry(&variants) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// Writes each of [`VARIANTS`] into `OUT_DIR/variants/` (only when its text changes, and with
/// its source's modification time, so that the generator's `rerun-if-changed` on it does not
/// loop).
fn write_variants() -> Result<Vec<PathBuf>, String> {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?;
    let out_dir = std::env::var("OUT_DIR").map_err(|e| e.to_string())?;
    let dir = Path::new(&out_dir).join("variants");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut out = Vec::new();
    for (file, name, variant, keys) in VARIANTS {
        let path = Path::new(&manifest).join(file);
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let old = format!("name = \"{name}\"\n");
        if !text.contains(&old) {
            return Err(format!("{}: no `{}` line", path.display(), old.trim()));
        }
        let text = text.replacen(&old, &format!("name = \"{variant}\"\n{keys}\n"), 1);
        let target = dir.join(format!("{variant}.toml"));
        write_dated(&target, &text, &path)?;
        out.push(target);
    }
    Ok(out)
}

/// Writes `text` to `target` when it differs from what is there, dated like `source` (the file
/// it is derived from): a file written during this run would look changed to the next build
/// (Cargo compares with the run's start) and the generator's `rerun-if-changed` on it would loop.
fn write_dated(target: &Path, text: &str, source: &Path) -> Result<(), String> {
    if std::fs::read_to_string(target).ok().as_deref() == Some(text) {
        return Ok(());
    }
    std::fs::write(target, text).map_err(|e| format!("{}: {e}", target.display()))?;
    let modified = std::fs::metadata(source)
        .and_then(|m| m.modified())
        .map_err(|e| format!("{}: {e}", source.display()))?;
    std::fs::File::options()
        .write(true)
        .open(target)
        .and_then(|f| f.set_modified(modified))
        .map_err(|e| format!("{}: {e}", target.display()))
}

/// Writes the model file of each chain of `random_chain::BENCH` into `OUT_DIR/random/`, dated like
/// `src/random_chain.rs` that draws them.
fn write_random_chains() -> Result<Vec<PathBuf>, String> {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?;
    let out_dir = std::env::var("OUT_DIR").map_err(|e| e.to_string())?;
    let source = Path::new(&manifest).join("src/random_chain.rs");
    let dir = Path::new(&out_dir).join("random");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut out = Vec::new();
    for (joints, seed) in random_chain::BENCH {
        let target = dir.join(format!("random_{joints}_{seed}.toml"));
        write_dated(&target, &random_chain::toml(joints, seed), &source)?;
        out.push(target);
    }
    Ok(out)
}

fn model_files() -> Result<Vec<PathBuf>, String> {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for d in DIRS {
        let dir = Path::new(&manifest).join(d);
        let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        found.sort();
        out.extend(found);
    }
    Ok(out)
}

fn write_registry(variants: &[PathBuf]) -> Result<(), String> {
    let out_dir = std::env::var("OUT_DIR").map_err(|e| e.to_string())?;
    let mut impls =
        String::from("// @generated by tests/build.rs: one GeneratedModel impl per model.\n");
    let mut list = String::new();
    let mut floating = String::new();
    for path in model_files()?.into_iter().chain(variants.iter().cloned()) {
        let robot = robodyn_codegen::model::load(&path).map_err(|e| e.to_string())?;
        let module = &robot.name;
        let ty = robodyn_codegen::emit::names::camel_case(module);
        if robot.is_floating() {
            // their own traits (NQ configuration entries, NV velocity coordinates)
            writeln!(
                floating,
                "            {module} => $crate::{module}::{ty} [{{ $crate::{module}::NQ }}, {{ $crate::{module}::NV }}],"
            )
            .map_err(|e| e.to_string())?;
            continue;
        }
        let canonical = path
            .canonicalize()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let fields: String = robot
            .symbols
            .iter()
            .enumerate()
            .map(|(i, s)| format!("{}: values[{i}], ", s.name))
            .collect();
        let n = robot.symbols.len();
        writeln!(
            impls,
            "impl crate::GeneratedModel<{{ crate::{module}::NQ }}, {{ crate::{module}::P }}, {{ crate::{module}::P_INERTIAL }}> for crate::{module}::{ty} {{
    const NAME: &'static str = {module:?};
    const MODEL_FILE: &'static str = {file:?};
    fn from_values(values: &[f64]) -> Self {{
        assert_eq!(values.len(), {n}, \"model `{module}` has {n} symbolic parameters\");
        Self::new(crate::{module}::Params {{ {fields}}})
    }}
}}",
            file = canonical.display().to_string(),
        )
        .map_err(|e| e.to_string())?;
        writeln!(
            list,
            "            {module} => $crate::{module}::{ty} [{{ $crate::{module}::NQ }}, {{ $crate::{module}::P }}, {{ $crate::{module}::P_INERTIAL }}],"
        )
        .map_err(|e| e.to_string())?;
    }
    let registry = format!(
        "{impls}
/// Calls `$callback! {{ name => Type [NQ, P, P_INERTIAL], ... }}` with every generated
/// fixed-base model.
#[macro_export]
macro_rules! for_each_model {{
    ($callback:ident) => {{
        $callback! {{
{list}        }}
    }};
}}

/// Calls `$callback! {{ name => Type [NQ, NV], ... }}` with every generated floating-base model.
#[macro_export]
macro_rules! for_each_floating_model {{
    ($callback:ident) => {{
        $callback! {{
{floating}        }}
    }};
}}
"
    );
    let target = Path::new(&out_dir).join("registry.rs");
    if std::fs::read_to_string(&target).is_ok_and(|old| old == registry) {
        return Ok(());
    }
    std::fs::write(&target, registry).map_err(|e| format!("{}: {e}", target.display()))
}
