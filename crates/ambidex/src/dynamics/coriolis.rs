//! The Coriolis matrix `C(q, q̇)` of Property 2 (44), `Ṁ = C + Cᵀ`, after Echeandia and Wensing
//! (2021) and Pinocchio's `computeCoriolisMatrix`, in Σ_b coordinates.

use nalgebra::{DVector, Matrix6, Vector6};

use super::placements::update_placements;
use super::{DynamicsData, DynamicsError, Force, Motion, SpatialInertia};
use crate::model::{JointId, Model};

/// The Coriolis matrix `C(q, q̇)`, consistent with the Christoffel symbols of M, so that
/// `C q̇` is the velocity-product term of `M q̈ + C q̇ + g = τ` and `Ṁ − 2C` is
/// skew-symmetric (44). Writes `data.coriolis` (and the position stage, `data.velocities`,
/// `data.motion_subspace_rates`, `data.composite_inertias`, `data.composite_coriolis`).
/// Allocates nothing.
///
/// With body Jacobians `J_k` (columns `S_j` for the joints j supporting body k),
/// `M = Σ_k J_kᵀ I_k J_k` and
/// `C = Σ_k J_kᵀ (I_k J̇_k + B_k J_k)`, `B_k = ½ (v_k ×* I_k − I_k v_k× + (I_k v_k)×̄)`,
/// where `J̇_k` has columns `Ṡ_j = v_j × S_j`. Then `Ṁ − 2C = Σ_k (J̇_kᵀ I_k J_k − J_kᵀ I_k J̇_k)
/// − J_kᵀ (I_k v_k)×̄ J_k`, skew because `(f)×̄` is. Summed over subtrees with composites `I^c`,
/// `B^c`: for j supporting i, `C_ij = S_iᵀ (I^c_i Ṡ_j + B^c_i S_j)` and
/// `C_ji = S_jᵀ (I^c_i Ṡ_i + B^c_i S_i)`.
pub fn coriolis_matrix(
    model: &Model,
    data: &mut DynamicsData,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), DynamicsError> {
    model.check_len("v", v.len())?;
    update_placements(model, data, q)?;
    let n = data.joints.len();
    // Velocities, subspace rates and each body's B_k.
    for i in 0..n {
        let s = data.motion_subspaces[i];
        let vel = match data.joints[i].parent {
            Some(p) => data.velocities[p] + s * v[i],
            None => s * v[i],
        };
        let inertia = &data.body_inertias[i];
        data.velocities[i] = vel;
        data.motion_subspace_rates[i] = vel.cross(&s);
        data.composite_coriolis[i] = coriolis_b(inertia, &vel);
    }
    data.composite_inertias.copy_from_slice(&data.body_inertias);
    data.coriolis.as_mut_slice().fill(0.0);
    // Leaves first: at joint i its subtree's composites are complete.
    for i in (0..n).rev() {
        let ic = data.composite_inertias[i];
        let bc = data.composite_coriolis[i];
        let s_i = data.motion_subspaces[i];
        let sd_i = data.motion_subspace_rates[i];
        // The column of joint i seen by its subtree: I^c_i Ṡ_i + B^c_i S_i.
        let f_i = ic.apply(&sd_i) + apply_b(&bc, &s_i);
        for &j in model.joint_support(JointId(i)) {
            let s_j = data.motion_subspaces[j.0];
            let sd_j = data.motion_subspace_rates[j.0];
            let f_j = ic.apply(&sd_j) + apply_b(&bc, &s_j);
            data.coriolis[(i, j.0)] = s_i.dot(&f_j);
            if j.0 != i {
                data.coriolis[(j.0, i)] = s_j.dot(&f_i);
            }
        }
        if let Some(p) = data.joints[i].parent {
            data.composite_inertias[p] += ic;
            data.composite_coriolis[p] += bc;
        }
    }
    Ok(())
}

/// `B(I, v) = ½ (v ×* I − I v× + (I v)×̄)`, as a 6 × 6 matrix from motion to force.
fn coriolis_b(inertia: &SpatialInertia, v: &Motion) -> Matrix6<f64> {
    let i6 = inertia.to_matrix();
    let h = inertia.apply(v);
    (v.cross_force_matrix() * i6 - i6 * v.cross_matrix() + h.cross_bar_matrix()) * 0.5
}

/// A 6 × 6 motion-to-force matrix applied to a motion.
#[inline]
fn apply_b(b: &Matrix6<f64>, m: &Motion) -> Force {
    let f: Vector6<f64> = b * m.to_vector();
    Force {
        linear: f.fixed_rows::<3>(0).into_owned(),
        angular: f.fixed_rows::<3>(3).into_owned(),
    }
}
