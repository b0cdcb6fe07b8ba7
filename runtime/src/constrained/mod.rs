//! Dynamics of robots under holonomic (geometric) constraints, from matrices the caller evaluates.
//!
//! The model is
//!
//! ```text
//! M(q) q̈ + n(q, q̇) = τ + Aᵀ(q) λ,      h(q) = 0,   A(q) = ∂h/∂q   (k×n, full row rank)
//! ```
//!
//! with `λ` the k Lagrange multipliers (the constraint generalized force is `Aᵀ λ`). Differentiating
//! `h` twice gives the acceleration-level constraint `A q̈ + Ȧ q̇ = 0`. Callers evaluate `M`, `n`,
//! `A` and `Ȧq̇` at the current state (for instance from generated robot code) and wrap them in
//! [`ConstrainedTerms`]; this module never differentiates anything itself.
//!
//! Three ways to solve or use the model:
//! - [`kkt_solve`]: the saddle-point system `[[M, −Aᵀ], [A, 0]] [q̈; λ] = [τ − n; −Ȧq̇]`;
//! - [`ReducedModel`]: pseudo-velocities `v = D q̇` for a bordering `D` ([`Bordering`]), the
//!   reduced model `FᵀMF v̇ = Fᵀ(τ − n − M Ḟ v)`, the multipliers `λ = Eᵀ(M(F v̇ + Ḟ v) + n − τ)`
//!   and the control law `τ = M(F v̇_d + Ḟ v) + n − Aᵀ λ_d`;
//! - [`PartitionedModel`]: the special case `h(q) = q_b − q_b,d` of a coordinate partition
//!   ([`CoordinatePartition`]), `M_aa q̈_a + n_a = τ_a`, `λ = M_abᵀ q̈_a + n_b − τ_b`.
//!
//! Static-size callers (`SMatrix`, e.g. generated models) have [`kkt_solve_static`].
//!
//! Every entry point checks shapes, finiteness, symmetry and positive definiteness of `M`
//! ([`SYMMETRY_TOLERANCE`]) and the rank of `A` ([`RANK_TOLERANCE`]), and reports failures as a
//! [`ConstraintError`] naming the offending input.

mod bordering;
mod error;
mod kkt;
mod partition;
mod reduced;
mod static_kkt;
mod terms;

pub use bordering::Bordering;
pub use error::ConstraintError;
pub use kkt::{ConstrainedMotion, kkt_solve};
pub use partition::{CoordinatePartition, PartitionedModel, PartitionedMotion};
pub use reduced::{ReducedModel, ReducedMotion};
pub use static_kkt::{STATIC_CONDITION_LIMIT, kkt_solve_static};
pub use terms::{ConstrainedTerms, RANK_TOLERANCE, SYMMETRY_TOLERANCE};
