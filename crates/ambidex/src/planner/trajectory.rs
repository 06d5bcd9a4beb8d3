//! The desired object motion (T_od, v_od) of (26): held still (the case study) or moved
//! smoothly from the initial pose to a goal.

use nalgebra::Vector3;

use crate::kinematics::MotionSpace;
use crate::spatial::{axis_angle, euler_xyz, placement, Placement};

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

    /// This trajectory set to `nominal` with every pose shifted by `offset` (the object
    /// feedback's correction: a held pose, or both ends of a minimum-jerk motion). Returns false,
    /// changing nothing, if the two are not of one kind and size. Allocates nothing.
    pub fn shift_from(&mut self, nominal: &Self, offset: &[f64]) -> bool {
        let shift = |out: &mut [f64], from: &[f64]| {
            for ((o, f), d) in out.iter_mut().zip(from).zip(offset) {
                *o = f + d;
            }
        };
        match (self, nominal) {
            (ObjectTrajectory::Hold { pose }, ObjectTrajectory::Hold { pose: p0 })
                if pose.len() == p0.len() && offset.len() == p0.len() =>
            {
                shift(pose, p0);
                true
            }
            (
                ObjectTrajectory::MinimumJerk { start, goal, .. },
                ObjectTrajectory::MinimumJerk {
                    start: s0,
                    goal: g0,
                    ..
                },
            ) if start.len() == s0.len() && goal.len() == g0.len() && offset.len() == s0.len() => {
                shift(start, s0);
                shift(goal, g0);
                true
            }
            _ => false,
        }
    }
}

/// The placement T_od whose pose coordinates are `x_od`, for an object that starts at
/// `initial`: spatial, `(o, φ)` with R = R(φ) of the XYZ Euler angles; planar, `(x, y, ψ)` in the
/// plane of `initial` (its z kept, its rotation turned about z by ψ − ψ₀).
pub fn desired_placement(space: MotionSpace, x_od: &[f64], initial: &Placement) -> Placement {
    match space {
        MotionSpace::Spatial => placement(
            euler_xyz(&Vector3::new(x_od[3], x_od[4], x_od[5])),
            Vector3::new(x_od[0], x_od[1], x_od[2]),
        ),
        MotionSpace::Planar => {
            let mut x0 = [0.0; 3];
            space.pose_coordinates(initial, &mut x0);
            let turn = axis_angle(&Vector3::z(), x_od[2] - x0[2]);
            let z = initial.translation.vector.z;
            placement(
                turn * initial.rotation.matrix(),
                Vector3::new(x_od[0], x_od[1], z),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_desired_placement_has_the_pose_coordinates_it_was_built_from() {
        let initial = placement(
            euler_xyz(&Vector3::new(0.0, 0.0, 0.3)),
            Vector3::new(0.1, 0.2, 0.05),
        );
        for (space, x) in [
            (MotionSpace::Planar, vec![0.01, -0.02, 0.7]),
            (MotionSpace::Spatial, vec![0.01, -0.02, 0.3, 0.4, -0.5, 2.9]),
        ] {
            let p = desired_placement(space, &x, &initial);
            let mut back = vec![0.0; space.dim()];
            space.pose_coordinates(&p, &mut back);
            for (a, b) in x.iter().zip(&back) {
                assert!((a - b).abs() < 1e-12, "{space:?}: {x:?} -> {back:?}");
            }
            if space == MotionSpace::Planar {
                assert_eq!(p.translation.vector.z, 0.05);
            }
        }
    }

    #[test]
    fn a_shift_moves_every_pose_of_the_nominal_trajectory() {
        let nominal = ObjectTrajectory::MinimumJerk {
            start: vec![0.0, 1.0, 2.0],
            goal: vec![1.0, 1.0, 0.0],
            t0: 0.5,
            t1: 1.5,
        };
        let mut shifted = nominal.clone();
        assert!(shifted.shift_from(&nominal, &[0.1, 0.2, 0.3]));
        let (mut x, mut x0, mut v, mut v0) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        for t in [0.0, 0.7, 1.0, 2.0] {
            nominal.sample(t, &mut x0, &mut v0);
            shifted.sample(t, &mut x, &mut v);
            for k in 0..3 {
                assert!((x[k] - x0[k] - [0.1, 0.2, 0.3][k]).abs() < 1e-15);
                assert!((v[k] - v0[k]).abs() < 1e-12);
            }
        }
        let mut hold = ObjectTrajectory::Hold { pose: vec![0.0; 3] };
        assert!(!hold.shift_from(&nominal, &[0.1, 0.2, 0.3]));
        assert_eq!(hold, ObjectTrajectory::Hold { pose: vec![0.0; 3] });
    }
}
