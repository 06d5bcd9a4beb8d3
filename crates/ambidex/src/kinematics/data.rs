use nalgebra::Vector3;

use crate::model::Model;
use crate::spatial::Placement;

/// The kinematics workspace of one [`Model`]: every buffer forward kinematics writes.
#[derive(Debug, Clone)]
pub struct KinematicsData {
    /// Placement of each joint frame in Σ_b, after the joint's motion (nq).
    /// Written by [`super::forward_kinematics`].
    pub joint_placements: Vec<Placement>,
    /// Each joint's unit axis in Σ_b (nq). Written by [`super::forward_kinematics`].
    pub joint_axes: Vec<Vector3<f64>>,
    /// Placement of each named frame in Σ_b (nframes). Written by
    /// [`super::forward_kinematics`].
    pub frame_placements: Vec<Placement>,
    /// (sin q_j, cos q_j) of each joint coordinate (nq), a revolute joint's rotation being made
    /// of them (the simplified manipulability (73) reads them too). Written by
    /// [`super::forward_kinematics`].
    pub joint_sin_cos: Vec<(f64, f64)>,
}

impl KinematicsData {
    /// A workspace sized for `model`, at identity placements.
    pub fn new(model: &Model) -> Self {
        Self {
            joint_placements: vec![Placement::identity(); model.nq()],
            joint_axes: vec![Vector3::zeros(); model.nq()],
            frame_placements: vec![Placement::identity(); model.frames.len()],
            joint_sin_cos: vec![(0.0, 1.0); model.nq()],
        }
    }
}
