use nalgebra::{DMatrix, Dyn, Matrix, StorageMut, Vector3, U6};

use super::KinematicsData;
use crate::model::{FrameId, JointId, JointKind, Model};

/// The geometric Jacobian of a frame, (3): `v_f = [ȯ_f; ω_f] = J_F q̇`, both parts in Σ_b,
/// linear part the velocity of the frame's origin. Columns of joints that do not move the
/// frame are zero. `data` must hold the forward kinematics of the same q. Allocates nothing.
///
/// For a finger frame this is J_{F_i} of (4): the arm block G_hᵀ(o_{f,h}) J_h and the finger
/// block R̄_h J^h_f, assembled here column by column from the joint axes.
pub fn frame_jacobian<S>(
    model: &Model,
    data: &KinematicsData,
    frame: FrameId,
    out: &mut Matrix<f64, U6, Dyn, S>,
) where
    S: StorageMut<f64, U6, Dyn>,
{
    // Column by column: nalgebra's element-wise fill is several times slower here.
    for mut c in out.column_iter_mut() {
        c.fill(0.0);
    }
    frame_jacobian_support(model, data, frame, out);
}

/// The columns of [`frame_jacobian`] that can be non-zero, those of the joints that move the
/// frame; the other columns of `out` are left as they are (for a workspace that keeps them
/// zero). Allocates nothing.
pub fn frame_jacobian_support<S>(
    model: &Model,
    data: &KinematicsData,
    frame: FrameId,
    out: &mut Matrix<f64, U6, Dyn, S>,
) where
    S: StorageMut<f64, U6, Dyn>,
{
    let p = data.frame_placements[frame.0].translation.vector;
    for &j in model.frame_support(frame) {
        write_column(model, data, j, &p, out);
    }
}

/// The Jacobian of a frame relative to an ancestor frame (the finger Jacobian J^h_f of (4)
/// relative to the palm Σ_h), expressed in that ancestor frame: only the joints between the
/// two have non-zero columns. Allocates nothing.
pub fn frame_jacobian_in_parent<S>(
    model: &Model,
    data: &KinematicsData,
    frame: FrameId,
    ancestor: FrameId,
    out: &mut Matrix<f64, U6, Dyn, S>,
) where
    S: StorageMut<f64, U6, Dyn>,
{
    out.fill(0.0);
    let p = data.frame_placements[frame.0].translation.vector;
    let r_h = data.frame_placements[ancestor.0].rotation;
    let above = model.frame_support(ancestor);
    for &j in model.frame_support(frame) {
        if above.contains(&j) {
            continue;
        }
        write_column(model, data, j, &p, out);
        let mut col = out.column_mut(j.0);
        let lin = r_h.inverse_transform_vector(&Vector3::new(col[0], col[1], col[2]));
        let ang = r_h.inverse_transform_vector(&Vector3::new(col[3], col[4], col[5]));
        col.fixed_rows_mut::<3>(0).copy_from(&lin);
        col.fixed_rows_mut::<3>(3).copy_from(&ang);
    }
}

/// The linear velocity of the point `p` (Σ_b) per unit rate of joint `j`, for a point the joint
/// moves: `z_j × (p − o_j)` for a revolute joint, `z_j` for a prismatic one (the linear part of
/// the Jacobian column (3)). `data` must hold the forward kinematics.
pub fn point_velocity(
    model: &Model,
    data: &KinematicsData,
    j: JointId,
    p: &Vector3<f64>,
) -> Vector3<f64> {
    let z = data.joint_axes[j.0];
    match model.joint(j).kind {
        JointKind::Revolute => z.cross(&(p - data.joint_placements[j.0].translation.vector)),
        JointKind::Prismatic => z,
    }
}

fn write_column<S>(
    model: &Model,
    data: &KinematicsData,
    j: JointId,
    p: &Vector3<f64>,
    out: &mut Matrix<f64, U6, Dyn, S>,
) where
    S: StorageMut<f64, U6, Dyn>,
{
    let z = data.joint_axes[j.0];
    let mut col = out.column_mut(j.0);
    match model.joint(j).kind {
        JointKind::Revolute => {
            let o = data.joint_placements[j.0].translation.vector;
            col.fixed_rows_mut::<3>(0).copy_from(&z.cross(&(p - o)));
            col.fixed_rows_mut::<3>(3).copy_from(&z);
        }
        JointKind::Prismatic => {
            col.fixed_rows_mut::<3>(0).copy_from(&z);
            col.fixed_rows_mut::<3>(3).fill(0.0);
        }
    }
}

/// The Jacobian J of the whole arm-hand system, (6)-(7): the frame Jacobians of `frames`
/// stacked, `ṽ_f = J q̇`. `out` must be (6·frames.len()) × nq. Allocates nothing.
pub fn system_jacobian(
    model: &Model,
    data: &KinematicsData,
    frames: &[FrameId],
    out: &mut DMatrix<f64>,
) {
    for (i, &f) in frames.iter().enumerate() {
        frame_jacobian(model, data, f, &mut out.fixed_rows_mut::<6>(6 * i));
    }
}

/// One column of the derivative of a frame Jacobian (the kinematic Hessian):
/// `∂J_j/∂q_k`, the change of the column of joint `j` with joint `k`, for a frame at `p` (Σ_b)
/// supported by both. On a chain, k ≤ j means k moves j's axis:
/// - revolute k below j: axes and lever arms turn with ω = z_k, so
///   `∂[z_j × r; z_j] = [z_k × (z_j × r); z_k × z_j]` (r = p − o_j; Jacobi identity), and
///   `[z_k × z_j; 0]` for a prismatic j; a prismatic k translates everything: 0;
/// - k above j: only p moves, by J_k's linear part: `[z_j × J_{P,k}; 0]` (0 for prismatic j).
pub fn frame_jacobian_derivative(
    model: &Model,
    data: &KinematicsData,
    p: &Vector3<f64>,
    j: JointId,
    k: JointId,
) -> nalgebra::Vector6<f64> {
    let z_j = data.joint_axes[j.0];
    let z_k = data.joint_axes[k.0];
    let o_j = data.joint_placements[j.0].translation.vector;
    let r = p - o_j;
    let mut out = nalgebra::Vector6::zeros();
    let revolute = |id: JointId| model.joint(id).kind == JointKind::Revolute;
    if k <= j {
        if !revolute(k) {
            return out;
        }
        if revolute(j) {
            out.fixed_rows_mut::<3>(0)
                .copy_from(&z_k.cross(&z_j.cross(&r)));
            out.fixed_rows_mut::<3>(3).copy_from(&z_k.cross(&z_j));
        } else {
            out.fixed_rows_mut::<3>(0).copy_from(&z_k.cross(&z_j));
        }
    } else if revolute(j) {
        let lin_k = point_velocity(model, data, k, p);
        out.fixed_rows_mut::<3>(0).copy_from(&z_j.cross(&lin_k));
    }
    out
}
