//! The scenario a command works on: a file, or the built-in case study, with fields set first
//! (`--set FIELD=VALUE`).

use std::path::PathBuf;

use ambidex::input::number;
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
        self.load_for(None, false)
    }

    /// [`Self::load`] for a run with `duration` (`--duration`), which must not conflict with a
    /// `--set` of `planner.duration`; a `planner_only` run refuses a `--set` of a field no plan
    /// reads.
    pub fn load_for(
        &self,
        duration: Option<f64>,
        planner_only: bool,
    ) -> Result<Scenario, CliError> {
        let name = scenario_name(self.scenario.as_ref());
        let overrides = self
            .set
            .iter()
            .map(|text| FieldOverride::parse(text, &name).map_err(CliError::from))
            .collect::<Result<Vec<_>, _>>()?;
        let sets: Vec<(&str, &str)> = overrides
            .iter()
            .zip(&self.set)
            .map(|(o, text)| (o.path.as_str(), text.as_str()))
            .collect();
        require_distinct_fields(&name, &sets, &|_| "give it once".into())?;
        require_one_duration(&name, duration, &sets)?;
        // Loaded first: a field that does not exist is named as such.
        let scenario = load_scenario(self.scenario.as_ref(), &overrides)?;
        require_plan_reads(&name, planner_only, &sets)?;
        Ok(scenario)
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

/// A `--set` path as an override (for comparing fields; the value does not matter).
pub fn field(path: &str) -> FieldOverride {
    FieldOverride {
        path: path.to_string(),
        value: String::new(),
    }
}

/// Refuses two `--set`s of one field (or of a field and a table holding it): the later would
/// silently replace the earlier. `sets` are the fields' paths and the options as written;
/// `fix` says how to give the values once.
pub fn require_distinct_fields(
    file: &str,
    sets: &[(&str, &str)],
    fix: &dyn Fn(&str) -> String,
) -> Result<(), CliError> {
    let fields: Vec<FieldOverride> = sets.iter().map(|(p, _)| field(p)).collect();
    for j in 1..sets.len() {
        for i in 0..j {
            if !fields[i].overlaps(&fields[j]) {
                continue;
            }
            let (first, second) = (sets[i].1, sets[j].1);
            let message = if fields[i].canonical_path() == fields[j].canonical_path() {
                format!(
                    "{file}: field {} is given twice (--set {first} and --set {second}): the \
                     second would silently replace the first; {}",
                    sets[i].0,
                    fix(sets[i].0)
                )
            } else {
                // The holder is the path of fewer steps (`contacts[1]` holds `contacts[1].xi`).
                let steps =
                    |f: &FieldOverride| f.canonical_path().map(|p| p.matches(['.', '[']).count());
                let (table, field) = if steps(&fields[i]) < steps(&fields[j]) {
                    (sets[i].0, sets[j].0)
                } else {
                    (sets[j].0, sets[i].0)
                };
                format!(
                    "{file}: --set {first} and --set {second} both set {field} ({table} holds \
                     it): one would silently replace the other; set the field once, inside the \
                     table or on its own"
                )
            };
            return Err(CliError::input(anyhow::anyhow!(message)));
        }
    }
    Ok(())
}

/// Refuses `--duration` together with a `--set` of `planner.duration` (or of the `planner`
/// table): `--duration` would silently replace the field's values.
pub fn require_one_duration(
    file: &str,
    duration: Option<f64>,
    sets: &[(&str, &str)],
) -> Result<(), CliError> {
    let Some(d) = duration else {
        return Ok(());
    };
    let duration_field = field("planner.duration");
    match sets
        .iter()
        .find(|(path, _)| field(path).overlaps(&duration_field))
    {
        None => Ok(()),
        Some((_, text)) => Err(CliError::input(anyhow::anyhow!(
            "{file}: --duration {} conflicts with --set {text}: both give the task duration \
             (planner.duration), and --duration would silently replace the --set value; give \
             the duration one way only",
            number(d)
        ))),
    }
}

/// Refuses, for a `planner_only` run, a `--set` of a field no plan reads
/// ([`ambidex::scenario::PLAN_IGNORES`]): every value would give the same plan.
pub fn require_plan_reads(
    file: &str,
    planner_only: bool,
    sets: &[(&str, &str)],
) -> Result<(), CliError> {
    if !planner_only {
        return Ok(());
    }
    match sets.iter().find(|(path, _)| field(path).plan_ignores()) {
        None => Ok(()),
        Some((path, text)) => Err(CliError::input(anyhow::anyhow!(
            "{file}: --set {text} does not change a --planner-only run: the plan is kinematic \
             and never reads {path} (nor the controller, the simulation, gravity, masses, \
             inertias, pad damping or friction); drop --planner-only to run the closed loop, \
             or drop the --set"
        ))),
    }
}
