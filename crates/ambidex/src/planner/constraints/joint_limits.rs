use nalgebra::DVector;

use super::Constraint;
use crate::planner::tasks::TaskContext;

/// Joint-limit avoidance (75): `c_j = k_j (e^{δ (q_j − q̄_j)²} − 1)` above the safe bound q̄_j,
/// the same below q̲_j, and 0 between.
///
/// The paper prints `k_j e^{δ(·)²} − 1`, which with its k_j = 2 would jump from 0 to 1 at the
/// safe bound; we read the − 1 inside the factor, so the cost is continuous (C¹ even), zero
/// on the safe range, as a cost watched against a threshold must be.
#[derive(Debug, Clone)]
pub struct JointLimitCost {
    /// q̲_j per joint (rad).
    pub lower: Vec<f64>,
    /// q̄_j per joint (rad).
    pub upper: Vec<f64>,
    /// δ.
    pub delta: f64,
    /// k_j.
    pub k: f64,
    /// γ of (30).
    pub weight: f64,
}

impl JointLimitCost {
    /// (c_j, ∂c_j/∂q_j).
    fn term(&self, j: usize, q: f64) -> (f64, f64) {
        let excess = if q > self.upper[j] {
            q - self.upper[j]
        } else if q < self.lower[j] {
            q - self.lower[j]
        } else {
            return (0.0, 0.0);
        };
        let e = (self.delta * excess * excess).exp();
        (self.k * (e - 1.0), self.k * e * 2.0 * self.delta * excess)
    }
}

impl Constraint for JointLimitCost {
    fn name(&self) -> &str {
        "joint_limits"
    }

    fn weight(&self) -> f64 {
        self.weight
    }

    fn cost(&self, ctx: &TaskContext) -> f64 {
        ctx.state
            .q
            .iter()
            .enumerate()
            .map(|(j, q)| self.term(j, *q).0)
            .sum()
    }

    fn reads_finger_frames(&self) -> bool {
        false
    }

    fn add_gradient(&self, ctx: &TaskContext, scale: f64, gradient: &mut DVector<f64>) -> f64 {
        let mut cost = 0.0;
        for (j, q) in ctx.state.q.iter().enumerate() {
            let (c, dc) = self.term(j, *q);
            cost += c;
            gradient[j] += scale * dc;
        }
        cost
    }
}
