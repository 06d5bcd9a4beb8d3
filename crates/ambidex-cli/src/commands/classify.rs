//! `ambidex classify`: the kinematic classification (Section II-C) of a scenario's initial
//! grasp.

use std::process::ExitCode;

use ambidex::grasp::GraspClass;
use ambidex::scenario::Scenario;
use clap::Args;
use serde_json::json;

use super::say;
use super::scenario_source::ScenarioSource;
use crate::cli_error::CliError;

/// Arguments of `ambidex classify`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
ambidex classify                       # the built-in case study\n  \
ambidex classify scenarios/paper.toml --json\n  \
ambidex classify --set 'contacts[0].free=[\"u\", \"theta2\"]'")]
pub struct ClassifyArgs {
    #[command(flatten)]
    source: ScenarioSource,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The classification as text.
pub fn describe(s: &Scenario, class: &GraspClass) -> String {
    let mut out = format!(
        "grasp of scenario '{}' ({} fingers, {} joints, {} free contact variables, {:?} motion space)\n",
        s.file.name,
        s.grasp.fingers.len(),
        s.model.nq(),
        s.grasp.n_free(),
        s.grasp.motion_space
    );
    for f in &class.fingers {
        out += &format!(
            "  {:<10} [J_F J_eta]: {} columns, rank {}, null space {} ({}); rank J_eta = {}\n",
            f.finger,
            f.columns,
            f.rank,
            f.null_space_dim,
            if f.null_space_dim > 0 {
                "redundant"
            } else {
                "not redundant"
            },
            f.j_eta_rank
        );
    }
    out += &format!(
        "  redundant: {}\n  indeterminate: {}",
        if class.redundant { "yes" } else { "no" },
        if class.indeterminate() {
            format!(
                "YES, {} object motion(s) possible with every active joint locked: {:?}",
                class.indeterminate_dim,
                class
                    .indeterminate_motions
                    .column_iter()
                    .map(|c| c.iter().copied().collect::<Vec<f64>>())
                    .collect::<Vec<_>>()
            )
        } else {
            "no (the planner's precondition holds)".to_string()
        }
    );
    out
}

/// Runs `ambidex classify`.
pub fn run(args: &ClassifyArgs) -> Result<ExitCode, CliError> {
    let s = args.source.load()?;
    let class = s.initial_class()?;
    if args.json {
        let mut doc = serde_json::to_value(&class).map_err(CliError::input)?;
        doc["scenario"] = json!(s.file.name);
        say!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(CliError::input)?
        )?;
    } else {
        say!("{}", describe(&s, &class))?;
    }
    Ok(ExitCode::SUCCESS)
}
