//! `ambidex check-gains`: the sufficient conditions (56) and (65) of Theorem 1 for each finger
//! of a scenario's controller, with the bounds they need estimated along the planned trajectory
//! and Φ from a closed-loop run; plus the sampled-data check of the controller held over its
//! control period.

use std::process::ExitCode;

use ambidex::control::GainConditionReport;
use ambidex::scenario::Scenario;
use ambidex::sim::gain_check::{
    check_gains, GainCheckError, GainCheckOptions, DEFAULT_SAMPLE_EVERY,
};
use clap::Args;

use super::scenario_source::ScenarioSource;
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
ambidex check-gains --set controller.kd=100   # one field of the scenario\n  \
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
    #[arg(long, default_value_t = DEFAULT_SAMPLE_EVERY)]
    every: usize,
}

/// Runs `ambidex check-gains`.
pub fn run(args: &CheckGainsArgs) -> Result<ExitCode, CliError> {
    let scenario = args.source.load()?;
    // The gains; `check_gains` checks --phi and --rho itself.
    for (name, value) in [("kp", args.kp), ("kd", args.kd), ("ki", args.ki)] {
        if let Some(x) = value.filter(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(CliError::input(anyhow::anyhow!(
                "--{name} {x} is invalid: expected a finite number >= 0"
            )));
        }
    }
    let mut controller = scenario.controller()?;
    for f in &mut controller.fingers {
        f.kp = args.kp.unwrap_or(f.kp);
        f.kd = args.kd.unwrap_or(f.kd);
        f.integral_gain = args.ki.unwrap_or(f.integral_gain);
    }
    let options = GainCheckOptions {
        phi: args.phi,
        rho: args.rho,
        sample_every: args.every,
    };
    // A plan that fails is a failed check; everything else is the input's.
    let checked = check_gains(&scenario, &controller, &options).map_err(|e| match e {
        GainCheckError::Planner { .. } => CliError::check(e),
        e => CliError::from(e),
    })?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&checked.to_json()).map_err(CliError::input)?
        );
    } else {
        println!(
            "{}",
            describe(&scenario, &checked.report, &checked.phi_source)
        );
    }
    Ok(if checked.holds() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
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
