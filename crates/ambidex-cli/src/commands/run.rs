//! `ambidex run`: the main job. Runs a scenario (default: the built-in case study) and writes
//! its time histories and summary.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use ambidex::hazards::HazardLog;
use ambidex::planner::{check_plan_fits, plan, Planner, StackEvent};
use ambidex::record::TimeSeries;
use ambidex::scenario::Scenario;
use anyhow::Context;
use clap::Args;
use serde_json::{json, Map, Value};

use super::report_files;
use super::say;
use super::scenario_source::ScenarioSource;
use crate::cli_error::CliError;
use ambidex::claims::{planner_claims, run_claims, Claim, ClaimSettings};
use ambidex::sim::closed_loop::{
    self, ClosedLoopOptions, ClosedLoopRecord, LoopParts, OBJECT_FEEDBACK_GAIN,
};

/// Arguments of `ambidex run`.
#[derive(Debug, Args, Default)]
#[command(
    after_help = "Examples:\n  ambidex run                                  # the paper's case study into out/paper/\n  ambidex run --planner-only --out out/plan    # the planner alone (Figs. 5-6)\n  ambidex run my_scenario.toml --duration 2\n  ambidex run --set controller.kp=2e4 --set planner.supervisor.transition_rate=40"
)]
pub struct RunArgs {
    #[command(flatten)]
    pub source: ScenarioSource,
    /// Output folder (default: out/NAME, NAME the scenario's name).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run the planner only (Figs. 5-6), no simulation.
    #[arg(long)]
    pub planner_only: bool,
    /// Close the planner's loop on the simulated object pose (beyond the paper: removes the
    /// constant offset of Fig. 7). Not with --planner-only (there is no simulated object).
    #[arg(long, conflicts_with = "planner_only")]
    pub object_feedback: bool,
    /// Override the task duration (s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `ambidex run`.
pub fn run(args: &RunArgs) -> Result<ExitCode, CliError> {
    let scenario = args.source.load_for(args.duration, args.planner_only)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&scenario.file.name));
    let how = How {
        planner_only: args.planner_only,
        object_feedback: args.object_feedback,
        duration: args.duration,
    };
    // Every input checked, and the output folder made, before a long run starts.
    let prepared = prepare(&scenario, &how)?;
    fs::create_dir_all(&out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))
        .map_err(CliError::input)?;
    let duration = prepared.duration();
    let bar = if args.planner_only {
        None
    } else {
        progress_bar(args.quiet, duration)
    };
    let run = execute(&scenario, prepared, &how, &mut |t| {
        if let Some(b) = &bar {
            b.set_position((t * 1000.0).round() as u64);
            b.set_message(format!("t = {t:.3} s of {duration} s"));
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let run = run?;
    let files = write_outcome(&scenario, &run, &out)?;
    let RunOutcome {
        series,
        events,
        claims,
        summary,
        wall,
    } = run;
    if !args.quiet {
        let label = if args.planner_only {
            "planner"
        } else {
            "closed loop (planner online)"
        };
        say!("{}", text_summary(label, &series, &events, wall, &out))?;
        if let Some(cl) = summary.get("closed_loop") {
            say!(
                "closed loop: final object error {} m, {} rad; contact breaks {}; largest |tau| {} N m; wall {} s",
                cl["final_object_error_pos"], cl["final_object_error_ori"], cl["contact_breaks"].as_array().map_or(0, |a| a.len()), cl["max_abs_tau_overall"], cl["wall_time_s"]
            )?;
        }
        say!(
            "  report: {} ({} figure files, animation {})",
            files.report.display(),
            files.figures.len(),
            files.animation.display()
        )?;
        let unmet: Vec<_> = claims.iter().filter(|c| !c.pass).collect();
        if !unmet.is_empty() && scenario.file.name != "paper" {
            say!(
                "  (the Fig. claims are the paper's case study's, CASE-STUDY.md; scenario '{}' is another task)",
                scenario.file.name
            )?;
        }
        if scenario.file.name == "paper" && unmet.iter().any(|c| c.figure == "Fig. 6(c)") {
            say!(
                "  (the built-in start of the case study does not give Fig. 6(c)'s rise; scenarios/paper_collision.toml starts where it does: README, \"Fig. 6(c) from a start outside d_s\")"
            )?;
        }
        for c in unmet {
            say!(
                "  claim not met: {}: {} (measured {})",
                c.figure,
                c.statement,
                c.measured
            )?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// What a run does: the planner alone or the closed loop, with or without object feedback,
/// for the task or `duration` s.
#[derive(Debug, Clone, Copy, Default)]
pub struct How {
    /// The planner alone (Figs. 5-6), no simulation.
    pub planner_only: bool,
    /// Close the planner's loop on the simulated object pose.
    pub object_feedback: bool,
    /// The task duration (s), overriding the scenario's.
    pub duration: Option<f64>,
}

/// What a run needs, built and checked: the planner, and for a closed loop every other part.
pub enum Prepared {
    /// The planner alone.
    Plan(Box<Planner>),
    /// The closed loop's parts.
    ClosedLoop(Box<LoopParts>),
}

impl Prepared {
    /// The task duration the run will cover (s).
    pub fn duration(&self) -> f64 {
        match self {
            Self::Plan(p) => p.duration,
            Self::ClosedLoop(parts) => parts.planner.duration,
        }
    }
}

/// Builds and checks everything a run as `how` says needs, in the order a user fixes them:
/// the planner's precondition (a determinate grasp), the planner (with the duration), and for
/// a closed loop the controller, the simulated world and the timing. Input errors (exit code 2).
pub fn prepare(scenario: &Scenario, how: &How) -> Result<Prepared, CliError> {
    scenario.require_determinate()?;
    let planner = scenario.planner_for(how.duration)?;
    Ok(if how.planner_only {
        check_plan_fits(&scenario.model, &scenario.grasp, &planner, 1)
            .map_err(|e| CliError::input(anyhow::anyhow!("{}: planner: {e}", scenario.name)))?;
        Prepared::Plan(Box::new(planner))
    } else {
        Prepared::ClosedLoop(Box::new(LoopParts {
            planner,
            controller: scenario.controller()?,
            world: scenario.world()?,
            settings: scenario.simulation_settings()?,
        }))
    })
}

/// Runs a scenario as `how` says with the parts [`prepare`] made; `progress` gets the
/// simulated time of a closed loop.
pub fn execute(
    scenario: &Scenario,
    prepared: Prepared,
    how: &How,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutcome, CliError> {
    let settings = ClaimSettings::for_scenario(scenario);
    Ok(match prepared {
        Prepared::Plan(planner) => {
            let started = Instant::now();
            let record = plan(
                &scenario.model,
                &scenario.grasp,
                &planner,
                &scenario.initial_state,
                1,
            )
            .map_err(|e| CliError::check(anyhow::anyhow!("{}: planner: {e}", scenario.name)))?;
            let wall = started.elapsed().as_secs_f64();
            let claims = planner_claims(&record.series, &record.events, &settings);
            RunOutcome::new(
                scenario,
                record.series,
                record.events,
                &record.hazards,
                claims,
                wall,
            )
        }
        Prepared::ClosedLoop(parts) => {
            let options = ClosedLoopOptions {
                object_feedback: how.object_feedback.then_some(OBJECT_FEEDBACK_GAIN),
                ..ClosedLoopOptions::default()
            };
            let cl = closed_loop::run_with_progress(scenario, *parts, &options, progress).map_err(
                |e| CliError::check(anyhow::anyhow!("{}: closed loop: {e}", scenario.name)),
            )?;
            // The online planner's columns and stack changes are the run's (with object feedback,
            // they differ from an off-line plan's).
            let claims = run_claims(&cl, &settings);
            let closed_loop = closed_loop_summary(&cl);
            let mut run = RunOutcome::new(
                scenario,
                cl.series,
                cl.stack_events,
                &cl.hazards,
                claims,
                cl.wall_time.as_secs_f64(),
            );
            run.summary["closed_loop"] = closed_loop;
            run
        }
    })
}

/// Writes a run's files into `out`: timeseries.csv, summary.json, the figures and the report.
pub fn write_outcome(
    scenario: &Scenario,
    run: &RunOutcome,
    out: &Path,
) -> Result<report_files::ReportFiles, CliError> {
    fs::create_dir_all(out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))
        .map_err(CliError::input)?;
    write_csv(&run.series, &out.join("timeseries.csv"))?;
    let text = serde_json::to_string_pretty(&run.summary).map_err(CliError::input)?;
    fs::write(out.join("summary.json"), text + "\n")
        .with_context(|| format!("cannot write {}", out.join("summary.json").display()))
        .map_err(CliError::input)?;
    report_files::write(
        scenario,
        &run.series,
        &run.events,
        &run.claims,
        &run.summary,
        out,
    )
}

/// The closed loop's part of `summary.json`.
fn closed_loop_summary(cl: &ClosedLoopRecord) -> Value {
    json!({
        "contact_breaks": cl.contact_breaks.iter().map(|b| json!({"finger": b.finger, "t": b.t})).collect::<Vec<_>>(),
        "releases": cl.releases.iter().map(|b| json!({"finger": b.finger, "t": b.t})).collect::<Vec<_>>(),
        "max_abs_tau": cl.max_abs_tau,
        "max_abs_tau_overall": cl.max_abs_tau.iter().copied().fold(0.0, f64::max),
        "saturated_steps": cl.saturated_steps,
        "final_force_errors": cl.final_force_errors,
        "final_object_error_pos": cl.final_object_error.0,
        "final_object_error_ori": cl.final_object_error.1,
        "steps": cl.steps,
        "wall_time_s": cl.wall_time.as_secs_f64(),
    })
}

/// A hazard log for `summary.json`: the counts by `[hazards]` setting and the first hazards,
/// each with its setting, time and message.
fn hazards_json(log: &HazardLog) -> Value {
    json!({
        "singular_steps": log.singular_steps,
        "task_rank_losses": log.task_rank_losses,
        "joint_limits": log.joint_limits,
        "contacts_lost": log.contacts_lost,
        "chart_holds": log.chart_holds,
        "first": log.hazards.iter().map(|h| json!({
            "setting": h.setting(),
            "t": h.time(),
            "message": h.to_string(),
        })).collect::<Vec<_>>(),
    })
}

fn write_csv(series: &TimeSeries, path: &Path) -> Result<(), CliError> {
    let file = fs::File::create(path)
        .with_context(|| format!("cannot write {}", path.display()))
        .map_err(CliError::input)?;
    series
        .write_csv(std::io::BufWriter::new(file))
        .with_context(|| format!("cannot write {}", path.display()))
        .map_err(CliError::input)
}

/// What a run leaves for its files and its text summary.
pub struct RunOutcome {
    /// The time histories.
    pub series: TimeSeries,
    /// The stack changes.
    pub events: Vec<StackEvent>,
    /// The case study's claims on the run.
    pub claims: Vec<Claim>,
    /// `summary.json`, claims included.
    pub summary: Value,
    /// The run's wall time (s).
    pub wall: f64,
}

impl RunOutcome {
    /// A run's outcome with its `summary.json` (the closed loop adds its own part).
    fn new(
        scenario: &Scenario,
        series: TimeSeries,
        events: Vec<StackEvent>,
        hazards: &HazardLog,
        claims: Vec<Claim>,
        wall: f64,
    ) -> Self {
        let summary = run_summary(scenario, &series, &events, hazards, &claims, wall);
        Self {
            series,
            events,
            claims,
            summary,
            wall,
        }
    }
}

/// The top level of `summary.json`: the stack events, the hazards (the planner's, and in a
/// closed-loop run the simulator's too), the final values, the wall time.
fn run_summary(
    scenario: &Scenario,
    series: &TimeSeries,
    events: &[StackEvent],
    hazards: &HazardLog,
    claims: &[Claim],
    wall: f64,
) -> Value {
    let mut finals = Map::new();
    for name in series.columns() {
        if let Some(v) = series.last(name) {
            finals.insert(name.clone(), json!(v));
        }
    }
    json!({
        "scenario": scenario.file.name,
        "events": events.iter().map(|e| json!({
            "task": e.task,
            "t": e.t,
            "kind": if e.removed { "removal" } else { "insertion" },
        })).collect::<Vec<_>>(),
        "removals": events.iter().filter(|e| e.removed).map(|e| json!({"task": e.task, "t": e.t})).collect::<Vec<_>>(),
        "insertions": events.iter().filter(|e| !e.removed).map(|e| json!({"task": e.task, "t": e.t})).collect::<Vec<_>>(),
        "singular_steps": hazards.singular_steps,
        "hazards": hazards_json(hazards),
        "final": Value::Object(finals),
        "wall_time_s": wall,
        "claims": claims_json(claims),
    })
}

fn text_summary(
    label: &str,
    s: &TimeSeries,
    events: &[StackEvent],
    wall: f64,
    out: &Path,
) -> String {
    let last = |n: &str| s.last(n).unwrap_or(f64::NAN);
    let peak = |n: &str| {
        s.column(n)
            .map(|c| c.iter().copied().fold(0.0, f64::max))
            .unwrap_or(f64::NAN)
    };
    let events: Vec<String> = events
        .iter()
        .map(|e| {
            format!(
                "task {} {} at {:.3} s",
                e.task,
                if e.removed { "removed" } else { "reinserted" },
                e.t
            )
        })
        .collect();
    format!(
        "{label}: {} samples in {:.3} s wall\n  final object pose error (max over fingers): {:.2e} m, {:.2e} rad\n  stack changes: {}\n  constraint peaks: joint limits {:.3e}, collision {:.3e}\n  files: {}/timeseries.csv, {}/summary.json",
        s.len(),
        wall,
        (1..=4).map(|i| last(&format!("obj_err_pos_{i}"))).fold(0.0, f64::max),
        (1..=4).map(|i| last(&format!("obj_err_ori_{i}"))).fold(0.0, f64::max),
        if events.is_empty() { "none".to_string() } else { events.join(", ") },
        peak("cost_joint_limits"),
        peak("cost_collision"),
        out.display(),
        out.display()
    )
}

/// The claims as JSON rows for `summary.json`.
fn claims_json(claims: &[Claim]) -> Value {
    Value::Array(
        claims
            .iter()
            .map(|c| {
                json!({
                    "figure": c.figure,
                    "claim": c.statement,
                    "measured": c.measured,
                    "pass": c.pass,
                })
            })
            .collect(),
    )
}

/// A progress bar on standard error, in milliseconds of simulated time, with the wall time and
/// an estimate to finish; none with `--quiet` or when standard error is not a terminal.
fn progress_bar(quiet: bool, duration: f64) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new((duration * 1000.0).round() as u64);
    let style = indicatif::ProgressStyle::with_template(
        "simulating {bar:40} {msg}  wall {elapsed_precise}, eta {eta}",
    )
    .ok()?;
    bar.set_style(style);
    Some(bar)
}
