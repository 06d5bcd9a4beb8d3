//! Forward kinematics and geometric Jacobians of a kinematic tree, (1)-(7), into a workspace
//! allocated once: updates allocate nothing.

mod data;
mod forward_kinematics;
mod jacobian;
mod motion_space;

pub use data::KinematicsData;
pub use forward_kinematics::forward_kinematics;
pub use jacobian::{
    frame_jacobian, frame_jacobian_derivative, frame_jacobian_in_parent, frame_jacobian_support,
    point_velocity, system_jacobian,
};
pub use motion_space::MotionSpace;
