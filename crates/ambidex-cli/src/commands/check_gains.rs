//! `ambidex check-gains`: the sufficient conditions (56) and (65) of Theorem 1 for each finger
//! of a scenario's controller, with the bounds they need estimated along the planned trajectory
//! and Φ from a closed-loop run; plus the sampled-data check of the controller held over its
//! control period.

use std::process::ExitCode;

use ambidex::control::GainConditionReport;
use ambidex::scenario::{FieldOverride, Scenario};
use ambidex::sim::gain_check::{
    check_gains, GainCheckError, GainCheckOptions, DEFAULT_SAMPLE_EVERY,
};
use clap::Args;

use ambidex::input::number;

use super::say;
use super::scenario_source::{self, ScenarioSource};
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
    // The options first, each by the rule of the scenario field it stands for
    // (`check_gains` checks --phi and --rho itself).
    for (name, value, field, unit, least) in [
        ("kp", args.kp, "controller.kp", "N/m", Least::Positive),
        ("kd", args.kd, "controller.kd", "N s/m", Least::Positive),
        (
            "ki",
            args.ki,
            "controller.integral_gain",
            "1/s",
            Least::Zero,
        ),
    ] {
        if let Some(x) = value.filter(|x| !least.admits(*x)) {
            let x = number(x);
            return Err(CliError::input(anyhow::anyhow!(
                "--{name} {x} is invalid: expected a finite number {} ({unit}), as {field} in a scenario",
                least.bound()
            )));
        }
        // --kp beside --set controller.kp: one would silently replace the other.
        let gain = scenario_source::field(field);
        let set = args
            .source
            .set
            .iter()
            .find(|text| FieldOverride::parse(text, "").is_ok_and(|o| o.overlaps(&gain)));
        if let (Some(x), Some(text)) = (value, set) {
            let x = number(x);
            return Err(CliError::input(anyhow::anyhow!(
                "--{name} {x} conflicts with --set {text}: both give {field}, and --{name} would \
                 silently replace the --set value; give the gain one way only"
            )));
        }
    }
    if args.every == 0 {
        return Err(CliError::input(anyhow::anyhow!(
            "--every 0 is invalid: expected at least 1 (use every N-th planner sample for the bounds)"
        )));
    }
    let scenario = args.source.load()?;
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
    let json = report_json(&scenario.name, &checked.to_json(), &checked.report)?;
    if args.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&json).map_err(CliError::input)?
        )?;
    } else {
        say!(
            "{}",
            describe(&scenario, &checked.report, &checked.phi_source)
        )?;
    }
    Ok(if checked.holds() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The least value a gain may take: > 0 or >= 0 (and finite).
#[derive(Clone, Copy)]
enum Least {
    Positive,
    Zero,
}

impl Least {
    fn admits(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Self::Positive => x > 0.0,
                Self::Zero => x >= 0.0,
            }
    }

    fn bound(self) -> &'static str {
        match self {
            Self::Positive => "> 0",
            Self::Zero => ">= 0",
        }
    }
}

/// The report's JSON with no number lost to `null`: a right side that is infinite (the
/// condition cannot hold at that ρ), its margin (−∞), an infinite λ_M (J̄ lost rank) and an
/// infinite decay rate are written as the strings "inf" and "-inf"; a NaN anywhere, or an
/// infinity anywhere else, is numerical trouble, an error naming the quantity.
fn report_json(
    file: &str,
    doc: &serde_json::Value,
    r: &GainConditionReport,
) -> Result<serde_json::Value, CliError> {
    let mut doc = doc.clone();
    let mut numbers: Vec<(String, String, f64, bool)> = Vec::new();
    let mut add = |pointer: String, what: String, x: f64, may_be_infinite: bool| {
        numbers.push((pointer, what, x, may_be_infinite));
    };
    for (i, f) in r.fingers.iter().enumerate() {
        let at = |key: &str| format!("/fingers/{i}/{key}");
        let name = &f.bounds.finger;
        let g = &f.gains;
        for (key, x) in [
            ("kp", g.kp),
            ("kd", g.kd),
            ("kf", g.kf),
            ("ki", g.ki),
            ("k", g.k),
        ] {
            add(
                at(&format!("gains/{key}")),
                format!("{name}: gain {key}"),
                x,
                false,
            );
        }
        let b = &f.bounds;
        for (key, x, may) in [
            ("lambda_min", b.lambda_min.0, false),
            ("lambda_max", b.lambda_max.0, true),
            ("k_c", b.k_c, false),
            ("k_n", b.k_n, false),
            ("phi", f.phi, false),
        ] {
            add(
                at(&format!("bounds/{key}")),
                format!("{name}: bound {key}"),
                x,
                may,
            );
        }
        let best = &f.check.best;
        add(at("rho"), format!("{name}: rho"), best.rho, false);
        for (key, c) in [("condition_56", &best.c56), ("condition_65", &best.c65)] {
            let what = format!("{name}: {key} at rho = {:e}", best.rho);
            let cannot_hold = c.rhs == f64::INFINITY;
            add(
                at(&format!("{key}/lhs")),
                format!("{what}, left side"),
                c.lhs,
                false,
            );
            add(
                at(&format!("{key}/rhs")),
                format!("{what}, right side"),
                c.rhs,
                true,
            );
            add(
                at(&format!("{key}/margin")),
                format!("{what}, margin"),
                c.margin(),
                cannot_hold,
            );
        }
        if let Some((lo, hi)) = f.check.rho_interval {
            add(
                at("rho_interval/0"),
                format!("{name}: rho interval"),
                lo,
                false,
            );
            add(
                at("rho_interval/1"),
                format!("{name}: rho interval"),
                hi,
                false,
            );
        }
        if let Some(kd) = f.check.required_kd {
            add(
                at("required_kd"),
                format!("{name}: required K_D"),
                kd,
                false,
            );
        }
    }
    let sd = &r.sampled;
    add(
        "/sampled/spectral_radius".into(),
        "sampled-data spectral radius".into(),
        sd.spectral_radius,
        false,
    );
    add(
        "/sampled/decay_rate".into(),
        "sampled-data decay rate".into(),
        sd.decay_rate,
        true,
    );
    for (pointer, what, x, may_be_infinite) in numbers {
        if x.is_nan() || (x.is_infinite() && !may_be_infinite) {
            return Err(CliError::input(anyhow::anyhow!(
                "{file}: numerical trouble in the gain check: {what} is {x}: the gains, --rho \
                 or --phi are too large or too small for f64 arithmetic; give values of \
                 physical size"
            )));
        }
        if x.is_infinite() {
            if let Some(slot) = doc.pointer_mut(&pointer) {
                *slot = serde_json::json!(if x > 0.0 { "inf" } else { "-inf" });
            }
        }
    }
    Ok(doc)
}

fn yes(b: bool) -> &'static str {
    if b {
        "holds"
    } else {
        "FAILS"
    }
}

/// `x` with `decimals` decimals, or in exponent notation from 10⁶ on (a fixed-point number of
/// that size would print every digit).
fn fixed(x: f64, decimals: usize) -> String {
    if x.is_finite() && x.abs() >= 1e6 {
        format!("{x:.2e}")
    } else {
        format!("{x:.decimals$}")
    }
}

/// A margin as a percentage with one decimal.
fn percent(margin: f64) -> String {
    format!("{}%", fixed(100.0 * margin, 1))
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
            b.finger, f.gains.kp, f.gains.kd, number(f.gains.kf), number(f.gains.ki), number(f.gains.k),
            b.samples, b.lambda_min.0, b.lambda_min.1, b.lambda_max.0, b.lambda_max.1, b.k_c, b.k_n, f.phi
        );
        out += &format!(
            "    best rho = {:.4e}: (56) {} ({:.4e} > {:.4e}, margin {}), (65) {} ({:.4e} >= {:.4e}, margin {})\n",
            c.best.rho,
            yes(c.best.c56.holds()),
            c.best.c56.lhs,
            c.best.c56.rhs,
            percent(c.best.c56.margin()),
            yes(c.best.c65.holds()),
            c.best.c65.lhs,
            c.best.c65.rhs,
            percent(c.best.c65.margin()),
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
        "  sampled data (torques held over T = {} s, rigid robot, no contact): worst spectral radius {} at planner sample {} ({}; slowest decay rate {} 1/s)\n",
        number(sd.period),
        fixed(sd.spectral_radius, 4),
        sd.at,
        if sd.spectral_radius < 1.0 { "stable" } else { "UNSTABLE" },
        fixed(sd.decay_rate, 1)
    );
    out += &format!(
        "  verdict: (56) and (65) {} for every finger; the sampled loop is {}. (Sufficient conditions: a failure proves nothing.)",
        if r.conditions_hold() { "hold" } else { "do NOT hold" },
        if sd.spectral_radius < 1.0 { "stable" } else { "unstable" }
    );
    out
}
