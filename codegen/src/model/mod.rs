//! Model files: the raw schema ([`file`]), diagnostics, scalar expressions, and the typed,
//! validated [`Robot`] they resolve to ([`resolve`]).

pub mod angles;
pub mod diagnostics;
pub mod file;
pub mod resolve;
pub mod robot;
pub mod scalar;
pub mod urdf;

pub use diagnostics::ModelError;
pub use resolve::{load, parse_str};
pub use robot::{Base, Frame, Geometry, Joint, JointKind, Link, Motor, Robot, Symbol};
pub use scalar::Scalar;
