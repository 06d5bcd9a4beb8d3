use nalgebra::{DMatrix, DVector, Matrix6xX};

use super::{Grasp, GraspState};
use crate::contact::ExtendedFingerKinematics;
use crate::kinematics::{forward_kinematics, frame_jacobian_support, KinematicsData};
use crate::model::{Model, ModelError};

/// The differential kinematics of the whole grasp, (25), at one state: a workspace allocated
/// once per grasp; [`GraspKinematics::update`] allocates nothing.
#[derive(Debug, Clone)]
pub struct GraspKinematics {
    /// Forward kinematics of the robot.
    pub kinematics: KinematicsData,
    /// Per finger: the extended-finger kinematics (8)-(24).
    pub fingers: Vec<ExtendedFingerKinematics>,
    /// Per finger: J_{F_i} of (3)-(4), 6 × nq, zero outside the finger's support ([`Self::update`]
    /// writes the support's columns; the others stay the zeros of [`Self::new`]).
    pub finger_jacobians: Vec<Matrix6xX<f64>>,
    /// J̃ = [J  J_η] of (25) on the motion space's rows: (dim·N) × (nq + n_free). Finger i's
    /// rows are non-zero only on the joints that move its tip and its own free contact
    /// variables; [`Self::update`] writes exactly those entries, the others stay the zeros of
    /// [`Self::new`].
    pub j_tilde: DMatrix<f64>,
    /// Gᵀ = diag(G_iᵀ) of (25) on the motion space's rows and columns: (dim·N) × (dim·N).
    /// [`Self::update`] writes the diagonal blocks; the others stay the zeros of [`Self::new`].
    pub grasp_transpose: DMatrix<f64>,
    /// x̃_o of (27): the object pose seen through each finger, in motion-space coordinates
    /// (planar: x, y, ψ; spatial: o, XYZ Euler angles), dim·N.
    pub x_o: DVector<f64>,
}

impl GraspKinematics {
    /// A workspace for `grasp` on `model`.
    pub fn new(model: &Model, grasp: &Grasp) -> Self {
        let m = grasp.task_rows();
        Self {
            kinematics: KinematicsData::new(model),
            fingers: vec![ExtendedFingerKinematics::default(); grasp.fingers.len()],
            finger_jacobians: vec![Matrix6xX::zeros(model.nq()); grasp.fingers.len()],
            j_tilde: DMatrix::zeros(m, grasp.n_tilde()),
            grasp_transpose: DMatrix::zeros(m, m),
            x_o: DVector::zeros(m),
        }
    }

    /// Forward kinematics and the finger frames Σ_f only (`fingers[i].finger_position` and
    /// `finger_rotation`); everything else keeps its last value. What the constraint costs
    /// need at a predicted state (32), at a fraction of [`Self::update`]'s cost.
    pub fn update_finger_frames(
        &mut self,
        model: &Model,
        grasp: &Grasp,
        state: &GraspState,
    ) -> Result<(), ModelError> {
        forward_kinematics(model, &mut self.kinematics, &state.q)?;
        for (i, finger) in grasp.fingers.iter().enumerate() {
            let tip = &self.kinematics.frame_placements[finger.tip_frame.0];
            self.fingers[i].finger_position = tip.translation.vector;
            self.fingers[i].finger_rotation = tip.rotation.matrix() * finger.alignment;
        }
        Ok(())
    }

    /// Recomputes everything at `state`. Allocates nothing.
    pub fn update(
        &mut self,
        model: &Model,
        grasp: &Grasp,
        state: &GraspState,
    ) -> Result<(), ModelError> {
        forward_kinematics(model, &mut self.kinematics, &state.q)?;
        let rows = grasp.motion_space.twist_rows();
        let d = rows.len();
        for (i, finger) in grasp.fingers.iter().enumerate() {
            let chart =
                grasp
                    .object
                    .chart(finger.chart)
                    .ok_or_else(|| ModelError::UnknownName {
                        what: "object chart",
                        name: format!("{:?} (finger {})", finger.chart, finger.name),
                        known: format!("{} charts", grasp.object.chart_count()),
                    })?;
            let fk = finger.kinematics(chart, &self.kinematics, &state.eta[i], state.delta_l[i]);
            frame_jacobian_support(
                model,
                &self.kinematics,
                finger.tip_frame,
                &mut self.finger_jacobians[i],
            );
            let col0 = grasp.eta_offset(i);
            // Column-major storage: J̃ (m rows), J_{F_i} (6 rows).
            let m = self.j_tilde.nrows();
            let (j_tilde, j_f) = (
                self.j_tilde.as_mut_slice(),
                self.finger_jacobians[i].as_slice(),
            );
            for (r, &row) in rows.iter().enumerate() {
                let out = d * i + r;
                // J_{F_i} is zero outside the joints that move the tip (where J̃ stays zero).
                for &j in model.frame_support(finger.tip_frame) {
                    j_tilde[out + j.0 * m] = j_f[row + j.0 * 6];
                }
                for (k, idx) in finger.mask.free_indices().enumerate() {
                    j_tilde[out + (col0 + k) * m] = fk.j_eta[(row, idx)];
                }
                for (s, &col) in rows.iter().enumerate() {
                    self.grasp_transpose[(out, d * i + s)] = fk.grasp_transpose[(row, col)];
                }
            }
            grasp.motion_space.pose_coordinates(
                &fk.object_placement(),
                &mut self.x_o.as_mut_slice()[d * i..d * (i + 1)],
            );
            self.fingers[i] = fk;
        }
        Ok(())
    }
}
