//! Generated code for every model of `models/` and `tests/models/`, included exactly as a user
//! would, plus what the tests need to check it independently: an oracle (numeric multibody
//! dynamics written from the physical conventions, reading only the numbers of a model file), a
//! registry that drives every generated model generically, seeded sampling of parameters and
//! states, numerical rank, and tolerance checks.

#[allow(missing_docs)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/robodyn/models.rs"));
}
pub use generated::*;

pub mod compare;
pub mod finite_difference;
pub mod known;
pub mod oracle;
pub mod random_chain;
pub mod rank;
pub mod registry;
pub mod sampling;

pub use registry::GeneratedModel;

/// The README's quickstart, compiled and run as a doctest against this crate's generated code.
#[doc = include_str!("../../README.md")]
pub mod readme {}

/// One `#[test]` per generated floating-base model, each calling the test file's own
/// `check::<Type, NQ, NV>(name)`: `robodyn_tests::for_each_floating_model!(floating_model_tests);`
/// after `use robodyn_tests::floating_model_tests;`.
#[macro_export]
macro_rules! floating_model_tests {
    ($($name:ident => $ty:ty [$nq:expr, $nv:expr]),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                check::<$ty, $nq, $nv>(stringify!($name));
            }
        )*
    };
}
