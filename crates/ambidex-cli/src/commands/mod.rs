//! One file per command; `run` dispatches.

mod check_gains;
mod classify;
mod dynamics;
mod finite;
mod fk;
mod report_files;
mod robustness;
mod run;
mod scenario;
mod scenario_source;
mod simulate;
mod sweep;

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
    /// Theorem 1's gain conditions (56) and (65) per finger, with their bounds and margins.
    CheckGains(check_gains::CheckGainsArgs),
    /// Mass matrix, bias (C(q, v) v + g) and gravity torques of a URDF at a configuration, as JSON.
    Dynamics(dynamics::DynamicsArgs),
    /// Runs a scenario (default: the paper's case study) and writes its results.
    Run(run::RunArgs),
    /// The case study under faults (sensor noise and bias, model mismatch), as a table.
    Robustness(robustness::RobustnessArgs),
    /// Inspects a scenario: validate, show the resolved file, export the robot as URDF.
    Scenario(scenario::ScenarioArgs),
    /// Runs a scenario over a grid of field values (each --set one axis), as a table.
    Sweep(sweep::SweepArgs),
    /// The robot of a URDF alone under constant efforts, integrated by the simulator's RK4, as JSON.
    Simulate(simulate::SimulateArgs),
}

/// The most worker threads a batch takes (`--threads`): far more than any run needs (each run
/// is one thread), and few enough that starting them cannot exhaust the machine.
const MAX_THREADS: usize = 256;

/// The worker threads of a batch (`--threads N`, 1 to [`MAX_THREADS`]; default one per core).
/// Writes `text` to standard output, a newline after it if `newline`, and flushes it; an
/// output that cannot be written is an error ([`CliError::stdout`]), not a panic.
fn write_out(text: impl std::fmt::Display, newline: bool) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let end = if newline { "\n" } else { "" };
    write!(out, "{text}{end}")
        .and_then(|()| out.flush())
        .map_err(CliError::stdout)
}

/// `println!` that returns an error instead of panicking (see [`write_out`]).
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::commands::write_out(format_args!($($arg)*), true)
    };
}
pub(crate) use say;

fn worker_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    if let Some(n) = threads.filter(|n| !(1..=MAX_THREADS).contains(n)) {
        return Err(CliError::input(anyhow::anyhow!(
            "--threads {n} is invalid: expected 1 to {MAX_THREADS} worker threads (default: one per core)"
        )));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::input(anyhow::anyhow!("cannot start the worker threads: {e}")))
}

/// Runs a command (`None`: the default job).
pub fn run(command: Option<Command>) -> Result<ExitCode, CliError> {
    match command {
        Some(Command::Fk(args)) => fk::run(&args),
        Some(Command::Classify(args)) => classify::run(&args),
        Some(Command::CheckGains(args)) => check_gains::run(&args),
        Some(Command::Dynamics(args)) => dynamics::run(&args),
        Some(Command::Run(args)) => run::run(&args),
        Some(Command::Robustness(args)) => robustness::run(&args),
        Some(Command::Scenario(args)) => scenario::run(&args),
        Some(Command::Sweep(args)) => sweep::run(&args),
        Some(Command::Simulate(args)) => simulate::run(&args),
        None => run::run(&run::RunArgs::default()),
    }
}
