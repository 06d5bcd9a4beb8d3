use nalgebra::{DVector, Translation3};

use super::KinematicsData;
use crate::model::{JointKind, Model, ModelError};
use crate::spatial::{axis_angle_from_sin_cos, placement, Placement};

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
        let (s, c) = q[i].sin_cos();
        data.joint_sin_cos[i] = (s, c);
        let motion = match joint.kind {
            JointKind::Revolute => placement(
                axis_angle_from_sin_cos(&axis, s, c),
                nalgebra::Vector3::zeros(),
            ),
            JointKind::Prismatic => Placement::from_parts(
                Translation3::from(axis * q[i]),
                nalgebra::Rotation3::identity(),
            ),
        };
        let local = joint.placement * motion;
        let world = match joint.parent {
            Some(p) => data.joint_placements[p.0] * local,
            None => local,
        };
        data.joint_axes[i] = world.rotation * axis;
        data.joint_placements[i] = world;
    }
    for (f, frame) in model.frames.iter().enumerate() {
        data.frame_placements[f] = match frame.parent {
            Some(p) => data.joint_placements[p.0] * frame.placement,
            None => frame.placement,
        };
    }
    Ok(())
}
