//! Same input, same output, bit for bit: the planner-only run and the closed-loop case study
//! twice give byte-equal CSV (no threads, no hashing, no clocks in numeric paths).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::planner::plan;
use ambidex::scenario::{FieldOverride, Scenario, PLAN_IGNORES};
use ambidex::sim::closed_loop::{self, ClosedLoopOptions};

fn csv(series: &ambidex::record::TimeSeries) -> Vec<u8> {
    let mut out = Vec::new();
    series.write_csv(&mut out).unwrap();
    out
}

#[test]
fn the_planner_run_is_bit_for_bit_repeatable() {
    let s = Scenario::paper().unwrap();
    let p = s.planner().unwrap();
    let a = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
    let b = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
    assert_eq!(csv(&a.series), csv(&b.series));
    assert_eq!(a.events, b.events);
}

#[test]
fn the_closed_loop_run_is_bit_for_bit_repeatable() {
    let s = Scenario::paper().unwrap();
    let options = ClosedLoopOptions {
        duration: Some(0.5),
        ..ClosedLoopOptions::default()
    };
    let a = closed_loop::run(&s, &options).unwrap();
    let b = closed_loop::run(&s, &options).unwrap();
    let (ca, cb) = (csv(&a.series), csv(&b.series));
    assert!(ca.len() > 10_000);
    assert_eq!(ca, cb);
}

/// The plan over its first 0.1 s (both stack changes of the case study) with `overrides`.
fn plan_csv(overrides: &[FieldOverride]) -> Vec<u8> {
    let s = Scenario::paper_with(overrides).unwrap_or_else(|e| panic!("{e}"));
    let p = s.planner_for(Some(0.1)).unwrap();
    csv(&plan(&s.model, &s.grasp, &p, &s.initial_state, 1)
        .unwrap()
        .series)
}

#[test]
fn the_fields_a_plan_ignores_leave_it_bit_identical() {
    // One changed value under every entry of PLAN_IGNORES (what `--planner-only` refuses).
    let ignored = [
        ("gravity", "[0.0, 0.0, -1.0]"),
        ("controller.kp", "2e4"),
        ("simulation.record_every", "10"),
        ("object.mass", "0.1"),
        ("object.inertia", "[2e-5, 3e-5, 4e-5]"),
        ("object.friction", "0.3"),
        ("contacts[2].pad.damping", "5.0"),
        ("robot.joints[3].inertia.mass", "0.1"),
        ("robot.joints[3].armature", "1e-4"),
        ("hazards.contact_lost", "\"stop\""),
        ("robot.joints[3].limits.effort", "3.0"),
        ("robot.joints[3].limits.velocity", "9.0"),
    ];
    let keys = |path: &str| -> Vec<String> {
        path.split('.')
            .map(|k| k.split('[').next().unwrap_or(k).to_string())
            .collect()
    };
    for entry in PLAN_IGNORES {
        assert!(
            ignored.iter().any(|(p, _)| keys(p)
                .starts_with(&entry.iter().map(|k| k.to_string()).collect::<Vec<_>>())),
            "no check of {entry:?}"
        );
    }
    let base = plan_csv(&[]);
    for (path, value) in ignored {
        let o = FieldOverride::parse(&format!("{path}={value}"), "test").unwrap();
        assert!(o.plan_ignores(), "{path}");
        assert!(plan_csv(&[o]) == base, "{path} = {value} changed the plan");
    }
    // A field the plan reads does change it.
    let read = FieldOverride::parse("contacts[2].pad.stiffness=800", "test").unwrap();
    assert!(!read.plan_ignores());
    assert!(plan_csv(&[read]) != base);
}
