//! Constraints as cost functions C_s(q̃) that grow near a violation, (30)-(31): the planner
//! descends their weighted sum C_Σ = Σ γ_s C_s in the null space of every task, and the
//! supervisor watches it.

mod finger_collision;
mod joint_limits;

use nalgebra::DVector;

pub use finger_collision::{FingerCollision, FingerPoints};
pub use joint_limits::JointLimitCost;

use super::tasks::TaskContext;

/// A constraint cost C_s(q̃) of (30).
pub trait Constraint: std::fmt::Debug + Send + Sync {
    /// A short name for reports and time histories.
    fn name(&self) -> &str;
    /// γ_s of (30).
    fn weight(&self) -> f64;
    /// C_s at the context's state. May read only q̃ (the state) and, if
    /// [`Self::reads_finger_frames`], the finger frames of the kinematics: at predicted states
    /// (32), (36) only those are updated, and only when some constraint reads them.
    fn cost(&self, ctx: &TaskContext) -> f64;
    /// Whether [`Self::cost`] reads the finger frames of the kinematics.
    fn reads_finger_frames(&self) -> bool;
    /// Adds `scale · ∇_q̃ C_s` into `gradient` (n_tilde) and returns C_s, as [`Self::cost`]
    /// (computed on the way). Allocates nothing.
    fn add_gradient(&self, ctx: &TaskContext, scale: f64, gradient: &mut DVector<f64>) -> f64;
}
