//! # robodyn-codegen
//!
//! Reads a robot model file (a serial chain described in TOML, or a URDF), derives its dynamics
//! symbolically and emits specialized, documented Rust for the runtime crate `robodyn`.
//!
//! The pipeline, one module per stage:
//! 1. [`model`]: parse and validate model files into a typed [`model::Robot`].

pub mod model;
