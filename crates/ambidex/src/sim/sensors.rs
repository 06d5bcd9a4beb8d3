//! [`Sensors`]: what the robot and the experimenter read from the simulated world.

use nalgebra::{DVector, Vector3};

use super::contact::ContactState;
use super::state::SimState;
use crate::control::TipForce;
use crate::spatial::Placement;

/// A fingertip force sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSensor {
    /// Whether the pad touches the object.
    pub in_contact: bool,
    /// The force the fingertip exerts on the object (N, Σ_b), normal and friction parts.
    pub force: Vector3<f64>,
    /// The measured contact normal: the object's outward unit normal at the contact (Σ_b).
    pub normal: Vector3<f64>,
    /// The normal force f_n ≥ 0 (N): the pad's push along −n̂.
    pub normal_force: f64,
    /// The pad compression Δl (m).
    pub compression: f64,
}

impl From<&ContactSensor> for TipForce {
    /// What the controller (40) reads of a fingertip sensor.
    fn from(s: &ContactSensor) -> Self {
        Self {
            force: s.force,
            normal: s.normal,
            normal_force: s.normal_force,
        }
    }
}

impl ContactSensor {
    fn read(c: &ContactState) -> Self {
        Self {
            in_contact: c.in_contact,
            force: c.force,
            normal: c.normal,
            normal_force: c.normal_force,
            compression: c.compression,
        }
    }
}

/// The sensor readings at one instant (all vectors in Σ_b).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    /// Time (s).
    pub t: f64,
    /// Joint positions q (n).
    pub q: DVector<f64>,
    /// Joint velocities q̇ (n).
    pub v: DVector<f64>,
    /// Per fingertip, its force sensor (c).
    pub contacts: Vec<ContactSensor>,
    /// The object's pose T_o.
    pub object_pose: Placement,
    /// The object's linear velocity ȯ_o (m/s).
    pub object_velocity: Vector3<f64>,
    /// The object's angular velocity ω_o (rad/s).
    pub object_angular_velocity: Vector3<f64>,
}

impl Sensors {
    /// Zero readings for n joints and c contacts.
    pub fn new(n: usize, c: usize) -> Self {
        Self {
            t: 0.0,
            q: DVector::zeros(n),
            v: DVector::zeros(n),
            contacts: vec![
                ContactSensor {
                    in_contact: false,
                    force: Vector3::zeros(),
                    normal: Vector3::z(),
                    normal_force: 0.0,
                    compression: 0.0,
                };
                c
            ],
            object_pose: Placement::identity(),
            object_velocity: Vector3::zeros(),
            object_angular_velocity: Vector3::zeros(),
        }
    }

    /// Reads the sensors at `state`, whose contact stage is `contacts`. Allocates nothing.
    pub(crate) fn read(&mut self, state: &SimState, contacts: &[ContactState]) {
        self.t = state.t;
        self.q.copy_from(&state.q);
        self.v.copy_from(&state.v);
        for (s, c) in self.contacts.iter_mut().zip(contacts) {
            *s = ContactSensor::read(c);
        }
        self.object_pose = state.object_pose();
        self.object_velocity = state.object_velocity;
        self.object_angular_velocity = state.object_angular_velocity;
    }
}
