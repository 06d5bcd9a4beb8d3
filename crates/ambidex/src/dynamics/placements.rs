//! The position stage every dynamics algorithm starts with: forward kinematics (1)-(2) of the
//! joint frames, the joints' motion subspaces and the bodies' spatial inertias, all in Σ_b.

use nalgebra::{DVector, Matrix3, Vector3};

use super::{DynamicsData, DynamicsError, Motion, SpatialInertia};
use crate::model::{JointKind, Model};
use crate::spatial::sin_cos;

/// Writes `rotations`, `origins`, `motion_subspaces` and `body_inertias` of `data` for
/// configuration `q`. Checks the sizes; allocates nothing.
pub(crate) fn update_placements(
    model: &Model,
    data: &mut DynamicsData,
    q: &DVector<f64>,
) -> Result<(), DynamicsError> {
    data.check(model)?;
    model.check_len("q", q.len())?;
    // The previous joint's placement, kept in registers: it is usually the parent, and reading
    // it back from memory right after storing it stalls.
    let mut prev_r = Matrix3::identity();
    let mut prev_o = Vector3::zeros();
    for i in 0..data.joints.len() {
        let c = &data.joints[i];
        // Motion frame at q_i = 0 in Σ_b: R_λ A_i, o_λ + R_λ t_i.
        let (b, mut o) = match c.parent {
            Some(p) => {
                let (rp, op) = if p + 1 == i {
                    (prev_r, prev_o)
                } else {
                    (data.rotations[p], data.origins[p])
                };
                let b = if c.rotation_in_parent_is_identity {
                    rp
                } else {
                    rp * c.rotation_in_parent
                };
                (b, op + rp * c.position_in_parent)
            }
            None => (c.rotation_in_parent, c.position_in_parent),
        };
        let z: Vector3<f64> = b.column(2).into_owned();
        let (r, s) = match c.kind {
            JointKind::Revolute => {
                // R = B R_z(q): the first two columns turn in their plane.
                let (sn, cs) = sin_cos(q[i]);
                let b0 = b.column(0);
                let b1 = b.column(1);
                let r = Matrix3::from_columns(&[b0 * cs + b1 * sn, b1 * cs - b0 * sn, z]);
                (
                    r,
                    Motion {
                        linear: o.cross(&z),
                        angular: z,
                    },
                )
            }
            JointKind::Prismatic => {
                o += z * q[i];
                (
                    b,
                    Motion {
                        linear: z,
                        angular: Vector3::zeros(),
                    },
                )
            }
        };
        let com = o + r * c.com;
        let inertia = if c.inertia_is_diagonal {
            rotate_diagonal(&r, &c.inertia_about_com)
        } else {
            rotate_symmetric(&r, &c.inertia_about_com)
        };
        data.body_inertias[i] = SpatialInertia::from_body(c.mass, &com, &inertia);
        data.rotations[i] = r;
        data.origins[i] = o;
        data.motion_subspaces[i] = s;
        prev_r = r;
        prev_o = o;
    }
    Ok(())
}

/// `R I Rᵀ` for a symmetric `I`, computing the six distinct entries only.
#[inline]
fn rotate_symmetric(r: &Matrix3<f64>, i: &Matrix3<f64>) -> Matrix3<f64> {
    let t = r * i;
    let e =
        |a: usize, b: usize| t[(a, 0)] * r[(b, 0)] + t[(a, 1)] * r[(b, 1)] + t[(a, 2)] * r[(b, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// `R D Rᵀ` for a diagonal `D`.
#[inline]
fn rotate_diagonal(r: &Matrix3<f64>, d: &Matrix3<f64>) -> Matrix3<f64> {
    let (d0, d1, d2) = (d[(0, 0)], d[(1, 1)], d[(2, 2)]);
    let e = |a: usize, b: usize| {
        r[(a, 0)] * d0 * r[(b, 0)] + r[(a, 1)] * d1 * r[(b, 1)] + r[(a, 2)] * d2 * r[(b, 2)]
    };
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}
