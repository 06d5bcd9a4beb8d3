//! One file per command; `run` dispatches.

mod classify;
mod fk;

use std::process::ExitCode;

use clap::Subcommand;

use crate::cli_error::CliError;

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Forward kinematics and frame Jacobians of a URDF at a configuration, as JSON.
    Fk(fk::FkArgs),
    /// The kinematic classification of a scenario's initial grasp (Section II-C).
    Classify(classify::ClassifyArgs),
}

/// Runs a command (`None`: the default job).
pub fn run(command: Option<Command>) -> Result<ExitCode, CliError> {
    match command {
        Some(Command::Fk(args)) => fk::run(&args),
        Some(Command::Classify(args)) => classify::run(&args),
        None => default_job(),
    }
}

/// `ambidex` with no command: the paper's case study. At this stage: its grasp analysis.
fn default_job() -> Result<ExitCode, CliError> {
    let s = classify::load_scenario(None)?;
    let class = classify::initial_class(&s)?;
    println!("{}", classify::describe(&s, &class));
    Ok(ExitCode::SUCCESS)
}
