//! [`SimData`]: the simulator's workspace, every buffer a step needs, allocated once.

use nalgebra::{DMatrix, DVector, Vector3};

use super::contact::ContactState;
use super::planar_tree::PlanarData;
use super::sensors::Sensors;
use super::state::SimState;
use super::{SimEvent, World};
use crate::dynamics::DynamicsData;

/// Room for events kept in [`SimData::events`]; later ones are counted in
/// [`SimData::dropped_events`] (no allocation during a run).
pub const EVENT_CAPACITY: usize = 256;

/// The workspace of one [`World`]. `n` is the number of joints, `c` of contacts,
/// `m = 2n + 13` the size of the packed state (q, q̇, o_o, quaternion, ȯ_o, ω_o).
#[derive(Debug, Clone)]
pub struct SimData {
    // --- Robot dynamics: written by every evaluation (`forward`). ---
    /// The dynamics workspace of the general path: placements, twists, M, b.
    pub dynamics: DynamicsData,
    /// The buffers of the planar fast path.
    pub(crate) planar: PlanarData,
    /// The tree-sparse `M = Lᵀ D L` factor of the last evaluation (n × n, lower triangle).
    pub(crate) factor: DMatrix<f64>,
    /// τ_c, the joint torques of the pad forces and of the end stops (n).
    pub contact_torques: DVector<f64>,
    /// The joint accelerations of the last evaluation (n).
    pub joint_accelerations: DVector<f64>,
    /// The object's linear and angular accelerations of the last evaluation (Σ_b).
    pub object_accelerations: (Vector3<f64>, Vector3<f64>),

    // --- Contact stage: written by every evaluation. ---
    /// Per contact, geometry and force of the last evaluation (c).
    pub contacts: Vec<ContactState>,

    // --- Sensors: written at the end of every step (and by `forward`). ---
    /// What the robot's and the object's sensors read at the current state.
    pub sensors: Sensors,
    /// Contacts made and lost, joints entering their end stops, in time order (at most
    /// [`EVENT_CAPACITY`]).
    pub events: Vec<SimEvent>,
    /// Events that did not fit in `events`.
    pub dropped_events: usize,

    // --- Integrator scratch: written by `step`. ---
    /// The packed state at the step's start (m).
    pub(crate) y0: DVector<f64>,
    /// The packed state of a stage (m).
    pub(crate) y_stage: DVector<f64>,
    /// The four stage derivatives of RK4 (m each).
    pub(crate) k: [DVector<f64>; 4],
    /// q and q̇ of a stage (n each).
    pub(crate) q: DVector<f64>,
    /// q̇ of a stage.
    pub(crate) v: DVector<f64>,
    /// Scratch for M⁻¹ τ (n).
    pub(crate) scratch: DVector<f64>,

    // --- The passive evaluation at the current state, reused by stage 1 of the next step (the
    // forces and M do not depend on τ). Written by `forward` and at the end of `step`. ---
    /// `τ_c − b` at the current state (n): stage 1 solves `M q̈ = τ_c − b + τ` once.
    pub(crate) cached_rhs: DVector<f64>,
    /// The factor of M at the current state (n × n).
    pub(crate) cached_factor: DMatrix<f64>,
    /// The object's accelerations at the current state.
    pub(crate) cached_object_accelerations: (Vector3<f64>, Vector3<f64>),
    /// Whether the cache describes `state` (set by `forward`, kept by `step`).
    pub(crate) cache_valid: bool,
    /// Contact flags of the current state, for events (c).
    pub(crate) in_contact: Vec<bool>,
    /// Per joint, whether it is past a position limit at the current state (n).
    pub(crate) at_limit: Vec<bool>,
    /// Which friction anchors the last return map moved (c).
    pub(crate) anchor_moved: Vec<bool>,
}

impl SimData {
    /// A workspace for `world`.
    pub fn new(world: &World) -> Self {
        let n = world.nq();
        let m = SimState::packed_len(n);
        let c = world.contacts.len();
        Self {
            dynamics: DynamicsData::new(&world.model),
            planar: PlanarData::new(n),
            factor: DMatrix::zeros(n, n),
            contact_torques: DVector::zeros(n),
            joint_accelerations: DVector::zeros(n),
            object_accelerations: (Vector3::zeros(), Vector3::zeros()),
            contacts: vec![ContactState::default(); c],
            sensors: Sensors::new(n, c),
            events: Vec::with_capacity(EVENT_CAPACITY),
            dropped_events: 0,
            y0: DVector::zeros(m),
            y_stage: DVector::zeros(m),
            k: std::array::from_fn(|_| DVector::zeros(m)),
            q: DVector::zeros(n),
            v: DVector::zeros(n),
            scratch: DVector::zeros(n),
            cached_rhs: DVector::zeros(n),
            cached_factor: DMatrix::zeros(n, n),
            cached_object_accelerations: (Vector3::zeros(), Vector3::zeros()),
            cache_valid: false,
            in_contact: vec![false; c],
            at_limit: vec![false; n],
            anchor_moved: vec![false; c],
        }
    }

    /// Records an event without allocating.
    pub(crate) fn push_event(&mut self, e: SimEvent) {
        if self.events.len() < EVENT_CAPACITY {
            self.events.push(e);
        } else {
            self.dropped_events += 1;
        }
    }
}
