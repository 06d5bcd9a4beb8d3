//! [`SimState`]: what the integrator advances.

use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3};

use super::World;
use crate::spatial::Placement;

/// The state of the simulated world at time `t`. All vectors in Σ_b.
#[derive(Debug, Clone, PartialEq)]
pub struct SimState {
    /// Time (s).
    pub t: f64,
    /// Joint positions q (rad or m), nq.
    pub q: DVector<f64>,
    /// Joint velocities q̇, nq.
    pub v: DVector<f64>,
    /// The object's centre of mass o_o (m).
    pub object_position: Vector3<f64>,
    /// The object's orientation R_o as a unit quaternion (renormalised after every step).
    pub object_orientation: Quaternion<f64>,
    /// ȯ_o (m/s).
    pub object_velocity: Vector3<f64>,
    /// ω_o (rad/s).
    pub object_angular_velocity: Vector3<f64>,
    /// Per contact, the friction anchor (a point in Σ_o; `None` while not touching). Updated
    /// between steps by the stick-slip return map ([`super::contact`]).
    pub anchors: Vec<Option<Vector3<f64>>>,
}

impl SimState {
    /// The world at rest at joint positions `q` with the object at `object_pose`; friction
    /// anchors are set by the first [`super::forward`] (every touching pad sticks where it is).
    pub fn at_rest(world: &World, q: &DVector<f64>, object_pose: &Placement) -> Self {
        let rotation = UnitQuaternion::from_rotation_matrix(&object_pose.rotation);
        Self {
            t: 0.0,
            q: q.clone(),
            v: DVector::zeros(world.nq()),
            object_position: object_pose.translation.vector,
            object_orientation: rotation.into_inner(),
            object_velocity: Vector3::zeros(),
            object_angular_velocity: Vector3::zeros(),
            anchors: vec![None; world.contacts.len()],
        }
    }

    /// The object's placement T_o.
    pub fn object_pose(&self) -> Placement {
        let r = UnitQuaternion::from_quaternion(self.object_orientation).to_rotation_matrix();
        Placement::from_parts(self.object_position.into(), r)
    }

    /// The size of the packed integrator vector: q, q̇, o_o, quaternion, ȯ_o, ω_o.
    pub(crate) fn packed_len(nq: usize) -> usize {
        2 * nq + 13
    }

    /// Writes the integrated part of the state into `y` (see [`Self::packed_len`]).
    pub(crate) fn pack(&self, y: &mut DVector<f64>) {
        let n = self.q.len();
        y.rows_mut(0, n).copy_from(&self.q);
        y.rows_mut(n, n).copy_from(&self.v);
        let o = 2 * n;
        y.fixed_rows_mut::<3>(o).copy_from(&self.object_position);
        y.fixed_rows_mut::<4>(o + 3)
            .copy_from(&self.object_orientation.coords);
        y.fixed_rows_mut::<3>(o + 7)
            .copy_from(&self.object_velocity);
        y.fixed_rows_mut::<3>(o + 10)
            .copy_from(&self.object_angular_velocity);
    }

    /// Reads the integrated part back from `y`, renormalising the quaternion.
    pub(crate) fn unpack(&mut self, y: &DVector<f64>) {
        let n = self.q.len();
        self.q.copy_from(&y.rows(0, n));
        self.v.copy_from(&y.rows(n, n));
        let o = 2 * n;
        self.object_position = y.fixed_rows::<3>(o).into_owned();
        let coords = y.fixed_rows::<4>(o + 3).into_owned();
        let norm = coords.norm();
        self.object_orientation = Quaternion::from(if norm > 0.0 { coords / norm } else { coords });
        self.object_velocity = y.fixed_rows::<3>(o + 7).into_owned();
        self.object_angular_velocity = y.fixed_rows::<3>(o + 10).into_owned();
    }
}
