//! The recursive Newton-Euler algorithm (Featherstone, RBDA §5.3), in Σ_b coordinates, and its
//! special cases: the bias (nonlinear effects) and the generalized gravity of (40).

use nalgebra::{DVector, Vector3};

use super::placements::update_placements;
use super::{DynamicsData, DynamicsError, Force, Motion};
use crate::model::Model;

/// Inverse dynamics: `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` for the gravity vector `gravity` (m/s²,
/// in Σ_b; e.g. (0, 0, −9.81)). Writes `data.tau` (and the position, velocity and acceleration
/// stages). Allocates nothing.
///
/// Forward pass, parents first, with `a_root = [−g; 0]`:
/// `v_i = v_λ + S_i q̇_i`, `a_i = a_λ + S_i q̈_i + v_i × S_i q̇_i`,
/// `f_i = I_i a_i + v_i ×* I_i v_i`; backward pass, leaves first: `τ_i = S_iᵀ f_i`,
/// `f_λ += f_i`; then each joint's armature times its q̈_i.
pub fn rnea(
    model: &Model,
    data: &mut DynamicsData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<(), DynamicsError> {
    model.check_len("v", v.len())?;
    model.check_len("a", a.len())?;
    update_placements(model, data, q)?;
    newton_euler(data, Some(v), Some(a), gravity, Output::Tau);
    for (i, j) in model.joints.iter().enumerate() {
        data.tau[i] += j.armature * a[i];
    }
    Ok(())
}

/// The nonlinear effects `b(q, q̇) = C(q, q̇) q̇ + g(q)`: RNEA with `q̈ = 0`. Writes `data.bias`.
/// Allocates nothing.
pub fn bias(
    model: &Model,
    data: &mut DynamicsData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<(), DynamicsError> {
    model.check_len("v", v.len())?;
    update_placements(model, data, q)?;
    newton_euler(data, Some(v), None, gravity, Output::Bias);
    Ok(())
}

/// The generalized gravity `g(q)` of (40), the gradient of the potential energy
/// `U = −Σ_k m_k gᵀ c_k`: RNEA with `q̇ = q̈ = 0`. Writes `data.gravity`. Allocates nothing.
pub fn gravity(
    model: &Model,
    data: &mut DynamicsData,
    q: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<(), DynamicsError> {
    update_placements(model, data, q)?;
    newton_euler(data, None, None, gravity, Output::Gravity);
    Ok(())
}

/// Which joint-space vector the backward pass writes.
#[derive(Clone, Copy)]
pub(crate) enum Output {
    /// `data.tau`.
    Tau,
    /// `data.bias`.
    Bias,
    /// `data.gravity`.
    Gravity,
}

/// RNEA after the position stage; `None` velocities or accelerations are zero.
pub(crate) fn newton_euler(
    data: &mut DynamicsData,
    v: Option<&DVector<f64>>,
    a: Option<&DVector<f64>>,
    gravity: &Vector3<f64>,
    output: Output,
) {
    let base = Motion {
        linear: -gravity,
        angular: Vector3::zeros(),
    };
    // The previous body's motion, kept in registers (usually the parent's).
    let mut prev = (Motion::zero(), base);
    for i in 0..data.joints.len() {
        let s = data.motion_subspaces[i];
        let (v_parent, a_parent) = match data.joints[i].parent {
            Some(p) if p + 1 == i => prev,
            Some(p) => (data.velocities[p], data.accelerations[p]),
            None => (Motion::zero(), base),
        };
        let inertia = &data.body_inertias[i];
        let mut acc = a_parent;
        if let Some(a) = a {
            acc += s * a[i];
        }
        let (vel, force) = match v {
            Some(v) => {
                let s_qd = s * v[i];
                let vel = v_parent + s_qd;
                acc += vel.cross(&s_qd);
                let force = inertia.apply(&acc) + vel.cross_force(&inertia.apply(&vel));
                (vel, force)
            }
            None => (Motion::zero(), inertia.apply(&acc)),
        };
        data.velocities[i] = vel;
        data.accelerations[i] = acc;
        data.forces[i] = force;
        prev = (vel, acc);
    }
    let DynamicsData {
        joints,
        motion_subspaces,
        forces,
        tau,
        bias,
        gravity: gravity_out,
        ..
    } = data;
    let out = match output {
        Output::Tau => tau,
        Output::Bias => bias,
        Output::Gravity => gravity_out,
    };
    for i in (0..joints.len()).rev() {
        let f: Force = forces[i];
        out[i] = motion_subspaces[i].dot(&f);
        if let Some(p) = joints[i].parent {
            forces[p] += f;
        }
    }
}
