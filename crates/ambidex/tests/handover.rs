//! Beyond the paper: hand-to-hand passing (`scenarios/handover.toml`). After the case study's
//! regrasp, tips 3 and 4 load to 2 N, tips 1 and 2 unload to 0 and back off 10 mm: gripper 2
//! holds the box alone. The force references f_d(t) and the pad references Δl_d(t) of the
//! planner and the controller follow the contacts' schedules.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::OnceLock;

use ambidex::claims::{run_claims, ClaimSettings};
use ambidex::planner::{plan, PlanRecord};
use ambidex::scenario::{FieldOverride, Scenario};
use ambidex::sim::closed_loop::{self, ClosedLoopOptions, ClosedLoopRecord};

fn path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/handover.toml")
}

fn handover() -> &'static Scenario {
    static S: OnceLock<Scenario> = OnceLock::new();
    S.get_or_init(|| Scenario::from_path(&path()).unwrap())
}

fn closed_loop_run() -> &'static ClosedLoopRecord {
    static R: OnceLock<ClosedLoopRecord> = OnceLock::new();
    R.get_or_init(|| closed_loop::run(handover(), &ClosedLoopOptions::default()).unwrap())
}

fn planned() -> &'static PlanRecord {
    static R: OnceLock<PlanRecord> = OnceLock::new();
    R.get_or_init(|| {
        let s = handover();
        let p = s.planner().unwrap();
        plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap()
    })
}

fn column(series: &ambidex::record::TimeSeries, name: &str) -> Vec<f64> {
    series
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn the_file_is_the_case_study_with_the_passing_appended() {
    let s = handover();
    let paper = Scenario::paper().unwrap();
    assert_eq!(s.file.name, "handover");
    assert_eq!(s.initial_state, paper.initial_state);
    assert_eq!(s.desired_forces, paper.desired_forces);
    let releases: Vec<_> = s.pad_references.iter().map(|r| r.release_time()).collect();
    assert_eq!(releases, [Some(4.5), Some(4.5), None, None]);
    // Until the passing starts, the plan is the case study's, bit for bit.
    let p = paper.planner().unwrap();
    let base = plan(&paper.model, &paper.grasp, &p, &paper.initial_state, 1).unwrap();
    let ours = planned();
    for name in ["q_1", "q_14", "eta_finger3.u", "cost_joint_limits"] {
        let (a, b) = (column(&base.series, name), column(&ours.series, name));
        assert_eq!(a[..3999], b[..3999], "{name}");
    }
}

#[test]
fn the_planned_pads_change_length_without_moving_the_object() {
    // Δl_d(t) changes by 12 mm on fingers 1 and 2 at up to 19 mm/s: the main task's feedforward
    // −J_Δl Δl̇_d keeps every extended finger's object pose error at the discretization's size.
    // Without it the CLIK would lag by Δl̇_d / K_o ≈ 8e-5 m.
    let r = planned();
    let t = column(&r.series, "t");
    for i in 1..=4 {
        let err = column(&r.series, &format!("obj_err_pos_{i}"));
        let worst = err
            .iter()
            .zip(&t)
            .filter(|(_, t)| **t >= 4.0)
            .map(|(e, _)| *e)
            .fold(0.0, f64::max);
        assert!(worst < 1e-5, "finger {i}: {worst:.2e} m");
    }
    // The stack does not change during the passing, and no joint leaves the safe range by
    // more than the case study does.
    assert!(r.events.iter().all(|e| e.t < 4.0), "{:?}", r.events);
    for j in 1..=14 {
        let q = column(&r.series, &format!("q_{j}"));
        assert!(q.iter().all(|x| x.abs() < 1.74), "q_{j}");
    }
}

#[test]
fn gripper_two_takes_the_box_and_gripper_one_lets_go() {
    let s = handover();
    let r = closed_loop_run();
    let claims = run_claims(r, &ClaimSettings::for_scenario(s));
    let passing: Vec<_> = claims.iter().filter(|c| c.figure == "Passing").collect();
    assert_eq!(passing.len(), 4);
    for c in &passing {
        assert!(c.pass, "{}: {}", c.statement, c.measured);
    }
    // Exactly fingers 1 and 2 let go, after their unloading began, and no contact broke.
    assert!(r.contact_breaks.is_empty(), "{:?}", r.contact_breaks);
    let names: Vec<_> = r.releases.iter().map(|b| b.finger.as_str()).collect();
    assert_eq!(names, ["finger1", "finger2"]);
    assert!(
        r.releases.iter().all(|b| (4.5..5.5).contains(&b.t)),
        "{:?}",
        r.releases
    );
    assert_eq!(r.hazards.contacts_lost, 0);
    // Tips 3 and 4 end at the 2 N they were loaded to; tips 1 and 2 carry nothing.
    let f = |i: usize| *column(&r.series, &format!("f_n_{i}")).last().unwrap();
    assert!(
        (f(3) - 2.0).abs() < 0.02 && (f(4) - 2.0).abs() < 0.02,
        "{} {}",
        f(3),
        f(4)
    );
    assert_eq!((f(1), f(2)), (0.0, 0.0));
}

#[test]
fn the_passing_claims_fail_when_no_hand_holds_on() {
    // Every finger lets go: the box falls out of both grippers, and the claims say so.
    let mut sets = Vec::new();
    for (i, f) in [(2, "0.2"), (3, "-0.2")] {
        sets.push(FieldOverride {
            path: format!("contacts[{i}].force_schedule"),
            value: format!("[[4.0, {f}], [4.5, 0.0]]"),
        });
        sets.push(FieldOverride {
            path: format!("contacts[{i}].standoff_schedule"),
            value: "[[4.5, 0.0], [5.0, 0.01]]".into(),
        });
    }
    let text = std::fs::read_to_string(path()).unwrap();
    let dir = path().parent().unwrap().to_path_buf();
    let s = Scenario::from_toml_with(&text, "handover.toml", &dir, &sets).unwrap();
    let r = closed_loop::run(&s, &ClosedLoopOptions::default()).unwrap();
    assert_eq!(r.releases.len(), 4, "{:?}", r.releases);
    let claims = run_claims(&r, &ClaimSettings::for_scenario(&s));
    let held = claims
        .iter()
        .find(|c| c.statement.starts_with("the object stays held"))
        .unwrap();
    assert!(!held.pass, "{}", held.measured);
    let forces = claims
        .iter()
        .find(|c| c.statement.starts_with("the holding fingers' normal-force"))
        .unwrap();
    assert!(!forces.pass, "no finger holds on: {}", forces.measured);
}

#[test]
fn a_scenario_without_schedules_has_no_passing_claims() {
    let paper = Scenario::paper().unwrap();
    assert!(paper.pad_references.iter().all(|r| !r.varies()));
    assert_eq!(ClaimSettings::for_scenario(&paper), ClaimSettings::paper());
}
