//! An independent numeric oracle for the generated dynamics: a multibody tree (links and rotors,
//! each joint carried by its `parent`'s link) built from the numbers of a model file, with the
//! inertia matrix from the kinetic energy, generalized forces by projected Newton–Euler, potential
//! energy, joint forces, the standard-parameter regressor and the kinematics of the named frames,
//! plus its self-checks ([`checks`]). It reads model files with `robodyn_codegen::model::load`
//! (or text with `parse_str`) and evaluates their scalars; it never calls the code generator's
//! derivation or expression engine.

pub mod checks;
pub mod dynamics;
pub mod kinematics;
pub mod multibody;
pub mod pose;
pub mod standard;

pub use dynamics::Oracle;
pub use standard::{Column, ColumnKind};

use robodyn_codegen::model::Robot;

/// Loads a model file (panics with the loader's message: test helper).
pub fn load_robot(path: &str) -> Robot {
    match robodyn_codegen::model::load(std::path::Path::new(path)) {
        Ok(r) => r,
        Err(e) => panic!("cannot load model {path}: {e}"),
    }
}
