//! Figs. 5-9: every panel is written, is not blank, and draws the run's data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use ambidex_report::{figure_names, write_figures, FigureStyle};
use common::*;

#[test]
fn every_panel_is_written_and_not_blank() {
    let scenario = paper();
    let (series, events) = planner_run(&scenario, 0.3);
    let series = with_closed_loop(&series);
    let dir = scratch("all-panels");
    let set = write_figures(&series, &events, &dir, &FigureStyle::default()).unwrap();
    assert!(set.skipped.is_empty(), "skipped: {:?}", set.skipped);
    let names: Vec<&str> = set.figures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, figure_names());
    for expected in [
        "fig5_position",
        "fig5_orientation",
        "fig6a_stack",
        "fig6b_joint_limits",
        "fig6c_collision",
        "fig6_supervisor",
        "fig6d_eps_m",
        "fig6e_sigma",
        "fig6f_manipulability",
        "fig7_position",
        "fig7_orientation",
        "fig8_force_errors",
        "fig9a_torques",
        "fig9b_torques",
        "fig9c_torques",
        "fig9d_torques",
        "fig9e_torques",
        "fig9f_torques",
    ] {
        assert!(
            names.contains(&expected),
            "{expected} missing from {names:?}"
        );
    }
    assert_eq!(set.paths().len(), 2 * names.len());
    for f in &set.figures {
        let (w, h, _) = decode_png(&f.png);
        assert_eq!((w, h), (1000, 560), "{}", f.name);
        // Axes, grid, text (anti-aliased) and the curves' colours: far more than a few.
        let colors = distinct_colors(&f.png);
        assert!(colors > 20, "{}: only {colors} distinct colours", f.name);
        let svg = std::fs::read_to_string(&f.svg).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("</svg>"),
            "{}",
            f.name
        );
        assert!(
            svg.contains("<polyline") || svg.contains("<path"),
            "{}: no curve in the SVG",
            f.name
        );
        assert!(svg.contains("t (s)"), "{}: no time axis label", f.name);
    }
}

#[test]
fn panels_without_their_columns_are_skipped_and_listed() {
    let scenario = paper();
    let (series, events) = planner_run(&scenario, 0.1);
    let dir = scratch("planner-only");
    let set = write_figures(&series, &events, &dir, &FigureStyle::default()).unwrap();
    let written: Vec<&str> = set.figures.iter().map(|f| f.name.as_str()).collect();
    let skipped: Vec<&str> = set.skipped.iter().map(|s| s.name.as_str()).collect();
    assert!(
        written
            .iter()
            .all(|n| n.starts_with("fig5") || n.starts_with("fig6")),
        "{written:?}"
    );
    // Figs. 5 (2 panels) and 6 (7: (a)-(f) and C_Σ).
    assert_eq!(written.len(), 9);
    assert_eq!(skipped.len(), figure_names().len() - 9);
    let fig8 = set
        .skipped
        .iter()
        .find(|s| s.name == "fig8_force_errors")
        .unwrap();
    assert_eq!(
        fig8.missing,
        ["force_err_1", "force_err_2", "force_err_3", "force_err_4"]
    );
    assert!(!dir.join("fig8_force_errors.png").exists());
}

#[test]
fn a_panel_draws_the_run_data() {
    let scenario = paper();
    let (series, events) = planner_run(&scenario, 0.3);
    let style = FigureStyle::default();
    let dir_data_a = scratch("data-a");
    let a = write_figures(&series, &events, &dir_data_a, &style).unwrap();
    let dir_data_b = scratch("data-b");
    let b = write_figures(&series, &events, &dir_data_b, &style).unwrap();
    let changed = with_column_changed(&series, "obj_err_pos_3", |t, v| {
        v + 1e-7 * (t > 0.2) as u8 as f64
    });
    let dir_data_c = scratch("data-c");
    let c = write_figures(&changed, &events, &dir_data_c, &style).unwrap();
    let bytes = |set: &ambidex_report::FigureSet, name: &str| {
        let f = set.figures.iter().find(|f| f.name == name).unwrap();
        (
            std::fs::read(&f.png).unwrap(),
            std::fs::read(&f.svg).unwrap(),
        )
    };
    // Same data, same bytes (the figures are reproducible) ...
    assert_eq!(bytes(&a, "fig5_position"), bytes(&b, "fig5_position"));
    // ... a changed column changes its panel, PNG and SVG, and no other.
    let (png_a, svg_a) = bytes(&a, "fig5_position");
    let (png_c, svg_c) = bytes(&c, "fig5_position");
    assert_ne!(png_a, png_c);
    assert_ne!(svg_a, svg_c);
    assert_eq!(bytes(&a, "fig5_orientation"), bytes(&c, "fig5_orientation"));
    assert_eq!(
        bytes(&a, "fig6f_manipulability"),
        bytes(&c, "fig6f_manipulability")
    );
}

#[test]
fn stack_changes_and_desired_values_are_drawn() {
    let scenario = paper();
    let (series, events) = planner_run(&scenario, 0.3);
    assert!(
        !events.is_empty(),
        "the case study's planner changes its stack before 0.1 s"
    );
    let style = FigureStyle::default();
    let dir_events_on = scratch("events-on");
    let with = write_figures(&series, &events, &dir_events_on, &style).unwrap();
    let dir_events_off = scratch("events-off");
    let without = write_figures(&series, &[], &dir_events_off, &style).unwrap();
    let svg = |set: &ambidex_report::FigureSet, name: &str| {
        std::fs::read_to_string(&set.figures.iter().find(|f| f.name == name).unwrap().svg).unwrap()
    };
    let on = svg(&with, "fig6c_collision");
    assert!(on.contains("task removed") && on.contains("task reinserted"));
    assert!(!svg(&without, "fig6c_collision").contains("task removed"));
    // Fig. 6(f): the desired values given in the style are its dashed references.
    let mut other = style.clone();
    other.desired_manipulability = vec![1.5, 1.2, 1.5, 1.2];
    let dir_events_wd = scratch("events-wd");
    let changed = write_figures(&series, &events, &dir_events_wd, &other).unwrap();
    assert!(svg(&with, "fig6f_manipulability").contains("w_d1, w_d3 = 1.80"));
    assert!(svg(&changed, "fig6f_manipulability").contains("w_d1, w_d3 = 1.50"));
    // The paper's finger colours: finger 1 blue, 2 red, 3 green, 4 black.
    let fig5 = svg(&with, "fig5_position");
    for color in ["#0000FF", "#DC0000", "#00A000", "#000000"] {
        assert!(fig5.to_uppercase().contains(color), "fig5 lacks {color}");
    }
}
