//! The parallel force/pose control law (40) of one finger, in operational space relative to the
//! palm Σ_h that carries it:
//!
//! `τ_i = J_iᵀ(q_i) (K_P Δx_i + K_D Δẋ_i + f_di + k_F Δf_ni + k_I ∫₀ᵗ Δf_ni dζ) + g_i(q_i)`
//!
//! - x_i is the pose of the finger frame relative to Σ_h (planar: x, y, angle), x_id the same
//!   at the planned q_d, J_i the finger's Jacobian relative to Σ_h in Σ_h's axes (the motion
//!   space's rows), over the finger's joints.
//! - **Σ_h and the wrist.** The paper counts the wrist joint in both branches of its gripper
//!   ((73): finger 1 uses joints 2, 3, 4, 5 and finger 2 joints 2, 6, 7), so Σ_h is the palm as
//!   the arm carries it, before the wrist's motion: a frame fixed to the body of the wrist's
//!   parent joint ([`ParallelForcePosition::reference_joint`]). The wrist is then the first
//!   joint of both branches and its torque the sum of both branches' J_iᵀ u_i; only the arm joints
//!   are left to a joint PD. (The other reading, Σ_h turned by the wrist and the wrist on a joint
//!   PD, leaves the light palm floating between the branches' K_D: with the reconstructed links its
//!   fastest pole is ~5·10⁴ s⁻¹, which a 5 kHz controller holding torques over a period cannot
//!   damp.) With isotropic gains any frame fixed to that body gives the same torques.
//! - (40) is printed with `−K_D ẋ_i` under Assumption 1 (ẋ_d = 0). The planner's references
//!   move, so this uses `K_D Δẋ_i`, `Δẋ_i = ẋ_id − ẋ_i` (ẋ_id = J_i(q_d) q̇_d): the z₁ of (48),
//!   equal to the printed term whenever ẋ_d = 0.
//! - `f_di = −|f_d| n̂_i`: the finger presses into the object along the measured outward normal
//!   n̂_i (the paper's signs of f_d only say which side of the object a finger is on);
//!   `Δf_ni = |f_d| − f_ni` with f_ni ≥ 0 the measured normal force, so `Δf_ni = k(Δl_d − Δl)`,
//!   (47), and `Δf_ni = [−Δf_ni n̂_iᵀ 0ᵀ]ᵀ` pushes further in when the pad is under-compressed.
//! - g_i: added in joint space, `J_iᵀ g_i(x_i) = g(q)` on the finger's joints.
//!
//! **Homogeneous pose coordinates.** K_P = k_P I₃ (the paper's 2·10⁵ I₃) mixes metres and
//! radians. Here it acts on `x̄ = (position, L · angle)`, L the orientation length
//! ([`ORIENTATION_LENGTH`]): in x̄ every coordinate is a length, K̄_P = k_P I and K̄_D = k_D I
//! exactly as printed, and in (x, angle) the angular gains are k_P L² and k_D L². With L = 1 m
//! (angles in rad) the paper's K_D = 150 on a fingertip rotation of ~5·10⁻⁶ kg m² puts a pole at
//! ~3·10⁷ s⁻¹, which neither a 0.2 ms explicit step nor a 5 kHz digital controller can follow.

use nalgebra::{DVector, Matrix3, Matrix6xX, Vector3};

use crate::kinematics::{KinematicsData, MotionSpace};
use crate::model::{FrameId, JointId, JointKind, Model};
use crate::spatial::wrap_angle;

/// The default orientation length L (m). About twice the radius of gyration `√(λ_ψ/λ_lin)` of
/// the case study's fingers' operational-space inertia (9-12 mm), so the angular coordinate's
/// inertia is a few times the linear ones' — enough angular damping `k_D L²` to settle the
/// fingers' rotations, and still well inside the sampled-data bound `k_D L² T / I_tip < 2` of the
/// lightest (5·10⁻⁶ kg m²) phalanx at the 0.2 ms control period.
pub const ORIENTATION_LENGTH: f64 = 0.02;

/// Which coordinates of the finger frame's pose x_i the law (40) regulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PoseRows {
    /// The motion space's whole pose, as the paper: (x, y, angle) in the plane, position and
    /// orientation (6) in space.
    #[default]
    Full,
    /// The finger frame's position only: (x, y) in the plane, (x, y, z) in space. A sharp
    /// fingertip touches the object at one point, so the contact depends on its position alone
    /// (the pad angles θ are passive contact variables); a finger with fewer joints than the
    /// full pose has coordinates (four in space) is then regulated without an over-determined
    /// J_i, and Λ_i = (J_i M⁻¹ J_iᵀ)⁻¹ of Theorem 1's bounds exists.
    Position,
}

impl PoseRows {
    /// The twist rows (0-2 linear, 3-5 angular) this selection keeps of `space`'s.
    pub fn of(self, space: MotionSpace) -> &'static [usize] {
        match (self, space) {
            (PoseRows::Full, _) => space.twist_rows(),
            (PoseRows::Position, MotionSpace::Planar) => &[0, 1],
            (PoseRows::Position, MotionSpace::Spatial) => &[0, 1, 2],
        }
    }
}

/// The gains and frames of (40) for one finger.
#[derive(Debug, Clone, PartialEq)]
pub struct ParallelForcePosition {
    /// The finger's name.
    pub finger: String,
    /// The finger frame (its origin is o_f).
    pub tip_frame: FrameId,
    /// The joint whose body Σ_h is fixed to (the wrist's parent: the arm's last joint); `None`
    /// for a palm on the base.
    pub reference_joint: Option<JointId>,
    /// The finger's joints: those between Σ_h and the tip (the wrist first), root first.
    pub joints: Vec<JointId>,
    /// K_P = k_P I on x̄ (N/m).
    pub kp: f64,
    /// K_D = k_D I on x̄ (N s/m).
    pub kd: f64,
    /// k_F (dimensionless).
    pub force_gain: f64,
    /// k_I (1/s).
    pub integral_gain: f64,
    /// |f_d| (N), unless the reference supplies f_d(t).
    pub desired_force: f64,
    /// The orientation length L of x̄ (m).
    pub orientation_length: f64,
    /// Which pose coordinates x_i are regulated.
    pub rows: PoseRows,
}

/// The terms of (40) at the last control step, for one finger (records and analysis). Arrays
/// hold the law's pose rows ([`PoseRows`]: planar 3 or 2, spatial 6 or 3), in Σ_h's axes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FingerTerms {
    /// Number of pose coordinates used (the law's [`PoseRows`]).
    pub dim: usize,
    /// Δx̄ = x̄_d − x̄ (m): position error, then L times the orientation error.
    pub pose_error: [f64; 6],
    /// Δẋ̄ = ẋ̄_d − ẋ̄ (m/s).
    pub velocity_error: [f64; 6],
    /// The measured normal force f_n (N).
    pub normal_force: f64,
    /// Δf_n = |f_d| − f_n (N).
    pub force_error: f64,
    /// ∫ Δf_n (N s).
    pub force_integral: f64,
    /// The operational-space force u of (42), `τ = J_iᵀ u` (N for position rows, N m for angles).
    pub wrench: [f64; 6],
}

impl FingerTerms {
    /// |(Δẋ̄, Δx̄)|, the part of the state z of (48) the gain conditions bound by Φ.
    pub fn tracking_norm(&self) -> f64 {
        let d = self.dim;
        (self.pose_error[..d].iter().map(|x| x * x).sum::<f64>()
            + self.velocity_error[..d].iter().map(|x| x * x).sum::<f64>())
        .sqrt()
    }
}

/// What the law reads at one control step.
pub(crate) struct FingerInputs<'a> {
    pub model: &'a Model,
    pub space: MotionSpace,
    /// Forward kinematics at the measured q.
    pub kin: &'a KinematicsData,
    /// Forward kinematics at the planned q_d.
    pub kin_d: &'a KinematicsData,
    pub v: &'a DVector<f64>,
    pub v_d: &'a DVector<f64>,
    /// |f_d| at this step (N).
    pub desired_force: f64,
    /// Measured f_n and outward normal n̂ (Σ_b).
    pub normal_force: f64,
    pub normal: Vector3<f64>,
    /// ∫ Δf_n up to now, this step's error included (N s).
    pub force_integral: f64,
}

impl ParallelForcePosition {
    /// Adds `J_iᵀ u` of (40) to `tau` on the finger's joints (gravity is added by the caller) and
    /// writes the terms. `jac`, `jac_d` are 6 × n scratch. Allocates nothing.
    pub(crate) fn add_torques(
        &self,
        inp: &FingerInputs,
        jac: &mut Matrix6xX<f64>,
        jac_d: &mut Matrix6xX<f64>,
        terms: &mut FingerTerms,
        tau: &mut DVector<f64>,
    ) {
        let rows = self.rows.of(inp.space);
        let l = self.orientation_length;
        self.relative_jacobian(inp.model, inp.kin, jac);
        self.relative_jacobian(inp.model, inp.kin_d, jac_d);

        // Pose error Δx̄ in Σ_h's axes: positions, then L times the orientation error.
        let (p, r) = self.relative_pose(inp.kin);
        let (p_d, r_d) = self.relative_pose(inp.kin_d);
        let dp = p_d - p;
        let orientation_error = match inp.space {
            // The angle about Σ_h's z, wrapped.
            MotionSpace::Planar => Vector3::new(
                0.0,
                0.0,
                wrap_angle(r_d[(1, 0)].atan2(r_d[(0, 0)]) - r[(1, 0)].atan2(r[(0, 0)])),
            ),
            // ½ Σ_k r_k × r_dk, the usual rotation-error vector (exact direction, |·| = sin).
            MotionSpace::Spatial => (0..3).fold(Vector3::zeros(), |acc, k| {
                acc + r.column(k).cross(&r_d.column(k)) * 0.5
            }),
        };

        // Force terms along the measured normal, in Σ_h's axes. The integral is the scalar
        // ∫ Δf_n times the present normal, not (40)'s ∫ Δf_n n̂: the analysis's state z₃ of
        // (48)-(51) is that scalar too, and on a flat face the two are the same.
        let inward = -(self.reference_rotation(inp.kin).transpose() * inp.normal);
        let force_error = inp.desired_force - inp.normal_force;
        let push = inp.desired_force
            + self.force_gain * force_error
            + self.integral_gain * inp.force_integral;

        terms.dim = rows.len();
        terms.normal_force = inp.normal_force;
        terms.force_error = force_error;
        terms.force_integral = inp.force_integral;
        for (k, &row) in rows.iter().enumerate() {
            // ẋ = J q̇ on the finger's joints, ẋ_d = J(q_d) q̇_d.
            let mut rate = 0.0;
            let mut rate_d = 0.0;
            for &j in &self.joints {
                rate += jac[(row, j.0)] * inp.v[j.0];
                rate_d += jac_d[(row, j.0)] * inp.v_d[j.0];
            }
            let u = if row < 3 {
                terms.pose_error[k] = dp[row];
                terms.velocity_error[k] = rate_d - rate;
                self.kp * dp[row] + self.kd * (rate_d - rate) + inward[row] * push
            } else {
                terms.pose_error[k] = l * orientation_error[row - 3];
                terms.velocity_error[k] = l * (rate_d - rate);
                // u_angle = L ū: K̄ acts on L·angle and its work pairs with L·angle.
                l * (self.kp * terms.pose_error[k] + self.kd * terms.velocity_error[k])
            };
            terms.wrench[k] = u;
            for &j in &self.joints {
                tau[j.0] += jac[(row, j.0)] * u;
            }
        }
    }
}

impl ParallelForcePosition {
    /// R_h, the orientation of Σ_h in Σ_b.
    pub fn reference_rotation(&self, kin: &KinematicsData) -> Matrix3<f64> {
        match self.reference_joint {
            Some(j) => *kin.joint_placements[j.0].rotation.matrix(),
            None => Matrix3::identity(),
        }
    }

    /// The tip frame relative to Σ_h: `R_hᵀ (o_f − o_h)` and `R_hᵀ R_f`.
    pub fn relative_pose(&self, kin: &KinematicsData) -> (Vector3<f64>, Matrix3<f64>) {
        let f = &kin.frame_placements[self.tip_frame.0];
        let (r_h, o_h) = match self.reference_joint {
            Some(j) => {
                let h = &kin.joint_placements[j.0];
                (*h.rotation.matrix(), h.translation.vector)
            }
            None => (Matrix3::identity(), Vector3::zeros()),
        };
        (
            r_h.transpose() * (f.translation.vector - o_h),
            r_h.transpose() * f.rotation.matrix(),
        )
    }

    /// J_i: the columns of the finger's joints of the tip's Jacobian (3), rotated into Σ_h's
    /// axes (the velocity of o_f relative to Σ_h, which these joints alone move):
    /// `[z_j × (o_f − o_j); z_j]` for a revolute joint, `[z_j; 0]` for a prismatic one. Other
    /// columns are not written and not used. Allocates nothing.
    pub fn relative_jacobian(&self, model: &Model, kin: &KinematicsData, jac: &mut Matrix6xX<f64>) {
        let r_t = self.reference_rotation(kin).transpose();
        let p = kin.frame_placements[self.tip_frame.0].translation.vector;
        for &j in &self.joints {
            let z = kin.joint_axes[j.0];
            let (lin, ang) = match model.joint(j).kind {
                JointKind::Revolute => {
                    let o = kin.joint_placements[j.0].translation.vector;
                    (r_t * z.cross(&(p - o)), r_t * z)
                }
                JointKind::Prismatic => (r_t * z, Vector3::zeros()),
            };
            for k in 0..3 {
                jac[(k, j.0)] = lin[k];
                jac[(3 + k, j.0)] = ang[k];
            }
        }
    }
}
