//! The symbolic engine: a hash-consed expression DAG with exact constant folding
//! ([`arena`], [`number`], [`rules`]), differentiation and substitution ([`transform`]),
//! polynomial expansion for readable closed forms ([`poly`]), numerical evaluation ([`eval`]) and
//! printing as text or LaTeX ([`print`]).

pub mod arena;
pub mod eval;
pub mod number;
pub mod poly;
pub mod print;
pub mod rules;
pub mod transform;

pub use arena::{Arena, Id, Node, Var};
pub use number::Number;
