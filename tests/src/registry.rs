//! The registry of generated models: [`GeneratedModel`] ties each generated type to its model
//! file and builds it from a vector of symbolic parameter values (model-file order), and
//! [`crate::for_each_model!`] instantiates a test for every model of the build. Both are written by
//! `tests/build.rs` from the model files.

use robodyn::model::{
    Dynamics, DynamicsDerivatives, InertialRegressor, KinematicsDerivatives, Regressor,
    TimeDerivatives,
};

/// A generated robot type, driven generically by the tests.
pub trait GeneratedModel<const N: usize, const P: usize, const PM: usize>:
    Dynamics<N>
    + DynamicsDerivatives<N>
    + KinematicsDerivatives<N>
    + TimeDerivatives<N>
    + Regressor<N, P>
    + InertialRegressor<N, PM>
    + Sized
{
    /// Model (module) name.
    const NAME: &'static str;
    /// Absolute path of the model file.
    const MODEL_FILE: &'static str;
    /// The robot with the given symbolic parameter values (in `PARAMETERS` order, which is the
    /// model file's order).
    fn from_values(values: &[f64]) -> Self;
}

include!(concat!(env!("OUT_DIR"), "/registry.rs"));
