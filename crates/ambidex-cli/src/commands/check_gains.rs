//! `ambidex check-gains`: the sufficient conditions (56) and (65) of Theorem 1 for each finger
//! of a scenario's controller, with the bounds they need estimated along the planned trajectory
//! and Φ from a closed-loop run; plus the sampled-data check of the controller held over its
//! control period.

use std::process::ExitCode;

use ambidex::control::{evaluate_gain_conditions, GainConditionOptions, GainConditionReport};
use ambidex::planner::plan;
use ambidex::scenario::Scenario;
use ambidex::sim::closed_loop::{run_with, ClosedLoopOptions, LoopParts};
use clap::Args;
use serde_json::json;

use super::classify::ScenarioSource;
use crate::cli_error::CliError;

/// Arguments of `ambidex check-gains`.
#[derive(Debug, Args)]
#[command(
    after_help = "Evaluates, per finger, (56) (P of (55) positive definite) and (65) (Q of (64) positive \
definite) over a search of rho, with lambda_m, lambda_M (operational-space inertia along the plan), \
k_c (Coriolis bound), k_n (normal-rate bound) and Phi (largest |(dx', dx)| of a closed-loop run); \
reports the margins, the rho interval where both hold and the smallest K_D that would satisfy them, \
then the spectral radius of the controller held over its control period. Exit code 1 if a check fails.\n\n\
Examples:\n  ambidex check-gains                          # the built-in case study\n  \
ambidex check-gains --kp 2e5 --kd 150 --ki 10 # the paper's printed gains\n  \
ambidex check-gains scenarios/paper.toml --json"
)]
pub struct CheckGainsArgs {
    #[command(flatten)]
    source: ScenarioSource,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Φ (m) for every finger instead of the closed-loop run's.
    #[arg(long)]
    phi: Option<f64>,
    /// Fix ρ instead of searching it.
    #[arg(long)]
    rho: Option<f64>,
    /// Override K_P = kp I (N/m) of every finger.
    #[arg(long)]
    kp: Option<f64>,
    /// Override K_D = kd I (N s/m) of every finger.
    #[arg(long)]
    kd: Option<f64>,
    /// Override k_I (1/s) of every finger.
    #[arg(long)]
    ki: Option<f64>,
    /// Use every this many planner samples for the bounds.
    #[arg(long, default_value_t = 20)]
    every: usize,
}

/// Runs `ambidex check-gains`.
pub fn run(args: &CheckGainsArgs) -> Result<ExitCode, CliError> {
    let scenario = args.source.load()?;
    for (name, value) in [
        ("kp", args.kp),
        ("kd", args.kd),
        ("ki", args.ki),
        ("phi", args.phi),
        ("rho", args.rho),
    ] {
        if let Some(x) = value {
            if !(x.is_finite() && x >= 0.0) || (name == "rho" && x == 0.0) {
                return Err(CliError::input(anyhow::anyhow!(
                    "--{name} {x} is invalid: expected a finite number >= 0 (> 0 for --rho)"
                )));
            }
        }
    }
    let mut controller = scenario.controller()?;
    for f in &mut controller.fingers {
        f.kp = args.kp.unwrap_or(f.kp);
        f.kd = args.kd.unwrap_or(f.kd);
        f.integral_gain = args.ki.unwrap_or(f.integral_gain);
    }
    // The bounds are taken over the plan, which needs a determinate grasp (Section III).
    scenario.require_determinate()?;
    let planner = scenario.planner()?;
    let record = plan(
        &scenario.model,
        &scenario.grasp,
        &planner,
        &scenario.initial_state,
        1_000_000,
    )
    .map_err(|e| CliError::check(anyhow::anyhow!("{}: planner: {e}", scenario.name)))?;

    // Φ: the largest |(Δẋ̄, Δx̄)| of the closed-loop run with these gains, unless given.
    let (phi, phi_source) = match args.phi {
        Some(p) => (
            vec![p; controller.fingers.len()],
            "given (--phi)".to_string(),
        ),
        None => closed_loop_phi(&scenario, &controller)?,
    };
    let options = GainConditionOptions {
        phi,
        rho: args.rho,
        sample_every: args.every,
    };
    let report = evaluate_gain_conditions(
        &scenario.model,
        &scenario.grasp,
        &controller,
        &scenario.initial_state,
        &scenario.pad_references,
        &record.q_tilde,
        planner.period,
        &options,
    )?;
    if args.json {
        let doc = to_json(&scenario, &report, &phi_source);
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(CliError::input)?
        );
    } else {
        println!("{}", describe(&scenario, &report, &phi_source));
    }
    let ok = report.conditions_hold() && report.sampled.spectral_radius < 1.0;
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Φ per finger from a closed-loop run with `controller`; if the run fails, Φ = 0 (the limit
/// of a vanishing domain) and the reason.
fn closed_loop_phi(
    scenario: &Scenario,
    controller: &ambidex::control::Controller,
) -> Result<(Vec<f64>, String), CliError> {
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
                    "the closed-loop run's largest |(dx', dx)| (that run lost {} contacts and saturated in {} control steps)",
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

fn yes(b: bool) -> &'static str {
    if b {
        "holds"
    } else {
        "FAILS"
    }
}

/// The report as text.
fn describe(s: &Scenario, r: &GainConditionReport, phi_source: &str) -> String {
    let mut out = format!(
        "Theorem 1's sufficient conditions for scenario '{}' (coordinates x = (position, L angle); Phi: {phi_source})\n",
        s.file.name
    );
    for f in &r.fingers {
        let b = &f.bounds;
        let c = &f.check;
        out += &format!(
            "  {}: K_P = {:.4e}, K_D = {:.4e}, k_F = {}, k_I = {}, k = {}\n    bounds over {} planned samples: lambda_m = {:.4e} kg (t = {:.3} s), lambda_M = {:.4e} kg (t = {:.3} s), k_c = {:.4e} kg/m, k_n = {:.4e} 1/m, Phi = {:.4e}\n",
            b.finger, f.gains.kp, f.gains.kd, f.gains.kf, f.gains.ki, f.gains.k,
            b.samples, b.lambda_min.0, b.lambda_min.1, b.lambda_max.0, b.lambda_max.1, b.k_c, b.k_n, f.phi
        );
        out += &format!(
            "    best rho = {:.4e}: (56) {} ({:.4e} > {:.4e}, margin {:.1}%), (65) {} ({:.4e} >= {:.4e}, margin {:.1}%)\n",
            c.best.rho,
            yes(c.best.c56.holds()),
            c.best.c56.lhs,
            c.best.c56.rhs,
            100.0 * c.best.c56.margin(),
            yes(c.best.c65.holds()),
            c.best.c65.lhs,
            c.best.c65.rhs,
            100.0 * c.best.c65.margin(),
        );
        out += &match c.rho_interval {
            Some((lo, hi)) => format!("    both hold for rho in [{lo:.3e}, {hi:.3e}]"),
            None => "    no rho satisfies both".to_string(),
        };
        out += &match c.required_kd {
            Some(kd) => {
                format!("; the smallest K_D satisfying them (other gains fixed): {kd:.4e} N s/m\n")
            }
            None => "; no K_D satisfies them with these K_P, k_I\n".to_string(),
        };
    }
    let sd = &r.sampled;
    out += &format!(
        "  sampled data (torques held over T = {} s, rigid robot, no contact): worst spectral radius {:.4} at planner sample {} ({}; slowest decay rate {:.1} 1/s)\n",
        sd.period,
        sd.spectral_radius,
        sd.at,
        if sd.spectral_radius < 1.0 { "stable" } else { "UNSTABLE" },
        sd.decay_rate
    );
    out += &format!(
        "  verdict: (56) and (65) {} for every finger; the sampled loop is {}. (Sufficient conditions: a failure proves nothing.)",
        if r.conditions_hold() { "hold" } else { "do NOT hold" },
        if sd.spectral_radius < 1.0 { "stable" } else { "unstable" }
    );
    out
}

/// The report as JSON.
fn to_json(s: &Scenario, r: &GainConditionReport, phi_source: &str) -> serde_json::Value {
    json!({
        "scenario": s.file.name,
        "phi_source": phi_source,
        "conditions_hold": r.conditions_hold(),
        "fingers": r.fingers.iter().map(|f| {
            let c = &f.check;
            json!({
                "finger": f.bounds.finger,
                "gains": {"kp": f.gains.kp, "kd": f.gains.kd, "kf": f.gains.kf, "ki": f.gains.ki, "k": f.gains.k},
                "bounds": {
                    "lambda_min": f.bounds.lambda_min.0, "lambda_min_t": f.bounds.lambda_min.1,
                    "lambda_max": f.bounds.lambda_max.0, "lambda_max_t": f.bounds.lambda_max.1,
                    "k_c": f.bounds.k_c, "k_n": f.bounds.k_n, "phi": f.phi, "samples": f.bounds.samples,
                },
                "rho": c.best.rho,
                "condition_56": {"holds": c.best.c56.holds(), "lhs": c.best.c56.lhs, "rhs": c.best.c56.rhs, "margin": c.best.c56.margin()},
                "condition_65": {"holds": c.best.c65.holds(), "lhs": c.best.c65.lhs, "rhs": c.best.c65.rhs, "margin": c.best.c65.margin()},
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
