//! Everything a user of generated robot code needs in scope: `use robodyn::prelude::*;`.

pub use crate::model::{
    Dynamics, DynamicsError, InertialRegressor, Kinematics, MassMatrix, Pose, Regressor,
};
pub use nalgebra::{DMatrix, DVector, SMatrix, SVector};
