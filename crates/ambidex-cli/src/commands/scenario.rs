//! `ambidex scenario validate|show|export`: inspect a scenario file.

use std::path::PathBuf;
use std::process::ExitCode;

use ambidex::model::model_to_urdf;
use anyhow::Context;
use clap::{Args, Subcommand};

use super::say;
use super::scenario_source::ScenarioSource;
use crate::cli_error::CliError;

/// Arguments of `ambidex scenario`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  ambidex scenario validate scenarios/paper.toml\n  ambidex scenario show > resolved.toml\n  ambidex scenario export --urdf paper.urdf"
)]
pub struct ScenarioArgs {
    #[command(subcommand)]
    command: ScenarioCommand,
}

#[derive(Debug, Subcommand)]
enum ScenarioCommand {
    /// Checks a scenario: parses it, builds the robot, the grasp, the initial configuration and
    /// the planner, and reports the first problem (exit code 2) or "ok".
    #[command(after_help = "Example:\n  ambidex scenario validate scenarios/paper.toml")]
    Validate {
        /// The scenario file.
        file: PathBuf,
        /// Set a field of the scenario first (as `ambidex run --set`); repeatable.
        #[arg(long = "set", value_name = "FIELD=VALUE")]
        set: Vec<String>,
    },
    /// Prints the resolved scenario (TOML, defaults filled in).
    #[command(after_help = "Examples:\n  \
ambidex scenario show            # the built-in case study\n  \
ambidex scenario show --set controller.kd=30 | grep -A3 '^\\[controller'")]
    Show {
        #[command(flatten)]
        source: ScenarioSource,
    },
    /// Writes the scenario's robot as URDF, so other tools (Pinocchio, MuJoCo) load the same
    /// model; q keeps the same order.
    #[command(after_help = "Example:\n  ambidex scenario export --urdf paper.urdf")]
    Export {
        #[command(flatten)]
        source: ScenarioSource,
        /// Where to write the URDF.
        #[arg(long)]
        urdf: PathBuf,
    },
}

/// Runs `ambidex scenario ...`.
pub fn run(args: &ScenarioArgs) -> Result<ExitCode, CliError> {
    match &args.command {
        ScenarioCommand::Validate { file, set } => {
            let source = ScenarioSource {
                scenario: Some(file.clone()),
                set: set.clone(),
            };
            let s = source.load()?;
            s.validate()?;
            say!(
                "{}: ok ({} joints, {} fingers, {} free contact variables)",
                file.display(),
                s.model.nq(),
                s.grasp.fingers.len(),
                s.grasp.n_free()
            )?;
        }
        ScenarioCommand::Show { source } => {
            let s = source.load()?;
            let text = toml::to_string(&s.file).map_err(CliError::input)?;
            super::write_out(&text, false)?;
        }
        ScenarioCommand::Export { source, urdf } => {
            let s = source.load()?;
            std::fs::write(urdf, model_to_urdf(&s.model))
                .with_context(|| format!("cannot write {}", urdf.display()))
                .map_err(CliError::input)?;
            say!("{}: {} joints written", urdf.display(), s.model.nq())?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
