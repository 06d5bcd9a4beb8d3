use thiserror::Error;

use crate::model::{JointId, ModelError};

/// What went wrong in a dynamics algorithm, with a hint at the fix.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DynamicsError {
    /// A vector has the wrong length for the model (boxed: model errors carry file context
    /// and are large, and the success path should stay cheap).
    #[error(transparent)]
    Model(Box<ModelError>),
    /// The workspace was sized for another model.
    #[error("the dynamics workspace was built for {data} joints, the model has {model}; hint: build it with DynamicsData::new(&model) for this model")]
    WorkspaceMismatch {
        /// Joints the workspace was built for.
        data: usize,
        /// Joints of the model passed.
        model: usize,
    },
    /// The mass matrix (or the block being inverted) is not positive definite: a pivot of its
    /// factorization is not positive.
    #[error("the mass matrix is not positive definite: pivot {pivot:e} at joint '{name}' (#{}); hint: give the bodies moved by that joint mass and rotational inertia about its axis", joint.0)]
    NotPositiveDefinite {
        /// The joint whose pivot failed.
        joint: JointId,
        /// Its name.
        name: String,
        /// The pivot D_k of `M = Lᵀ D L` (kg m² or kg).
        pivot: f64,
    },
    /// The twist rows asked for are not a valid selection.
    #[error("operational-space rows {rows:?}: {problem}; hint: pass 1 to 6 distinct rows of [vx, vy, vz, wx, wy, wz], e.g. [0, 1, 5] (planar) or [0, 1, 2] (linear)")]
    BadRows {
        /// The rows passed.
        rows: Vec<usize>,
        /// What is wrong.
        problem: &'static str,
    },
    /// The base frame of an operational-space query does not carry the frame.
    #[error("frame '{base}' is not fixed to a body on the path from the root to frame '{frame}'; hint: pass the palm that carries the finger, or no base")]
    NotAnAncestor {
        /// The frame asked about.
        frame: String,
        /// The base frame passed.
        base: String,
    },
}

impl From<ModelError> for DynamicsError {
    fn from(e: ModelError) -> Self {
        Self::Model(Box::new(e))
    }
}
