//! The scenario file format (TOML), as serde structures. Every table rejects unknown fields;
//! values are range-checked when the scenario is built ([`super::Scenario`]). The README documents
//! each field.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::contact::ContactVariable;

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// A short name (used in reports).
    pub name: String,
    /// What the scenario is.
    #[serde(default)]
    pub description: String,
    /// `"planar"` (vx, vy, ωz: the paper's case study) or `"spatial"`.
    pub motion_space: MotionSpaceName,
    /// Gravity in Σ_b (m/s²).
    #[serde(default = "default_gravity", deserialize_with = "exact::array")]
    pub gravity: [f64; 3],
    /// The robot.
    pub robot: RobotSection,
    /// The object.
    pub object: ObjectSection,
    /// One entry per finger, in the paper's finger order.
    pub contacts: Vec<ContactSection>,
    /// The initial configuration.
    pub initial: InitialSection,
    /// The motion planner (39).
    #[serde(default)]
    pub planner: Option<PlannerSection>,
    /// The parallel force/position controller (40).
    #[serde(default)]
    pub controller: Option<ControllerSection>,
    /// The dynamic simulation.
    #[serde(default)]
    pub simulation: Option<SimulationSection>,
    /// What a run does on each numerical hazard (see [`crate::hazards`]).
    #[serde(default)]
    pub hazards: HazardsSection,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// The motion space by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionSpaceName {
    /// (vx, vy, ωz).
    Planar,
    /// All six twist components.
    Spatial,
}

/// The robot: a URDF file or an inline tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// A URDF file, relative to the scenario file. Exclusive with `joints`.
    #[serde(default)]
    pub urdf: Option<String>,
    /// Inline joints, parents before children.
    #[serde(default)]
    pub joints: Vec<JointSection>,
    /// Extra named frames (palms, fingertips) on inline or URDF bodies.
    #[serde(default)]
    pub frames: Vec<FrameSection>,
}

/// A placement: translation and URDF-style roll-pitch-yaw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OriginSection {
    /// Translation (m).
    #[serde(default, deserialize_with = "exact::array")]
    pub xyz: [f64; 3],
    /// Fixed-axis roll, pitch, yaw (rad), as in URDF.
    #[serde(default, deserialize_with = "exact::array")]
    pub rpy: [f64; 3],
}

/// An inline joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSection {
    /// Unique name.
    pub name: String,
    /// `"revolute"` or `"prismatic"`.
    #[serde(rename = "type")]
    pub kind: JointKindName,
    /// The parent joint's name; omitted for a joint on the base.
    #[serde(default)]
    pub parent: Option<String>,
    /// Placement in the parent joint's frame at q = 0.
    #[serde(default)]
    pub origin: OriginSection,
    /// Joint axis in the joint frame.
    #[serde(deserialize_with = "exact::array")]
    pub axis: [f64; 3],
    /// Position limits (rad or m) and effort/velocity limits.
    #[serde(default)]
    pub limits: Option<LimitsSection>,
    /// The moved body's inertia.
    #[serde(default)]
    pub inertia: Option<InertiaSection>,
    /// The actuator's reflected inertia on this joint (kg m², or kg for a prismatic joint):
    /// N² J_rotor behind an N:1 gear. 0 if omitted.
    #[serde(default)]
    pub armature: f64,
}

/// Joint kinds by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKindName {
    /// Rotation about the axis.
    Revolute,
    /// Translation along the axis.
    Prismatic,
}

/// Joint limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Lower position limit.
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Largest |τ| (N m or N).
    #[serde(default)]
    pub effort: Option<f64>,
    /// Largest |q̇|.
    #[serde(default)]
    pub velocity: Option<f64>,
}

/// A body's inertia.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaSection {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the joint frame (m).
    #[serde(default, deserialize_with = "exact::array")]
    pub com: [f64; 3],
    /// Principal moments about the centre of mass, joint-frame axes (kg m²):
    /// [ixx, iyy, izz].
    #[serde(deserialize_with = "exact::array")]
    pub diagonal: [f64; 3],
}

/// A named frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSection {
    /// Unique name.
    pub name: String,
    /// The joint (inline) or frame/link (URDF or inline) it is fixed to.
    pub parent: String,
    /// Placement relative to the parent.
    #[serde(default)]
    pub origin: OriginSection,
}

/// The object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSection {
    /// Its surface.
    pub shape: ShapeSection,
    /// Mass (kg).
    pub mass: f64,
    /// Principal moments of inertia about the centre of mass (kg m²); default: those of a
    /// solid of the shape and mass.
    #[serde(default, deserialize_with = "exact::option")]
    pub inertia: Option<[f64; 3]>,
    /// Initial pose of Σ_o in Σ_b; also the desired pose unless `trajectory` says otherwise.
    pub pose: OriginSection,
    /// The desired object motion (T_od, v_od) of (26); without it the object is held at `pose`.
    #[serde(default)]
    pub trajectory: Option<TrajectorySection>,
    /// Coulomb friction coefficient between pads and object.
    #[serde(default = "default_friction")]
    pub friction: f64,
}

/// A desired object motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectorySection {
    /// From `object.pose` to `goal` over [start_time, end_time] along the minimum-jerk profile
    /// of the pose coordinates (position and the motion space's angles), then held.
    MinimumJerk {
        /// The pose to reach.
        goal: OriginSection,
        /// When the motion starts (s).
        start_time: f64,
        /// When it ends (s), within `planner.duration` (a shorter `--duration` ends the run
        /// partway along the motion).
        end_time: f64,
    },
}

fn default_friction() -> f64 {
    0.8
}

/// Object shapes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSection {
    /// A box with half extents (m); optional per-face chart origin offsets along c_u (m).
    Box {
        /// Half extents [a, b, c] (m).
        #[serde(deserialize_with = "exact::array")]
        half_extents: [f64; 3],
        /// Face name ("+x", "-y", ...) to the offset of its chart origin along ĉ_u (m).
        #[serde(default)]
        face_origins: BTreeMap<String, f64>,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// An ellipsoid.
    Ellipsoid {
        /// Semi-axes (m).
        #[serde(deserialize_with = "exact::array")]
        semi_axes: [f64; 3],
    },
    /// The side of a cylinder about z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half length (m).
        half_length: f64,
    },
}

/// One finger's contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// The finger's name (e.g. "finger1").
    pub finger: String,
    /// The robot frame at the finger's rigid tip, o_f of (8).
    pub tip_frame: String,
    /// The palm frame Σ_h the finger's controller works in.
    pub palm_frame: String,
    /// The object chart it touches (box: "+x", "-x", "+y", "-y", "+z", "-z"; other shapes:
    /// their chart's name).
    pub chart: String,
    /// The elastic pad.
    pub pad: PadSection,
    /// Desired normal force f_d (N); the sign follows the paper's convention for opposite
    /// sides and does not change the magnitude pressed.
    pub desired_force: f64,
    /// f_d over time (hand-to-hand passing): knots `[t, f]` (s, N), joined by quintic
    /// smoothsteps; the first knot's force is `desired_force`, and f_d stays at the last
    /// knot's. A finger whose schedule ends at 0 lets go of the object.
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "exact::knots"
    )]
    pub force_schedule: Vec<[f64; 2]>,
    /// How far a released tip backs off beyond the unloaded pad: knots `[t, s]` (s, m), the
    /// first at s = 0 and no earlier than the force schedule's last knot, which must be 0.
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "exact::knots"
    )]
    pub standoff_schedule: Vec<[f64; 2]>,
    /// The free contact variables: any of "u", "v", "theta1", "theta2", "theta3".
    pub free: Vec<String>,
    /// Where the tip touches initially, ξ = [u, v] on the chart (used with
    /// `initial.solve = true`).
    #[serde(default, deserialize_with = "exact::option")]
    pub xi: Option<[f64; 2]>,
}

/// Pad parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PadSection {
    /// Rest length l (m).
    pub rest_length: f64,
    /// Stiffness k (N/m).
    pub stiffness: f64,
    /// Damping (N s/m).
    pub damping: f64,
}

/// The initial configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSection {
    /// Joint positions (rad or m) in model order; with `solve`, the initial guess.
    pub q: Vec<f64>,
    /// Solve for q so that every tip touches its `xi` with the desired pad compression.
    #[serde(default)]
    pub solve: bool,
}

/// The planner (39).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerSection {
    /// Task duration (s).
    pub duration: f64,
    /// Planner period T (s), the integration step of q̃_d.
    pub period: f64,
    /// K_o = object_gain · I of (26).
    pub object_gain: f64,
    /// Weights of W in J̃† = W⁻¹J̃ᵀ(J̃W⁻¹J̃ᵀ)⁻¹ by joint name; others weigh `default_weight`.
    #[serde(default)]
    pub joint_weights: BTreeMap<String, f64>,
    /// Weight of every joint not in `joint_weights`.
    #[serde(default = "one")]
    pub default_weight: f64,
    /// Weight of every free contact variable; default: `default_weight`.
    #[serde(default)]
    pub contact_weight: Option<f64>,
    /// Damping λ of the pseudo-inverses (0: the paper's exact inverse).
    #[serde(default)]
    pub damping: f64,
    /// "augmented" (28) or "successive": how a secondary task is projected below the tasks
    /// above it.
    #[serde(default = "augmented")]
    pub priority: String,
    /// Damping λ_t of secondary-task rows in the null projectors (0: exact).
    #[serde(default)]
    pub task_damping: f64,
    /// k_∇ of (31).
    pub constraint_gain: f64,
    /// Supervisor thresholds and transition rate, (33), (37), (38).
    pub supervisor: SupervisorSection,
    /// Secondary tasks in priority order (the main task is priority 1; these are 2, 3, ...).
    #[serde(default)]
    pub tasks: Vec<TaskSection>,
    /// Constraints, (30).
    #[serde(default)]
    pub constraints: Vec<ConstraintSection>,
    /// Smallest tip-to-tip distance allowed anywhere in the run (m), a check on the result.
    #[serde(default)]
    pub physical_clearance: Option<f64>,
}

fn tips() -> String {
    "tips".to_string()
}

fn augmented() -> String {
    "augmented".to_string()
}

fn one() -> f64 {
    1.0
}

fn two() -> usize {
    2
}

/// The task supervisor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupervisorSection {
    /// C̄ of (33): remove a task when the predicted cost reaches it.
    pub remove_threshold: f64,
    /// C̲ of (37): reinsert a task when its predicted cost stays at or below it.
    pub insert_threshold: f64,
    /// μ of (38) (1/s); 0 switches instantly.
    pub transition_rate: f64,
    /// "exponential" (the paper's (38), the default) or "critically_damped" (ρ̇ continuous
    /// too).
    #[serde(default = "exponential")]
    pub transition_profile: String,
}

fn exponential() -> String {
    "exponential".to_string()
}

/// A secondary task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TaskSection {
    /// Unit frictionless equilibrium (68)-(70): drive ε_f and/or ε_m to zero.
    FrictionlessEquilibrium {
        /// Which residuals: "force", "moment" or both.
        residuals: Vec<String>,
        /// k_t (scalar gain).
        gain: f64,
    },
    /// Grasp quality by symmetric placement (71).
    SymmetricPlacement {
        /// The sliding fingers.
        fingers: Vec<String>,
        /// The chart coordinate ξ_i the task places: "u" (the default, the case study's) or
        /// "v" (beyond the paper: a second task on a 2D chart places the other coordinate).
        #[serde(default = "ContactVariable::first")]
        coordinate: ContactVariable,
        /// ξ_d per finger (that chart coordinate, m).
        desired: Vec<f64>,
        /// Activation thresholds ξ̄ (m).
        thresholds: Vec<f64>,
        /// K_t = gain · I.
        gain: f64,
    },
    /// Manipulability (72)-(74).
    Manipulability {
        /// "full" (72) or "simplified" (73).
        index: String,
        /// Per index: the fingers (full) or the joints whose sines enter (simplified).
        groups: Vec<Vec<String>>,
        /// w_d per index.
        desired: Vec<f64>,
        /// Activation thresholds w̄.
        thresholds: Vec<f64>,
        /// K_t = gain · I.
        gain: f64,
    },
}

/// A constraint cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ConstraintSection {
    /// Joint limits (75).
    JointLimits {
        /// Safe lower bound q̲ (rad), all joints (the paper's); with `upper`, instead of
        /// `margin`.
        #[serde(default)]
        lower: Option<f64>,
        /// Safe upper bound q̄ (rad), all joints.
        #[serde(default)]
        upper: Option<f64>,
        /// Instead of `lower` and `upper`: each joint's safe range is its own mechanical range
        /// shrunk by this margin at both ends (rad, or m for a prismatic joint), for robots
        /// whose joints have different limits.
        #[serde(default)]
        margin: Option<f64>,
        /// δ of (75).
        delta: f64,
        /// k_j of (75).
        k: f64,
        /// γ of (30).
        #[serde(default = "one")]
        weight: f64,
    },
    /// Finger collision avoidance (76)-(77).
    FingerCollision {
        /// d_s (m).
        safety_distance: f64,
        /// k_{ii'} for every pair.
        gain: f64,
        /// γ of (30).
        #[serde(default = "one")]
        weight: f64,
        /// Between which points: "tips" (the finger frames, by forward kinematics) or
        /// "on_object" (where the contact variables put the finger frames on the object at its
        /// initial, desired pose).
        #[serde(default = "tips")]
        points: String,
    },
    /// Finger–object clearance (beyond the paper): a barrier k (d_s/d − 1)² between points along the
    /// finger links and the object's surface.
    ObjectClearance {
        /// d_s (m): the distance the finger links keep from the surface.
        clearance: f64,
        /// k.
        gain: f64,
        /// γ of (30).
        #[serde(default = "one")]
        weight: f64,
        /// Points measured per link, evenly spaced from its joint towards its end.
        #[serde(default = "two")]
        points_per_link: usize,
    },
}

/// The controller (40).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// K_P = kp · I (N/m).
    pub kp: f64,
    /// K_D = kd · I (N s/m).
    pub kd: f64,
    /// k_F per finger.
    pub force_gains: Vec<f64>,
    /// k_I (1/s).
    pub integral_gain: f64,
    /// Joint PD of the arm joints: stiffness (N m/rad).
    pub arm_kp: f64,
    /// Joint PD of the arm joints: damping (N m s/rad).
    pub arm_kd: f64,
    /// Optional |τ| limit applied to every joint (N m).
    #[serde(default)]
    pub torque_limit: Option<f64>,
    /// Which pose coordinates (40) regulates: "full" (the motion space's pose, the paper's) or
    /// "position" (the finger frame's position alone).
    #[serde(default)]
    pub pose: PoseName,
    /// Posture PD on the finger joints, added to (40): stiffness (N m/rad).
    #[serde(default)]
    pub posture_kp: f64,
    /// Posture PD on the finger joints: damping (N m s/rad).
    #[serde(default)]
    pub posture_kd: f64,
}

/// The pose rows of (40), see [`crate::control::PoseRows`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseName {
    /// The motion space's whole pose.
    #[default]
    Full,
    /// The finger frame's position.
    Position,
}

/// The simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// RK4 step (s).
    pub step: f64,
    /// Control period (s); a multiple of the step.
    pub control_period: f64,
    /// Record every this many control periods.
    #[serde(default = "one_usize")]
    pub record_every: usize,
    /// Stiffness of the joints' end stops at their position limits (N m/rad).
    #[serde(default)]
    pub end_stop_stiffness: Option<f64>,
    /// Damping of the end stops (N m s/rad).
    #[serde(default)]
    pub end_stop_damping: Option<f64>,
}

/// `[hazards]`: `"stop"` or `"continue"` per hazard (default continue, but stop for
/// `left_chart`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HazardsSection {
    /// A (near) singular main-task Jacobian.
    #[serde(default)]
    pub singular_step: OnHazardName,
    /// A secondary task's Jacobian of zero rank.
    #[serde(default)]
    pub task_rank: OnHazardName,
    /// A planned or simulated joint at its mechanical limit.
    #[serde(default)]
    pub joint_limit: OnHazardName,
    /// A contact lost in the simulator.
    #[serde(default)]
    pub contact_lost: OnHazardName,
    /// A sliding contact leaving its chart (default "stop").
    #[serde(default = "stop")]
    pub left_chart: OnHazardName,
}

impl Default for HazardsSection {
    fn default() -> Self {
        Self {
            singular_step: OnHazardName::Continue,
            task_rank: OnHazardName::Continue,
            joint_limit: OnHazardName::Continue,
            contact_lost: OnHazardName::Continue,
            left_chart: OnHazardName::Stop,
        }
    }
}

fn stop() -> OnHazardName {
    OnHazardName::Stop
}

/// What a run does on a hazard, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnHazardName {
    /// Stop with an error naming the hazard.
    Stop,
    /// Log it and go on in its degraded mode.
    #[default]
    Continue,
}

fn one_usize() -> usize {
    1
}

/// Fixed-length number arrays read exactly: serde's arrays take the first N entries of a
/// longer TOML array and drop the rest, so `xi = [0.03, 0.0, 5.0]` would load as
/// `[0.03, 0.0]` without a word.
mod exact {
    use serde::de::{Deserialize, Deserializer, Error};

    fn sized<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
        let found = v.len();
        v.try_into()
            .map_err(|_| E::custom(format!("expected {N} numbers, found {found}")))
    }

    /// `[f64; N]` from an array of exactly N numbers.
    pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        sized(Vec::deserialize(d)?)
    }

    /// [`array`], optional.
    pub fn option<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[f64; N]>, D::Error> {
        Option::<Vec<f64>>::deserialize(d)?.map(sized).transpose()
    }

    /// Schedule knots `[t, x]`, each exactly two numbers.
    pub fn knots<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
        Vec::<Vec<f64>>::deserialize(d)?
            .into_iter()
            .map(sized)
            .collect()
    }
}
