//! What can go wrong in a control step.

use thiserror::Error;

use crate::model::ModelError;

/// A control step refused its inputs or produced a non-finite torque.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    /// A configuration-sized input has the wrong length.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// One force measurement per finger is needed.
    #[error("{got} fingertip force measurements for {expected} fingers; hint: pass one per finger, in the grasp's order")]
    WrongForceCount {
        /// Measurements passed.
        got: usize,
        /// Fingers of the controller.
        expected: usize,
    },
    /// An input or the computed torque is NaN or infinite.
    #[error("the controller's {field} is not finite (NaN or inf); hint: check the measurements and the references")]
    NonFinite {
        /// Which quantity.
        field: &'static str,
    },
}
