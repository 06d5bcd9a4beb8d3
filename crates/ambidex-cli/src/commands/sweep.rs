//! `ambidex sweep`: a scenario run over a grid of field values (each `--set` one axis of the
//! grid), the runs spread over the cores, one table row per run.

use std::path::PathBuf;
use std::process::ExitCode;

use ambidex::scenario::{FieldOverride, Scenario};
use anyhow::Context;
use clap::Args;
use rayon::prelude::*;
use serde_json::{json, Value};

use super::run::{execute, prepare, write_outcome, How, Prepared, RunOutcome};
use super::say;
use super::scenario_source::{
    load_scenario, require_distinct_fields, require_one_duration, require_plan_reads, scenario_name,
};
use crate::cli_error::CliError;

/// Arguments of `ambidex sweep`.
#[derive(Debug, Args)]
#[command(
    after_help = "Each --set FIELD=V1,V2,... is one axis of the grid (FIELD a dotted TOML \
path, [k] for the k-th table of an array: contacts[2].pad.stiffness; the values TOML, commas \
inside [...] or \"...\" kept). Every combination runs. The table has one row per run: the values, \
the claims met, the unmet ones, and for a closed loop the final object error, the largest |tau| \
and the contact breaks. Exit code 1 if a run fails.\n\nExamples:\n  ambidex sweep --set \
controller.kp=2e4,5e4,1e5 --set controller.kd=10,15\n  ambidex sweep --planner-only --set \
planner.supervisor.transition_rate=10,20,40 --out out/mu"
)]
pub struct SweepArgs {
    /// A scenario file (default: the built-in case study).
    scenario: Option<PathBuf>,
    /// FIELD=V1,V2,...: one axis of the grid.
    #[arg(long = "set", required = true)]
    set: Vec<String>,
    /// Run the planner only (Figs. 5-6), no simulation.
    #[arg(long)]
    planner_only: bool,
    /// Close the planner's loop on the simulated object pose. Not with --planner-only (there is
    /// no simulated object).
    #[arg(long, conflicts_with = "planner_only")]
    object_feedback: bool,
    /// Override the task duration (s).
    #[arg(long)]
    duration: Option<f64>,
    /// Also write every run's files into DIR/run_K/ (as `ambidex run --out`), the table as
    /// DIR/sweep.md and its rows as DIR/sweep.json.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: one per core). The table does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

/// The most points a grid may have (each point's scenario is built and held before the runs).
const MAX_POINTS: usize = 10_000;

/// One axis of the grid: a field and its values.
#[derive(Debug)]
struct Axis {
    path: String,
    values: Vec<String>,
}

/// Runs `ambidex sweep`.
pub fn run(args: &SweepArgs) -> Result<ExitCode, CliError> {
    let name = scenario_name(args.scenario.as_ref());
    let axes = args
        .set
        .iter()
        .map(|s| axis(s, &name))
        .collect::<Result<Vec<_>, _>>()?;
    // Every value asked for runs: one axis per field, and --duration not beside a
    // planner.duration axis.
    let sets: Vec<(&str, &str)> = axes
        .iter()
        .zip(&args.set)
        .map(|(a, text)| (a.path.as_str(), text.as_str()))
        .collect();
    require_distinct_fields(&name, &sets, &|path| {
        format!("give every value of a field in one axis, e.g. --set {path}=V1,V2,...")
    })?;
    require_one_duration(&name, args.duration, &sets)?;
    let size = axes
        .iter()
        .fold(1usize, |n, a| n.saturating_mul(a.values.len()));
    if size > MAX_POINTS {
        return Err(CliError::input(anyhow::anyhow!(
            "{name}: the grid has {size} points, more than {MAX_POINTS}: every point's scenario \
             is built before the runs start; sweep fewer values, or split the grid into \
             several sweeps"
        )));
    }
    let pool = super::worker_pool(args.threads)?;
    let how = How {
        planner_only: args.planner_only,
        object_feedback: args.object_feedback,
        duration: args.duration,
    };
    // Every point's scenario is built and checked before any run starts.
    let points: Vec<Vec<FieldOverride>> = grid(&axes);
    let load = |o: &Vec<FieldOverride>| {
        let s = load_scenario(args.scenario.as_ref(), o)?;
        let p = prepare(&s, &how)?;
        Ok((s, p))
    };
    // The first point, then the fields a plan ignores: after a load, so a field that does not
    // exist is named as such, and before the rest, so a large grid is refused at once.
    // (The grid has a point at least: every axis has a value.)
    let (head, rest) = points.split_first().unzip();
    let first = head.map(load).transpose()?;
    require_plan_reads(&name, args.planner_only, &sets)?;
    let (scenarios, prepared): (Vec<Scenario>, Vec<Prepared>) = first
        .map(Ok)
        .into_iter()
        .chain(rest.unwrap_or_default().iter().map(load))
        .collect::<Result<Vec<_>, CliError>>()?
        .into_iter()
        .unzip();
    if let Some(out) = &args.out {
        std::fs::create_dir_all(out)
            .with_context(|| format!("cannot create the output folder {}", out.display()))
            .map_err(CliError::input)?;
    }
    // Each run is independent and deterministic; `collect` keeps the grid's order.
    let outcomes: Vec<Result<RunOutcome, CliError>> = pool.install(|| {
        scenarios
            .par_iter()
            .zip(prepared)
            .map(|(s, p)| execute(s, p, &how, &mut |_| {}))
            .collect()
    });
    let table = table(&axes, &points, &outcomes);
    say!("{table}")?;
    if let Some(out) = &args.out {
        for (k, (scenario, outcome)) in scenarios.iter().zip(&outcomes).enumerate() {
            if let Ok(run) = outcome {
                write_outcome(scenario, run, &out.join(format!("run_{k}")))?;
            }
        }
        let json = serde_json::to_string_pretty(&rows_json(&points, &outcomes))
            .map_err(CliError::input)?;
        for (file, text) in [("sweep.md", table), ("sweep.json", json)] {
            std::fs::write(out.join(file), text + "\n")
                .with_context(|| format!("cannot write {}", out.join(file).display()))
                .map_err(CliError::input)?;
        }
    }
    Ok(if outcomes.iter().all(Result::is_ok) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Parses `FIELD=V1,V2,...` (commas inside brackets or quotes belong to a value).
fn axis(text: &str, file: &str) -> Result<Axis, CliError> {
    let whole = FieldOverride::parse(text, file)?;
    let values = split_values(&whole.value);
    if values.iter().any(|v| v.is_empty()) {
        return Err(CliError::input(anyhow::anyhow!(
            "--set {text}: an empty value; expected FIELD=V1,V2,... with a TOML value between every two commas"
        )));
    }
    Ok(Axis {
        path: whole.path,
        values,
    })
}

/// The top-level comma-separated items of `text` (commas inside brackets, braces, "basic" or
/// 'literal' strings belong to an item; `\"` does not end a basic string).
fn split_values(text: &str) -> Vec<String> {
    let (mut out, mut current, mut depth) = (Vec::new(), String::new(), 0i32);
    let (mut quote, mut escaped): (Option<char>, bool) = (None, false);
    for c in text.chars() {
        let in_string = quote.is_some();
        match c {
            _ if escaped => escaped = false,
            '\\' if quote == Some('"') => escaped = true,
            '"' | '\'' if quote == Some(c) => quote = None,
            '"' | '\'' if !in_string => quote = Some(c),
            '[' | '{' if !in_string => depth += 1,
            ']' | '}' if !in_string => depth -= 1,
            ',' if !in_string && depth == 0 => {
                out.push(current.trim().to_string());
                current.clear();
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    out.push(current.trim().to_string());
    out
}

/// Every combination of the axes' values, the last axis varying fastest.
fn grid(axes: &[Axis]) -> Vec<Vec<FieldOverride>> {
    axes.iter().fold(vec![Vec::new()], |points, axis| {
        points
            .iter()
            .flat_map(|p| {
                axis.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(FieldOverride {
                        path: axis.path.clone(),
                        value: v.clone(),
                    });
                    q
                })
            })
            .collect()
    })
}

/// The table, Markdown: one row per run.
fn table(
    axes: &[Axis],
    points: &[Vec<FieldOverride>],
    outcomes: &[Result<RunOutcome, CliError>],
) -> String {
    let mut header: Vec<String> = vec!["run".into()];
    header.extend(axes.iter().map(|a| a.path.clone()));
    header.extend(
        [
            "claims met",
            "claims not met",
            "final object error",
            "largest torque",
            "contact breaks",
            "wall",
        ]
        .map(String::from),
    );
    let mut out = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        " --- |".repeat(header.len())
    );
    for (k, (point, outcome)) in points.iter().zip(outcomes).enumerate() {
        let mut row = vec![k.to_string()];
        row.extend(point.iter().map(|o| cell(&o.value)));
        match outcome {
            Ok(run) => row.extend(result_cells(run)),
            Err(e) => {
                row.push("-".into());
                row.push(cell(&format!("run failed: {e}")));
                row.extend(["-", "-", "-", "-"].map(String::from));
            }
        }
        out += &format!("| {} |\n", row.join(" | "));
    }
    out
}

/// The table as JSON, one object per run in grid order: `run`, `set` (field → value as
/// written), and either `error` or the run's `claims` and, for a closed loop, its
/// `closed_loop` summary (the `summary.json` parts).
fn rows_json(points: &[Vec<FieldOverride>], outcomes: &[Result<RunOutcome, CliError>]) -> Value {
    Value::Array(
        points
            .iter()
            .zip(outcomes)
            .enumerate()
            .map(|(k, (point, outcome))| {
                let set: serde_json::Map<String, Value> = point
                    .iter()
                    .map(|o| (o.path.clone(), json!(o.value)))
                    .collect();
                let mut row = json!({ "run": k, "set": set });
                match outcome {
                    Ok(run) => {
                        for key in ["claims", "closed_loop", "wall_time_s"] {
                            if let Some(v) = run.summary.get(key) {
                                row[key] = v.clone();
                            }
                        }
                    }
                    Err(e) => row["error"] = json!(e.to_string()),
                }
                row
            })
            .collect(),
    )
}

/// Text as one Markdown table cell: `|` escaped, line breaks as spaces.
fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// A finished run's cells: claims met, the unmet figures, and for a closed loop the final
/// object error, the largest |τ| and the contact breaks; the wall time.
fn result_cells(run: &RunOutcome) -> Vec<String> {
    let met = run.claims.iter().filter(|c| c.pass).count();
    let unmet: Vec<&str> = run
        .claims
        .iter()
        .filter(|c| !c.pass)
        .map(|c| c.figure)
        .collect();
    let cl = run.summary.get("closed_loop");
    let number = |key: &str| cl.and_then(|c| c[key].as_f64());
    vec![
        format!("{met}/{}", run.claims.len()),
        if unmet.is_empty() {
            "-".into()
        } else {
            unmet.join(", ")
        },
        match (
            number("final_object_error_pos"),
            number("final_object_error_ori"),
        ) {
            (Some(p), Some(o)) => format!("{:.3} mm, {:.3} mrad", 1e3 * p, 1e3 * o),
            _ => "-".into(),
        },
        number("max_abs_tau_overall").map_or("-".into(), |t| format!("{t:.3} N m")),
        cl.and_then(|c| c["contact_breaks"].as_array())
            .map_or("-".into(), |b| b.len().to_string()),
        format!("{:.3} s", run.wall),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_at_top_level_commas_only() {
        assert_eq!(split_values("1,2e4, 3"), ["1", "2e4", "3"]);
        assert_eq!(
            split_values("[0.0, 0.1], [1, 2],\"a,b\""),
            ["[0.0, 0.1]", "[1, 2]", "\"a,b\""]
        );
        assert_eq!(split_values("'a,b', \"c\\\",d\""), ["'a,b'", "\"c\\\",d\""]);
    }

    #[test]
    fn the_grid_is_every_combination_last_axis_fastest() {
        let axes = [
            Axis {
                path: "a".into(),
                values: vec!["1".into(), "2".into()],
            },
            Axis {
                path: "b".into(),
                values: vec!["x".into(), "y".into(), "z".into()],
            },
        ];
        let points: Vec<String> = grid(&axes)
            .iter()
            .map(|p| p.iter().map(|o| o.value.as_str()).collect())
            .collect();
        assert_eq!(points, ["1x", "1y", "1z", "2x", "2y", "2z"]);
    }
}
