//! Secondary tasks of the augmented projection method (28): each is a value σ_t(q̃) with its
//! Jacobian J_t = ∂σ_t/∂q̃, a desired value, a gain and activation thresholds. Adding a task
//! means writing those, nothing else: the planner and the supervisor treat all alike.

mod frictionless_equilibrium;
mod manipulability;
mod symmetric_placement;

use nalgebra::DMatrix;

pub use frictionless_equilibrium::FrictionlessEquilibrium;
pub use manipulability::{Manipulability, ManipulabilityIndex};
pub use symmetric_placement::SymmetricPlacement;

use crate::grasp::{Grasp, GraspKinematics, GraspState};
use crate::model::Model;

/// What a task may read: the model, the grasp, the state and its kinematics (updated).
#[derive(Clone, Copy)]
pub struct TaskContext<'a> {
    /// The robot.
    pub model: &'a Model,
    /// The grasp.
    pub grasp: &'a Grasp,
    /// The configuration q̃ (as q, η, Δl).
    pub state: &'a GraspState,
    /// The grasp kinematics at `state`.
    pub kinematics: &'a GraspKinematics,
    /// Each finger's desired object pose coordinates x_od of the main task (26) at this step
    /// (fingers × dim; a detached finger's own): where points placed on the object are. Empty:
    /// the object held at its initial pose.
    pub object_targets: &'a [f64],
}

/// A secondary task σ_t(q̃) of (28).
pub trait SecondaryTask: std::fmt::Debug + Send + Sync {
    /// A short name for reports.
    fn name(&self) -> &str;
    /// Number of rows m_t of σ_t.
    fn dim(&self) -> usize;
    /// σ_t into `sigma` (dim) and J_t = ∂σ_t/∂q̃ into the first `dim` rows of `jacobian`
    /// (dim × n_tilde, already zeroed by the caller). Allocates nothing.
    fn evaluate(&self, ctx: &TaskContext, sigma: &mut [f64], jacobian: &mut DMatrix<f64>);
    /// The desired value σ_{t,d} (dim).
    fn desired(&self) -> &[f64];
    /// The diagonal of the gain K_t (dim).
    fn gain(&self) -> &[f64];
    /// Names of the quantities [`Self::record`] writes, for the time histories.
    fn channels(&self) -> Vec<String>;
    /// The recorded quantities (one per channel).
    fn record(&self, ctx: &TaskContext, out: &mut [f64]);
}

/// `|d|` with the activation threshold of (71) and (74): `|d|` if `|d| > threshold`, else 0;
/// and its derivative with respect to the task's own variable x in d = x_d − x.
fn thresholded_distance(d: f64, threshold: f64) -> (f64, f64) {
    if d.abs() > threshold {
        (d.abs(), -d.signum())
    } else {
        (0.0, 0.0)
    }
}
