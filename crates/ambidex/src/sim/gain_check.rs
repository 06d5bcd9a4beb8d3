//! Theorem 1's gain conditions for a scenario, as `ambidex check-gains` (and the Python
//! `Scenario.check_gains`) evaluate them: the bounds of (56) and (65) along the scenario's plan,
//! Φ from a closed-loop run with the gains checked (or given), and the sampled-data check of the
//! controller held over its period.

use serde_json::{json, Value};
use thiserror::Error;

use crate::control::{
    evaluate_gain_conditions, Controller, GainConditionOptions, GainConditionReport,
};
use crate::dynamics::DynamicsError;
use crate::input::number;
use crate::planner::{plan, PlannerError};
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::closed_loop::{run_with, ClosedLoopOptions, LoopParts};

/// The bounds' default sampling: every this many planner samples.
pub const DEFAULT_SAMPLE_EVERY: usize = 20;

/// What to check besides the scenario's controller.
#[derive(Debug, Clone, PartialEq)]
pub struct GainCheckOptions {
    /// Φ (m) for every finger instead of the closed-loop run's.
    pub phi: Option<f64>,
    /// Fix ρ instead of searching it.
    pub rho: Option<f64>,
    /// Use every this many planner samples for the bounds.
    pub sample_every: usize,
}

impl Default for GainCheckOptions {
    /// Φ from the closed loop, ρ searched, every [`DEFAULT_SAMPLE_EVERY`]-th planner sample.
    fn default() -> Self {
        Self {
            phi: None,
            rho: None,
            sample_every: DEFAULT_SAMPLE_EVERY,
        }
    }
}

/// The check of one scenario and controller.
#[derive(Debug, Clone, PartialEq)]
pub struct GainCheck {
    /// The scenario's name.
    pub scenario: String,
    /// Per finger (56) and (65), and the sampled-data check.
    pub report: GainConditionReport,
    /// Where Φ came from, in words.
    pub phi_source: String,
}

/// Why a check could not be made.
#[derive(Debug, Error)]
pub enum GainCheckError {
    /// The scenario cannot give a planner, controller or world, or its grasp is indeterminate.
    #[error(transparent)]
    Scenario(Box<ScenarioError>),
    /// The plan the bounds are taken along failed.
    #[error("{scenario}: planner: {source}")]
    Planner {
        /// The scenario's name.
        scenario: String,
        /// What stopped it.
        source: PlannerError,
    },
    /// The dynamics along the plan failed.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// An option out of range.
    #[error("{field} = {} is invalid: expected {expected}", number(*.value))]
    Option {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
}

impl From<ScenarioError> for GainCheckError {
    fn from(e: ScenarioError) -> Self {
        Self::Scenario(Box::new(e))
    }
}

impl GainCheck {
    /// Whether (56) and (65) hold for every finger and the sampled loop is stable.
    pub fn holds(&self) -> bool {
        self.report.conditions_hold() && self.report.sampled.spectral_radius < 1.0
    }

    /// The check as JSON (`ambidex check-gains --json`; the README documents its keys).
    pub fn to_json(&self) -> Value {
        let r = &self.report;
        json!({
            "scenario": self.scenario,
            "phi_source": self.phi_source,
            "conditions_hold": r.conditions_hold(),
            "fingers": r.fingers.iter().map(|f| {
                let c = &f.check;
                let inequality = |i: &crate::control::gain_conditions::Inequality| json!({
                    "holds": i.holds(), "lhs": i.lhs, "rhs": i.rhs, "margin": i.margin(),
                });
                json!({
                    "finger": f.bounds.finger,
                    "gains": {
                        "kp": f.gains.kp, "kd": f.gains.kd, "kf": f.gains.kf, "ki": f.gains.ki,
                        "k": f.gains.k,
                    },
                    "bounds": {
                        "lambda_min": f.bounds.lambda_min.0, "lambda_min_t": f.bounds.lambda_min.1,
                        "lambda_max": f.bounds.lambda_max.0, "lambda_max_t": f.bounds.lambda_max.1,
                        "k_c": f.bounds.k_c, "k_n": f.bounds.k_n, "phi": f.phi,
                        "samples": f.bounds.samples,
                    },
                    "rho": c.best.rho,
                    "condition_56": inequality(&c.best.c56),
                    "condition_65": inequality(&c.best.c65),
                    "rho_interval": c.rho_interval.map(|(a, b)| vec![a, b]),
                    "required_kd": c.required_kd,
                })
            }).collect::<Vec<_>>(),
            "sampled": {
                "period": r.sampled.period,
                "spectral_radius": r.sampled.spectral_radius,
                "at_sample": r.sampled.at,
                "decay_rate": r.sampled.decay_rate,
                "stable": r.sampled.spectral_radius < 1.0,
            },
        })
    }
}

/// Checks Theorem 1's conditions for `controller` (the scenario's, or one with other gains) on
/// `scenario`: the bounds along the scenario's plan (which needs a determinate grasp, Section
/// III), Φ from a closed-loop run with `controller` unless `options.phi` gives it.
pub fn check_gains(
    scenario: &Scenario,
    controller: &Controller,
    options: &GainCheckOptions,
) -> Result<GainCheck, GainCheckError> {
    // Φ ≥ 0 (m), ρ > 0.
    for (field, value, least, expected) in [
        ("phi", options.phi, 0.0, "a finite number >= 0 (m)"),
        ("rho", options.rho, f64::MIN_POSITIVE, "a finite number > 0"),
    ] {
        if let Some(x) = value.filter(|x| !(x.is_finite() && *x >= least)) {
            return Err(GainCheckError::Option {
                field,
                value: x,
                expected,
            });
        }
    }
    if options.sample_every == 0 {
        return Err(GainCheckError::Option {
            field: "every",
            value: 0.0,
            expected: "at least 1 (the bounds use every N-th planner sample)",
        });
    }
    scenario.require_determinate()?;
    let planner = scenario.planner()?;
    let record = plan(
        &scenario.model,
        &scenario.grasp,
        &planner,
        &scenario.initial_state,
        1_000_000,
    )
    .map_err(|source| GainCheckError::Planner {
        scenario: scenario.name.clone(),
        source,
    })?;
    let (phi, phi_source) = match options.phi {
        Some(p) => (vec![p; controller.fingers.len()], "given".to_string()),
        None => closed_loop_phi(scenario, controller)?,
    };
    let report = evaluate_gain_conditions(
        &scenario.model,
        &scenario.grasp,
        controller,
        &scenario.initial_state,
        &scenario.pad_references,
        &record.q_tilde,
        planner.period,
        &GainConditionOptions {
            phi,
            rho: options.rho,
            sample_every: options.sample_every,
        },
    )?;
    Ok(GainCheck {
        scenario: scenario.file.name.clone(),
        report,
        phi_source,
    })
}

/// Φ per finger from a closed-loop run with `controller`; if the run fails, Φ = 0 (the limit
/// of a vanishing domain) and the reason.
fn closed_loop_phi(
    scenario: &Scenario,
    controller: &Controller,
) -> Result<(Vec<f64>, String), GainCheckError> {
    let parts = LoopParts {
        planner: scenario.planner()?,
        controller: controller.clone(),
        world: scenario.world()?,
        settings: scenario.simulation_settings()?,
    };
    let options = ClosedLoopOptions {
        record_every: Some(usize::MAX),
        ..ClosedLoopOptions::default()
    };
    Ok(match run_with(scenario, parts, &options) {
        Ok(r) => {
            let source = if r.contact_breaks.is_empty() && r.saturated_steps == 0 {
                "the closed-loop run's largest |(dx', dx)|".to_string()
            } else {
                format!(
                    "the closed-loop run's largest |(dx', dx)| (that run lost {} contacts and \
                     saturated in {} control steps)",
                    r.contact_breaks.len(),
                    r.saturated_steps
                )
            };
            (r.max_tracking_norm, source)
        }
        Err(e) => (
            vec![0.0; controller.fingers.len()],
            format!("0: the closed-loop run failed ({e})"),
        ),
    })
}
