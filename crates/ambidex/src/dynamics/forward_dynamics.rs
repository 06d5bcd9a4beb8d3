//! Forward dynamics: the joint accelerations of `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ`.

use nalgebra::{DVector, Vector3};

use super::crba::mass_matrix_stage;
use super::ltdl;
use super::rnea::bias;
use super::{DynamicsData, DynamicsError};
use crate::model::Model;

/// M(q) (CRBA) into `data.mass_matrix` and b(q, q̇) = C(q, q̇) q̇ + g(q) (RNEA with q̈ = 0) into
/// `data.bias`, on one pass of the placements: what [`forward_dynamics`] needs before it
/// factorizes M, for a caller with its own factorization (the simulator's). Allocates nothing.
pub fn mass_matrix_and_bias(
    model: &Model,
    data: &mut DynamicsData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<(), DynamicsError> {
    bias(model, data, q, v, gravity)?;
    mass_matrix_stage(model, data);
    Ok(())
}

/// `q̈ = M(q)⁻¹ (τ − b(q, q̇))` for joint efforts `tau` (N m or N) and the gravity vector
/// `gravity` (m/s², in Σ_b). Writes `data.ddq`, and on the way `data.mass_matrix` (CRBA),
/// `data.bias` (RNEA with q̈ = 0) and `data.mass_matrix_factor` (the tree-sparse `Lᵀ D L`
/// factorization of M, Featherstone's LTDL, a Cholesky factorization that keeps the tree's
/// sparsity). Allocates nothing.
///
/// Fails with [`DynamicsError::NotPositiveDefinite`] when M is not positive definite (a joint
/// that moves no inertia), naming the joint.
pub fn forward_dynamics(
    model: &Model,
    data: &mut DynamicsData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<(), DynamicsError> {
    model.check_len("tau", tau.len())?;
    mass_matrix_and_bias(model, data, q, v, gravity)?;
    data.mass_matrix_factor
        .as_mut_slice()
        .copy_from_slice(data.mass_matrix.as_slice());
    data.active_joints.fill(true);
    ltdl::factor(model, &data.active_joints, 0, &mut data.mass_matrix_factor)?;
    for (i, ddq) in data.ddq.iter_mut().enumerate() {
        *ddq = tau[i] - data.bias[i];
    }
    ltdl::solve_in_place(
        model,
        &data.active_joints,
        0,
        &data.mass_matrix_factor,
        data.ddq.as_mut_slice(),
    );
    Ok(())
}
