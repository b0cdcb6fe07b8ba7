//! # robodyn-codegen
//!
//! Reads a robot model file (a serial chain described in TOML, or a URDF), derives its dynamics
//! symbolically and emits specialized, documented Rust for the runtime crate `robodyn`.
//!
//! The pipeline, one module per stage:
//! 1. [`model`]: parse and validate model files into a typed [`model::Robot`].
//! 2. [`expr`]: the hash-consed symbolic engine.
//! 3. [`mechanics`]: the chain in body frames, inertia matrix and inverse dynamics, symbolically.
//! 4. [`regressor`]: grouped and base (minimal) dynamic parameters.
//! 5. [`derivation`]: every output of one model, in one pass.
//! 6. [`emit`]: formatted, documented Rust.
//! 7. [`builder`]: the build-script API.
//!
//! [`progress`] names the stages for front ends that show progress.
// Symbolic matrices are indexed by coordinate numbers throughout: index loops read like the math.
#![allow(clippy::needless_range_loop)]

pub mod builder;
pub mod derivation;
pub mod derivatives;
pub mod emit;
pub mod expr;
pub mod factor;
pub mod floating;
pub mod jets;
pub mod mechanics;
pub mod model;
pub mod numeric;
mod parallel;
pub mod progress;
pub mod reduction;
pub mod regressor;

pub use builder::{Builder, Error, Generated, generate_str};
