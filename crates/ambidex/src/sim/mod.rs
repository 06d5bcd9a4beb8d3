//! The simulated world of Section IV-B: the robot (a fixed-base tree driven by joint torques),
//! the object (a free rigid body, held to the plane in the planar motion space) and one
//! elastic-pad contact per fingertip, (8), with Coulomb friction; integrated by Runge-Kutta 4.
//!
//! Model and workspace apart, as in the rest of the crate: a [`World`] is immutable (the true
//! robot, object and pads), a [`SimData`] holds every buffer a step needs (allocated once), a
//! [`SimState`] is the integrated state. [`step`] is the one short function that calls the
//! stages of a step in order (MuJoCo's `mj_step`); it allocates nothing. Numerical trouble is a
//! [`SimError`] with the time (the state keeps its last valid value); contacts made and lost are
//! [`SimEvent`]s in [`SimData::events`], never errors.
//!
//! Per evaluation of the dynamics: the robot's positions, twists, M(q) and b(q, q̇) (from
//! [`crate::dynamics::mass_matrix_and_bias`], or [`planar_tree`] when every joint turns about ±ẑ —
//! the same numbers, a quarter of the work), the pads' forces, the object's Newton-Euler
//! equations, then `q̈ = M⁻¹ (τ + τ_c − b)` by a tree-sparse factorization of M. The
//! torque-independent part at the end of a step is what the sensors read and what the next
//! step's first stage needs, so a step costs four evaluations.
//!
//! Contact model (see [`contact`]): the pad lies along the object's outward normal through the
//! finger point o_f, (8); its compression Δl = l − d comes from the distance d of o_f to the
//! surface, so contact is made and broken by geometry; the normal force is `k Δl + d Δl̇`,
//! never pulling. Friction is a stick-slip law with a tangential spring (an elasto-plastic
//! anchor): true sticking below the Coulomb cone, exactly `μ f_n` while sliding, and a force
//! that is a continuous function of the state, which is what RK4 needs.
//!
//! [`closed_loop`] runs planner (39) → controller (40) → simulator for the case study, the
//! planner online; [`mod@reference`] fills the controller's reference in between planner samples.

pub mod closed_loop;
pub mod contact;
mod data;
mod energy;
mod error;
pub mod gain_check;
mod integrator;
mod object;
pub mod planar_tree;
pub mod reference;
mod robot;
pub mod robustness;
mod sensors;
mod settings;
mod state;
mod step;
mod world;

pub use contact::{ContactState, Friction, PadContact};
pub use data::{SimData, EVENT_CAPACITY};
pub use energy::{energy, Energy};
pub use error::{SimError, SimEvent};
pub use object::RigidObject;
pub use sensors::{ContactSensor, Sensors};
pub use settings::{whole_multiple, SimulationSettings};
pub use state::SimState;
pub use step::{forward, step, StepReport};
pub use world::{EndStops, World};
