//! The scenario a command works on: a file, or the built-in case study, with fields set first
//! (`--set FIELD=VALUE`).

use std::path::PathBuf;

use ambidex::scenario::{FieldOverride, Scenario, PAPER_SCENARIO_NAME};
use clap::Args;

use crate::cli_error::CliError;

/// The scenario a command works on: a file (or the built-in case study) and the fields to set
/// first.
#[derive(Debug, Args, Default)]
pub struct ScenarioSource {
    /// A scenario file (default: the built-in case study).
    pub scenario: Option<PathBuf>,
    /// Set a field of the scenario first: a dotted TOML path (`[k]` for the k-th table of an
    /// array, as `ambidex sweep --set`) and one TOML value; repeatable.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
}

impl ScenarioSource {
    /// The scenario, with its `--set` fields overridden; a bad field or value is an error
    /// naming it.
    pub fn load(&self) -> Result<Scenario, CliError> {
        let name = scenario_name(self.scenario.as_ref());
        let overrides = self
            .set
            .iter()
            .map(|text| FieldOverride::parse(text, &name).map_err(CliError::from))
            .collect::<Result<Vec<_>, _>>()?;
        load_scenario(self.scenario.as_ref(), &overrides)
    }
}

/// The name messages give the scenario of `path` (the built-in case study without one).
pub fn scenario_name(path: Option<&PathBuf>) -> String {
    path.map_or(PAPER_SCENARIO_NAME.into(), |p| p.display().to_string())
}

/// Loads a scenario file, or the built-in case study, with fields overridden first.
pub fn load_scenario(
    path: Option<&PathBuf>,
    overrides: &[FieldOverride],
) -> Result<Scenario, CliError> {
    Ok(match path {
        Some(p) => Scenario::from_path_with(p, overrides)?,
        None => Scenario::paper_with(overrides)?,
    })
}
