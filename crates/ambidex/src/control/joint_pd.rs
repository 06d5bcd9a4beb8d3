//! Joint-space PD for the joints that are no finger's: the arms, which "follow the planned
//! references with any joint-space motion controller" (Section III-B). (The wrists belong to both
//! branches of their gripper, see [`super::parallel_force_position`].)
//!
//! **Load compensation.** Besides gravity g(q), each joint gets `Σ_i J_{F_i,j}ᵀ f_i`, the torque
//! the measured fingertip forces f_i load it with through the fingers it carries (J_{F_i,j} the
//! column of the fingertip's Jacobian (3) for joint j). Compensated, the PD sees no static load and
//! tracks q_d with no steady error, while the contact forces stay the finger laws' job.

use nalgebra::{DVector, Vector3};

use crate::kinematics::{point_velocity, KinematicsData};
use crate::model::{FrameId, JointId, Model};

/// `τ_j = k_p (q_dj − q_j) + k_d (q̇_dj − q̇_j) + g_j(q) + Σ_i J_{F_i,j}ᵀ f_i` for each joint j in
/// `joints`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPd {
    /// The joints it drives.
    pub joints: Vec<JointId>,
    /// Stiffness k_p (N m/rad or N/m).
    pub kp: f64,
    /// Damping k_d (N m s/rad or N s/m).
    pub kd: f64,
}

impl JointPd {
    /// Writes the law's torque of each of its joints into `tau` (others untouched). `gravity`
    /// is g(q); `tips` are the fingertip frames with the force each exerts on the object (Σ_b),
    /// `kin` the forward kinematics at q. Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn torques(
        &self,
        model: &Model,
        kin: &KinematicsData,
        q: &DVector<f64>,
        v: &DVector<f64>,
        q_d: &DVector<f64>,
        v_d: &DVector<f64>,
        gravity: &DVector<f64>,
        tips: &[(FrameId, Vector3<f64>)],
        tau: &mut DVector<f64>,
    ) {
        for &j in &self.joints {
            let k = j.0;
            let mut t = self.kp * (q_d[k] - q[k]) + self.kd * (v_d[k] - v[k]) + gravity[k];
            for (frame, force) in tips {
                if !model.frame_support(*frame).contains(&j) {
                    continue;
                }
                let p = kin.frame_placements[frame.0].translation.vector;
                t += point_velocity(model, kin, j, &p).dot(force);
            }
            tau[k] = t;
        }
    }
}
