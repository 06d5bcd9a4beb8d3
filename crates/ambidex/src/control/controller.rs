//! The whole robot's controller: the finger joints (the wrist included, shared by both branches)
//! follow the parallel force/position law (40) of their finger, every other joint (the arms) a
//! joint PD; gravity compensation from the
//! dynamics; an optional torque limit.

use nalgebra::{DVector, Matrix6xX, Vector3};

use super::joint_pd::JointPd;
use super::parallel_force_position::{FingerInputs, FingerTerms, ParallelForcePosition};
use super::ControlError;
use crate::kinematics::{forward_kinematics, KinematicsData, MotionSpace};
use crate::model::{FrameId, JointKind, Model};

/// A fingertip force measurement, what (40) needs of the contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipForce {
    /// The force the fingertip exerts on the object (N, Σ_b).
    pub force: Vector3<f64>,
    /// The measured outward normal of the object at the contact (unit, Σ_b).
    pub normal: Vector3<f64>,
    /// The normal force f_n ≥ 0 (N).
    pub normal_force: f64,
}

impl Default for TipForce {
    fn default() -> Self {
        Self {
            force: Vector3::zeros(),
            normal: Vector3::z(),
            normal_force: 0.0,
        }
    }
}

/// The planned references of one control step: q_d and q̇_d (nq each).
#[derive(Debug, Clone, Copy)]
pub struct Reference<'a> {
    /// q_d.
    pub q: &'a DVector<f64>,
    /// q̇_d.
    pub v: &'a DVector<f64>,
    /// |f_d(t)| per finger (N), for a force reference that changes (a hand-to-hand passing);
    /// `None`: each law's constant `desired_force`.
    pub forces: Option<&'a [f64]>,
}

/// The measurements of one control step.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// q.
    pub q: &'a DVector<f64>,
    /// q̇.
    pub v: &'a DVector<f64>,
    /// One per finger, in the controller's finger order.
    pub tips: &'a [TipForce],
}

/// The controller: which joints follow which law, the gains, gravity, the period.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// The finger laws (40), in the grasp's finger order.
    pub fingers: Vec<ParallelForcePosition>,
    /// The joint PD of every joint that is no finger's.
    pub joint_pd: JointPd,
    /// The posture PD added to (40) on every joint the joint PD does not drive (the finger
    /// joints, for a scenario's controller; zero: the paper's law alone).
    pub posture: Posture,
    /// The pose coordinates of (40): planar (x, y, angle) or spatial.
    pub motion_space: MotionSpace,
    /// Gravity in Σ_b for g(q) (m/s²).
    pub gravity: Vector3<f64>,
    /// The control period (s): the step of ∫ Δf_n.
    pub period: f64,
    /// |τ_j| ≤ limit on every joint, if set (N m).
    pub torque_limit: Option<f64>,
    /// Time constant τ_f of the first-order low-pass filter on the measured normal forces (s);
    /// 0: unfiltered. See [`FORCE_FILTER_TIME`].
    pub force_filter: f64,
}

/// A joint-space PD toward the plan on every finger joint, added to the laws (40) (beyond the
/// paper): `τ_j += k_p (q_dj − q_j) + k_d (q̇_dj − q̇_j)`. (40) regulates each finger frame's pose
/// coordinates; joint motions that leave them unchanged are not regulated. The paper's planar
/// grippers have none (each gripper's branches with the shared wrist are square), but with
/// [`crate::control::PoseRows::Position`] a 3D hand has some (four fingers of four joints on one
/// wrist: 17 joints, 12 rows), and this stiffness holds them at the plan. In the pose rows it adds
/// a joint stiffness to K_P; the force integral of (40) still drives each Δf_n to zero.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Posture {
    /// Stiffness (N m/rad or N/m).
    pub kp: f64,
    /// Damping (N m s/rad or N s/m).
    pub kd: f64,
}

impl Posture {
    /// The torque on joint `k`.
    fn torque(&self, k: usize, reference: &Reference, measured: &Measurement) -> f64 {
        self.kp * (reference.q[k] - measured.q[k]) + self.kd * (reference.v[k] - measured.v[k])
    }
}

/// The default time constant of the force measurement's low-pass filter (s): a 32 Hz sensor
/// bandwidth. The pad's damper makes the raw normal force `k Δl + d Δl̇` partly a velocity
/// measurement, so unfiltered the force gain acts as a damping `k_F d` (250 N s/m for k_F = 12.5,
/// d = 20 N s/m) held over each control period, far beyond what the light fingers tolerate at
/// 5 kHz; filtered, that term is a bounded stiffness `k_F d / τ_f` above 1/τ_f. The force loop
/// itself (the integral's time constant is seconds) is unaffected.
pub const FORCE_FILTER_TIME: f64 = 0.005;

/// The controller's own state, per finger: the filtered normal force and ∫ Δf_n.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerState {
    /// ∫₀ᵗ Δf_ni dζ per finger (N s).
    pub force_integrals: Vec<f64>,
    /// The low-pass filtered normal force per finger (N); `None` before the first measurement.
    pub filtered_forces: Vec<Option<f64>>,
}

/// Every buffer a control step needs (n = number of joints).
#[derive(Debug, Clone)]
pub struct ControllerWorkspace {
    /// Forward kinematics at the measured q.
    pub kinematics: KinematicsData,
    /// Forward kinematics at the planned q_d.
    pub reference_kinematics: KinematicsData,
    /// g(q) at the measured q (n).
    pub gravity: DVector<f64>,
    /// Scratch of [`gravity_torques`]: each joint's subtree weight and its moment (n).
    subtree_weights: Vec<[Vector3<f64>; 2]>,
    /// Per finger, the terms of (40) at the last step.
    pub fingers: Vec<FingerTerms>,
    /// The torques before the limit (n).
    pub command: DVector<f64>,
    /// Scratch: J_i at q and at q_d (6 × n).
    jacobian: Matrix6xX<f64>,
    reference_jacobian: Matrix6xX<f64>,
    /// The fingertip frames with the measured forces, for the joint PD's load compensation.
    tips: Vec<(FrameId, Vector3<f64>)>,
}

/// What one control step did besides computing torques.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControlReport {
    /// Joints whose command exceeded the torque limit and was clipped.
    pub saturated: usize,
}

impl Controller {
    /// A fresh state: every force integral zero.
    pub fn initial_state(&self) -> ControllerState {
        ControllerState {
            force_integrals: vec![0.0; self.fingers.len()],
            filtered_forces: vec![None; self.fingers.len()],
        }
    }

    /// A workspace for this controller on `model`.
    pub fn workspace(&self, model: &Model) -> ControllerWorkspace {
        ControllerWorkspace {
            kinematics: KinematicsData::new(model),
            reference_kinematics: KinematicsData::new(model),
            gravity: DVector::zeros(model.nq()),
            subtree_weights: vec![[Vector3::zeros(); 2]; model.nq()],
            fingers: vec![FingerTerms::default(); self.fingers.len()],
            command: DVector::zeros(model.nq()),
            jacobian: Matrix6xX::zeros(model.nq()),
            reference_jacobian: Matrix6xX::zeros(model.nq()),
            tips: self
                .fingers
                .iter()
                .map(|f| (f.tip_frame, Vector3::zeros()))
                .collect(),
        }
    }

    /// One control step: the torques `tau` (n) from the references and the measurements, the
    /// force integrals advanced by one period. Finger joints: (40); the others: the joint PD;
    /// every joint: + g(q); then the limit. Allocates nothing.
    pub fn step(
        &self,
        model: &Model,
        ws: &mut ControllerWorkspace,
        state: &mut ControllerState,
        reference: &Reference,
        measured: &Measurement,
        tau: &mut DVector<f64>,
    ) -> Result<ControlReport, ControlError> {
        for (what, x) in [
            ("q", measured.q),
            ("q̇", measured.v),
            ("q_d", reference.q),
            ("q̇_d", reference.v),
        ] {
            model.check_len(what, x.len())?;
            if !x.iter().all(|e| e.is_finite()) {
                return Err(ControlError::NonFinite { field: what });
            }
        }
        model.check_len("tau", tau.len())?;
        if measured.tips.len() != self.fingers.len() {
            return Err(ControlError::WrongForceCount {
                got: measured.tips.len(),
                expected: self.fingers.len(),
            });
        }
        if let Some(forces) = reference.forces {
            if forces.len() != self.fingers.len() {
                return Err(ControlError::WrongForceCount {
                    got: forces.len(),
                    expected: self.fingers.len(),
                });
            }
            if !forces.iter().all(|f| f.is_finite()) {
                return Err(ControlError::NonFinite {
                    field: "desired force f_d",
                });
            }
        }
        forward_kinematics(model, &mut ws.kinematics, measured.q)?;
        forward_kinematics(model, &mut ws.reference_kinematics, reference.q)?;
        gravity_torques(
            model,
            &ws.kinematics,
            &self.gravity,
            &mut ws.subtree_weights,
            &mut ws.gravity,
        );

        // Gravity on every joint, then each finger's J_iᵀ u_i on its joints (the wrist, shared by
        // both branches, gets the sum).
        ws.command.copy_from(&ws.gravity);
        let alpha = if self.force_filter > 0.0 {
            1.0 - (-self.period / self.force_filter).exp()
        } else {
            1.0
        };
        for (i, law) in self.fingers.iter().enumerate() {
            let tip = &measured.tips[i];
            if !tip.normal_force.is_finite() {
                return Err(ControlError::NonFinite {
                    field: "measured normal force",
                });
            }
            // f_n filtered (first order, exact discretization), starting at the first reading.
            let f_n = match state.filtered_forces[i] {
                Some(f) => f + alpha * (tip.normal_force - f),
                None => tip.normal_force,
            };
            state.filtered_forces[i] = Some(f_n);
            let desired_force = reference.forces.map_or(law.desired_force, |f| f[i]);
            let error = desired_force - f_n;
            state.force_integrals[i] += error * self.period;
            if reference.forces.is_some() && desired_force == 0.0 {
                // A finger the reference has let go (a passing): the integral it holds balanced
                // the position loop against the pad; on a free tip it would only offset it, so
                // it fades (a step would jolt the finger's joints). Decided by the reference,
                // not by the reading, so a biased or noisy sensor fades it all the same.
                state.force_integrals[i] *= (-self.period / RELEASED_INTEGRAL_FADE).exp();
            }
            let inputs = FingerInputs {
                model,
                space: self.motion_space,
                kin: &ws.kinematics,
                kin_d: &ws.reference_kinematics,
                v: measured.v,
                v_d: reference.v,
                desired_force,
                normal_force: f_n,
                normal: tip.normal,
                force_integral: state.force_integrals[i],
            };
            law.add_torques(
                &inputs,
                &mut ws.jacobian,
                &mut ws.reference_jacobian,
                &mut ws.fingers[i],
                &mut ws.command,
            );
            ws.tips[i].1 = tip.force;
        }
        if self.posture != Posture::default() {
            for k in 0..ws.command.len() {
                ws.command[k] += self.posture.torque(k, reference, measured);
            }
        }
        // The joint PD overwrites its joints (its own g(q) included), the posture's with them.
        self.joint_pd.torques(
            model,
            &ws.kinematics,
            measured.q,
            measured.v,
            reference.q,
            reference.v,
            &ws.gravity,
            &ws.tips,
            &mut ws.command,
        );

        let mut report = ControlReport::default();
        for (t, &c) in tau.iter_mut().zip(ws.command.iter()) {
            if !c.is_finite() {
                return Err(ControlError::NonFinite { field: "torque" });
            }
            *t = match self.torque_limit {
                Some(limit) if c.abs() > limit => {
                    report.saturated += 1;
                    c.clamp(-limit, limit)
                }
                _ => c,
            };
        }
        Ok(report)
    }
}

/// The generalized gravity `g(q) = ∂U/∂q` of (40), `U = −Σ_k m_k gᵀ c_k`, from the forward
/// kinematics the controller has computed anyway: `g_j = −Σ_{k ⊒ j} m_k gᵀ ∂c_k/∂q_j` with
/// `∂c_k/∂q_j = z_j × (c_k − o_j)` (revolute) or `z_j` (prismatic) — the same vector as
/// [`crate::dynamics::gravity`] (checked in the tests) without a second position stage.
///
/// One backward pass over the tree: each joint's subtree weight `F_j = Σ_{k ⊒ j} m_k g` and its
/// moment about Σ_b's origin `N_j = Σ_{k ⊒ j} c_k × m_k g` (children before parents, into
/// `subtree`, one entry per joint), then `g_j = −z_j · (N_j − o_j × F_j)` (revolute) or
/// `−z_j · F_j` (prismatic). Allocates nothing.
pub fn gravity_torques(
    model: &Model,
    kin: &KinematicsData,
    gravity: &Vector3<f64>,
    subtree: &mut [[Vector3<f64>; 2]],
    out: &mut DVector<f64>,
) {
    for (k, body) in model.joints.iter().enumerate() {
        let weight = gravity * body.inertia.mass;
        let c = kin.joint_placements[k] * nalgebra::Point3::from(body.inertia.com);
        subtree[k] = [weight, c.coords.cross(&weight)];
    }
    for (j, joint) in model.joints.iter().enumerate().rev() {
        let [force, moment] = subtree[j];
        let z = kin.joint_axes[j];
        out[j] = match joint.kind {
            JointKind::Revolute => {
                let o = kin.joint_placements[j].translation.vector;
                -z.dot(&(moment - o.cross(&force)))
            }
            JointKind::Prismatic => -z.dot(&force),
        };
        if let Some(p) = joint.parent {
            subtree[p.0][0] += force;
            subtree[p.0][1] += moment;
        }
    }
}

/// The time constant (s) with which a released finger's force integral fades once its force
/// reference is zero (a hand-to-hand passing).
pub const RELEASED_INTEGRAL_FADE: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{gravity, DynamicsData};
    use crate::model::random::random_tree;

    #[test]
    fn gravity_from_the_kinematics_is_the_dynamics_gravity() {
        let g = Vector3::new(0.4, -9.81, 1.3);
        for seed in 0..8 {
            let model = random_tree(6 + seed as usize, seed);
            let q = DVector::from_fn(model.nq(), |i, _| (i as f64 * 0.7 + seed as f64).sin());
            let mut kin = KinematicsData::new(&model);
            let mut data = DynamicsData::new(&model);
            let mut out = DVector::zeros(model.nq());
            let mut subtree = vec![[Vector3::zeros(); 2]; model.nq()];
            if let (Ok(()), Ok(())) = (
                forward_kinematics(&model, &mut kin, &q),
                gravity(&model, &mut data, &q, &g),
            ) {
                gravity_torques(&model, &kin, &g, &mut subtree, &mut out);
                let scale = data.gravity.amax().max(1e-9);
                assert!(
                    (&out - &data.gravity).amax() < 1e-12 * scale,
                    "seed {seed}: {out} vs {}",
                    data.gravity
                );
            } else {
                panic!("seed {seed}: kinematics or dynamics failed");
            }
        }
    }
}
