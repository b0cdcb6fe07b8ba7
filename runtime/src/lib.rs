//! # robodyn (runtime)
//!
//! The runtime half of robodyn. Generated robot modules (written by `robodyn-codegen`, usually from
//! a `build.rs`) implement the traits of [`prelude`]; this crate also holds the numerical methods that
//! consume those models: SNS redundancy resolution ([`sns`]), reduced dynamics under geometric
//! constraints ([`constrained`]) and visual-servoing interaction matrices ([`visual`]).
//!
//! This crate never depends on the code generator: the contract between the two is the set of paths
//! (`::robodyn::...`) that generated code names.

pub mod constrained;
pub mod dispatch;
pub mod elastic;
pub mod floating;
pub mod identification;
pub mod math;
pub mod model;
pub mod prelude;
pub mod sns;
pub mod trajectory;
pub mod visual;

pub use nalgebra;

/// Includes the module generated for model `name` by `robodyn_codegen::Builder::compile`.
///
/// The generated file `$OUT_DIR/robodyn/<name>.rs` holds a single item, `pub mod <name> { ... }`;
/// this macro includes it, so `robodyn::include_model!("planar_2r_elastic");` at the top of a crate
/// defines the module `planar_2r_elastic`.
///
/// ```ignore
/// robodyn::include_model!("planar_2r_elastic");
/// let robot = planar_2r_elastic::Planar2rElastic::default();
/// ```
#[macro_export]
macro_rules! include_model {
    ($name:literal) => {
        include!(concat!(env!("OUT_DIR"), "/robodyn/", $name, ".rs"));
    };
    ($name:ident) => {
        include!(concat!(
            env!("OUT_DIR"),
            "/robodyn/",
            stringify!($name),
            ".rs"
        ));
    };
}
