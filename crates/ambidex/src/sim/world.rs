//! [`World`]: everything the simulator takes as the truth, fixed during a run.

use nalgebra::{DVector, Vector3};

use super::contact::PadContact;
use super::object::RigidObject;
use super::planar_tree::{PlanarPoint, PlanarTree};
use super::robot::{Engine, ROOT};
use super::SimError;
use crate::dynamics::{crba, DynamicsData};
use crate::kinematics::{forward_kinematics, KinematicsData, MotionSpace};
use crate::model::Model;
use crate::surface::Shape;

/// Where a contact's finger point o_f sits on the robot, derived once from the model: the
/// joint whose body carries the tip frame and the frame origin in that joint's motion frame
/// (the frame [`DynamicsData::rotations`] describes), or a fixed point for a frame on the base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TipMount {
    /// Fixed to joint `joint`'s body, `offset` in its motion frame (m).
    Body {
        /// The carrying joint's index.
        joint: usize,
        /// o_f in the joint's motion frame (m).
        offset: Vector3<f64>,
        /// The same point for the planar fast path.
        planar: PlanarPoint,
    },
    /// Fixed to the base at this point of Σ_b (m).
    Base(Vector3<f64>),
}

/// The joints' end stops: where a joint passes its mechanical limit (the model's
/// [`crate::model::JointLimits`]) a unilateral spring-damper pushes it back,
/// `τ = max(0, k (q_lo − q) − d q̇)` below the lower limit and `min(0, k (q_hi − q) − d q̇)` above
/// the upper one: zero at the limit, so the torque is continuous in the state (what RK4 needs),
/// and never pulling the joint into the stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndStops {
    /// k (N m/rad or N/m).
    pub stiffness: f64,
    /// d (N m s/rad or N s/m).
    pub damping: f64,
}

impl EndStops {
    /// A servo's hard stop, soft enough for the 0.2 ms step: k = 50 N m/rad holds the case
    /// study's 1.5 N m torque limit 0.03 rad past the limit; on the case study's lightest
    /// distal link (M_jj ≈ 6e-6 kg m²) it rings at ≈2900 rad/s (ω h = 0.58 at h = 0.2 ms) and
    /// d = 0.02 N m s/rad damps it at ζ ≈ 0.6 with d h / M_jj = 0.67, both well inside RK4's
    /// stability region (|λ h| < 2.8).
    pub const SERVO: Self = Self {
        stiffness: 50.0,
        damping: 0.02,
    };

    /// No end stops: joints pass their limits freely (a conservative world).
    pub const NONE: Self = Self {
        stiffness: 0.0,
        damping: 0.0,
    };
}

/// The simulated world: the true robot, object and pads, gravity, the motion space and the
/// integration step. Immutable during a run; build it with [`World::new`] (or
/// [`crate::scenario::Scenario::world`]).
#[derive(Debug, Clone)]
pub struct World {
    /// The robot: a fixed-base tree driven by joint torques.
    pub model: Model,
    /// The manipulated object.
    pub object: RigidObject,
    /// One elastic-pad contact per fingertip, in the paper's finger order.
    pub contacts: Vec<PadContact>,
    /// Gravity in Σ_b (m/s²).
    pub gravity: Vector3<f64>,
    /// `Planar`: the object is held to x, y and the rotation about z (the robot's motion is
    /// whatever its joints allow). `Spatial`: the object moves freely.
    pub motion_space: MotionSpace,
    /// The Runge-Kutta 4 step (s).
    pub step: f64,
    /// The joints' end stops at the model's position limits.
    pub end_stops: EndStops,
    /// Per contact, where its finger point is mounted.
    pub(crate) mounts: Vec<TipMount>,
    /// The implementation of the robot's dynamics.
    pub(crate) engine: Engine,
    /// Each joint's parent ([`super::robot::ROOT`] for a root), for the sparse factorization.
    pub(crate) parents: Vec<usize>,
}

impl World {
    /// A world, every value checked.
    pub fn new(
        model: Model,
        object: RigidObject,
        contacts: Vec<PadContact>,
        gravity: Vector3<f64>,
        motion_space: MotionSpace,
        step: f64,
    ) -> Result<Self, SimError> {
        let bad = |field: String, value: String, expected: &str| SimError::BadWorld {
            field,
            value,
            expected: expected.to_string(),
        };
        if !(step.is_finite() && step > 0.0) {
            return Err(bad(
                "step".into(),
                step.to_string(),
                "a finite step > 0 (s)",
            ));
        }
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(bad(
                "gravity".into(),
                format!("{:?}", gravity.as_slice()),
                "finite numbers (m/s²)",
            ));
        }
        object.check()?;
        for (i, c) in contacts.iter().enumerate() {
            if c.tip_frame.0 >= model.frames.len() {
                return Err(bad(
                    format!("contacts[{i}].tip_frame"),
                    format!("#{}", c.tip_frame.0),
                    "a frame of the robot model",
                ));
            }
            c.check(i)?;
        }
        let mounts = tip_mounts(&model, &contacts)?;
        let engine = PlanarTree::new(&model).map_or(Engine::General, Engine::Planar);
        let parents = model
            .joints
            .iter()
            .map(|j| j.parent.map_or(ROOT, |p| p.0))
            .collect();
        Ok(Self {
            model,
            object,
            contacts,
            gravity,
            motion_space,
            step,
            end_stops: EndStops::SERVO,
            mounts,
            engine,
            parents,
        })
    }

    /// The robot alone, for its rigid-body motion `M q̈ + C q̇ + g = τ` under the simulator's
    /// RK4 and end stops (`ambidex simulate`, compared with MuJoCo's RK4): no contacts, and in
    /// the object's place a 1 kg ball of 0.1 m radius that nothing touches (it falls freely and
    /// does not act on the robot).
    pub fn robot_only(model: Model, gravity: Vector3<f64>, step: f64) -> Result<Self, SimError> {
        let ball = RigidObject {
            shape: Shape::sphere(0.1).map_err(|e| SimError::BadWorld {
                field: "object".into(),
                value: "a 0.1 m ball".into(),
                expected: e.to_string(),
            })?,
            mass: 1.0,
            inertia: Vector3::from_element(0.004),
        };
        Self::new(model, ball, Vec::new(), gravity, MotionSpace::Spatial, step)
    }

    /// The same world with other end stops (each value finite and ≥ 0).
    pub fn with_end_stops(mut self, end_stops: EndStops) -> Result<Self, SimError> {
        for (field, value) in [
            ("end_stop_stiffness", end_stops.stiffness),
            ("end_stop_damping", end_stops.damping),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::BadWorld {
                    field: field.into(),
                    value: value.to_string(),
                    expected: "a finite value >= 0".into(),
                });
            }
        }
        self.end_stops = end_stops;
        Ok(self)
    }

    /// Whether the robot's dynamics use the planar fast path ([`super::planar_tree`]): chosen by
    /// [`World::new`] when every joint is revolute about ±ẑ.
    pub fn uses_planar_dynamics(&self) -> bool {
        matches!(self.engine, Engine::Planar(_))
    }

    /// The same world computing the robot's dynamics with [`crate::dynamics`] (for comparisons).
    pub fn with_general_dynamics(mut self) -> Self {
        self.engine = Engine::General;
        self
    }

    /// Number of robot joints.
    pub fn nq(&self) -> usize {
        self.model.nq()
    }
}

/// Each tip frame's origin in the motion frame of the joint carrying it, read off one
/// evaluation of forward kinematics and of the dynamics' position stage at q = 0:
/// `offset = R_mᵀ (o_f − o_j)`, constant because both move with the body.
fn tip_mounts(model: &Model, contacts: &[PadContact]) -> Result<Vec<TipMount>, SimError> {
    let q = DVector::zeros(model.nq());
    let mut kin = KinematicsData::new(model);
    forward_kinematics(model, &mut kin, &q).map_err(|source| SimError::Dynamics {
        t: 0.0,
        source: source.into(),
    })?;
    let mut dyn_data = DynamicsData::new(model);
    crba(model, &mut dyn_data, &q).map_err(|source| SimError::Dynamics { t: 0.0, source })?;
    Ok(contacts
        .iter()
        .map(|c| {
            let p = kin.frame_placements[c.tip_frame.0].translation.vector;
            match model.frame(c.tip_frame).parent {
                Some(j) => TipMount::Body {
                    joint: j.0,
                    offset: dyn_data.rotations[j.0].transpose() * (p - dyn_data.origins[j.0]),
                    planar: PlanarTree::point(model, j.0, &p),
                },
                None => TipMount::Base(p),
            }
        })
        .collect())
}
