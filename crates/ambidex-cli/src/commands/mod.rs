//! One file per command; `run` dispatches.

mod fk;

use std::process::ExitCode;

use clap::Subcommand;

use crate::cli_error::CliError;

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Forward kinematics and frame Jacobians of a URDF at a configuration, as JSON.
    Fk(fk::FkArgs),
}

/// Runs a command (`None`: the default job).
pub fn run(command: Option<Command>) -> Result<ExitCode, CliError> {
    match command {
        Some(Command::Fk(args)) => fk::run(&args),
        None => Err(CliError::input(anyhow::anyhow!(
            "no command given; see `ambidex --help`"
        ))),
    }
}
