//! Rigid-body dynamics of the kinematic tree, `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ`: the joint-space
//! counterpart of the operational-space model (41), with the properties (43)-(45) the stability
//! analysis of Section III-B rests on.
//!
//! Pinocchio's Model/Data split: every algorithm reads `algorithm(model, data, q, …)`, writes its
//! results into the [`DynamicsData`] workspace (allocated once from the model) and allocates
//! nothing. One algorithm per file: [`crba`] (M), [`rnea`] / [`bias`] / [`gravity`] (τ, b, g),
//! [`forward_dynamics`] (q̈), [`coriolis_matrix`] (C with `Ṁ = C + Cᵀ`, (44)),
//! [`operational_space_inertia`] (Λ and its λ_m, λ_M, (43)).
//!
//! Frames: spatial quantities are computed in Σ_b coordinates at Σ_b's origin (see [`Motion`]);
//! the gravity vector is given in Σ_b (m/s²). Joint-space vectors are in model order.

mod coriolis;
mod crba;
mod data;
mod error;
mod forward_dynamics;
mod ltdl;
mod operational_space;
mod placements;
mod rnea;
mod spatial_vectors;

pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use data::DynamicsData;
pub use error::DynamicsError;
pub use forward_dynamics::{forward_dynamics, mass_matrix_and_bias};
pub use operational_space::{
    operational_space_inertia, OperationalSpaceInertia, DAMPING_RATIO, SINGULAR_RATIO,
};
pub use rnea::{bias, gravity, rnea};
pub use spatial_vectors::{Force, Motion, SpatialInertia};
