//! `ambidex robustness`: the case study under faults (sensor noise and bias, model mismatch),
//! run as a seeded batch on every core, as a table.

use std::process::ExitCode;

use ambidex::sim::robustness::{run_fault, standard_faults, FaultOutcome};
use clap::Args;
use rayon::prelude::*;

use super::run::{prepare, How};
use super::say;
use super::scenario_source::ScenarioSource;
use crate::cli_error::CliError;

/// Arguments of `ambidex robustness`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
ambidex robustness            # the built-in case study, every fault\n  \
ambidex robustness --seed 7 --threads 2\n  \
ambidex robustness --set controller.integral_gain=50")]
pub struct RobustnessArgs {
    #[command(flatten)]
    source: ScenarioSource,
    /// Seed of the random faults (the same seed gives the same table).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: one per core). The table does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

/// Runs `ambidex robustness`.
pub fn run(args: &RobustnessArgs) -> Result<ExitCode, CliError> {
    let pool = super::worker_pool(args.threads)?;
    let scenario = args.source.load()?;
    // Refuse what no fault can make runnable before starting the batch.
    prepare(&scenario, &How::default())?;
    // Each run is independent and deterministic, and `collect` keeps the faults' order: the
    // table does not depend on the number of threads.
    let outcomes: Vec<FaultOutcome> = pool.install(|| {
        standard_faults()
            .into_par_iter()
            .map(|fault| run_fault(&scenario, fault, args.seed))
            .collect()
    });
    say!("{}", table(&outcomes))?;
    Ok(ExitCode::SUCCESS)
}

/// The table, Markdown.
fn table(outcomes: &[FaultOutcome]) -> String {
    let mut out = String::from(
        "| fault | size | contacts held | final force errors (% of f_d) | final object error | worst torque | survived |\n| --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for o in outcomes {
        let survived = o.failure.is_none()
            && o.contacts_held
            && o.final_force_errors.iter().all(|e| *e < 0.05);
        let forces = o
            .final_force_errors
            .iter()
            .map(|e| format!("{:.1}", 100.0 * e))
            .collect::<Vec<_>>()
            .join(", ");
        out += &format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            o.fault.name(),
            o.fault.size(),
            if o.contacts_held { "yes" } else { "no" },
            if forces.is_empty() {
                "-".into()
            } else {
                forces
            },
            if o.failure.is_some() {
                o.failure.clone().unwrap_or_default()
            } else {
                format!(
                    "{:.2} mm, {:.2} mrad",
                    1e3 * o.final_object_error.0,
                    1e3 * o.final_object_error.1
                )
            },
            if o.worst_torque.is_finite() {
                format!("{:.3} N m", o.worst_torque)
            } else {
                "-".into()
            },
            if survived { "yes" } else { "no" },
        );
    }
    out
}
