//! The kinematic tree of a branched robot, (1)-(2): joints, bodies, named frames, limits,
//! inertias; built in code, from a scenario file or from URDF.

mod error;
mod inertia;
pub mod random;
mod tree;
mod urdf;
mod urdf_export;
mod urdf_locate;

pub use error::ModelError;
pub use inertia::Inertia;
pub use tree::{Frame, FrameId, Joint, JointId, JointKind, JointLimits, Model, ModelBuilder};
pub use urdf::{model_from_urdf_file, model_from_urdf_str, UrdfModel};
pub use urdf_export::model_to_urdf;
