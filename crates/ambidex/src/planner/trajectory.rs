//! The desired object motion (T_od, v_od) of (26): held still (the case study) or moved
//! smoothly from the initial pose to a goal.

use crate::kinematics::MotionSpace;
use crate::spatial::Placement;

/// A desired object trajectory, in motion-space pose coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum ObjectTrajectory {
    /// Keep the object at `pose` (x_od constant, ẋ_od = 0).
    Hold {
        /// The pose coordinates x_od (dim).
        pose: Vec<f64>,
    },
    /// Minimum-jerk motion from `start` to `goal` over [t0, t1], then hold.
    MinimumJerk {
        /// Start pose coordinates.
        start: Vec<f64>,
        /// Goal pose coordinates.
        goal: Vec<f64>,
        /// Start time (s).
        t0: f64,
        /// End time (s).
        t1: f64,
    },
}

impl ObjectTrajectory {
    /// Holding the pose of `placement`.
    pub fn hold(space: MotionSpace, placement: &Placement) -> Self {
        let mut pose = vec![0.0; space.dim()];
        space.pose_coordinates(placement, &mut pose);
        ObjectTrajectory::Hold { pose }
    }

    /// x_od(t) and ẋ_od(t) into the two slices (dim each). Allocates nothing.
    pub fn sample(&self, t: f64, x: &mut [f64], x_dot: &mut [f64]) {
        match self {
            ObjectTrajectory::Hold { pose } => {
                x.copy_from_slice(pose);
                x_dot.fill(0.0);
            }
            ObjectTrajectory::MinimumJerk {
                start,
                goal,
                t0,
                t1,
            } => {
                let span = (t1 - t0).max(f64::MIN_POSITIVE);
                let s = ((t - t0) / span).clamp(0.0, 1.0);
                // s ↦ 10s³ − 15s⁴ + 6s⁵ and its derivative 30s²(1 − s)².
                let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                let dp = if (0.0..1.0).contains(&s) {
                    30.0 * s * s * (1.0 - s) * (1.0 - s) / span
                } else {
                    0.0
                };
                for k in 0..x.len() {
                    x[k] = start[k] + (goal[k] - start[k]) * p;
                    x_dot[k] = (goal[k] - start[k]) * dp;
                }
            }
        }
    }
}
