//! The parallel force/position controller of Section III-B, one file per law:
//! [`parallel_force_position`] (40) for the finger joints (the wrist, shared by both branches of
//! a gripper, included), [`joint_pd`] for the others (the arms), [`controller`] putting them
//! together into one torque per joint; and the analyses: [`gain_conditions`], the sufficient
//! conditions (56) and (65) of Theorem 1, with the bounds they need from [`gain_bounds`], and
//! [`sampled_stability`], what holding the torques over a control period does to the loop.
//!
//! Model and workspace apart: a [`Controller`] is immutable (gains, which joints follow which
//! law), a [`ControllerWorkspace`] holds every buffer a control step needs and a
//! [`ControllerState`] the filtered forces and the integral of the force error. [`Controller::step`] allocates nothing.

pub mod controller;
mod error;
pub mod gain_bounds;
pub mod gain_conditions;
pub mod joint_pd;
pub mod parallel_force_position;
pub mod sampled_stability;

pub use controller::{
    gravity_torques, ControlReport, Controller, ControllerState, ControllerWorkspace, Measurement,
    Posture, Reference, TipForce, FORCE_FILTER_TIME, RELEASED_INTEGRAL_FADE,
};
pub use error::ControlError;
pub use gain_bounds::FingerBounds;
pub use gain_conditions::{
    evaluate_gain_conditions, FingerGainReport, FingerGains, GainConditionOptions,
    GainConditionReport,
};
pub use joint_pd::JointPd;
pub use parallel_force_position::{
    FingerTerms, ParallelForcePosition, PoseRows, ORIENTATION_LENGTH,
};
pub use sampled_stability::SampledStability;
