//! The grasp as a whole: the object, its extended fingers and the motion space; the stacked
//! differential kinematics (25) of all fingers; the kinematic classification of Section II-C;
//! and the set-up of consistent initial contact variables.

mod classification;
mod grasp_kinematics;
mod initial;
mod layout;

pub use classification::{classify, FingerRedundancy, GraspClass};
pub use grasp_kinematics::GraspKinematics;
pub use initial::{initial_contacts, solve_grasp_configuration, GraspSetupError, InitialContact};
pub use layout::{Grasp, GraspState};
