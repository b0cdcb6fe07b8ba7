//! Generated code for every model in `models/`, included exactly as a user would, plus small
//! numerical helpers shared by the tests.
#![allow(missing_docs)]

include!(concat!(env!("OUT_DIR"), "/robodyn/models.rs"));

/// The README's quickstart, compiled and run as a doctest against this crate's generated code.
#[doc = include_str!("../../README.md")]
pub mod readme {}
