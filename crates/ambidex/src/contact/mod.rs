//! Contact kinematics of sharp fingertips with elastic pads, (8)-(24): each finger extended
//! by the passive contact variables η_i = [ξ_i; θ_i] into an "extended finger" whose
//! kinematics gives the object pose.

mod elastic_pad;
mod extended_finger;
mod pad_reference;
mod variables;

pub use elastic_pad::ElasticPad;
pub use extended_finger::{ExtendedFinger, ExtendedFingerKinematics};
pub use pad_reference::{PadReference, Schedule};
pub use variables::{ContactMask, ContactVariable, ETA_DIM};
