//! Fig. 10: the drawings come from the library's kinematics, the animation page carries them
//! with its controls and nothing external, and the still images are not blank.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use ambidex_report::{
    animation_json, scene_frames, write_animation, write_configurations, FigureStyle, SceneGeometry,
};
use common::*;
use serde_json::Value;

/// The JSON embedded in an animation page.
fn embedded_data(html: &str) -> Value {
    let start =
        html.find("class=\"anim-data\">").expect("no data script") + "class=\"anim-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

#[test]
fn drawings_follow_the_grasp_geometry() {
    let scenario = paper();
    let (series, _) = planner_run(&scenario, 0.2);
    let geometry = SceneGeometry::from_scenario(&scenario);
    let frames = scene_frames(&geometry, &series, 100.0).unwrap();
    assert_eq!(frames.q_source, "q");
    // 0.2 s at 100 frames/s, both ends included.
    assert_eq!(frames.snapshots.len(), 21);
    assert_eq!(
        frames.snapshots.last().unwrap().t,
        series.last("t").unwrap()
    );
    let nq = scenario.model.nq();
    let first = &frames.snapshots[0];
    assert_eq!(first.points.len(), nq + scenario.model.frames.len());
    // 14 joints on two grippers: 12 joint-to-joint links plus the links to the tip frames.
    assert!(
        frames.topology.links.len() >= 12 + 4,
        "{:?}",
        frames.topology.links
    );
    assert_eq!(frames.topology.bases.len(), 2);
    // The box: 109 x 28.6 mm at [0, 0.1] m.
    let xs: Vec<f64> = first.object.iter().map(|p| p[0]).collect();
    let ys: Vec<f64> = first.object.iter().map(|p| p[1]).collect();
    let span = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert!((span(&xs) - 0.109).abs() < 1e-9 && (span(&ys) - 0.0286).abs() < 1e-9);
    // Each pad runs along the outward normal from the contact point on the box face to the
    // tip, compressed by f_d / k from its rest length: 24.5 mm − 2 mm (tips 1, 2), − 0.2 mm (3, 4).
    for (i, c) in first.contacts.iter().enumerate() {
        assert!(c.touching, "finger {}", i + 1);
        let expected_face = if i % 2 == 0 {
            0.1 + 0.0143
        } else {
            0.1 - 0.0143
        };
        assert!(
            (c.contact[1] - expected_face).abs() < 1e-9,
            "finger {}: contact {:?}",
            i + 1,
            c.contact
        );
        let d = [c.tip[0] - c.contact[0], c.tip[1] - c.contact[1]];
        let length = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let f_d = scenario.desired_forces[i].abs();
        assert!(
            (length - (0.0245 - f_d / 1000.0)).abs() < 1e-6,
            "finger {}: pad {length}",
            i + 1
        );
        let along = (d[0] * c.normal[0] + d[1] * c.normal[1]) / length;
        assert!(
            (along - 1.0).abs() < 1e-9,
            "finger {}: pad not along the normal",
            i + 1
        );
        assert!(c.force.is_none());
    }
}

#[test]
fn the_page_holds_the_data_a_slider_and_nothing_external() {
    let scenario = paper();
    let (series, _) = planner_run(&scenario, 0.2);
    let series = with_closed_loop(&series);
    let dir = scratch("animation");
    let path = dir.join("animation.html");
    let frames = write_animation(&SceneGeometry::from_scenario(&scenario), &series, &path).unwrap();
    // Closed-loop columns: the simulated joints are drawn and the forces carried.
    assert_eq!(frames.q_source, "q_sim");
    let html = std::fs::read_to_string(&path).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(
        html.contains("<input type=\"range\" class=\"anim-slider\""),
        "no time slider"
    );
    assert!(html.contains("class=\"anim-play\""), "no play button");
    assert!(
        html.contains("location.hash"),
        "the page should honour #t=..."
    );
    // Offline: no external script, style sheet, image or frame.
    for needle in [
        "src=\"http",
        "href=\"http",
        "<link",
        "<iframe",
        "@import",
        "url(http",
    ] {
        assert!(!html.contains(needle), "external reference {needle:?}");
    }
    let data = embedded_data(&html);
    assert_eq!(data, animation_json(&frames));
    let t = data["t"].as_array().unwrap();
    assert_eq!(t.len(), frames.snapshots.len());
    assert_eq!(data["frames"].as_array().unwrap().len(), t.len());
    assert_eq!(data["qSource"], "q_sim");
    let c = &data["frames"][t.len() - 1]["c"][0];
    assert!(
        c[7].as_f64().unwrap() > 1.0,
        "finger 1's force should be carried: {c}"
    );
    // The drawings differ from the first frame to the last (the fingers slide).
    assert_ne!(data["frames"][0]["p"], data["frames"][t.len() - 1]["p"]);
}

#[test]
fn configurations_are_drawn() {
    let scenario = paper();
    let (series, _) = planner_run(&scenario, 0.2);
    let frames = scene_frames(&SceneGeometry::from_scenario(&scenario), &series, 100.0).unwrap();
    let dir = scratch("fig10");
    let figures = write_configurations(&frames, &dir, &FigureStyle::default()).unwrap();
    let names: Vec<&str> = figures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["fig10a_initial", "fig10b_final"]);
    for f in &figures {
        assert!(distinct_colors(&f.png) > 20, "{} looks blank", f.name);
        let svg = std::fs::read_to_string(&f.svg).unwrap();
        assert!(
            svg.contains("x (mm)") && svg.contains("finger 3 pad"),
            "{}",
            f.name
        );
    }
    let a = std::fs::read(&figures[0].png).unwrap();
    let b = std::fs::read(&figures[1].png).unwrap();
    assert_ne!(a, b, "initial and final configurations should differ");
}

#[test]
fn missing_joint_columns_are_an_error_naming_them() {
    let scenario = paper();
    let mut s = ambidex::record::TimeSeries::new(vec!["t".into(), "x".into()], 2);
    s.push_row(&[0.0, 1.0]);
    let e = scene_frames(&SceneGeometry::from_scenario(&scenario), &s, 100.0).unwrap_err();
    assert!(e.to_string().contains("q_1"), "{e}");
}
