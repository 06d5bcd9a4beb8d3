use nalgebra::DVector;

use super::Constraint;
use crate::planner::tasks::TaskContext;

/// Finger collision avoidance (76)-(77): over every pair of fingers,
/// `c_{ii'} = k_{ii'} (d_s − d_{ii'}) / d_{ii'}²` when their tips are closer than d_s, else 0;
/// d_{ii'} is the distance between the finger frames' origins o_{f_i}.
#[derive(Debug, Clone)]
pub struct FingerCollision {
    /// d_s (m).
    pub safety_distance: f64,
    /// k_{ii'}.
    pub gain: f64,
    /// γ of (30).
    pub weight: f64,
}

impl FingerCollision {
    /// (c, ∂c/∂d) for one pair at distance d.
    fn term(&self, d: f64) -> (f64, f64) {
        if d > self.safety_distance || d <= 0.0 {
            return (0.0, 0.0);
        }
        let ds = self.safety_distance;
        (
            self.gain * (ds - d) / (d * d),
            -self.gain * (2.0 * ds - d) / (d * d * d),
        )
    }

    /// The smallest tip-to-tip distance of the grasp (m).
    pub fn min_distance(ctx: &TaskContext) -> f64 {
        let f = &ctx.kinematics.fingers;
        let mut min = f64::INFINITY;
        for i in 0..f.len() {
            for k in i + 1..f.len() {
                min = min.min((f[i].finger_position - f[k].finger_position).norm());
            }
        }
        min
    }
}

impl Constraint for FingerCollision {
    fn name(&self) -> &str {
        "collision"
    }

    fn weight(&self) -> f64 {
        self.weight
    }

    fn cost(&self, ctx: &TaskContext) -> f64 {
        let f = &ctx.kinematics.fingers;
        let mut c = 0.0;
        for i in 0..f.len() {
            for k in i + 1..f.len() {
                c += self.term((f[i].finger_position - f[k].finger_position).norm()).0;
            }
        }
        c
    }

    fn add_gradient(&self, ctx: &TaskContext, scale: f64, gradient: &mut DVector<f64>) {
        let f = &ctx.kinematics.fingers;
        let jf = &ctx.kinematics.finger_jacobians;
        for i in 0..f.len() {
            for k in i + 1..f.len() {
                let diff = f[i].finger_position - f[k].finger_position;
                let d = diff.norm();
                let (_, dc_dd) = self.term(d);
                if dc_dd == 0.0 {
                    continue;
                }
                // ∂d/∂q = (p_i − p_k)ᵀ (J_{P,i} − J_{P,k}) / d.
                let u = diff / d;
                for c in 0..ctx.grasp.nq {
                    let dp = (jf[i][(0, c)] - jf[k][(0, c)]) * u.x
                        + (jf[i][(1, c)] - jf[k][(1, c)]) * u.y
                        + (jf[i][(2, c)] - jf[k][(2, c)]) * u.z;
                    gradient[c] += scale * dc_dd * dp;
                }
            }
        }
    }
}
