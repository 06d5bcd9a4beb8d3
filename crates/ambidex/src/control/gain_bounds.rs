//! The bounds the conditions of Theorem 1 need, estimated for each finger along a planned
//! trajectory, in the homogeneous coordinates x̄ = (position, L·angle) of
//! [`super::parallel_force_position`] (so every bound has one unit):
//!
//! - λ_m, λ_M of (43): the extreme eigenvalues of the finger's operational-space inertia
//!   `M̄ = (J̄ M_c⁻¹ J̄ᵀ)⁻¹` (kg), M_c the block of M(q) on the finger's joints (every other joint
//!   locked: the finger model of (41)), J̄ its Jacobian relative to Σ_h — the min and max over
//!   the sampled configurations;
//! - k_c of (45): with the dynamically consistent inverse `J̄# = M_c⁻¹ J̄ᵀ M̄`, the
//!   operational-space Coriolis matrix is `C̄(ẋ) = J̄#ᵀ C_c(q, J̄# ẋ) J̄# − M̄ J̄̇(J̄# ẋ) J̄#`, linear in
//!   ẋ: `C̄(ẋ) = Σ_k ẋ_k C̄_k`, so `‖C̄(ẋ)‖ ≤ (Σ_k ‖C̄_k‖²)^½ ‖ẋ‖`; k_c is the max of that root over
//!   the samples (kg/m) — an upper bound, as (45) needs;
//! - k_n of (46), (85): `‖L_f‖` with `L_f = (∂n̂/∂c) A_n⁻¹ P_t`, `A_n = I + (l − Δl) ∂n̂/∂c` (81)-(82)
//!   at the planned contact points (1/m); zero on the flat faces of a box.

use nalgebra::{DMatrix, DVector, Matrix3, Vector2, Vector3};

use super::{Controller, ParallelForcePosition};
use crate::contact::PadReference;
use crate::dynamics::{coriolis_matrix, crba, DynamicsData, DynamicsError};
use crate::grasp::{Grasp, GraspState};
use crate::kinematics::{
    forward_kinematics, frame_jacobian_derivative, KinematicsData, MotionSpace,
};
use crate::model::Model;

/// The bounds of one finger over the sampled configurations.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerBounds {
    /// The finger.
    pub finger: String,
    /// λ_m(M̄) (kg) and the planner time it occurs at (s).
    pub lambda_min: (f64, f64),
    /// λ_M(M̄) (kg) and its time (s); infinite if J̄ lost rank somewhere.
    pub lambda_max: (f64, f64),
    /// k_c of (45) (kg/m).
    pub k_c: f64,
    /// k_n of (46) (1/m).
    pub k_n: f64,
    /// The pad stiffness k (N/m).
    pub pad_stiffness: f64,
    /// Configurations sampled.
    pub samples: usize,
}

/// The bounds of every finger of `controller` along the planned q̃_d samples `q_tilde` (taken
/// every `period` s; every `every`-th is used), `start` supplying the locked contact variables
/// and `pad_references` the pad length l − Δl_d(t) at each sample.
#[allow(clippy::too_many_arguments)]
pub fn finger_bounds(
    model: &Model,
    grasp: &Grasp,
    controller: &Controller,
    start: &GraspState,
    pad_references: &[PadReference],
    q_tilde: &[DVector<f64>],
    period: f64,
    every: usize,
) -> Result<Vec<FingerBounds>, DynamicsError> {
    let mut out: Vec<FingerBounds> = controller
        .fingers
        .iter()
        .zip(&grasp.fingers)
        .map(|(law, f)| FingerBounds {
            finger: law.finger.clone(),
            lambda_min: (f64::INFINITY, 0.0),
            lambda_max: (0.0, 0.0),
            k_c: 0.0,
            k_n: 0.0,
            pad_stiffness: f.pad.stiffness,
            samples: 0,
        })
        .collect();
    let mut state = start.clone();
    let mut kin = KinematicsData::new(model);
    let mut data = DynamicsData::new(model);
    let every = every.max(1);
    for (s, qt) in q_tilde.iter().enumerate().step_by(every) {
        let t = s as f64 * period;
        grasp.unpack(qt, &mut state);
        forward_kinematics(model, &mut kin, &state.q)?;
        crba(model, &mut data, &state.q)?;
        let mass = data.mass_matrix.clone();
        for (i, law) in controller.fingers.iter().enumerate() {
            let b = &mut out[i];
            let op = OperationalSpace::new(model, &kin, &mass, law, controller.motion_space);
            let (lmin, lmax) = op.eigen_range();
            if lmin < b.lambda_min.0 {
                b.lambda_min = (lmin, t);
            }
            if lmax > b.lambda_max.0 {
                b.lambda_max = (lmax, t);
            }
            if lmax.is_finite() {
                let kc = op.coriolis_bound(model, &kin, &mut data, &state.q, law)?;
                b.k_c = b.k_c.max(kc);
            }
            let finger = &grasp.fingers[i];
            if let Some(chart) = grasp.object.chart(finger.chart) {
                let eta = &state.eta[i];
                let cp = chart.eval(&Vector2::new(eta[0], eta[1]));
                let compression = pad_references.get(i).map_or(0.0, |r| r.compression(t).0);
                let arm = finger.pad.rest_length - compression;
                b.k_n = b.k_n.max(normal_rate_bound(
                    &cp.tangents,
                    &cp.normal_jacobian,
                    &cp.normal,
                    arm,
                ));
            }
            b.samples += 1;
        }
    }
    Ok(out)
}

/// ‖L_f‖ of (82) at one contact point: `∂n̂/∂c` on the tangent plane is `N (∂c/∂ξ)⁺` (N = ∂n̂/∂ξ),
/// `A_n = I + arm ∂n̂/∂c` with arm = l − Δl, `P_t = I − n̂ n̂ᵀ`.
pub fn normal_rate_bound(
    tangents: &nalgebra::Matrix3x2<f64>,
    normal_jacobian: &nalgebra::Matrix3x2<f64>,
    normal: &Vector3<f64>,
    arm: f64,
) -> f64 {
    let pinv = match (tangents.transpose() * tangents).try_inverse() {
        Some(g) => g * tangents.transpose(),
        None => return f64::INFINITY,
    };
    let w: Matrix3<f64> = normal_jacobian * pinv;
    let a_n = Matrix3::identity() + w * arm;
    let p_t = Matrix3::identity() - normal * normal.transpose();
    match a_n.try_inverse() {
        Some(inv) => (w * inv * p_t).svd(false, false).singular_values.max(),
        None => f64::INFINITY,
    }
}

/// One finger's operational space at one configuration, scaled coordinates.
struct OperationalSpace {
    /// J̄ on the finger's joints (dim × n_c).
    jac: DMatrix<f64>,
    /// M_c⁻¹ (n_c × n_c).
    mass_inv: DMatrix<f64>,
    /// J̄ M_c⁻¹ J̄ᵀ = M̄⁻¹ (dim × dim).
    inverse_inertia: DMatrix<f64>,
    /// The twist rows of J̄ (the law's pose rows).
    rows: &'static [usize],
}

impl OperationalSpace {
    fn new(
        model: &Model,
        kin: &KinematicsData,
        mass: &DMatrix<f64>,
        law: &ParallelForcePosition,
        space: MotionSpace,
    ) -> Self {
        let jac = scaled_jacobian(model, kin, law, space);
        let n = law.joints.len();
        let m_c = DMatrix::from_fn(n, n, |r, c| mass[(law.joints[r].0, law.joints[c].0)]);
        let mass_inv = m_c
            .try_inverse()
            .unwrap_or_else(|| DMatrix::from_element(n, n, f64::NAN));
        let inverse_inertia = &jac * &mass_inv * jac.transpose();
        Self {
            jac,
            mass_inv,
            inverse_inertia,
            rows: law.rows.of(space),
        }
    }

    /// (λ_m, λ_M) of M̄ = (J̄ M_c⁻¹ J̄ᵀ)⁻¹; λ_M infinite when J̄ loses rank.
    fn eigen_range(&self) -> (f64, f64) {
        let mu = self.inverse_inertia.clone().symmetric_eigenvalues();
        let mu_max = mu.max();
        let mu_min = mu.min();
        let lmax = if mu_min > 1e-9 * mu_max {
            1.0 / mu_min
        } else {
            f64::INFINITY
        };
        (1.0 / mu_max, lmax)
    }

    /// `(Σ_k ‖C̄_k‖²)^½`, the k_c of (45) at this configuration (see the module docs).
    fn coriolis_bound(
        &self,
        model: &Model,
        kin: &KinematicsData,
        data: &mut DynamicsData,
        q: &DVector<f64>,
        law: &ParallelForcePosition,
    ) -> Result<f64, DynamicsError> {
        let Some(inertia) = self.inverse_inertia.clone().try_inverse() else {
            return Ok(f64::INFINITY);
        };
        let j_sharp = &self.mass_inv * self.jac.transpose() * &inertia;
        let (dim, n_c) = (self.jac.nrows(), self.jac.ncols());
        let p = kin.frame_placements[law.tip_frame.0].translation.vector;
        let r_t = law.reference_rotation(kin).transpose();
        let rows = self.rows;
        let mut sum = 0.0;
        for k in 0..dim {
            let qd_c = j_sharp.column(k).into_owned();
            let mut qd = DVector::zeros(model.nq());
            for (c, j) in law.joints.iter().enumerate() {
                qd[j.0] = qd_c[c];
            }
            coriolis_matrix(model, data, q, &qd)?;
            let c_c = DMatrix::from_fn(n_c, n_c, |r, c| {
                data.coriolis[(law.joints[r].0, law.joints[c].0)]
            });
            // J̄̇ = Σ_m ∂J̄/∂q_m q̇_m over the finger's joints, in Σ_h's axes, scaled.
            let mut j_dot = DMatrix::zeros(dim, n_c);
            for (c, &j) in law.joints.iter().enumerate() {
                let mut col = nalgebra::Vector6::zeros();
                for (m, &jm) in law.joints.iter().enumerate() {
                    col += frame_jacobian_derivative(model, kin, &p, j, jm) * qd_c[m];
                }
                let lin = r_t * col.fixed_rows::<3>(0);
                let ang = r_t * col.fixed_rows::<3>(3);
                for (r, &row) in rows.iter().enumerate() {
                    j_dot[(r, c)] = if row < 3 {
                        lin[row]
                    } else {
                        law.orientation_length * ang[row - 3]
                    };
                }
            }
            let c_bar = j_sharp.transpose() * c_c * &j_sharp - &inertia * j_dot * &j_sharp;
            let norm = c_bar.svd(false, false).singular_values.max();
            sum += norm * norm;
        }
        Ok(sum.sqrt())
    }
}

/// J̄: the finger's Jacobian relative to Σ_h on its joints, the law's pose rows of the motion
/// space, angular rows times the orientation length (dim × n_c).
pub(crate) fn scaled_jacobian(
    model: &Model,
    kin: &KinematicsData,
    law: &ParallelForcePosition,
    space: MotionSpace,
) -> DMatrix<f64> {
    let mut full = nalgebra::Matrix6xX::zeros(model.nq());
    law.relative_jacobian(model, kin, &mut full);
    let rows = law.rows.of(space);
    DMatrix::from_fn(rows.len(), law.joints.len(), |r, c| {
        let v = full[(rows[r], law.joints[c].0)];
        if rows[r] < 3 {
            v
        } else {
            law.orientation_length * v
        }
    })
}
