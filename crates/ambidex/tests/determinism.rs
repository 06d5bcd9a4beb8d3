//! Same input, same output, bit for bit: the planner-only run and the closed-loop case study
//! twice give byte-equal CSV (no threads, no hashing, no clocks in numeric paths).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::planner::plan;
use ambidex::scenario::Scenario;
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
