//! The `ambidex` command-line tool. `main` only parses arguments and maps the outcome to an
//! exit code: 0 success, 1 a run that finished but failed a check it was asked to make, 2 bad
//! input.

mod cli_error;
mod commands;
mod parse;

use std::process::ExitCode;

use clap::Parser;

use commands::Command;

/// Plans and controls redundant dual-arm/hand manipulation (Caccavale et al. 2013).
#[derive(Debug, Parser)]
#[command(name = "ambidex", version, about, long_about = None)]
struct Args {
    #[command(subcommand)]
    command: Option<Command>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match commands::run(args.command) {
        Ok(code) => code,
        Err(e) => {
            if !e.is_quiet() {
                eprintln!("error: {e:#}");
            }
            ExitCode::from(e.exit_code())
        }
    }
}
