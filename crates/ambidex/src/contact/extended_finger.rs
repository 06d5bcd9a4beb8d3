use nalgebra::{Matrix3, Matrix3x2, Matrix6, Matrix6x5, Vector2, Vector3, Vector5, Vector6};

use super::{ContactMask, ElasticPad};
use crate::kinematics::KinematicsData;
use crate::model::FrameId;
use crate::spatial::{euler_xyz, euler_xyz_rate_map, skew, Placement};
use crate::surface::{Chart, ChartId, ChartPoint};

/// A finger extended by its contact: the arm and finger joints (active) and the contact
/// variables η_i (passive), Section II-B. This is the fixed description; the kinematics at a
/// configuration is an [`ExtendedFingerKinematics`].
#[derive(Debug, Clone, PartialEq)]
pub struct ExtendedFinger {
    /// The finger's name (for reports).
    pub name: String,
    /// The robot frame at the rigid end of the finger, whose origin is o_{f_i} of (8).
    pub tip_frame: FrameId,
    /// The palm frame Σ_h the finger's controller works in, (40).
    pub palm_frame: FrameId,
    /// The constant rotation from the tip frame to the finger frame Σ_{f_i}:
    /// `R_f = R_tip · alignment`. Chosen when the grasp is set up so that θ_i = 0 there, far
    /// from the Euler singularity θ₂ = ±π/2 (any constant choice is a valid Σ_f).
    pub alignment: Matrix3<f64>,
    /// The object chart the tip touches.
    pub chart: ChartId,
    /// The elastic pad.
    pub pad: ElasticPad,
    /// Which contact variables are free.
    pub mask: ContactMask,
}

/// Everything (8)-(24) gives for one extended finger at (q, η_i, Δl_i), in Σ_b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtendedFingerKinematics {
    /// R_{f_i}, the finger frame's orientation.
    pub finger_rotation: Matrix3<f64>,
    /// o_{f_i}, the finger frame's origin.
    pub finger_position: Vector3<f64>,
    /// The chart at ξ_i (object frame).
    pub chart_point: ChartPoint,
    /// R_o as seen through this finger: `R_o = R_f R^f_c(θ) R°_c(ξ)ᵀ`.
    pub object_rotation: Matrix3<f64>,
    /// o_o as seen through this finger: `o_o = o_c − R_o c°(ξ)`.
    pub object_position: Vector3<f64>,
    /// o_{c_i} = o_{k_i} of (16).
    pub contact_point: Vector3<f64>,
    /// The outward normal R_o n̂°(ξ) at the contact.
    pub normal: Vector3<f64>,
    /// J_{η_i} = [−(J_ξ + J'_ξ)  J_θ] of (23), all five columns (6 × 5).
    pub j_eta: Matrix6x5<f64>,
    /// G_iᵀ = G_ξᵀ + G_Δlᵀ of (14), (22), (23) (6 × 6).
    pub grasp_transpose: Matrix6<f64>,
    /// J_{Δl_i} of (20).
    pub j_delta_l: Vector6<f64>,
}

impl ExtendedFinger {
    /// The extended-finger kinematics (8)-(24) at the current forward kinematics `data`,
    /// contact variables `eta` = [u, v, θ₁, θ₂, θ₃] and pad compression `delta_l`.
    /// Allocates nothing.
    pub fn kinematics(
        &self,
        chart: &dyn Chart,
        data: &KinematicsData,
        eta: &Vector5<f64>,
        delta_l: f64,
    ) -> ExtendedFingerKinematics {
        let tip = &data.frame_placements[self.tip_frame.0];
        let r_f = tip.rotation.matrix() * self.alignment;
        let o_f = tip.translation.vector;
        let xi = Vector2::new(eta[0], eta[1]);
        let theta = Vector3::new(eta[2], eta[3], eta[4]);
        let cp = chart.eval(&xi);

        // Orientation chain R_c = R_f R^f_c(θ) = R_o R°_c(ξ) (Section II-B).
        let r_c = r_f * euler_xyz(&theta);
        let r_o = r_c * cp.rotation.transpose();
        let normal = r_o * cp.normal;
        // (16): o_c = o_f − (l − Δl) R_o n̂°; then o_o = o_c − R_o c°.
        let arm = self.pad.rest_length - delta_l;
        let contact_point = o_f - arm * normal;
        let object_position = contact_point - r_o * cp.position;

        // (14): J_ξ = [R_o ∂c°/∂ξ; R_o C]; (21): J'_ξ = [(l − Δl) R_o ∂n̂°/∂ξ; O];
        // (19): J_θ = [O; R_f H(θ)].
        let mut j_eta = Matrix6x5::zeros();
        let lin = -(r_o * (cp.tangents + cp.normal_jacobian * arm));
        let ang = -(r_o * cp.angular_jacobian);
        j_eta.fixed_view_mut::<3, 2>(0, 0).copy_from(&lin);
        j_eta.fixed_view_mut::<3, 2>(3, 0).copy_from(&ang);
        j_eta
            .fixed_view_mut::<3, 3>(3, 2)
            .copy_from(&(r_f * euler_xyz_rate_map(&theta)));

        // (14), (22): G_iᵀ = [I  −S(R_o c°) + (Δl − l) S(R_o n̂°); O  I].
        let mut grasp_transpose = Matrix6::identity();
        grasp_transpose
            .fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-skew(&(r_o * cp.position)) - skew(&normal) * arm));

        let mut j_delta_l = Vector6::zeros();
        j_delta_l.fixed_rows_mut::<3>(0).copy_from(&normal);

        ExtendedFingerKinematics {
            finger_rotation: r_f,
            finger_position: o_f,
            chart_point: cp,
            object_rotation: r_o,
            object_position,
            contact_point,
            normal,
            j_eta,
            grasp_transpose,
            j_delta_l,
        }
    }
}

impl Default for ExtendedFingerKinematics {
    /// The kinematics of a finger at the identity, before the first update.
    fn default() -> Self {
        Self {
            finger_rotation: Matrix3::identity(),
            finger_position: Vector3::zeros(),
            chart_point: ChartPoint {
                position: Vector3::zeros(),
                tangents: Matrix3x2::zeros(),
                normal: Vector3::z(),
                normal_jacobian: Matrix3x2::zeros(),
                rotation: Matrix3::identity(),
                angular_jacobian: Matrix3x2::zeros(),
            },
            object_rotation: Matrix3::identity(),
            object_position: Vector3::zeros(),
            contact_point: Vector3::zeros(),
            normal: Vector3::z(),
            j_eta: Matrix6x5::zeros(),
            grasp_transpose: Matrix6::identity(),
            j_delta_l: Vector6::zeros(),
        }
    }
}

impl ExtendedFingerKinematics {
    /// The object placement T_o seen through this finger.
    pub fn object_placement(&self) -> Placement {
        crate::spatial::placement(self.object_rotation, self.object_position)
    }

    /// The object twist v_o that joint, contact and pad velocities give through (23):
    /// `v_o = G_i⁻ᵀ (J_F q̇ + J_η η̇ + J_Δl Δl̇)`, from the sum `s` in parentheses.
    /// G_iᵀ is unit upper block-triangular, so its inverse only flips the sign of its corner.
    pub fn object_twist_from(&self, s: &Vector6<f64>) -> Vector6<f64> {
        let corner = self.grasp_transpose.fixed_view::<3, 3>(0, 3);
        let w = s.fixed_rows::<3>(3).into_owned();
        let mut v = *s;
        let lin = s.fixed_rows::<3>(0) - corner * w;
        v.fixed_rows_mut::<3>(0).copy_from(&lin);
        v
    }
}
