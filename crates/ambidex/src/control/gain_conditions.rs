//! The sufficient conditions of Theorem 1 for one finger, in the homogeneous coordinates x̄ of
//! (40) (so λ_m(K̄_P) = k_P and λ_m(K̄_D) = k_D):
//!
//! - (56), P of (55) positive definite:
//!   `ρ λ_m(K_D) + λ_m(K_P) > max{2 ρ² λ_M(M)² / λ_m(M), k_I k / ρ}`, and beyond the paper
//!   `> ρ² λ_M(M) + k_I k / ρ` too. P's Schur complements (of its ρ k_I / k corner, then of
//!   its M block) leave `ρ K_D + K_P − (k_I k / ρ) n nᵀ − ρ² M`, positive definite exactly when
//!   P is; the sum is sufficient for that (and necessary when n is M's top eigenvector). As
//!   printed, (56) takes the larger of the two terms only, which the sum exceeds when
//!   k_I k / ρ dominates: then P can be indefinite although (56) holds (a test shows one). The
//!   check requires both, and k_I > 0 (with k_I = 0, P's last row is zero);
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
    /// `>` (true) or `≥`.
    pub strict: bool,
}

impl Inequality {
    /// Whether it holds.
    pub fn holds(&self) -> bool {
        self.lhs > self.rhs || (!self.strict && self.lhs == self.rhs && self.rhs.is_finite())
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

/// (56) at ρ, with P's own Schur-complement bound `ρ² λ_M(M) + k_I k / ρ` (see the module
/// documentation): the right side is the larger of the two.
pub fn condition_56(g: &FingerGains, b: &ConditionBounds, rho: f64) -> Inequality {
    let coupling = g.ki * g.k / rho;
    let printed = (2.0 * rho * rho * b.lambda_max * b.lambda_max / b.lambda_min).max(coupling);
    let schur = rho * rho * b.lambda_max + coupling;
    Inequality {
        lhs: rho * g.kd + g.kp,
        // P's corner ρ k_I / k must be positive too.
        rhs: if g.ki > 0.0 {
            printed.max(schur)
        } else {
            f64::INFINITY
        },
        strict: true,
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
    Inequality {
        lhs: g.kd,
        rhs,
        strict: false,
    }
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
    /// The least k_D for which some ρ (the given one, if any) satisfies both, the other gains
    /// fixed: the conditions hold for every k_D above it (`None`: no k_D does, e.g. when
    /// ρ k_P ≤ k_I k for every admissible ρ).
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
    let rhos: Vec<f64> = match rho {
        Some(r) => vec![r],
        None => rho_grid().collect(),
    };
    let required_kd = rhos
        .into_iter()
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
    use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn conditions_match_a_hand_evaluation() {
        // k_P = 2e5, k_D = 150, k_F = 12.5, k_I = 10, k = 1000, λ_m = 0.02, λ_M = 0.07,
        // k_c = 1, k_n = 0, Φ = 0.01, at ρ = 10:
        // (56): 10·150 + 2e5 = 201500 > max{2·100·0.0049/0.02 = 49, 1e4/10 = 1000} and
        // > 100·0.07 + 1000 = 1007 (P's Schur complement).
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
        assert!((c56.lhs - 201_500.0).abs() < 1e-9 && (c56.rhs - 1007.0).abs() < 1e-9);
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

    /// P of (55) for a finger with K_P = k_P I, K_D = k_D I, the inertia `m` and normal `n`.
    fn lyapunov_p(g: &FingerGains, m: &Matrix3<f64>, n: &Vector3<f64>, rho: f64) -> DMatrix<f64> {
        let mut p = DMatrix::zeros(7, 7);
        let diag = Matrix3::identity() * (rho * g.kd + g.kp);
        p.view_mut((0, 0), (3, 3)).copy_from(m);
        p.view_mut((0, 3), (3, 3)).copy_from(&(m * rho));
        p.view_mut((3, 0), (3, 3)).copy_from(&(m * rho));
        p.view_mut((3, 3), (3, 3)).copy_from(&diag);
        for k in 0..3 {
            p[(3 + k, 6)] = -g.ki * n[k];
            p[(6, 3 + k)] = -g.ki * n[k];
        }
        p[(6, 6)] = rho * g.ki / g.k;
        p
    }

    #[test]
    fn condition_56_implies_p_positive_definite_where_the_printed_one_does_not() {
        // The printed (56) alone: isotropic M = 2 kg, ρ = 1, k_I k = 1000, k_P + ρ k_D = 1001
        // > max{2·4/2, 1000}; but P's Schur complement is 1001 − 1000 − 2 = −1 along n: P is
        // indefinite. The check's (56) refuses it.
        let g = FingerGains {
            kp: 1000.0,
            kd: 1.0,
            kf: 0.0,
            ki: 1.0,
            k: 1000.0,
        };
        let b = ConditionBounds {
            lambda_min: 2.0,
            lambda_max: 2.0,
            k_c: 0.0,
            k_n: 0.0,
            phi: 0.0,
        };
        let (m, n) = (Matrix3::identity() * 2.0, Vector3::x());
        let printed = (2.0 * 4.0 / 2.0f64).max(g.ki * g.k);
        assert!(g.kp + g.kd > printed, "the printed (56) holds");
        assert!(
            lyapunov_p(&g, &m, &n, 1.0).cholesky().is_none(),
            "P is not positive definite"
        );
        assert!(!condition_56(&g, &b, 1.0).holds());
        // Wherever the check's (56) holds, P is positive definite: random inertias (their
        // eigenvalues the bounds), normals, gains and ρ.
        let mut rng = ChaCha8Rng::seed_from_u64(56);
        let (mut held, mut printed_only) = (0, 0);
        for _ in 0..2000 {
            let r =
                Rotation3::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0)));
            let eig = Vector3::from_fn(|_, _| rng.random_range(0.01..1.0));
            let m = r.matrix() * Matrix3::from_diagonal(&eig) * r.matrix().transpose();
            let n = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)).normalize();
            let g = FingerGains {
                kp: rng.random_range(1.0..2000.0),
                kd: rng.random_range(0.0..100.0),
                kf: 0.0,
                ki: rng.random_range(0.0..50.0),
                k: rng.random_range(10.0..2000.0),
            };
            let b = ConditionBounds {
                lambda_min: eig.min(),
                lambda_max: eig.max(),
                ..b
            };
            let rho = 10f64.powf(rng.random_range(-2.0..2.0));
            let lhs = rho * g.kd + g.kp;
            let printed =
                (2.0 * rho * rho * b.lambda_max.powi(2) / b.lambda_min).max(g.ki * g.k / rho);
            if lhs > printed && lyapunov_p(&g, &m, &n, rho).cholesky().is_none() {
                printed_only += 1;
            }
            if condition_56(&g, &b, rho).holds() {
                held += 1;
                assert!(
                    lyapunov_p(&g, &m, &n, rho).cholesky().is_some(),
                    "(56) holds but P is not positive definite: {g:?} {b:?} ρ = {rho}"
                );
            }
        }
        assert!(held > 100, "only {held} cases held");
        assert!(
            printed_only > 0,
            "no draw where the printed (56) alone lets P be indefinite"
        );
    }
}
