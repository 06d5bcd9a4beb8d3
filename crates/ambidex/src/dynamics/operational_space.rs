//! The operational-space inertia of a frame (Khatib 1987, the paper's [38]): the inertia
//! matrix M_i(x_i) of the operational-space model (41) and its extreme eigenvalues, the λ_m and
//! λ_M of Property 1 (43) that the gain conditions (56) and (65) of Theorem 1 use.

use nalgebra::{DVector, Matrix6};

use super::crba::mass_matrix_stage;
use super::ltdl;
use super::placements::update_placements;
use super::{DynamicsData, DynamicsError};
use crate::model::{FrameId, JointId, Model};

/// `Λ⁻¹` counts as singular when its smallest eigenvalue is below this fraction of its largest.
pub const SINGULAR_RATIO: f64 = 1e-9;

/// The damping added to the eigenvalues of a singular `Λ⁻¹`, as a fraction of its largest.
pub const DAMPING_RATIO: f64 = 1e-6;

/// The extreme eigenvalues of an operational-space inertia; the matrix itself is in
/// `data.os_inertia`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperationalSpaceInertia {
    /// Number of selected twist rows k: Λ is k × k.
    pub dim: usize,
    /// λ_m(Λ), the smallest eigenvalue (kg for linear rows, kg m² for angular ones).
    pub lambda_min: f64,
    /// λ_M(Λ), the largest eigenvalue.
    pub lambda_max: f64,
    /// `None` when `Λ = (J M⁻¹ Jᵀ)⁻¹` exactly; `Some(δ)` when `J M⁻¹ Jᵀ` was singular (the
    /// frame cannot move along some selected direction: a kinematic singularity, or more rows
    /// than joints) and `Λ = (J M⁻¹ Jᵀ + δ I)⁻¹` was used instead. λ_M is then about 1/δ: a
    /// bound (43) does not hold uniformly there.
    pub damping: Option<f64>,
}

/// The operational-space inertia `Λ = (J M⁻¹ Jᵀ)⁻¹` of `frame` on the twist rows `rows` (of
/// `[vx, vy, vz, ωx, ωy, ωz]`: `[0, 1, 5]` planar, `[0, 1, 2]` linear, `0..6` spatial; see
/// [`crate::kinematics::MotionSpace::twist_rows`]), with J the frame Jacobian in Σ_b axes at the
/// frame's origin (the `J_F` of (3)).
///
/// `base`: `None` uses every joint (the whole-body M, all other branches free);
/// `Some(palm)` moves only the joints on the path from the palm to the frame and locks every
/// other joint (the arm, and the other fingers): M becomes the finger's block `M_i` of M and J
/// the finger Jacobian (the Σ_b-axes counterpart of `J^h_f` in (4)), the finger model of
/// (41)-(42). Other fingers branching at the palm body are decoupled from this one once the palm
/// is held, so locking them changes nothing there.
///
/// Λ's eigenvalues are those of the paper's palm-frame model when the row set is closed under
/// the palm's rotation (linear rows, all six, or planar rows with the palm turning about z).
///
/// Writes `data.os_*`, `data.mass_matrix`, `data.mass_matrix_factor`, `data.active_joints`.
/// Allocates nothing. When `J M⁻¹ Jᵀ` is singular it uses a damped inverse and says so in
/// [`OperationalSpaceInertia::damping`].
pub fn operational_space_inertia(
    model: &Model,
    data: &mut DynamicsData,
    q: &DVector<f64>,
    frame: FrameId,
    rows: &[usize],
    base: Option<FrameId>,
) -> Result<OperationalSpaceInertia, DynamicsError> {
    check_rows(rows)?;
    update_placements(model, data, q)?;
    mass_matrix_stage(model, data);
    let moving = mark_active_joints(model, data, frame, base)?;
    fill_jacobian_rows(model, data, frame, rows, moving);
    // The active joints' supports all start with the same locked joints.
    let locked = model.frame_support(frame).len() - moving.len();
    fill_inverse_inertia(model, data, rows.len(), locked)?;
    Ok(invert_inverse_inertia(data, rows.len()))
}

/// Marks in `data.active_joints` the joints that take part, and returns them: those that move
/// the frame, minus those that move the base.
fn mark_active_joints<'m>(
    model: &'m Model,
    data: &mut DynamicsData,
    frame: FrameId,
    base: Option<FrameId>,
) -> Result<&'m [JointId], DynamicsError> {
    let support = model.frame_support(frame);
    let Some(b) = base else {
        data.active_joints.fill(true);
        return Ok(support);
    };
    // Supports are root-first paths: the base's must be a prefix of the frame's.
    let above = model.frame_support(b);
    if above.last().is_some_and(|last| !support.contains(last)) {
        return Err(DynamicsError::NotAnAncestor {
            frame: model.frame(frame).name.clone(),
            base: model.frame(b).name.clone(),
        });
    }
    let moving = &support[above.len()..];
    data.active_joints.fill(false);
    for &j in moving {
        data.active_joints[j.0] = true;
    }
    Ok(moving)
}

/// The selected rows of the frame Jacobian into the first rows of `data.os_jacobian`: the
/// columns `S_j` of the moving joints seen at the frame origin, Σ_b axes.
fn fill_jacobian_rows(
    model: &Model,
    data: &mut DynamicsData,
    frame: FrameId,
    rows: &[usize],
    moving: &[JointId],
) {
    let f = model.frame(frame);
    let origin = match f.parent {
        // The frame placement is in the joint frame, i.e. the motion frame turned back by Pᵀ.
        Some(p) => {
            let c = &data.joints[p.0];
            data.origins[p.0]
                + data.rotations[p.0] * (c.alignment.transpose() * f.placement.translation.vector)
        }
        None => f.placement.translation.vector,
    };
    data.os_jacobian.as_mut_slice().fill(0.0);
    for &j in moving {
        let col = data.motion_subspaces[j.0].at_point(&origin).to_vector();
        for (r, &row) in rows.iter().enumerate() {
            data.os_jacobian[(r, j.0)] = col[row];
        }
    }
}

/// `Λ⁻¹ = J M_A⁻¹ Jᵀ` (k × k) into `data.os_inverse_inertia`, with `M_A⁻¹ Jᵀ` from the
/// tree-sparse factorization of the active block of M, one selected row at a time.
fn fill_inverse_inertia(
    model: &Model,
    data: &mut DynamicsData,
    k: usize,
    locked: usize,
) -> Result<(), DynamicsError> {
    let n = data.joints.len();
    data.mass_matrix_factor
        .as_mut_slice()
        .copy_from_slice(data.mass_matrix.as_slice());
    ltdl::factor(
        model,
        &data.active_joints,
        locked,
        &mut data.mass_matrix_factor,
    )?;
    data.os_minv_jt.as_mut_slice().fill(0.0);
    for r in 0..k {
        let x = &mut data.os_minv_jt.as_mut_slice()[r * n..(r + 1) * n];
        for (c, xc) in x.iter_mut().enumerate() {
            *xc = data.os_jacobian[(r, c)];
        }
        ltdl::solve_in_place(
            model,
            &data.active_joints,
            locked,
            &data.mass_matrix_factor,
            x,
        );
    }
    data.os_inverse_inertia.fill(0.0);
    for r in 0..k {
        for s in 0..=r {
            let mut sum = 0.0;
            for c in 0..n {
                sum += data.os_jacobian[(r, c)] * data.os_minv_jt[(c, s)];
            }
            data.os_inverse_inertia[(r, s)] = sum;
            data.os_inverse_inertia[(s, r)] = sum;
        }
    }
    Ok(())
}

/// `Λ` from the eigen-decomposition of `Λ⁻¹`, damped if `Λ⁻¹` is singular, into
/// `data.os_inertia`; its extreme eigenvalues.
fn invert_inverse_inertia(data: &mut DynamicsData, k: usize) -> OperationalSpaceInertia {
    let mut a = data.os_inverse_inertia;
    symmetric_eigen_jacobi(&mut a, &mut data.os_eigenvectors, k);
    sort_eigen(&mut a, &mut data.os_eigenvectors, k);
    data.os_inverse_eigenvalues.fill(0.0);
    for r in 0..k {
        data.os_inverse_eigenvalues[r] = a[(r, r)];
    }
    let mu_min = data.os_inverse_eigenvalues[0];
    let mu_max = data.os_inverse_eigenvalues[k - 1];
    let damping = if mu_max > 0.0 && mu_min > SINGULAR_RATIO * mu_max {
        None
    } else if mu_max > 0.0 {
        Some(DAMPING_RATIO * mu_max)
    } else {
        // The frame does not move at all: damp by 1 in the rows' own units.
        Some(1.0)
    };
    let delta = damping.unwrap_or(0.0);
    // Λ = V diag(1 / (μ + δ)) Vᵀ; rounding can leave μ slightly negative when singular.
    data.os_inertia.fill(0.0);
    for r in 0..k {
        for s in 0..k {
            let mut sum = 0.0;
            for e in 0..k {
                let mu = data.os_inverse_eigenvalues[e].max(0.0) + delta;
                sum += data.os_eigenvectors[(r, e)] * data.os_eigenvectors[(s, e)] / mu;
            }
            data.os_inertia[(r, s)] = sum;
        }
    }
    OperationalSpaceInertia {
        dim: k,
        lambda_min: 1.0 / (mu_max.max(0.0) + delta),
        lambda_max: 1.0 / (mu_min.max(0.0) + delta),
        damping,
    }
}

fn check_rows(rows: &[usize]) -> Result<(), DynamicsError> {
    let problem = if rows.is_empty() || rows.len() > 6 {
        Some("expected 1 to 6 rows")
    } else if rows.iter().any(|&r| r >= 6) {
        Some("a row is not in 0..6")
    } else if (1..rows.len()).any(|i| rows[..i].contains(&rows[i])) {
        Some("a row appears twice")
    } else {
        None
    };
    match problem {
        Some(problem) => Err(DynamicsError::BadRows {
            rows: rows.to_vec(),
            problem,
        }),
        None => Ok(()),
    }
}

/// Cyclic Jacobi eigen-decomposition of the symmetric top-left `k × k` block of `a`, in place:
/// on return its diagonal holds the eigenvalues and the columns of `v` (top-left block) the
/// eigenvectors. Allocation-free and accurate to a few ulps for k ≤ 6.
fn symmetric_eigen_jacobi(a: &mut Matrix6<f64>, v: &mut Matrix6<f64>, k: usize) {
    v.fill_with_identity();
    for _sweep in 0..50 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for p in 0..k {
            diag += a[(p, p)] * a[(p, p)];
            for q in (p + 1)..k {
                off += a[(p, q)] * a[(p, q)];
            }
        }
        if off <= (f64::EPSILON * f64::EPSILON) * diag * 1e-4 || off == 0.0 {
            return;
        }
        for p in 0..k {
            for q in (p + 1)..k {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                // The rotation that zeroes a_pq (Numerical Recipes §11.1).
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for r in 0..k {
                    let (arp, arq) = (a[(r, p)], a[(r, q)]);
                    a[(r, p)] = c * arp - s * arq;
                    a[(r, q)] = s * arp + c * arq;
                }
                for r in 0..k {
                    let (apr, aqr) = (a[(p, r)], a[(q, r)]);
                    a[(p, r)] = c * apr - s * aqr;
                    a[(q, r)] = s * apr + c * aqr;
                }
                for r in 0..k {
                    let (vrp, vrq) = (v[(r, p)], v[(r, q)]);
                    v[(r, p)] = c * vrp - s * vrq;
                    v[(r, q)] = s * vrp + c * vrq;
                }
            }
        }
    }
}

/// Sorts the eigenvalues on the diagonal of `a` ascending, with the columns of `v`.
fn sort_eigen(a: &mut Matrix6<f64>, v: &mut Matrix6<f64>, k: usize) {
    for i in 1..k {
        let mut j = i;
        while j > 0 && a[(j - 1, j - 1)] > a[(j, j)] {
            a.swap((j - 1, j - 1), (j, j));
            v.swap_columns(j - 1, j);
            j -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn jacobi_matches_nalgebra_eigenvalues() {
        let b = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 1.7 + (i == j) as u8 as f64);
        let m = b * b.transpose();
        for k in 1..=6 {
            let mut a = m;
            let mut v = Matrix6::zeros();
            symmetric_eigen_jacobi(&mut a, &mut v, k);
            sort_eigen(&mut a, &mut v, k);
            let block = m.view((0, 0), (k, k)).into_owned();
            let mut expected: Vec<f64> = block.symmetric_eigenvalues().iter().copied().collect();
            expected.sort_by(f64::total_cmp);
            for r in 0..k {
                assert_relative_eq!(a[(r, r)], expected[r], epsilon = 1e-12 * expected[k - 1]);
                let vr = v.view((0, r), (k, 1)).into_owned();
                assert_relative_eq!(
                    &block * &vr,
                    vr.clone() * a[(r, r)],
                    epsilon = 1e-11 * expected[k - 1]
                );
            }
        }
    }
}
