//! Model files: the raw schema ([`file`]) and the typed, validated robot it resolves to.

pub mod file;
pub mod urdf;
