//! What can go wrong in a simulation, and what is only worth recording.

use thiserror::Error;

use crate::dynamics::DynamicsError;

/// Numerical trouble or a bad world: the step is refused, the state is left as it was before it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A value became (or was given as) NaN or infinite.
    #[error("t = {t:.6} s: {field}: not finite (NaN or inf); the state before this step was the last valid one; hint: lower the gains or the step, or check the torques")]
    NonFinite {
        /// Which quantity.
        field: &'static str,
        /// When (s).
        t: f64,
    },
    /// The dynamics rejected the state (a mass matrix that is not positive definite, a size).
    #[error("t = {t:.6} s: {source}")]
    Dynamics {
        /// When (s).
        t: f64,
        /// The dynamics' complaint.
        source: DynamicsError,
    },
    /// An input has the wrong length.
    #[error("{what} has {got} entries, expected {expected}; hint: one per {per}")]
    WrongLength {
        /// Which input.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
        /// What one entry stands for.
        per: &'static str,
    },
    /// A world parameter is out of range.
    #[error("simulated world: {field} = {value} is invalid: expected {expected}")]
    BadWorld {
        /// The field.
        field: String,
        /// The rejected value.
        value: String,
        /// What is accepted.
        expected: String,
    },
}

/// Something the simulator records (never an error): a contact made or lost (contact is made
/// and broken by geometry), a joint entering its end stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimEvent {
    /// Finger `finger` (index in [`super::World::contacts`]) started touching at time `t` (s).
    Made {
        /// The contact's index.
        finger: usize,
        /// When (s).
        t: f64,
    },
    /// Finger `finger` stopped touching at time `t` (s).
    Lost {
        /// The contact's index.
        finger: usize,
        /// When (s).
        t: f64,
    },
    /// Joint `joint` passed its position limit `limit` (entering the end stop) at time `t` (s).
    AtLimit {
        /// The joint's index.
        joint: usize,
        /// When (s).
        t: f64,
        /// Its position at that step's end (rad or m).
        q: f64,
        /// The limit it passed (rad or m).
        limit: f64,
    },
}
