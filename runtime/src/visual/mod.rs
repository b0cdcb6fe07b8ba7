//! Image-based visual servoing (IBVS) for point features: interaction matrices and the IBVS law.
//!
//! # Conventions
//!
//! - **Camera frame.** The optical axis is `Z` (pointing out of the lens, towards the scene); `X`
//!   and `Y` span the image plane. A point `P = (X, Y, Z)` expressed in the camera frame is in front
//!   of the camera when its depth `Z > 0`.
//! - **Image coordinates.** *Normalized* coordinates are `x = X/Z`, `y = Y/Z`. *Pixel* coordinates of
//!   a camera with focal length `λ` (in pixels, square pixels, no skew) are `u = λ X/Z`, `v = λ Y/Z`,
//!   measured from the principal point (the image centre), with `u` along `X` and `v` along `Y`.
//!   Normalized coordinates are the pixel coordinates of a camera with `λ = 1`
//!   ([`ImagePlane::Normalized`]).
//! - **Camera twist.** The 6-vector `ξ = (V, Ω) = (vx, vy, vz, ωx, ωy, ωz)`: the linear velocity
//!   `V` of the camera origin **first**, then the angular velocity `Ω`, both expressed in the camera
//!   frame. (Some toolboxes order the twist `(Ω, V)`; this module never does.)
//! - **Static point.** The observed point is fixed in the world, so in the moving camera frame it
//!   moves as `Ṗ = −V − Ω × P`.
//!
//! Under these conventions a feature `s = (u, v)` obeys `ṡ = J(u, v, Z) ξ`, where `J` is the 2×6
//! interaction matrix (image Jacobian) of [`pixel_interaction_matrix`]. Several points give the
//! stacked 2n×6 matrix ([`stacked_interaction_matrix`]) and their image centroid has the mean of the
//! individual matrices ([`centroid_interaction_matrix`]). [`IbvsLaw`] turns a feature error into a
//! camera twist `ξ = −k Ĵ⁺ (s − s*)`.

mod centroid;
mod error;
mod ibvs;
mod point_feature;

pub use centroid::{centroid_interaction_matrix, stacked_interaction_matrix};
pub use error::VisualError;
pub use ibvs::{DEFAULT_RANK_TOLERANCE, IbvsCommand, IbvsLaw, InteractionEstimate};
pub use point_feature::{
    ImagePlane, ImagePoint, InteractionMatrix, Twist, normalized_interaction_matrix,
    pixel_interaction_matrix, point_interaction_matrix,
};
