//! The build-script API, in the style of `prost-build`: a [`Builder`] with chained options;
//! [`Builder::generate`] returns the generated sources without writing anything, and
//! [`Builder::compile`] writes `$OUT_DIR/robodyn/<model>.rs` (only when the content changed) and
//! prints `cargo:rerun-if-changed` for every model file. When the generator itself was compiled
//! unoptimized (Cargo builds build-dependencies at opt-level 0 unless the user's Cargo.toml sets a
//! `build-override`) and generation was slow, `compile` prints a `cargo:warning` with the two
//! profile lines that fix it ([`speed_hint`]).
//!
//! ```no_run
//! // in build.rs, inside `fn main()`:
//! robodyn_codegen::Builder::new()
//!     .model("models/planar_2r_elastic.toml")
//!     .compile_or_exit();
//! ```

use crate::derivation::{Derivation, DerivationError};
use crate::emit::module::{self, EmitOptions};
use crate::model::{self, ModelError, Robot};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The optimization level this crate was compiled with (`"0"`–`"3"`, `"s"`, `"z"`), recorded by
/// its build script from Cargo's `OPT_LEVEL`.
pub const OPT_LEVEL: &str = env!("ROBODYN_CODEGEN_OPT_LEVEL");

/// Generation slower than this with an unoptimized generator triggers [`speed_hint`]'s warning.
pub const SLOW_GENERATION: Duration = Duration::from_millis(500);

/// Errors of code generation.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A model file is invalid (the message lists every problem with file:line:column).
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The derivation failed.
    #[error("{0}")]
    Derivation(#[from] DerivationError),
    /// The emitted tokens did not parse (a bug in robodyn: please report it).
    #[error("internal error: generated code for `{model}` does not parse: {message}")]
    Emit {
        /// Model name.
        model: String,
        /// Parser message.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// `compile` needs an output directory.
    #[error("OUT_DIR is not set: call `compile` from a build script or set `Builder::out_dir`")]
    NoOutDir,
    /// A reduced model is invalid.
    #[error("{0}")]
    Reduction(#[from] crate::reduction::ReductionError),
    /// `reduced` names no model of this build.
    #[error("reduced model `{reduced}`: no model named `{model}` in this build")]
    UnknownModel {
        /// The reduced model.
        reduced: String,
        /// The model it refers to.
        model: String,
    },
    /// Two models share a name.
    #[error("two models are named `{0}`: model names must be unique within one build")]
    DuplicateModel(String),
}

/// One generated module.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Generated {
    /// Model name (module name).
    pub name: String,
    /// The model file it comes from, as given.
    pub path: String,
    /// The formatted Rust source (a single `pub mod <name> { ... }` item).
    pub source: String,
    /// Things the user should know (printed as `cargo:warning` by `compile`).
    pub warnings: Vec<String>,
}

/// Configures and runs code generation.
#[derive(Debug, Clone, Default)]
pub struct Builder {
    models: Vec<PathBuf>,
    urdfs: Vec<UrdfSpec>,
    dirs: Vec<PathBuf>,
    out_dir: Option<PathBuf>,
    index: Option<String>,
    emit: EmitOptions,
    reductions: Vec<ReductionSpec>,
}

#[derive(Debug, Clone)]
struct UrdfSpec {
    path: PathBuf,
    base: String,
    tip: String,
    locks: Vec<(String, f64)>,
    options: crate::model::urdf::ImportOptions,
}

#[derive(Debug, Clone)]
struct ReductionSpec {
    /// The model by name, or `None` for the last one added with `model` before the call.
    model: Option<String>,
    /// How many models `model` had added when `reduced` was called.
    after: usize,
    name: String,
    fixed: Vec<String>,
}

impl Builder {
    /// A builder with no models.
    pub fn new() -> Self {
        Self::default()
    }
    /// Adds a model file (TOML).
    pub fn model(mut self, path: impl AsRef<Path>) -> Self {
        self.models.push(path.as_ref().to_path_buf());
        self
    }
    /// Generates `f32` code instead of `f64`.
    pub fn scalar_f32(mut self) -> Self {
        self.emit.float32 = true;
        self
    }
    /// Generates `no_std` code (for microcontrollers): it uses only `nalgebra` (without default
    /// features, with `libm`) and `libm`; the runtime traits, `forward_dynamics` and `Pose` are
    /// left out (poses are `(Vector3, Matrix3)` tuples), and for a floating base `integrate`
    /// and `difference` too (`neutral` stays). Reduced models need the runtime.
    pub fn no_std(mut self) -> Self {
        self.emit.no_std = true;
        self
    }
    /// Adds the chain from link `base` to link `tip` of a URDF (fixed joints merged, the tip as
    /// frame `tool`, gravity −9.81 along base z), as `robodyn import` would convert it.
    pub fn model_urdf(self, path: impl AsRef<Path>, base: &str, tip: &str) -> Self {
        self.model_urdf_with(
            path,
            base,
            tip,
            &[],
            crate::model::urdf::ImportOptions::default(),
        )
    }
    /// [`Builder::model_urdf`] with locked joints (`("finger_joint1", 0.0)`) and import options
    /// (model name, symbolic inertia, gravity).
    pub fn model_urdf_with(
        mut self,
        path: impl AsRef<Path>,
        base: &str,
        tip: &str,
        locks: &[(&str, f64)],
        options: crate::model::urdf::ImportOptions,
    ) -> Self {
        self.urdfs.push(UrdfSpec {
            path: path.as_ref().to_path_buf(),
            base: base.into(),
            tip: tip.into(),
            locks: locks.iter().map(|(j, v)| (j.to_string(), *v)).collect(),
            options,
        });
        self
    }
    /// Adds every `*.toml` file of a directory (sorted by name).
    pub fn model_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.dirs.push(dir.as_ref().to_path_buf());
        self
    }
    /// Also generates the reduced model `name` of the model added last (with [`Builder::model`]),
    /// holding the coordinates `fixed` at values that become parameters (`h(q) = q_b − q_b,d`).
    pub fn reduced(mut self, name: &str, fixed: &[&str]) -> Self {
        self.reductions.push(ReductionSpec {
            model: None,
            after: self.models.len(),
            name: name.into(),
            fixed: fixed.iter().map(|s| s.to_string()).collect(),
        });
        self
    }
    /// Like [`Builder::reduced`] for the model named `model` (e.g. one found by `model_dir`).
    pub fn reduced_of(mut self, model: &str, name: &str, fixed: &[&str]) -> Self {
        self.reductions.push(ReductionSpec {
            model: Some(model.into()),
            after: 0,
            name: name.into(),
            fixed: fixed.iter().map(|s| s.to_string()).collect(),
        });
        self
    }
    /// Writes into `dir` instead of `$OUT_DIR/robodyn`.
    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }
    /// Also writes an index file `<name>` that includes every generated module, for
    /// `include!(concat!(env!("OUT_DIR"), "/robodyn/<name>"))`.
    pub fn index(mut self, name: impl Into<String>) -> Self {
        self.index = Some(name.into());
        self
    }

    fn model_paths(&self) -> Result<Vec<PathBuf>, Error> {
        let mut out = self.models.clone();
        for d in &self.dirs {
            let rd = std::fs::read_dir(d).map_err(|source| Error::Io {
                path: d.display().to_string(),
                source,
            })?;
            let mut found: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            found.sort();
            out.extend(found);
        }
        Ok(out)
    }

    /// Generates every model's source; reads model files, writes nothing.
    pub fn generate(&self) -> Result<Vec<Generated>, Error> {
        let mut out: Vec<Generated> = Vec::new();
        let mut derived: Vec<(Option<usize>, Derivation)> = Vec::new();
        let explicit = self.models.len();
        let mut robots: Vec<(Option<usize>, Robot)> = Vec::new();
        let mut floating: Vec<(Option<usize>, crate::floating::FloatingDerivation)> = Vec::new();
        for (k, p) in self.model_paths()?.iter().enumerate() {
            robots.push(((k < explicit).then_some(k), model::load(p)?));
        }
        for u in &self.urdfs {
            robots.push((None, load_urdf(u)?));
        }
        for (k, robot) in robots {
            if out.iter().any(|g| g.name == robot.name) {
                return Err(Error::DuplicateModel(robot.name));
            }
            if robot.is_floating() {
                let (generated, d) = generate_floating(&robot, &self.emit)?;
                out.push(generated);
                floating.push((k, d));
                continue;
            }
            let d = Derivation::new(&robot)?;
            let source = module::module(&d, &self.emit).map_err(|e| Error::Emit {
                model: robot.name.clone(),
                message: e.to_string(),
            })?;
            out.push(Generated {
                name: robot.name.clone(),
                path: robot.path.clone(),
                source,
                warnings: warnings(&d),
            });
            derived.push((k, d));
        }
        for r in &self.reductions {
            let pos = match (&r.model, r.after) {
                (Some(name), _) => derived.iter().position(|(_, d)| &d.robot.name == name),
                (None, after) => after
                    .checked_sub(1)
                    .and_then(|k| derived.iter().position(|(i, _)| *i == Some(k))),
            };
            let on_floating = match (&r.model, r.after) {
                (Some(name), _) => floating.iter().position(|(_, f)| &f.robot.name == name),
                (None, after) => after
                    .checked_sub(1)
                    .and_then(|k| floating.iter().position(|(i, _)| *i == Some(k))),
            };
            if out.iter().any(|g| g.name == r.name) {
                return Err(Error::DuplicateModel(r.name.clone()));
            }
            let fixed: Vec<&str> = r.fixed.iter().map(|s| s.as_str()).collect();
            let emitted = match (pos, on_floating) {
                (Some(pos), _) => {
                    let d = &mut derived[pos].1;
                    let red = crate::reduction::reduce(d, &r.name, &fixed)?;
                    (
                        crate::emit::reduced::module(d, &red, &self.emit),
                        &d.robot.path,
                    )
                }
                (None, Some(at)) => {
                    let d = &mut floating[at].1;
                    let red = crate::reduction::reduce_floating(d, &r.name, &fixed)?;
                    let source = crate::emit::reduced::module_floating(d, &red, &self.emit);
                    (source, &d.robot.path)
                }
                (None, None) => {
                    return Err(Error::UnknownModel {
                        reduced: r.name.clone(),
                        model: r
                            .model
                            .clone()
                            .unwrap_or_else(|| "(none added before `reduced`)".into()),
                    });
                }
            };
            let (source, path) = emitted;
            out.push(Generated {
                name: r.name.clone(),
                path: path.clone(),
                source: source.map_err(|e| Error::Emit {
                    model: r.name.clone(),
                    message: e.to_string(),
                })?,
                warnings: Vec::new(),
            });
        }
        Ok(out)
    }

    /// Generates and writes every model into the output directory; prints
    /// `cargo:rerun-if-changed` lines for the model files and directories.
    pub fn compile(&self) -> Result<(), Error> {
        let dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => {
                PathBuf::from(std::env::var_os("OUT_DIR").ok_or(Error::NoOutDir)?).join("robodyn")
            }
        };
        std::fs::create_dir_all(&dir).map_err(|source| Error::Io {
            path: dir.display().to_string(),
            source,
        })?;
        for d in &self.dirs {
            println!("cargo:rerun-if-changed={}", d.display());
        }
        for p in self.model_paths()? {
            println!("cargo:rerun-if-changed={}", p.display());
        }
        for u in &self.urdfs {
            println!("cargo:rerun-if-changed={}", u.path.display());
        }
        let start = Instant::now();
        let generated = self.generate()?;
        for line in speed_hint(OPT_LEVEL, start.elapsed()) {
            println!("cargo:warning={line}");
        }
        for g in &generated {
            for w in &g.warnings {
                println!("cargo:warning={w}");
            }
            write_if_changed(&dir.join(format!("{}.rs", g.name)), &g.source)?;
        }
        if let Some(index) = &self.index {
            let mut s =
                String::from("// @generated by robodyn-codegen: every model of this build.\n");
            for g in &generated {
                s.push_str(&format!(
                    "include!(concat!(env!(\"OUT_DIR\"), \"/robodyn/{}.rs\"));\n",
                    g.name
                ));
            }
            write_if_changed(&dir.join(index), &s)?;
        }
        Ok(())
    }

    /// [`Builder::compile`], printing the error and exiting with status 1 instead of returning
    /// it (a readable message from build.rs, no panic backtrace).
    pub fn compile_or_exit(&self) {
        if let Err(e) = self.compile() {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}

/// The warning lines for a generation that took `elapsed` with a generator compiled at
/// `opt_level`: empty unless the generator ran unoptimized (opt-level 0) and slower than
/// [`SLOW_GENERATION`]; else a sentence and the exact Cargo.toml lines that fix it.
pub fn speed_hint(opt_level: &str, elapsed: Duration) -> Vec<String> {
    if opt_level != "0" || elapsed <= SLOW_GENERATION {
        return Vec::new();
    }
    let mut out = vec![format!(
        "robodyn-codegen runs unoptimized in this build script (opt-level 0): generation took {:.1} s, several times longer than optimized; add these lines to your Cargo.toml:",
        elapsed.as_secs_f64()
    )];
    for profile in ["dev", "release"] {
        out.push(format!("[profile.{profile}.build-override]"));
        out.push("opt-level = 3".into());
    }
    out
}

/// Imports a URDF chain into a resolved robot (through the same TOML the CLI writes).
fn load_urdf(u: &UrdfSpec) -> Result<Robot, Error> {
    use crate::model::urdf;
    let label = u.path.display().to_string();
    let file = urdf::import(
        urdf::UrdfSource::Path(&u.path),
        &u.base,
        &u.tip,
        &u.locks,
        &u.options,
    )
    .map_err(|e| ModelError::Urdf {
        path: label.clone(),
        message: e.to_string(),
    })?;
    let text = toml::to_string(&file).map_err(|e| ModelError::Urdf {
        path: label.clone(),
        message: e.to_string(),
    })?;
    let stem = u
        .path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("robot")
        .to_lowercase()
        .replace(['-', ' ', '.'], "_");
    Ok(model::parse_str(&text, &label, &stem)?)
}

/// Generates the module source for a resolved robot (pure).
pub fn generate_robot(robot: &Robot, opts: &EmitOptions) -> Result<String, Error> {
    if robot.is_floating() {
        return generate_floating(robot, opts).map(|(g, _)| g.source);
    }
    let d = Derivation::new(robot)?;
    module::module(&d, opts).map_err(|e| Error::Emit {
        model: robot.name.clone(),
        message: e.to_string(),
    })
}

/// Warnings about a derivation that a user should see (nearly dependent parameters).
pub fn warnings(d: &Derivation) -> Vec<String> {
    warnings_of(&d.robot, &d.grouped.names, &d.inertial, &d.dynamic)
}

/// The warnings of a floating-base derivation (as [`warnings`]).
pub fn floating_warnings(d: &crate::floating::FloatingDerivation) -> Vec<String> {
    warnings_of(&d.robot, &d.grouped.names, &d.inertial, &d.dynamic)
}

/// The module of floating-base `robot` ([`crate::floating`], [`crate::emit::floating`]).
fn generate_floating(
    robot: &Robot,
    opts: &EmitOptions,
) -> Result<(Generated, crate::floating::FloatingDerivation), Error> {
    let d = crate::floating::FloatingDerivation::new(robot)?;
    let source = crate::emit::floating::module(&d, opts, &mut |_| {}).map_err(|e| Error::Emit {
        model: robot.name.clone(),
        message: e.to_string(),
    })?;
    let generated = Generated {
        name: robot.name.clone(),
        path: robot.path.clone(),
        source,
        warnings: floating_warnings(&d),
    };
    Ok((generated, d))
}

fn warnings_of(
    robot: &Robot,
    grouped: &[String],
    inertial: &crate::derivation::CoefficientSet,
    dynamic: &crate::derivation::CoefficientSet,
) -> Vec<String> {
    let mut out = Vec::new();
    let name = &robot.name;
    for n in crate::model::angles::near_special(robot) {
        out.push(format!(
            "model `{name}`: {}: honoured as written (nothing folds, the generated code is slower); set `snap_angles = true` in [model] (or import with `robodyn import --snap-angles`) to use the exact value",
            n.describe()
        ));
    }
    for n in &robot.snapped {
        out.push(format!(
            "model `{name}`: {}: snapped to {} (snap_angles = true)",
            n.describe(),
            n.exact_text()
        ));
    }
    for (label, set) in [("inertial", inertial), ("dynamic", dynamic)] {
        for &(k, res) in &set.basis.near {
            out.push(format!(
                "model `{name}`: {label} coefficient `{}` is nearly dependent on the others (relative residual {res:.1e}); the model probably rounds an angle (1.5708 for pi/2): it is kept so that the model stays exact",
                grouped[k]
            ));
        }
    }
    out
}

/// Generates the module source for model text (pure: no file access). `path` labels messages
/// and the header; `default_name` is used when the model has no `[model] name`.
pub fn generate_str(text: &str, path: &str, default_name: &str) -> Result<String, Error> {
    let robot = model::parse_str(text, path, default_name)?;
    generate_robot(&robot, &EmitOptions::default())
}

fn write_if_changed(path: &Path, content: &str) -> Result<(), Error> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == content) {
        return Ok(());
    }
    std::fs::write(path, content).map_err(|source| Error::Io {
        path: path.display().to_string(),
        source,
    })
}
