//! The sufficient conditions of Theorem 1 for one finger, in the homogeneous coordinates x̄ of
//! (40) (so λ_m(K̄_P) = k_P and λ_m(K̄_D) = k_D):
//!
//! - (56), P of (55) positive definite:
//!   `ρ λ_m(K_D) + λ_m(K_P) > max{2 ρ² λ_M(M)² / λ_m(M), k_I k / ρ}`;
//! - (65), Q of (64) positive definite:
//!   `λ_m(K_D) ≥ ρ λ_M(M) + ρ k_c Φ + max{0, φ/4}`, with (66)
//!   `φ = (k (1 + k_F) + 2 k_I k k_n Φ / ρ)² / (ρ λ_m(K_P) − k_I k (1 + Φ k_n))` and the
//!   denominator positive (Q₂₂ > 0).
//!
//! ρ > 0 is the free constant of the Lyapunov function (54): the conditions hold if some ρ
//! satisfies both. [`check`] searches ρ on a logarithmic grid, reports the interval where both
//! hold, the margins at the best ρ, and the smallest k_D that would satisfy them (the other gains
//! fixed). The bounds come from [`super::gain_bounds`]; Φ, the radius of the domain (58) the
//! trajectories must stay in, from a closed-loop run ([`crate::sim::closed_loop`]'s largest
//! `|(Δẋ̄, Δx̄)|`) or the caller. These are sufficient conditions: failing them proves nothing.

use nalgebra::DVector;

use super::gain_bounds::{finger_bounds, FingerBounds};
use super::sampled_stability::{sampled_stability, SampledStability};
use super::Controller;
use crate::contact::PadReference;
use crate::dynamics::DynamicsError;
use crate::grasp::{Grasp, GraspState};
use crate::model::Model;

/// The gains of (40) for one finger, in x̄.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerGains {
    /// λ_m(K̄_P) = k_P (N/m).
    pub kp: f64,
    /// λ_m(K̄_D) = k_D (N s/m).
    pub kd: f64,
    /// k_F.
    pub kf: f64,
    /// k_I (1/s).
    pub ki: f64,
    /// The pad stiffness k (N/m).
    pub k: f64,
}

/// What the conditions need besides the gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConditionBounds {
    /// λ_m(M) (kg).
    pub lambda_min: f64,
    /// λ_M(M) (kg).
    pub lambda_max: f64,
    /// k_c (kg/m).
    pub k_c: f64,
    /// k_n (1/m).
    pub k_n: f64,
    /// Φ (m, m/s).
    pub phi: f64,
}

/// One side of an inequality: `lhs > rhs` (56) or `lhs ≥ rhs` (65).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inequality {
    /// Left-hand side.
    pub lhs: f64,
    /// Right-hand side (infinite where the condition cannot hold).
    pub rhs: f64,
}

impl Inequality {
    /// Whether it holds.
    pub fn holds(&self) -> bool {
        self.lhs > self.rhs || (self.lhs == self.rhs && self.rhs.is_finite())
    }

    /// `(lhs − rhs)/lhs`: positive when it holds (the fraction of the left side to spare).
    pub fn margin(&self) -> f64 {
        if self.rhs.is_finite() {
            (self.lhs - self.rhs) / self.lhs.abs().max(f64::MIN_POSITIVE)
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// (56) at ρ.
pub fn condition_56(g: &FingerGains, b: &ConditionBounds, rho: f64) -> Inequality {
    Inequality {
        lhs: rho * g.kd + g.kp,
        rhs: (2.0 * rho * rho * b.lambda_max * b.lambda_max / b.lambda_min).max(g.ki * g.k / rho),
    }
}

/// (65) with φ of (66) at ρ; the right side is infinite when `ρ k_P ≤ k_I k (1 + Φ k_n)`.
pub fn condition_65(g: &FingerGains, b: &ConditionBounds, rho: f64) -> Inequality {
    let denominator = rho * g.kp - g.ki * g.k * (1.0 + b.phi * b.k_n);
    let rhs = if denominator > 0.0 {
        let num = g.k * (1.0 + g.kf) + 2.0 * g.ki * g.k * b.k_n * b.phi / rho;
        let phi66 = num * num / denominator;
        rho * b.lambda_max + rho * b.k_c * b.phi + (phi66 / 4.0).max(0.0)
    } else {
        f64::INFINITY
    };
    Inequality { lhs: g.kd, rhs }
}

/// The conditions at one ρ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConditionsAt {
    /// ρ.
    pub rho: f64,
    /// (56).
    pub c56: Inequality,
    /// (65).
    pub c65: Inequality,
}

impl ConditionsAt {
    /// Both hold.
    pub fn hold(&self) -> bool {
        self.c56.holds() && self.c65.holds()
    }
}

/// The outcome of the ρ search for one finger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConditionCheck {
    /// The conditions at the ρ with the largest smaller margin (the best case).
    pub best: ConditionsAt,
    /// The ρ interval (on the grid) where both hold, if any.
    pub rho_interval: Option<(f64, f64)>,
    /// The smallest k_D for which some ρ satisfies both, the other gains fixed (`None`: no k_D
    /// does, e.g. when ρ k_P ≤ k_I k for every admissible ρ).
    pub required_kd: Option<f64>,
}

/// The logarithmic ρ grid of the search: 10⁻⁴ … 10⁶, 50 points a decade.
fn rho_grid() -> impl Iterator<Item = f64> {
    (0..=500).map(|i| 10f64.powf(-4.0 + i as f64 / 50.0))
}

/// Searches ρ for the conditions (56) and (65) (or evaluates them at `rho` if given).
pub fn check(g: &FingerGains, b: &ConditionBounds, rho: Option<f64>) -> ConditionCheck {
    let at = |r: f64| ConditionsAt {
        rho: r,
        c56: condition_56(g, b, r),
        c65: condition_65(g, b, r),
    };
    let score = |c: &ConditionsAt| c.c56.margin().min(c.c65.margin());
    let (best, rho_interval) = match rho {
        Some(r) => {
            let c = at(r);
            (c, c.hold().then_some((r, r)))
        }
        None => {
            let mut best = at(1.0);
            let mut interval: Option<(f64, f64)> = None;
            for r in rho_grid() {
                let c = at(r);
                if score(&c) > score(&best) {
                    best = c;
                }
                if c.hold() {
                    interval = Some(interval.map_or((r, r), |(lo, _)| (lo, r)));
                }
            }
            (best, interval)
        }
    };
    // The smallest k_D: at each ρ, (65) needs k_D ≥ its right side and (56) k_D > (rhs56 − k_P)/ρ.
    let required_kd = rho_grid()
        .filter_map(|r| {
            let c65 = condition_65(g, b, r).rhs;
            let c56 = condition_56(g, b, r);
            let need = c65.max((c56.rhs - g.kp) / r);
            need.is_finite().then_some(need.max(0.0))
        })
        .fold(None, |acc: Option<f64>, x| {
            Some(acc.map_or(x, |a| a.min(x)))
        });
    ConditionCheck {
        best,
        rho_interval,
        required_kd,
    }
}

/// Options of [`evaluate_gain_conditions`].
#[derive(Debug, Clone, PartialEq)]
pub struct GainConditionOptions {
    /// Φ per finger (m); e.g. the closed-loop run's largest `|(Δẋ̄, Δx̄)|`.
    pub phi: Vec<f64>,
    /// Fix ρ instead of searching it.
    pub rho: Option<f64>,
    /// Use every this many planner samples for the bounds.
    pub sample_every: usize,
}

/// The report of one finger.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerGainReport {
    /// The bounds along the plan.
    pub bounds: FingerBounds,
    /// The gains checked.
    pub gains: FingerGains,
    /// Φ used (m).
    pub phi: f64,
    /// The ρ search.
    pub check: ConditionCheck,
}

/// The gain conditions of every finger, and the sampled-data check of the whole controller.
#[derive(Debug, Clone, PartialEq)]
pub struct GainConditionReport {
    /// Per finger.
    pub fingers: Vec<FingerGainReport>,
    /// The worst spectral radius of the controller held over its period, along the plan.
    pub sampled: SampledStability,
}

impl GainConditionReport {
    /// Whether (56) and (65) hold for every finger.
    pub fn conditions_hold(&self) -> bool {
        self.fingers.iter().all(|f| f.check.rho_interval.is_some())
    }
}

/// Evaluates (56) and (65) for every finger of `controller` with the bounds estimated along the
/// planned q̃_d samples `q_tilde` (period `period` s), and the sampled-data stability along them.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_gain_conditions(
    model: &Model,
    grasp: &Grasp,
    controller: &Controller,
    start: &GraspState,
    pad_references: &[PadReference],
    q_tilde: &[DVector<f64>],
    period: f64,
    options: &GainConditionOptions,
) -> Result<GainConditionReport, DynamicsError> {
    let every = options.sample_every.max(1);
    let bounds = finger_bounds(
        model,
        grasp,
        controller,
        start,
        pad_references,
        q_tilde,
        period,
        every,
    )?;
    let fingers = bounds
        .into_iter()
        .zip(&controller.fingers)
        .enumerate()
        .map(|(i, (b, law))| {
            let gains = FingerGains {
                kp: law.kp,
                kd: law.kd,
                kf: law.force_gain,
                ki: law.integral_gain,
                k: b.pad_stiffness,
            };
            let phi = options.phi.get(i).copied().unwrap_or(0.0);
            let cb = ConditionBounds {
                lambda_min: b.lambda_min.0,
                lambda_max: b.lambda_max.0,
                k_c: b.k_c,
                k_n: b.k_n,
                phi,
            };
            FingerGainReport {
                check: check(&gains, &cb, options.rho),
                bounds: b,
                gains,
                phi,
            }
        })
        .collect();
    let nq = model.nq();
    let qs: Vec<DVector<f64>> = q_tilde.iter().map(|q| q.rows(0, nq).into_owned()).collect();
    let sampled = sampled_stability(model, controller, &qs, every)?;
    Ok(GainConditionReport { fingers, sampled })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conditions_match_a_hand_evaluation() {
        // k_P = 2e5, k_D = 150, k_F = 12.5, k_I = 10, k = 1000, λ_m = 0.02, λ_M = 0.07,
        // k_c = 1, k_n = 0, Φ = 0.01, at ρ = 10:
        // (56): 10·150 + 2e5 = 201500 > max{2·100·0.0049/0.02 = 49, 1e4/10 = 1000}.
        // (65): φ = 13500² / (2e6 − 1e4) = 91.58…; rhs = 0.7 + 0.1 + 22.89… = 23.69….
        let g = FingerGains {
            kp: 2e5,
            kd: 150.0,
            kf: 12.5,
            ki: 10.0,
            k: 1000.0,
        };
        let b = ConditionBounds {
            lambda_min: 0.02,
            lambda_max: 0.07,
            k_c: 1.0,
            k_n: 0.0,
            phi: 0.01,
        };
        let c56 = condition_56(&g, &b, 10.0);
        assert!((c56.lhs - 201_500.0).abs() < 1e-9 && (c56.rhs - 1000.0).abs() < 1e-9);
        let c65 = condition_65(&g, &b, 10.0);
        let phi = 13_500.0f64.powi(2) / (2e6 - 1e4);
        assert!((c65.rhs - (0.7 + 0.1 + phi / 4.0)).abs() < 1e-9);
        let r = check(&g, &b, None);
        assert!(r.best.hold() && r.rho_interval.is_some());
        // With k_D below the required value no ρ works.
        let need = r.required_kd.unwrap_or(f64::INFINITY);
        assert!(need > 0.0 && need < 150.0);
        let weak = FingerGains {
            kd: 0.9 * need,
            ..g
        };
        assert!(check(&weak, &b, None).rho_interval.is_none());
        let enough = FingerGains {
            kd: 1.1 * need,
            ..g
        };
        assert!(check(&enough, &b, None).rho_interval.is_some());
    }
}
