use nalgebra::{Matrix6, Vector3};

use crate::spatial::{euler_xyz_from_rotation, euler_xyz_rate_map, wrap_angle, Placement};

/// Which twist components count: everything is modelled in 3D and a motion space selects
/// rows of twists `[vx, vy, vz, ωx, ωy, ωz]` (and hence of Jacobians).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MotionSpace {
    /// All six components.
    #[default]
    Spatial,
    /// Motion in the x-y plane of Σ_b: `(vx, vy, ωz)`, the paper's case study.
    Planar,
}

impl MotionSpace {
    /// The selected twist rows.
    pub fn twist_rows(self) -> &'static [usize] {
        match self {
            MotionSpace::Spatial => &[0, 1, 2, 3, 4, 5],
            MotionSpace::Planar => &[0, 1, 5],
        }
    }

    /// Number of selected twist components (6 or 3).
    pub fn dim(self) -> usize {
        self.twist_rows().len()
    }
}

impl MotionSpace {
    /// The pose coordinates x of a placement in this motion space, into `out` (length
    /// [`Self::dim`]): planar `(x, y, ψ)` with ψ the rotation about z; spatial `(o, φ)` with φ
    /// the XYZ Euler angles of the rotation (the minimal representation of (26)).
    pub fn pose_coordinates(self, pose: &Placement, out: &mut [f64]) {
        let o = pose.translation.vector;
        let r = pose.rotation.matrix();
        match self {
            MotionSpace::Planar => {
                out[0] = o.x;
                out[1] = o.y;
                out[2] = r[(1, 0)].atan2(r[(0, 0)]);
            }
            MotionSpace::Spatial => {
                let phi = euler_xyz_from_rotation(r);
                out[..3].copy_from_slice(o.as_slice());
                out[3..6].copy_from_slice(phi.as_slice());
            }
        }
    }

    /// The pose error `e = x_d − x` of (27), angles wrapped to (-π, π].
    pub fn pose_error(self, desired: &[f64], actual: &[f64], out: &mut [f64]) {
        let n = self.dim();
        for k in 0..n {
            let d = desired[k] - actual[k];
            let angular = match self {
                MotionSpace::Planar => k == 2,
                MotionSpace::Spatial => k >= 3,
            };
            out[k] = if angular { wrap_angle(d) } else { d };
        }
    }

    /// Γ(x) of (26)-(27): the map from pose-coordinate rates ẋ to the twist v (in this motion
    /// space). Planar: the identity. Spatial: diag(I₃, H(φ)), H the XYZ Euler rate map.
    pub fn pose_rate_map(self, x: &[f64]) -> Matrix6<f64> {
        let mut g = Matrix6::identity();
        if self == MotionSpace::Spatial {
            let h = euler_xyz_rate_map(&Vector3::new(x[3], x[4], x[5]));
            g.fixed_view_mut::<3, 3>(3, 3).copy_from(&h);
        }
        g
    }
}
