//! Rust emission: expressions to straight-line code ([`code`]), identifiers ([`names`]) and the
//! whole generated module ([`module`]; [`floating`] for a floating base), each function in a portable and an AVX2+FMA copy chosen at
//! run time (`multiversion`).

pub mod code;
mod derivatives;
pub mod floating;
mod floating_elastic;
mod jets;
pub mod module;
mod multiversion;
pub mod names;
mod pieces;
pub mod prefetch;
pub mod reduced;
pub mod splice;
pub mod stats;
pub mod straight_line;
