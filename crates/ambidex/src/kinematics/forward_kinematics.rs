use nalgebra::{DVector, Rotation3, Translation3};

use super::KinematicsData;
use crate::model::{JointKind, Model, ModelError};
use crate::spatial::{rotate_about, sin_cos, Placement};

/// Forward kinematics (1)-(2): the placement in Σ_b of every joint frame and named frame at
/// configuration `q`, written into `data`. Allocates nothing.
///
/// Joint i sits at `T_parent · T_placement · motion_i(q_i)`, parents first.
pub fn forward_kinematics(
    model: &Model,
    data: &mut KinematicsData,
    q: &DVector<f64>,
) -> Result<(), ModelError> {
    model.check_len("q", q.len())?;
    for (i, joint) in model.joints.iter().enumerate() {
        let axis = joint.axis.into_inner();
        // T_parent · T_placement, then the joint's motion, which leaves its axis fixed.
        let fixed = match joint.parent {
            Some(p) => data.joint_placements[p.0] * joint.placement,
            None => joint.placement,
        };
        let r = fixed.rotation.matrix();
        data.joint_axes[i] = r * axis;
        let sc = sin_cos(q[i]);
        data.joint_sin_cos[i] = sc;
        data.joint_placements[i] = match joint.kind {
            JointKind::Revolute => Placement::from_parts(
                fixed.translation,
                Rotation3::from_matrix_unchecked(rotate_about(r, &axis, sc)),
            ),
            JointKind::Prismatic => Placement::from_parts(
                Translation3::from(fixed.translation.vector + data.joint_axes[i] * q[i]),
                fixed.rotation,
            ),
        };
    }
    for (f, frame) in model.frames.iter().enumerate() {
        data.frame_placements[f] = match frame.parent {
            Some(p) => data.joint_placements[p.0] * frame.placement,
            None => frame.placement,
        };
    }
    Ok(())
}
