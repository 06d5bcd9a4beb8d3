//! `ambidex scenario validate|show|export`: inspect a scenario file.

use std::path::PathBuf;
use std::process::ExitCode;

use ambidex::model::model_to_urdf;
use anyhow::Context;
use clap::{Args, Subcommand};

use super::classify::load_scenario;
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
    },
    /// Prints the resolved scenario (TOML, defaults filled in).
    #[command(
        after_help = "Example:\n  ambidex scenario show            # the built-in case study"
    )]
    Show {
        /// A scenario file (default: the built-in case study).
        file: Option<PathBuf>,
    },
    /// Writes the scenario's robot as URDF, so other tools (Pinocchio, MuJoCo) load the same
    /// model; q keeps the same order.
    #[command(after_help = "Example:\n  ambidex scenario export --urdf paper.urdf")]
    Export {
        /// A scenario file (default: the built-in case study).
        file: Option<PathBuf>,
        /// Where to write the URDF.
        #[arg(long)]
        urdf: PathBuf,
    },
}

/// Runs `ambidex scenario ...`.
pub fn run(args: &ScenarioArgs) -> Result<ExitCode, CliError> {
    match &args.command {
        ScenarioCommand::Validate { file } => {
            let s = load_scenario(Some(file), &[])?;
            s.validate()?;
            println!(
                "{}: ok ({} joints, {} fingers, {} free contact variables)",
                file.display(),
                s.model.nq(),
                s.grasp.fingers.len(),
                s.grasp.n_free()
            );
        }
        ScenarioCommand::Show { file } => {
            let s = load_scenario(file.as_ref(), &[])?;
            let text = toml::to_string(&s.file).map_err(CliError::input)?;
            print!("{text}");
        }
        ScenarioCommand::Export { file, urdf } => {
            let s = load_scenario(file.as_ref(), &[])?;
            std::fs::write(urdf, model_to_urdf(&s.model))
                .with_context(|| format!("cannot write {}", urdf.display()))
                .map_err(CliError::input)?;
            println!("{}: {} joints written", urdf.display(), s.model.nq());
        }
    }
    Ok(ExitCode::SUCCESS)
}
