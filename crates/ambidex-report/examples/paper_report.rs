//! Writes the figures, the animation and report.html of the paper's case study.
//!
//! ```sh
//! cargo run --release -p ambidex-report --example paper_report -- --out out/report            # planner only
//! cargo run --release -p ambidex-report --example paper_report -- --closed-loop --out out/cl  # Figs. 5-10
//! cargo run --release -p ambidex-report --example paper_report -- --run out/paper --out out/paper/report
//! ```
//!
//! `--run DIR` reads `DIR/timeseries.csv` and `DIR/summary.json` (from `ambidex run`); without
//! it the run is made here. The claims table is computed from the history with simple
//! thresholds (an illustration of the caller's side of [`ambidex_report::ClaimRow`]).

use std::path::PathBuf;
use std::time::Instant;

use ambidex::planner::{plan, StackEvent};
use ambidex::record::TimeSeries;
use ambidex::scenario::{Scenario, PAPER_SCENARIO};
use ambidex::sim::closed_loop::{self, ClosedLoopOptions};
use ambidex_report::{
    read_summary, read_timeseries_csv, write_animation, write_configurations, write_figures,
    write_report, ClaimRow, FigureStyle, ReportInput, SceneGeometry,
};
use serde_json::{json, Value};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|k| args.get(k + 1))
            .map(PathBuf::from)
    };
    let out = value("--out").unwrap_or_else(|| PathBuf::from("out/report"));
    let scenario = Scenario::paper()?;

    let started = Instant::now();
    let (series, events, summary) = if let Some(run) = value("--run") {
        let series = read_timeseries_csv(&run.join("timeseries.csv"))?;
        let (summary, events) = read_summary(&run.join("summary.json"))?;
        (series, events, summary)
    } else if args.iter().any(|a| a == "--closed-loop") {
        let record = closed_loop::run(&scenario, &ClosedLoopOptions::default())?;
        let summary = json!({
            "scenario": scenario.file.name,
            "mode": "closed loop (planner + controller + simulator)",
            "events": events_json(&record.stack_events),
            "final_force_errors_N": record.final_force_errors,
            "final_object_error": {"position_m": record.final_object_error.0, "orientation_rad": record.final_object_error.1},
            "max_abs_tau_Nm": record.max_abs_tau,
            "saturated_steps": record.saturated_steps,
            "contact_breaks": record.contact_breaks.iter().map(|b| json!({"finger": b.finger, "t": b.t})).collect::<Vec<_>>(),
            "steps": record.steps,
            "wall_time_s": record.wall_time.as_secs_f64(),
        });
        // The closed-loop history lacks the planner's task and constraint channels (Fig. 6);
        // its planner runs the same steps as the off-line one, so take them from that run.
        let planner = scenario.planner()?;
        let offline = plan(
            &scenario.model,
            &scenario.grasp,
            &planner,
            &scenario.initial_state,
            1,
        )?;
        (
            merge_columns(&record.series, &offline.series),
            record.stack_events,
            summary,
        )
    } else {
        let planner = scenario.planner()?;
        let record = plan(
            &scenario.model,
            &scenario.grasp,
            &planner,
            &scenario.initial_state,
            1,
        )?;
        let summary = json!({
            "scenario": scenario.file.name,
            "mode": "planner only",
            "events": events_json(&record.events),
            "singular_steps": record.singular_count,
        });
        (record.series, record.events, summary)
    };
    println!(
        "run: {} rows in {:.2} s",
        series.len(),
        started.elapsed().as_secs_f64()
    );
    std::fs::create_dir_all(&out)?;

    let style = FigureStyle::default();
    let t = Instant::now();
    let set = write_figures(&series, &events, &out.join("figures"), &style)?;
    let t_figures = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let geometry = SceneGeometry::from_scenario(&scenario);
    let animation_path = out.join("animation.html");
    let frames = write_animation(&geometry, &series, &animation_path)?;
    let t_animation = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let fig10 = write_configurations(&frames, &out.join("figures"), &style)?;
    let t_fig10 = t.elapsed().as_secs_f64();

    let mut figures = set.figures.clone();
    figures.extend(fig10);
    let input = ReportInput {
        scenario_name: scenario.file.name.clone(),
        settings_toml: PAPER_SCENARIO.to_string(),
        summary_json: summary,
        figures,
        skipped: set.skipped.clone(),
        animation: Some(&frames),
        animation_path: Some(animation_path.clone()),
        claims: claims(&series, &events, &style),
    };
    let t = Instant::now();
    write_report(&input, &out.join("report.html"))?;
    let t_report = t.elapsed().as_secs_f64();

    println!(
        "figures: {} panels ({} files) in {t_figures:.2} s; skipped: {}",
        set.figures.len(),
        set.paths().len(),
        set.skipped
            .iter()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "animation: {} frames in {t_animation:.2} s -> {}",
        frames.snapshots.len(),
        animation_path.display()
    );
    println!(
        "fig10: 2 panels in {t_fig10:.2} s; report in {t_report:.2} s -> {}",
        out.join("report.html").display()
    );
    Ok(())
}

/// `a` with the columns of `b` it lacks, row by row where the times agree (NaN elsewhere).
fn merge_columns(a: &TimeSeries, b: &TimeSeries) -> TimeSeries {
    let extra: Vec<String> = b
        .columns()
        .iter()
        .filter(|c| a.index(c).is_none())
        .cloned()
        .collect();
    let mut columns = a.columns().to_vec();
    columns.extend(extra.iter().cloned());
    let (ta, tb) = (a.index("t"), b.index("t"));
    let mut out = TimeSeries::new(columns, a.len());
    for r in 0..a.len() {
        let mut row = a.row(r).to_vec();
        let same_t = match (ta, tb) {
            (Some(ka), Some(kb)) if r < b.len() => (a.row(r)[ka] - b.row(r)[kb]).abs() < 1e-9,
            _ => false,
        };
        for c in &extra {
            let v = b
                .index(c)
                .filter(|_| same_t)
                .map_or(f64::NAN, |k| b.row(r)[k]);
            row.push(v);
        }
        out.push_row(&row);
    }
    out
}

fn events_json(events: &[StackEvent]) -> Vec<Value> {
    events
        .iter()
        .map(|e| json!({"task": e.task, "t": e.t, "kind": if e.removed { "removal" } else { "insertion" }}))
        .collect()
}

/// The case study's claims (shared/CASE-STUDY.md) checked with simple thresholds on whatever
/// columns the history has.
fn claims(s: &TimeSeries, events: &[StackEvent], style: &FigureStyle) -> Vec<ClaimRow> {
    let last = |c: &str| s.last(c);
    let max_abs = |c: &str| {
        s.column(c)
            .map(|v| v.iter().fold(0.0_f64, |m, x| m.max(x.abs())))
    };
    let mut rows = Vec::new();
    let mut row = |claim: &str, paper: &str, measured: String, pass: bool| {
        rows.push(ClaimRow {
            claim: claim.into(),
            paper: paper.into(),
            measured,
            pass,
        });
    };
    let finals: Vec<f64> = (1..=4)
        .filter_map(|i| last(&format!("obj_err_pos_{i}")))
        .collect();
    let finals_ori: Vec<f64> = (1..=4)
        .filter_map(|i| last(&format!("obj_err_ori_{i}")))
        .collect();
    if finals.len() == 4 && finals_ori.len() == 4 {
        let p = finals.iter().fold(0.0_f64, |m, x| m.max(*x));
        let o = finals_ori.iter().fold(0.0_f64, |m, x| m.max(*x));
        row(
            "Fig. 5: the object pose error of every extended finger goes to zero",
            "→ 0 for all 4 fingers",
            format!("final max {p:.2e} m, {o:.2e} rad"),
            p < 1e-6 && o < 1e-6,
        );
    }
    if s.index("stack_3").is_some() {
        let never3 = s
            .column("stack_3")
            .is_some_and(|c| c.iter().all(|v| *v > 0.5));
        let cycle = |h: usize| {
            let r = events.iter().position(|e| e.task == h && e.removed);
            r.is_some_and(|r| events[r..].iter().any(|e| e.task == h && !e.removed))
        };
        let list: Vec<String> = events
            .iter()
            .map(|e| {
                format!(
                    "{}{} @ {:.3} s",
                    if e.removed { "−" } else { "+" },
                    e.task,
                    e.t
                )
            })
            .collect();
        row("Fig. 6(a): tasks 2 and 4 removed and reinserted; task 3 never removed; main task never removed",
            "2, 4 removed then reinserted; 3 kept", list.join(", "), never3 && cycle(2) && cycle(4));
    }
    for (c, fig) in [("cost_joint_limits", "6(b)"), ("cost_collision", "6(c)")] {
        if let (Some(peak), Some(end)) = (max_abs(c), last(c)) {
            row(
                &format!("Fig. {fig}: {c} returns to about zero"),
                "rises, then ≈ 0",
                format!("peak {peak:.3e}, final {end:.3e}"),
                end.abs() <= 1e-3 * peak.max(1e-12) || end.abs() < 1e-9,
            );
        }
    }
    if let Some(e) = last("eps_m") {
        row(
            "Fig. 6(d): the moment residual ε_m converges to zero",
            "→ 0",
            format!("final {e:.2e} m²"),
            e.abs() < 1e-9,
        );
    }
    if let (Some(a), Some(b)) = (last("sigma_s3"), last("sigma_s4")) {
        row(
            "Fig. 6(e): σ_s3 and σ_s4 converge to zero",
            "→ 0",
            format!("final {a:.2e}, {b:.2e} m"),
            a.abs().max(b.abs()) < 1e-6,
        );
    }
    let w: Vec<f64> = (1..=4).filter_map(|i| last(&format!("w_{i}"))).collect();
    if w.len() == 4 {
        let ok = w
            .iter()
            .zip(&style.desired_manipulability)
            .all(|(w, d)| *w >= d - 1e-6);
        let text: Vec<String> = w.iter().map(|v| format!("{v:.3}")).collect();
        row(
            "Fig. 6(f): every w_i ends at or above w_di",
            "1.80, 1.30, 1.80, 1.30",
            text.join(", "),
            ok,
        );
    }
    if let (Some(col), Some(t)) = (s.column("obj_sim_err_pos"), s.column("t")) {
        let end = *col.last().unwrap_or(&f64::NAN);
        let t_end = *t.last().unwrap_or(&0.0);
        let late: Vec<f64> = t
            .iter()
            .zip(&col)
            .filter(|(t, _)| **t >= t_end - 0.5)
            .map(|(_, v)| *v)
            .collect();
        let spread = late.iter().fold(0.0_f64, |m, v| m.max((v - end).abs()));
        row(
            "Fig. 7: the simulated object error settles to a small constant offset",
            "constant offset, ≠ 0",
            format!("final {end:.2e} m, spread over the last 0.5 s {spread:.1e} m"),
            end < 5e-3 && spread < 0.1 * end.max(1e-9),
        );
    }
    let fe: Vec<f64> = (1..=4)
        .filter_map(|i| last(&format!("force_err_{i}")))
        .collect();
    if fe.len() == 4 {
        let m = fe.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        row(
            "Fig. 8: every normal-force error converges to zero",
            "→ 0",
            format!("final max |error| {m:.3e} N"),
            m < 0.05,
        );
    }
    let taus: Vec<f64> = (1..=14)
        .filter_map(|j| max_abs(&format!("tau_{j}")))
        .collect();
    if taus.len() == 14 {
        let m = taus.iter().fold(0.0_f64, |a, b| a.max(*b));
        row(
            "Fig. 9: joint torques of a size common servos deliver",
            "servo-sized (AX-12: 1.5 N m)",
            format!("max |τ| {m:.3} N m"),
            m <= 1.5,
        );
    }
    let q: Vec<f64> = (1..=14)
        .filter_map(|j| max_abs(&format!("q_{j}")))
        .collect();
    if let (14, Some(d)) = (q.len(), s.column("min_finger_distance")) {
        let qm = q.iter().fold(0.0_f64, |a, b| a.max(*b));
        let dm = d.iter().fold(f64::INFINITY, |a, b| a.min(*b));
        row(
            "No constraint violated during the task",
            "|q| < 1.74 rad, tips apart",
            format!("max |q| {qm:.3} rad, min tip distance {:.1} mm", dm * 1e3),
            qm < 1.74 && dm > 0.02,
        );
    }
    rows
}
