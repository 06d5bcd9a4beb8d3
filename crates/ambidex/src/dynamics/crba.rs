//! The composite rigid body algorithm (Featherstone, RBDA §6.2), in Σ_b coordinates.

use nalgebra::DVector;

use super::placements::update_placements;
use super::{DynamicsData, DynamicsError};
use crate::model::{JointId, Model};

/// The joint-space inertia matrix `M(q)` of `M q̈ + C q̇ + g = τ`, full and symmetric,
/// positive definite when every joint moves some inertia (Property 1 of Section III-B).
///
/// Writes `data.mass_matrix` (and the position stage and `data.composite_inertias`). With
/// composite inertias `I^c_i` (the subtree of joint i, about Σ_b's origin):
/// `M_ji = S_jᵀ I^c_i S_i` for every joint j that supports i, plus each joint's armature on
/// the diagonal. Allocates nothing.
pub fn crba(model: &Model, data: &mut DynamicsData, q: &DVector<f64>) -> Result<(), DynamicsError> {
    update_placements(model, data, q)?;
    mass_matrix_stage(model, data);
    Ok(())
}

/// CRBA after the position stage.
pub(crate) fn mass_matrix_stage(model: &Model, data: &mut DynamicsData) {
    data.composite_inertias.copy_from_slice(&data.body_inertias);
    let n = data.joints.len();
    // Entries of joints on different branches stay zero. (A slice fill is a memset; the
    // matrix's own `fill` goes element by element.)
    let m = data.mass_matrix.as_mut_slice();
    m.fill(0.0);
    // Leaves first: when joint i is reached its subtree's inertia is complete.
    for i in (0..n).rev() {
        let ic = data.composite_inertias[i];
        let f = ic.apply(&data.motion_subspaces[i]);
        for &j in model.joint_support(JointId(i)) {
            let mji = data.motion_subspaces[j.0].dot(&f);
            // Column-major: (j, i) then (i, j).
            m[i * n + j.0] = mji;
            m[j.0 * n + i] = mji;
        }
        if let Some(p) = data.joints[i].parent {
            data.composite_inertias[p] += ic;
        }
    }
    add_armature(model, m);
}

/// `M_ii += armature_i` (column-major n × n `m`): the actuators' reflected inertia.
pub(crate) fn add_armature(model: &Model, m: &mut [f64]) {
    let n = model.joints.len();
    for (i, j) in model.joints.iter().enumerate() {
        m[i * n + i] += j.armature;
    }
}
