//! ambidex: planning and parallel force/position control of redundant dual-arm/hand
//! manipulation, after Caccavale, Lippiello, Muscio, Pierri, Ruggiero and Villani,
//! "Grasp Planning and Parallel Control of a Redundant Dual-Arm/Hand Manipulation System",
//! Robotica 2013. Equation numbers in the docs, written (N), are the paper's.
//!
//! The library never prints or draws; the `ambidex` binary does.

// Nothing a user supplies may reach a panic: no unwrap/expect outside the unit tests.
#![deny(clippy::unwrap_used, clippy::expect_used)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod claims;
pub mod contact;
pub mod control;
pub mod dynamics;
pub mod grasp;
pub mod hazards;
pub mod input;
pub mod kinematics;
pub mod model;
pub mod planner;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod spatial;
pub mod surface;
