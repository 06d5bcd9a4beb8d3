//! The tree-sparse `M = Lᵀ D L` factorization of a joint-space inertia matrix (Featherstone,
//! RBDA §6.5, the "LTDL" algorithm): with joints stored parents first, L has the sparsity of the
//! tree (`L_ij ≠ 0` only where j supports i) and the factorization has no fill-in, so it costs
//! O(n d²) for a tree of depth d instead of O(n³).
//!
//! `active` and `skip` restrict both steps to the joints of a chain below a locked base (the
//! joints between a palm and a fingertip, say): the active joints' supports all start with the
//! same `skip` locked joints, which are left out, and the result is the factorization of the
//! active block of M. With every joint active and `skip = 0` it is the factorization of M.

use nalgebra::DMatrix;

use super::DynamicsError;
use crate::model::{JointId, Model};

/// The active ancestors of joint `k` (without k), root first.
#[inline]
fn ancestors(model: &Model, skip: usize, k: usize) -> &[JointId] {
    let support = model.joint_support(JointId(k));
    &support[skip.min(support.len() - 1)..support.len() - 1]
}

/// Factorizes M in place. On entry the upper triangle of `h` holds M (it is symmetric); on
/// return the diagonal holds D and the entry (j, i), j a supporting joint of i, holds `L_ij`:
/// the factor lives in the upper triangle so that every access runs down a column. The lower
/// triangle is left as it was. Fails on a pivot that is not positive (relative to the largest
/// diagonal entry of M, at n ε), naming the joint.
pub(crate) fn factor(
    model: &Model,
    active: &[bool],
    skip: usize,
    h: &mut DMatrix<f64>,
) -> Result<(), DynamicsError> {
    let n = active.len();
    let h = h.as_mut_slice();
    let mut scale = 0.0_f64;
    for k in 0..n {
        if active[k] {
            scale = scale.max(h[k * (n + 1)].abs());
        }
    }
    let tolerance = (n as f64) * f64::EPSILON * scale;
    for k in (0..n).rev() {
        if !active[k] {
            continue;
        }
        let d = h[k * (n + 1)];
        if d.is_nan() || d <= tolerance {
            return Err(DynamicsError::NotPositiveDefinite {
                joint: JointId(k),
                name: model.joints[k].name.clone(),
                pivot: d,
            });
        }
        // Remove L_kᵀ D_k L_k, row k's contribution, from the rows of k's ancestors. Column k
        // holds M_ik for the ancestors i; (j, i) at j + i n.
        let anc = ancestors(model, skip, k);
        for (idx, &i) in anc.iter().enumerate().rev() {
            let a = h[i.0 + k * n] / d;
            for &j in &anc[..=idx] {
                h[j.0 + i.0 * n] -= h[j.0 + k * n] * a;
            }
            h[i.0 + k * n] = a;
        }
    }
    Ok(())
}

/// Solves `M x = b` in place (`x` holds b on entry) with the factor from [`factor`] (same
/// `active` and `skip`); entries of locked joints are left untouched and take no part.
pub(crate) fn solve_in_place(
    model: &Model,
    active: &[bool],
    skip: usize,
    h: &DMatrix<f64>,
    x: &mut [f64],
) {
    let n = active.len();
    let h = h.as_slice();
    // x ← L⁻ᵀ x, leaves first.
    for i in (0..n).rev() {
        if active[i] {
            let xi = x[i];
            for &j in ancestors(model, skip, i) {
                x[j.0] -= h[j.0 + i * n] * xi;
            }
        }
    }
    // x ← D⁻¹ x.
    for i in 0..n {
        if active[i] {
            x[i] /= h[i * (n + 1)];
        }
    }
    // x ← L⁻¹ x, parents first.
    for i in 0..n {
        if active[i] {
            let mut xi = x[i];
            for &j in ancestors(model, skip, i) {
                xi -= h[j.0 + i * n] * x[j.0];
            }
            x[i] = xi;
        }
    }
}
