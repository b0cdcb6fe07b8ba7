//! Rust emission: expressions to straight-line code ([`code`]), identifiers ([`names`]) and the
//! whole generated module ([`module`]).

pub mod code;
pub mod module;
pub mod names;
pub mod reduced;
pub mod stats;
pub mod straight_line;
