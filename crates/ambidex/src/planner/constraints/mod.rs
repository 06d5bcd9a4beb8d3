//! Constraints as cost functions C_s(q̃) that grow near a violation, (30)-(31): the planner
//! descends their weighted sum C_Σ = Σ γ_s C_s in the null space of every task, and the
//! supervisor watches it.

mod finger_collision;
mod joint_limits;
mod object_clearance;

use nalgebra::DVector;

pub use finger_collision::{FingerCollision, FingerPoints};
pub use joint_limits::JointLimitCost;
pub use object_clearance::ObjectClearance;

use super::desired_placement;
use super::tasks::TaskContext;
use crate::spatial::Placement;

/// Finger i's desired object pose T_od,i: the object's `initial` pose, whose pose coordinates
/// are `coordinates`, unless the finger's main-task target ([`TaskContext::object_targets`]:
/// the object's x_od(t), or a detached finger's own) has moved from it.
fn object_pose(
    ctx: &TaskContext,
    i: usize,
    initial: &Placement,
    coordinates: &[f64; 6],
) -> Placement {
    let space = ctx.grasp.motion_space;
    let d = space.dim();
    match ctx.object_targets.get(d * i..d * (i + 1)) {
        Some(x) if x != &coordinates[..d] => desired_placement(space, x, initial),
        _ => *initial,
    }
}

/// A constraint cost C_s(q̃) of (30).
pub trait Constraint: std::fmt::Debug + Send + Sync {
    /// A short name for reports and time histories.
    fn name(&self) -> &str;
    /// γ_s of (30).
    fn weight(&self) -> f64;
    /// C_s at the context's state. May read only q̃ (the state) and, if
    /// [`Self::reads_finger_frames`], the forward kinematics (joint and frame placements) and
    /// the finger frames: at predicted states (32), (36) only those are updated
    /// ([`crate::grasp::GraspKinematics::update_finger_frames`]), and only when some
    /// constraint reads them.
    fn cost(&self, ctx: &TaskContext) -> f64;
    /// Whether [`Self::cost`] reads the forward kinematics or the finger frames.
    fn reads_finger_frames(&self) -> bool;
    /// Adds `scale · ∇_q̃ C_s` into `gradient` (n_tilde) and returns C_s, as [`Self::cost`]
    /// (computed on the way). Allocates nothing.
    fn add_gradient(&self, ctx: &TaskContext, scale: f64, gradient: &mut DVector<f64>) -> f64;
    /// Names of the quantities [`Self::record`] writes beside the cost, for the time
    /// histories (none by default).
    fn channels(&self) -> Vec<String> {
        Vec::new()
    }
    /// The recorded quantities (one per channel), at the same states as [`Self::cost`].
    /// Allocates nothing.
    fn record(&self, _ctx: &TaskContext, _out: &mut [f64]) {}
}
