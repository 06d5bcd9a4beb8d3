//! report.html: one offline page with every figure, the claims table, the summary, the
//! settings and the animation.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};

use ambidex::scenario::PAPER_SCENARIO;
use ambidex_report::{
    read_summary, read_timeseries_csv, write_animation, write_configurations, write_figures,
    write_report, ClaimRow, FigureStyle, ReportInput, SceneGeometry,
};
use common::*;

/// Writes a whole report (planner run + synthetic closed-loop columns) into `dir`.
fn build_report(dir: &Path) -> (PathBuf, Vec<String>, Vec<ClaimRow>) {
    let scenario = paper();
    let (series, events) = planner_run(&scenario, 0.2);
    let series = with_closed_loop(&series);
    let style = FigureStyle::default();
    let set = write_figures(&series, &events, &dir.join("figures"), &style).unwrap();
    let anim = dir.join("animation.html");
    let frames = write_animation(&SceneGeometry::from_scenario(&scenario), &series, &anim).unwrap();
    let mut figures = set.figures.clone();
    figures.extend(write_configurations(&frames, &dir.join("figures"), &style).unwrap());
    let names = figures.iter().map(|f| f.name.clone()).collect();
    let claims = vec![
        ClaimRow {
            claim: "Fig. 5: the object pose error goes to zero".into(),
            paper: "→ 0".into(),
            measured: "3.0e-17 m".into(),
            pass: true,
        },
        ClaimRow {
            claim: "Fig. 8: force errors <converge>".into(),
            paper: "→ 0".into(),
            measured: "0.07 N".into(),
            pass: false,
        },
    ];
    let summary = serde_json::json!({
        "scenario": "paper",
        "events": events.iter().map(|e| serde_json::json!({"task": e.task, "t": e.t, "kind": if e.removed {"removal"} else {"insertion"}})).collect::<Vec<_>>(),
        "final": {"obj_err_pos_1": 1.5e-17, "w_1": 1.8},
        "wall_time_s": 0.08,
    });
    let input = ReportInput {
        scenario_name: "paper".into(),
        settings_toml: PAPER_SCENARIO.into(),
        summary_json: summary,
        figures,
        skipped: set.skipped.clone(),
        animation: Some(&frames),
        animation_path: Some(anim),
        claims: claims.clone(),
    };
    let path = dir.join("report.html");
    write_report(&input, &path).unwrap();
    (path, names, claims)
}

#[test]
fn the_report_holds_every_figure_the_claims_and_the_settings() {
    let dir = scratch("report");
    let (path, names, _) = build_report(&dir);
    let html = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        names.len(),
        20,
        "17 panels of Figs. 5-9, C_Σ beside Fig. 6 and 2 of Fig. 10: {names:?}"
    );
    for name in &names {
        assert!(
            html.contains(&format!(
                "<figure id=\"{name}\"><img alt=\"{name}\" src=\"data:image/png;base64,"
            )),
            "{name} not inlined"
        );
    }
    assert_eq!(
        html.matches("src=\"data:image/png;base64,").count(),
        names.len()
    );
    // The claims table: a row per claim, pass and FAIL marked, text escaped.
    assert!(html.contains("<table class=\"claims\">"));
    assert!(html.contains("1 of 2 claims pass."));
    assert!(
        html.contains("<td class=\"pass\">pass</td>")
            && html.contains("<td class=\"fail\">FAIL</td>")
    );
    assert!(html.contains("force errors &lt;converge&gt;"));
    // Summary and settings.
    assert!(
        html.contains("<th>wall_time_s</th>")
            && html.contains("<th>kind</th>")
            && html.contains("removal")
    );
    assert!(html.contains("<details><summary>Scenario file"));
    assert!(html.contains("K_o") || html.contains("object_gain = 450.0"));
    // The animation, inline, with its slider; and a link to the standalone page.
    assert!(html.contains("<div class=\"ambidex-anim\" id=\"report-animation\">"));
    assert!(html.contains("class=\"anim-slider\""));
    assert!(html.contains("href=\"animation.html\""));
    // One self-contained file: nothing loaded from the network or from disk.
    for needle in [
        "src=\"http",
        "href=\"http",
        "<link",
        "<iframe",
        "src=\"file",
        "src=\"figures/",
    ] {
        assert!(!html.contains(needle), "external reference {needle:?}");
    }
}

#[test]
fn a_run_folder_reads_back() {
    let scenario = paper();
    let (series, events) = planner_run(&scenario, 0.1);
    let dir = scratch("run-folder");
    let mut csv = Vec::new();
    series.write_csv(&mut csv).unwrap();
    std::fs::write(dir.join("timeseries.csv"), csv).unwrap();
    let summary = serde_json::json!({"events": events.iter().map(|e| serde_json::json!({"task": e.task, "t": e.t, "kind": if e.removed {"removal"} else {"insertion"}})).collect::<Vec<_>>()});
    std::fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
    let back = read_timeseries_csv(&dir.join("timeseries.csv")).unwrap();
    assert_eq!(back, series);
    let (_, back_events) = read_summary(&dir.join("summary.json")).unwrap();
    assert_eq!(back_events, events);
}
