//! Sampled-data stability of the controller on the rigid robot: Theorem 1 is a continuous-time
//! result, but the controller holds its torques over a control period T. Linearised at a
//! configuration (no contact, gravity compensated), the joint-space closed loop is
//! `M q̈ = −K q − D q̇` with `K = Σ_i J̄_iᵀ K̄_P J̄_i + K_pd`, `D = Σ_i J̄_iᵀ K̄_D J̄_i + D_pd` (J̄_i the
//! fingers' scaled Jacobians of (40) on their joints; K_pd, D_pd the joint PD on the others and
//! the posture PD on the finger joints). With the
//! torques held over T (zero-order hold) the exact sampled system is
//! `[q; q̇]⁺ = (Φ − Γ [K D]) [q; q̇]`, `Φ = [I T I; 0 I]`, `Γ = [T²/2 M⁻¹; T M⁻¹]`; it is stable iff
//! its spectral radius is below 1. Two effects the continuous analysis does not see: a damping
//! whose pole `D/m` exceeds ~2/T flips sign every period, and the hold's half-period delay acts as
//! a negative damping `K T/2`.

use nalgebra::{DMatrix, DVector, Schur};

use super::gain_bounds::scaled_jacobian;
use super::Controller;
use crate::dynamics::{crba, DynamicsData, DynamicsError};
use crate::kinematics::{forward_kinematics, KinematicsData};
use crate::model::Model;

/// The worst sampled-data spectral radius over a set of configurations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledStability {
    /// The control period T (s).
    pub period: f64,
    /// The largest spectral radius found (< 1: stable).
    pub spectral_radius: f64,
    /// The index of the configuration where it occurs.
    pub at: usize,
    /// `−ln(radius)/T` (1/s): the slowest decay rate (negative: growth).
    pub decay_rate: f64,
}

/// The spectral radius of the sampled closed loop at configuration `q` (see the module docs).
pub fn spectral_radius(
    model: &Model,
    controller: &Controller,
    q: &DVector<f64>,
    period: f64,
) -> Result<f64, DynamicsError> {
    let n = model.nq();
    let mut kin = KinematicsData::new(model);
    forward_kinematics(model, &mut kin, q)?;
    let mut data = DynamicsData::new(model);
    crba(model, &mut data, q)?;
    let mut k = DMatrix::<f64>::zeros(n, n);
    let mut d = DMatrix::<f64>::zeros(n, n);
    for law in &controller.fingers {
        let jac = scaled_jacobian(model, &kin, law, controller.motion_space);
        let jtj = jac.transpose() * &jac;
        for (a, ja) in law.joints.iter().enumerate() {
            for (b, jb) in law.joints.iter().enumerate() {
                k[(ja.0, jb.0)] += law.kp * jtj[(a, b)];
                d[(ja.0, jb.0)] += law.kd * jtj[(a, b)];
            }
        }
    }
    for j in 0..n {
        let (kp, kd) = if controller.joint_pd.joints.iter().any(|p| p.0 == j) {
            (controller.joint_pd.kp, controller.joint_pd.kd)
        } else {
            (controller.posture.kp, controller.posture.kd)
        };
        k[(j, j)] += kp;
        d[(j, j)] += kd;
    }
    let Some(m_inv) = data.mass_matrix.clone().try_inverse() else {
        return Ok(f64::INFINITY);
    };
    let t = period;
    let mut a = DMatrix::<f64>::identity(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = t;
    }
    let mk = &m_inv * &k;
    let md = &m_inv * &d;
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] -= 0.5 * t * t * mk[(i, j)];
            a[(i, n + j)] -= 0.5 * t * t * md[(i, j)];
            a[(n + i, j)] -= t * mk[(i, j)];
            a[(n + i, n + j)] -= t * md[(i, j)];
        }
    }
    Ok(radius(a))
}

/// The spectral radius of `a`: from its real Schur form, or, where QR iteration does not
/// converge within its budget (nalgebra's unbounded default can loop for ever on some
/// matrices), by Gelfand's formula ρ = lim ‖A^k‖^{1/k}, k = 2^64 reached by squaring with a
/// rescale each time. Infinite for a matrix that is not finite.
fn radius(a: DMatrix<f64>) -> f64 {
    if a.iter().any(|x| !x.is_finite()) {
        return f64::INFINITY;
    }
    let budget = 100 * a.nrows().max(1);
    if let Some(schur) = Schur::try_new(a.clone(), f64::EPSILON, budget) {
        return schur
            .complex_eigenvalues()
            .iter()
            .map(|e| e.norm())
            .fold(0.0, f64::max);
    }
    gelfand_radius(a)
}

/// ρ(a) by Gelfand's formula (see [`radius`]), for a finite matrix.
fn gelfand_radius(a: DMatrix<f64>) -> f64 {
    let mut b = a;
    // ln ρ = lim 2^{-m} ln ‖A^{2^m}‖, with A^{2^m} kept as b · e^{scale}.
    let mut log_radius = 0.0;
    let mut weight = 1.0;
    for _ in 0..64 {
        let norm = b.norm();
        if norm == 0.0 {
            return 0.0;
        }
        b /= norm;
        log_radius += weight * norm.ln();
        weight *= 0.5;
        b = &b * &b;
    }
    log_radius.exp()
}

/// The worst spectral radius over the configurations `qs` (every `every`-th).
pub fn sampled_stability(
    model: &Model,
    controller: &Controller,
    qs: &[DVector<f64>],
    every: usize,
) -> Result<SampledStability, DynamicsError> {
    let mut worst = SampledStability {
        period: controller.period,
        spectral_radius: 0.0,
        at: 0,
        decay_rate: f64::INFINITY,
    };
    for (i, q) in qs.iter().enumerate().step_by(every.max(1)) {
        let r = spectral_radius(model, controller, q, controller.period)?;
        if r > worst.spectral_radius {
            worst.spectral_radius = r;
            worst.at = i;
        }
    }
    worst.decay_rate = -worst.spectral_radius.ln() / controller.period;
    Ok(worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gelfand_agrees_with_the_schur_form() {
        // A Jordan block (ρ = 0.5, ‖A^k‖ grows as k 0.5^k), a scaled rotation (ρ = 0.9) and a
        // fixed non-symmetric 6 × 6.
        let jordan = DMatrix::from_row_slice(2, 2, &[0.5, 1.0, 0.0, 0.5]);
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let rotation = DMatrix::from_row_slice(2, 2, &[0.9 * c, -0.9 * s, 0.9 * s, 0.9 * c]);
        let mixed = DMatrix::from_fn(6, 6, |i, j| ((3 * i + 5 * j) % 7) as f64 / 7.0 - 0.4);
        for (a, exact) in [(jordan, Some(0.5)), (rotation, Some(0.9)), (mixed, None)] {
            let schur = radius(a.clone());
            let gelfand = gelfand_radius(a);
            assert!((gelfand - schur).abs() < 1e-9 * schur, "{gelfand} {schur}");
            if let Some(x) = exact {
                assert!((schur - x).abs() < 1e-12, "{schur}");
            }
        }
        assert_eq!(
            radius(DMatrix::from_element(2, 2, f64::INFINITY)),
            f64::INFINITY
        );
        assert_eq!(gelfand_radius(DMatrix::zeros(3, 3)), 0.0);
    }
}
