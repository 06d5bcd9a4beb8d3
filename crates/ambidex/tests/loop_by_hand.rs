//! The closed loop composed by hand from the library's parts (`examples/closed_loop_by_hand.rs`)
//! is `closed_loop::run`, bit for bit: on the case study, and on the passing with its force
//! schedules and releases.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[allow(dead_code)]
#[path = "../examples/closed_loop_by_hand.rs"]
mod example;

use std::path::Path;

use ambidex::scenario::Scenario;

#[test]
fn the_case_study_by_hand_is_the_closed_loop_bit_for_bit() {
    let s = Scenario::paper().unwrap();
    let mine = example::loop_by_hand(&s, 0.2).unwrap();
    assert_eq!(mine.len(), 201);
    assert_eq!(mine, example::closed_loop_samples(&s, 0.2).unwrap());
}

#[test]
fn the_passing_by_hand_is_the_closed_loop_bit_for_bit() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/handover.toml");
    let s = Scenario::from_path(&path).unwrap();
    // Through the loading of tips 3-4 (4-4.5 s) and the release of tips 1-2 (5 s).
    let mine = example::loop_by_hand(&s, 5.2).unwrap();
    let run = example::closed_loop_samples(&s, 5.2).unwrap();
    assert_eq!(mine.len(), run.len());
    for (a, b) in mine.iter().zip(&run) {
        assert_eq!(a, b, "at t = {} s", a.t);
    }
    // Tips 1 and 2 let go: their normal forces end at zero.
    let last = mine.last().unwrap();
    assert_eq!(&last.normal_forces[..2], &[0.0, 0.0], "{last:?}");
}
