//! The desired object motion (T_od, v_od) of (26) from a scenario's `object.trajectory`: the
//! case study's box moved along a minimum-jerk trajectory, closed loop, and the file's checks.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::scenario::{FieldOverride, Scenario};
use ambidex::sim::closed_loop::{run, ClosedLoopOptions};

fn paper_with(trajectory: &str) -> Result<Scenario, String> {
    let o = [FieldOverride {
        path: "object.trajectory".into(),
        value: trajectory.into(),
    }];
    let s = Scenario::paper_with(&o).map_err(|e| e.to_string())?;
    s.planner().map_err(|e| e.to_string())?;
    Ok(s)
}

#[test]
fn the_grippers_move_the_box_along_a_minimum_jerk_trajectory() {
    // 2 mm along x, 2 mm up and 10 mrad between 1 s and 3 s, after the first second of the
    // regrasp.
    let s = paper_with(
        r#"{ kind = "minimum_jerk", goal = { xyz = [0.002, 0.102, 0.0], rpy = [0.0, 0.0, 0.01] }, start_time = 1.0, end_time = 3.0 }"#,
    )
    .unwrap();
    let r = run(&s, &ClosedLoopOptions::default()).unwrap();
    assert!(r.contact_breaks.is_empty(), "{:?}", r.contact_breaks);
    let last = |name: &str| r.series.last(name).unwrap();
    // The simulated box ends at the goal, give or take the case study's offset (Fig. 7:
    // 0.18 mm and 3.4 mrad), and its recorded error is measured against the goal, not the start.
    let off = ((last("obj_sim_x") - 0.002).powi(2) + (last("obj_sim_y") - 0.102).powi(2)).sqrt();
    assert!(off < 0.5e-3, "{off} m from the goal");
    assert!((last("obj_sim_err_pos") - off).abs() < 1e-12);
    assert!(r.final_object_error.1 < 5e-3, "{:?}", r.final_object_error);
    // The plan follows x_od(t) through every extended finger.
    for i in 1..=4 {
        let e = r.series.column(&format!("obj_err_pos_{i}")).unwrap();
        let after = e.iter().skip(500).fold(0.0_f64, |a, b| a.max(b.abs()));
        assert!(after < 1e-6, "finger {i}: {after}");
    }
    // With object feedback the offset goes.
    let fed = run(&s, &ClosedLoopOptions::with_object_feedback()).unwrap();
    assert!(
        fed.final_object_error.0 < 0.05e-3,
        "{:?}",
        fed.final_object_error
    );
}

#[test]
fn a_bad_trajectory_is_refused_with_the_field_and_the_fix() {
    for (trajectory, field, fix) in [
        (
            r#"{ kind = "minimum_jerk", goal = { xyz = [0.0, 0.1, 0.0] }, start_time = 2.0, end_time = 1.0 }"#,
            "object.trajectory.end_time = 1",
            "a time after start_time = 2 s",
        ),
        (
            r#"{ kind = "minimum_jerk", goal = { xyz = [0.0, 0.1, 0.0] }, start_time = 1.0, end_time = 5.0 }"#,
            "object.trajectory.end_time = 5",
            "within planner.duration = 4 s",
        ),
        (
            r#"{ kind = "minimum_jerk", goal = { xyz = [0.0, 0.1, 0.0] }, start_time = -1.0, end_time = 1.0 }"#,
            "object.trajectory.start_time",
            ">= 0",
        ),
        (
            r#"{ kind = "minimum_jerk", goal = { xyz = [0.0, 0.1, 0.02] }, start_time = 1.0, end_time = 2.0 }"#,
            "object.trajectory.goal",
            "a pose in the plane of object.pose",
        ),
        (
            r#"{ kind = "minimum_jerk", goal = { xyz = [0.0, 0.1, 0.0], rpy = [0.1, 0.0, 0.0] }, start_time = 1.0, end_time = 2.0 }"#,
            "object.trajectory.goal",
            "roll = 0",
        ),
        (
            r#"{ kind = "minimum_jerk", goal = { xyz = [0.0, nan, 0.0] }, start_time = 1.0, end_time = 2.0 }"#,
            "object.trajectory.goal.xyz",
            "finite",
        ),
        (
            r#"{ kind = "spline", goal = { xyz = [0.0, 0.1, 0.0] }, start_time = 1.0, end_time = 2.0 }"#,
            "object.trajectory.kind",
            "minimum_jerk",
        ),
    ] {
        let e = paper_with(trajectory).err().unwrap_or_default();
        assert!(e.contains(field) && e.contains(fix), "{trajectory}: {e}");
    }
}
