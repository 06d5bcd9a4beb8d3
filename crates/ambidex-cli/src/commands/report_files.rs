//! The files a run leaves besides its data: the paper's figures, Fig. 10 (stills and the
//! animation) and `report.html` with the claims table.

use std::path::{Path, PathBuf};

use ambidex::claims::{Claim, ClaimSettings};
use ambidex::planner::StackEvent;
use ambidex::record::TimeSeries;
use ambidex::scenario::Scenario;
use ambidex_report::{
    write_animation, write_configurations, write_figures, write_report, ClaimRow, FigureStyle,
    ReportInput, SceneGeometry,
};
use serde_json::Value;

use crate::cli_error::CliError;

/// What the report files were written as.
pub struct ReportFiles {
    /// Every figure file (PNG and SVG).
    pub figures: Vec<PathBuf>,
    /// The animation page.
    pub animation: PathBuf,
    /// The report page.
    pub report: PathBuf,
}

/// Writes figures, animation and report of a run into `out`.
pub fn write(
    scenario: &Scenario,
    series: &TimeSeries,
    events: &[StackEvent],
    claims: &[Claim],
    summary: &Value,
    out: &Path,
) -> Result<ReportFiles, CliError> {
    // Fig. 6(f)'s dashed references are the scenario's own w_d (none without a manipulability
    // task), not the paper's: a `--set` of the task's `desired` moves them; so are C̄ and C̲.
    let defaults = FigureStyle::default();
    let style = FigureStyle {
        desired_manipulability: ClaimSettings::for_scenario(scenario).desired_manipulability,
        supervisor_thresholds: scenario
            .file
            .planner
            .as_ref()
            .map_or(defaults.supervisor_thresholds, |p| {
                (p.supervisor.remove_threshold, p.supervisor.insert_threshold)
            }),
        ..defaults
    };
    let figures_dir = out.join("figures");
    let set = write_figures(series, events, &figures_dir, &style).map_err(CliError::input)?;
    let geometry = SceneGeometry::from_scenario(scenario);
    let animation = out.join("animation.html");
    let frames = write_animation(&geometry, series, &animation).map_err(CliError::input)?;
    let stills = write_configurations(&frames, &figures_dir, &style).map_err(CliError::input)?;
    let mut figures = set.figures.clone();
    figures.extend(stills.iter().cloned());
    let settings_toml = toml::to_string(&scenario.file).unwrap_or_default();
    let report = out.join("report.html");
    let input = ReportInput {
        scenario_name: scenario.file.name.clone(),
        settings_toml,
        summary_json: summary.clone(),
        figures: figures.clone(),
        skipped: set.skipped.clone(),
        animation: Some(&frames),
        animation_path: Some(animation.clone()),
        claims: claims
            .iter()
            .map(|c| ClaimRow {
                claim: format!("{}: {}", c.figure, c.statement),
                paper: c.figure.to_string(),
                measured: c.measured.clone(),
                pass: c.pass,
            })
            .collect(),
    };
    write_report(&input, &report).map_err(CliError::input)?;
    Ok(ReportFiles {
        figures: figures
            .iter()
            .flat_map(|f| [f.png.clone(), f.svg.clone()])
            .collect(),
        animation,
        report,
    })
}
