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
        self.load_for(None)
    }

    /// [`Self::load`] for a run with `duration` (`--duration`), which must not conflict with a
    /// `--set` of `planner.duration`.
    pub fn load_for(&self, duration: Option<f64>) -> Result<Scenario, CliError> {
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

/// A field path as its steps, canonical: `contacts[02]` as `contacts[2]`.
fn steps(path: &str) -> Vec<String> {
    path.split('.')
        .map(|s| {
            let s = s.trim();
            match s.split_once('[').and_then(|(key, rest)| {
                let k: usize = rest.strip_suffix(']')?.trim().parse().ok()?;
                Some(format!("{}[{k}]", key.trim()))
            }) {
                Some(canonical) => canonical,
                None => s.to_string(),
            }
        })
        .collect()
}

/// Whether one path names the other field or a table holding it.
fn overlap(a: &[String], b: &[String]) -> bool {
    let n = a.len().min(b.len());
    a[..n] == b[..n]
}

/// Refuses two `--set`s of one field (or of a field and a table holding it): the later would
/// silently replace the earlier. `sets` are the fields' paths and the options as written;
/// `fix` says how to give the values once.
pub fn require_distinct_fields(
    file: &str,
    sets: &[(&str, &str)],
    fix: &dyn Fn(&str) -> String,
) -> Result<(), CliError> {
    let paths: Vec<Vec<String>> = sets.iter().map(|(p, _)| steps(p)).collect();
    for j in 1..sets.len() {
        for i in 0..j {
            if !overlap(&paths[i], &paths[j]) {
                continue;
            }
            let (first, second) = (sets[i].1, sets[j].1);
            let message = if paths[i] == paths[j] {
                format!(
                    "{file}: field {} is given twice (--set {first} and --set {second}): the \
                     second would silently replace the first; {}",
                    sets[i].0,
                    fix(sets[i].0)
                )
            } else {
                let (table, field) = if paths[i].len() < paths[j].len() {
                    (sets[i].0, sets[j].0)
                } else {
                    (sets[j].0, sets[i].0)
                };
                format!(
                    "{file}: --set {first} and --set {second} both set {field} ({table} is the \
                     table holding it): one would silently replace the other; set the field \
                     once, inside the table or on its own"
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
    let field = steps("planner.duration");
    match sets.iter().find(|(path, _)| overlap(&steps(path), &field)) {
        None => Ok(()),
        Some((_, text)) => Err(CliError::input(anyhow::anyhow!(
            "{file}: --duration {d} conflicts with --set {text}: both give the task duration \
             (planner.duration), and --duration would silently replace the --set value; give \
             the duration one way only"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_overlap_when_one_names_the_other_or_a_table_holding_it() {
        let path = |p: &str| steps(p);
        assert!(overlap(&path("controller.kp"), &path(" controller.kp")));
        assert!(overlap(
            &path("contacts[02].pad.stiffness"),
            &path("contacts[2].pad")
        ));
        assert!(!overlap(&path("controller.kp"), &path("controller.kd")));
        assert!(!overlap(&path("contacts[1].pad"), &path("contacts[2].pad")));
        assert!(overlap(&path("planner"), &path("planner.duration")));
    }
}
