//! The controller (40), the simulated world and the hazard policy of a scenario, from its
//! `[controller]`, `[simulation]` and `[hazards]` tables, every value checked.

use super::build::Check;
use super::file::{OnHazardName, PoseName};
use super::{Scenario, ScenarioError};
use crate::control::{
    Controller, JointPd, ParallelForcePosition, PoseRows, Posture, FORCE_FILTER_TIME,
    ORIENTATION_LENGTH,
};
use crate::dynamics::{crba, DynamicsData};
use crate::hazards::{HazardPolicy, OnHazard};
use crate::input::number;
use crate::model::JointId;
use crate::sim::{
    whole_multiple, EndStops, Friction, PadContact, RigidObject, SimError, SimulationSettings,
    World,
};

impl Scenario {
    /// The timing of a simulated run from `[simulation]` (the paper's 0.2 ms RK4 step with
    /// control at every step if the table is missing).
    pub fn simulation_settings(&self) -> Result<SimulationSettings, ScenarioError> {
        /// The most RK4 steps in one control period (the case study takes one).
        const MAX_STEPS_PER_CONTROL: usize = 10_000;
        let c = Check { file: &self.name };
        let Some(s) = &self.file.simulation else {
            return Ok(SimulationSettings::PAPER);
        };
        c.positive("simulation.step", s.step)?;
        c.positive("simulation.control_period", s.control_period)?;
        match whole_multiple(s.control_period, s.step) {
            None => {
                return Err(c.invalid(
                    "simulation.control_period",
                    number(s.control_period),
                    format!("a whole multiple of simulation.step = {} s", number(s.step)),
                ))
            }
            Some(steps) if steps > MAX_STEPS_PER_CONTROL => {
                return Err(c.invalid(
                    "simulation.step",
                    number(s.step),
                    format!(
                        "at most {MAX_STEPS_PER_CONTROL} RK4 steps per control period (simulation.control_period = {} s)",
                        number(s.control_period)
                    ),
                ))
            }
            Some(_) => {}
        }
        if s.record_every == 0 {
            return Err(c.invalid("simulation.record_every", 0, "a count >= 1"));
        }
        Ok(SimulationSettings {
            step: s.step,
            control_period: s.control_period,
            record_every: s.record_every,
        })
    }

    /// What a run does on each hazard, from `[hazards]` (every one "continue" by default but
    /// `left_chart`, "stop").
    pub fn hazard_policy(&self) -> HazardPolicy {
        let h = &self.file.hazards;
        let on = |name: OnHazardName| match name {
            OnHazardName::Stop => OnHazard::Stop,
            OnHazardName::Continue => OnHazard::Continue,
        };
        HazardPolicy {
            singular_step: on(h.singular_step),
            task_rank: on(h.task_rank),
            joint_limit: on(h.joint_limit),
            contact_lost: on(h.contact_lost),
            left_chart: on(h.left_chart),
        }
    }

    /// The simulated world: the scenario's robot and object, one pad per contact with the
    /// object's friction coefficient (the pad's shear stiffness and damping taken equal to its
    /// normal k and d: the file has no separate values), gravity, the RK4 step, the joints' end
    /// stops (`simulation.end_stop_stiffness`, `end_stop_damping`; default [`EndStops::SERVO`]).
    pub fn world(&self) -> Result<World, ScenarioError> {
        let settings = self.simulation_settings()?;
        let friction = self.file.object.friction;
        let contacts = self
            .grasp
            .fingers
            .iter()
            .map(|f| PadContact {
                name: f.name.clone(),
                tip_frame: f.tip_frame,
                pad: f.pad,
                friction: Friction {
                    coefficient: friction,
                    stiffness: f.pad.stiffness,
                    damping: f.pad.damping,
                },
            })
            .collect();
        let object = RigidObject {
            shape: self.grasp.object.clone(),
            mass: self.file.object.mass,
            inertia: self.object_inertia,
        };
        let c = Check { file: &self.name };
        let section = self.file.simulation.as_ref();
        let mut end_stops = EndStops::SERVO;
        if let Some(k) = section.and_then(|s| s.end_stop_stiffness) {
            end_stops.stiffness = c.non_negative("simulation.end_stop_stiffness", k)?;
        }
        if let Some(d) = section.and_then(|s| s.end_stop_damping) {
            end_stops.damping = c.non_negative("simulation.end_stop_damping", d)?;
        }
        World::new(
            self.model.clone(),
            object,
            contacts,
            self.gravity,
            self.grasp.motion_space,
            settings.step,
        )
        .and_then(|w| w.with_end_stops(end_stops))
        .map_err(|e| self.sim_error(e))
    }

    /// The controller (40) from `[controller]`. Each finger's law works relative to its palm as
    /// the arm carries it: the joint carrying the palm frame is the wrist, the first joint of
    /// every branch on that palm, and the pose is taken in the body of the wrist's parent (see
    /// [`crate::control::parallel_force_position`]); the remaining joints (the arms) follow the
    /// joint PD with the arm gains, but for those of a hand's idle fingers (carried by a
    /// contact's wrist, in no contact's chain), which keep the posture PD alone (so a palm frame
    /// must be the hand's: one high in the tree would make other limbs idle fingers). The arm
    /// damping is checked against the lightest joint it drives, and idle fingers need a posture
    /// PD. The orientation length of the pose coordinates is
    /// [`ORIENTATION_LENGTH`] and the force measurement is filtered with [`FORCE_FILTER_TIME`] (the
    /// file has no fields for them).
    pub fn controller(&self) -> Result<Controller, ScenarioError> {
        let c = Check { file: &self.name };
        let s = self.file.controller.as_ref().ok_or_else(|| {
            c.invalid(
                "controller",
                "(missing)",
                "a [controller] table (see scenarios/paper.toml) for the closed loop; without one, plan alone (`ambidex run --planner-only`, `Scenario.plan()`)",
            )
        })?;
        c.positive("controller.kp", s.kp)?;
        c.positive("controller.kd", s.kd)?;
        c.len(
            "controller.force_gains",
            s.force_gains.len(),
            self.grasp.fingers.len(),
            "one k_F per finger of [[contacts]]",
        )?;
        for (i, k) in s.force_gains.iter().enumerate() {
            c.non_negative(format!("controller.force_gains[{i}]"), *k)?;
        }
        c.non_negative("controller.integral_gain", s.integral_gain)?;
        c.non_negative("controller.arm_kp", s.arm_kp)?;
        c.non_negative("controller.arm_kd", s.arm_kd)?;
        if let Some(limit) = s.torque_limit {
            c.positive("controller.torque_limit", limit)?;
        }
        c.non_negative("controller.posture_kp", s.posture_kp)?;
        c.non_negative("controller.posture_kd", s.posture_kd)?;
        let rows = match s.pose {
            PoseName::Full => PoseRows::Full,
            PoseName::Position => PoseRows::Position,
        };
        let period = self.simulation_settings()?.control_period;

        let mut finger_joints: Vec<JointId> = Vec::new();
        let mut wrists: Vec<JointId> = Vec::new();
        let mut fingers = Vec::with_capacity(self.grasp.fingers.len());
        for (i, f) in self.grasp.fingers.iter().enumerate() {
            let tip = self.model.frame_support(f.tip_frame);
            let palm = self.model.frame_support(f.palm_frame);
            if palm.len() > tip.len() || tip[..palm.len()] != *palm {
                return Err(c.invalid(
                    format!("contacts[{i}].palm_frame"),
                    format!("\"{}\"", self.model.frame(f.palm_frame).name),
                    format!(
                        "a frame on the chain from the base to the tip frame \"{}\" (the palm carrying the finger)",
                        self.model.frame(f.tip_frame).name
                    ),
                ));
            }
            // The wrist is the joint carrying the palm; Σ_h is fixed to its parent's body.
            let reference_joint = palm.len().checked_sub(2).map(|k| palm[k]);
            let base = palm.len().saturating_sub(1);
            let joints = tip[base..].to_vec();
            if joints.len() <= usize::from(!palm.is_empty()) {
                return Err(c.invalid(
                    format!("contacts[{i}].palm_frame"),
                    format!("\"{}\"", self.model.frame(f.palm_frame).name),
                    "a palm with at least one finger joint between it and the tip",
                ));
            }
            finger_joints.extend(&joints);
            wrists.extend(palm.last());
            fingers.push(ParallelForcePosition {
                finger: f.name.clone(),
                tip_frame: f.tip_frame,
                reference_joint,
                joints,
                kp: s.kp,
                kd: s.kd,
                force_gain: s.force_gains[i],
                integral_gain: s.integral_gain,
                desired_force: self.desired_forces[i].abs(),
                orientation_length: ORIENTATION_LENGTH,
                rows,
            });
        }
        // The arms: every joint no finger's law drives, but for the joints of a hand's idle
        // fingers (beyond a contact's wrist, in no contact's chain). Those are finger joints
        // too: they keep the posture PD toward the plan with g(q), as the contact fingers'
        // joints do, since the arm's gains would overpower a phalanx held over a control period.
        let (idle, others): (Vec<JointId>, Vec<JointId>) = (0..self.model.nq())
            .map(JointId)
            .filter(|j| !finger_joints.contains(j))
            .partition(|j| wrists.iter().any(|w| self.model.supports(*w, *j)));
        let unset = [("posture_kp", s.posture_kp), ("posture_kd", s.posture_kd)]
            .into_iter()
            .find(|(_, gain)| *gain == 0.0);
        if let Some((name, gain)) = unset.filter(|_| !idle.is_empty()) {
            return Err(c.invalid(
                format!("controller.{name}"),
                number(gain),
                format!(
                    "a posture PD (posture_kp and posture_kd > 0) for the idle finger joints {}: they touch nothing, so only it holds them (0.5 N m/rad and 0.005 N m s/rad, as in scenarios/ball_carry.toml)",
                    self.joint_list(&idle)
                ),
            ));
        }
        self.check_arm_damping(&c, s.arm_kd, period, &others)?;
        Ok(Controller {
            fingers,
            joint_pd: JointPd {
                joints: others,
                kp: s.arm_kp,
                kd: s.arm_kd,
            },
            posture: Posture {
                kp: s.posture_kp,
                kd: s.posture_kd,
            },
            motion_space: self.grasp.motion_space,
            gravity: self.gravity,
            period,
            torque_limit: s.torque_limit,
            force_filter: FORCE_FILTER_TIME,
        })
    }

    /// Refuses an arm damping that the control period makes unstable on one of `joints`: a PD
    /// torque held over T acts on a joint of inertia M_jj like explicit Euler, which diverges
    /// once k_d T / M_jj ≥ 2 (M at the initial q, its diagonal: a light joint under the arm's
    /// gains, such as the fingers of a hand with no contact, diverges within milliseconds).
    fn check_arm_damping(
        &self,
        c: &Check,
        kd: f64,
        period: f64,
        joints: &[JointId],
    ) -> Result<(), ScenarioError> {
        let mut data = DynamicsData::new(&self.model);
        crba(&self.model, &mut data, &self.initial_state.q)
            .map_err(|e| c.invalid("initial.q", "(the mass matrix)", e.to_string()))?;
        // The lightest joint bounds the damping.
        let lightest = joints
            .iter()
            .map(|j| (data.mass_matrix[(j.0, j.0)], j))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((inertia, j)) = lightest {
            if kd * period >= 2.0 * inertia {
                return Err(c.invalid(
                    "controller.arm_kd",
                    number(kd),
                    format!(
                        "a damping below {} for joint '{}': its inertia is {} kg m² (kg if prismatic) at the initial q, and held over the control period T = {} s the arm PD diverges once k_d T / M_jj ≥ 2; lower arm_kd, or give the joint's finger a contact (a hand's idle fingers then take the posture PD)",
                        number(2.0 * inertia / period),
                        self.model.joints[j.0].name,
                        number(inertia),
                        number(period)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The names of `joints`, quoted and comma-separated.
    fn joint_list(&self, joints: &[JointId]) -> String {
        joints
            .iter()
            .map(|j| format!("'{}'", self.model.joints[j.0].name))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn sim_error(&self, e: SimError) -> ScenarioError {
        let c = Check { file: &self.name };
        match e {
            SimError::BadWorld {
                field,
                value,
                expected,
            } => c.invalid(field, value, expected),
            other => c.invalid("simulation", "(world)", other.to_string()),
        }
    }
}
