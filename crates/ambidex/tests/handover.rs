//! Beyond the paper: hand-to-hand passing (`scenarios/handover.toml`). After the case study's
//! regrasp, tips 3 and 4 load to 2 N, tips 1 and 2 unload to 0 and back off 10 mm: gripper 2
//! holds the box alone. The force references f_d(t) and the pad references Δl_d(t) of the
//! planner and the controller follow the contacts' schedules.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::sync::OnceLock;

use ambidex::claims::{run_claims, ClaimSettings};
use ambidex::planner::{plan, PlanRecord};
use ambidex::scenario::{FieldOverride, Scenario};
use ambidex::sim::closed_loop::{self, ClosedLoopOptions, ClosedLoopRecord};
use ambidex::sim::robustness::{run_fault, Fault};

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
    // Δl_d(t) changes by 12 mm on fingers 1 and 2, at up to 1.875 · 10 mm / 0.5 s = 37.5 mm/s
    // while they back off: the main task's feedforward −J_Δl Δl̇_d keeps every extended
    // finger's object pose error at the discretization's size (2.6e-7 m). Without it the CLIK
    // would lag by Δl̇_d / K_o ≈ 8e-5 m.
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
        assert!(worst < 1e-6, "finger {i}: {worst:.2e} m");
    }
    // The stack does not change during the passing, and every joint stays in the safe range
    // ±1.6 rad then.
    assert!(r.events.iter().all(|e| e.t < 4.0), "{:?}", r.events);
    for j in 1..=14 {
        let q = column(&r.series, &format!("q_{j}"));
        let mut late = q.iter().zip(&t).filter(|(_, t)| **t >= 4.0);
        assert!(late.all(|(x, _)| x.abs() < 1.6), "q_{j}");
    }
}

#[test]
fn backing_off_15_mm_would_drive_a_joint_past_its_limit() {
    // Why the file backs off 10 mm: with 15 mm the plan takes a joint of gripper 1 past the
    // mechanical ±1.74 rad.
    let sets: Vec<FieldOverride> = (0..2)
        .map(|i| FieldOverride {
            path: format!("contacts[{i}].standoff_schedule"),
            value: "[[5.0, 0.0], [5.5, 0.015]]".into(),
        })
        .collect();
    let s = Scenario::from_path_with(&path(), &sets).unwrap();
    let p = s.planner().unwrap();
    let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
    let worst = (1..=7)
        .flat_map(|j| column(&r.series, &format!("q_{j}")))
        .map(f64::abs)
        .fold(0.0, f64::max);
    assert!(worst > 1.74, "{worst}");
}

#[test]
fn gripper_two_takes_the_box_and_gripper_one_lets_go() {
    let s = handover();
    let r = closed_loop_run();
    let claims = run_claims(r, &ClaimSettings::for_scenario(s));
    assert_eq!(claims.iter().filter(|c| c.figure == "Passing").count(), 3);
    for c in claims
        .iter()
        .filter(|c| c.figure == "Passing" || c.figure == "Fig. 8")
    {
        assert!(c.pass, "{}: {}", c.statement, c.measured);
    }
    // Exactly fingers 1 and 2 let go, at the end of their unloading (4.94 s and 5.07 s), and
    // no contact broke.
    assert!(r.contact_breaks.is_empty(), "{:?}", r.contact_breaks);
    let names: Vec<_> = r.releases.iter().map(|b| b.finger.as_str()).collect();
    assert_eq!(names, ["finger1", "finger2"]);
    let times: Vec<f64> = r.releases.iter().map(|b| b.t).collect();
    assert!(times.iter().all(|t| (4.9..5.1).contains(t)), "{times:?}");
    assert_eq!(r.hazards.contacts_lost, 0);
    // Tips 3 and 4 end at the 2 N they were loaded to (errors 0.2 % and 0.3 % over the last
    // 0.5 s); tips 1 and 2 carry nothing.
    let tail = |name: &str| {
        let v = column(&r.series, name);
        v[v.len() - 500..]
            .iter()
            .map(|x| x.abs())
            .fold(0.0, f64::max)
    };
    assert!(tail("force_err_3") < 0.01 && tail("force_err_4") < 0.01);
    let f = |i: usize| *column(&r.series, &format!("f_n_{i}")).last().unwrap();
    assert_eq!((f(1), f(2)), (0.0, 0.0));
    // From 4 s the box moves 0.20 mm and its orientation error grows by 3.3 mrad; the torques
    // stay at 0.16 N m.
    let t = column(&r.series, "t");
    let from = t.iter().position(|t| *t >= 4.0).unwrap();
    let [x, y] = ["obj_sim_x", "obj_sim_y"].map(|k| column(&r.series, k));
    let moved = (from..t.len())
        .map(|k| (x[k] - x[from]).hypot(y[k] - y[from]))
        .fold(0.0, f64::max);
    let ori = column(&r.series, "obj_sim_err_ori");
    let turned = ori[from..]
        .iter()
        .map(|a| a - ori[from])
        .fold(0.0, f64::max);
    assert!(
        moved < 3e-4 && turned < 5e-3,
        "{moved:.2e} m, {turned:.2e} rad"
    );
    let tau = (1..=14)
        .flat_map(|j| column(&r.series, &format!("tau_{j}"))[from..].to_vec())
        .map(f64::abs)
        .fold(0.0, f64::max);
    assert!(tau < 0.2, "{tau}");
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
    let s = Scenario::from_path_with(&path(), &sets).unwrap();
    let r = closed_loop::run(&s, &ClosedLoopOptions::default()).unwrap();
    // Every finger loses its contact: as a release, or (a pad the falling box leaves before
    // its force is unloaded) as a contact break.
    let mut lost: Vec<_> = r
        .releases
        .iter()
        .chain(&r.contact_breaks)
        .map(|b| b.finger.as_str())
        .collect();
    lost.sort_unstable();
    lost.dedup();
    assert_eq!(lost, ["finger1", "finger2", "finger3", "finger4"]);
    let claims = run_claims(&r, &ClaimSettings::for_scenario(&s));
    let find = |start: &str| {
        claims
            .iter()
            .find(|c| c.statement.starts_with(start))
            .unwrap_or_else(|| panic!("no claim {start:?}"))
    };
    let held = find("the object stays held");
    assert!(!held.pass, "{}", held.measured);
    let forces = find("the holding fingers' normal-force");
    assert!(!forces.pass, "no finger holds on: {}", forces.measured);
    // The falling box bumps the opening fingers: they touch again after letting go.
    let stays_off = find("each releasing finger");
    assert!(!stays_off.pass, "{}", stays_off.measured);
}

#[test]
fn a_scenario_without_schedules_has_no_passing_claims() {
    let paper = Scenario::paper().unwrap();
    assert!(paper
        .pad_references
        .iter()
        .all(|r| r.start_time().is_none()));
    let settings = ClaimSettings::for_scenario(&paper);
    assert_eq!(settings.passing, None);
    // The case study's numbers, its forces as magnitudes.
    let magnitudes: Vec<f64> = ClaimSettings::paper()
        .desired_forces
        .iter()
        .map(|f| f.abs())
        .collect();
    assert_eq!(
        ClaimSettings {
            desired_forces: magnitudes,
            ..ClaimSettings::paper()
        },
        settings
    );
}

#[test]
fn the_robustness_table_measures_the_holding_fingers_against_their_final_force() {
    // Tips 3 and 4 end at 2 N: their final errors are a fraction of 2 N, not of the 0.2 N they
    // started with; fingers 1 and 2 are measured against the 2 N they let go from.
    let r = run_fault(handover(), Fault::Nominal, 0);
    let e = &r.final_force_errors;
    assert!(r.contacts_held, "{r:?}");
    assert!(e.iter().all(|x| *x < 0.005), "{e:?}");
}

/// `scenarios/handover_carry.toml`: the passing completed, gripper 2 carrying the box away.
fn carry_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/handover_carry.toml")
}

#[test]
fn after_the_passing_gripper_two_carries_the_box_away_and_gripper_one_stays() {
    let s = Scenario::from_path(&carry_path()).unwrap();
    assert_eq!(s.pad_references[0].detach_time(), Some(5.5));
    assert_eq!(s.pad_references[2].detach_time(), None);
    let r = closed_loop::run(&s, &ClosedLoopOptions::default()).unwrap();
    assert!(r.contact_breaks.is_empty(), "{:?}", r.contact_breaks);
    for c in run_claims(&r, &ClaimSettings::for_scenario(&s))
        .iter()
        .filter(|c| c.figure == "Passing" || c.figure == "Fig. 8")
    {
        assert!(c.pass, "{}: {}", c.statement, c.measured);
    }
    let t = column(&r.series, "t");
    let after = |name: &str, from: f64| -> Vec<f64> {
        column(&r.series, name)
            .into_iter()
            .zip(&t)
            .filter(|(_, ti)| **ti >= from)
            .map(|(x, _)| x)
            .collect()
    };
    // Gripper 1's planned joints stay where its fingers let go (measured: within 0.6 µrad),
    // while the box goes 10 mm: were its fingers still tied to the box, they would follow it.
    for j in 1..=7 {
        let q = after(&format!("q_{j}"), 5.5);
        let span = q.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
            - q.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        assert!(span < 1e-5, "joint {j} moved {span} rad after detaching");
    }
    for finger in [0, 1] {
        let travel = common::tip_travel(&s, &r.series, "q_", finger, 5.6);
        assert!(travel < 1e-6, "finger {} moved {travel} m", finger + 1);
    }
    // The simulated box ends 10 mm up (measured 9.63 mm: gripper 2's compliance under its
    // weight), and the planned object pose error through gripper 2's fingers stays < 1 µm.
    let x = column(&r.series, "obj_sim_x");
    assert!((x[x.len() - 1] - 0.01).abs() < 1e-3, "{}", x[x.len() - 1]);
    for i in [3, 4] {
        let e = after(&format!("obj_err_pos_{i}"), 5.5);
        assert!(e.iter().all(|e| e.abs() < 1e-6));
    }
    // With object feedback gripper 2 brings it to the goal (measured 6e-7 m), and gripper 1
    // still stays put: the feedback's correction moves the object's target, not the pose a
    // detached finger keeps.
    let fed = closed_loop::run(&s, &ClosedLoopOptions::with_object_feedback()).unwrap();
    assert!(fed.contact_breaks.is_empty());
    assert!(
        fed.final_object_error.0 < 1e-5,
        "{:?}",
        fed.final_object_error
    );
    for finger in [0, 1] {
        let travel = common::tip_travel(&s, &fed.series, "q_", finger, 5.6);
        assert!(
            travel < 1e-6,
            "finger {} moved {travel} m (feedback)",
            finger + 1
        );
    }
}

#[test]
fn a_motion_across_a_detachment_is_refused() {
    let sets = [FieldOverride {
        path: "object.trajectory".into(),
        value: r#"{ kind = "minimum_jerk", goal = { xyz = [0.01, 0.1, 0.0] }, start_time = 5.0, end_time = 6.0 }"#.into(),
    }];
    let e = common::planner_setup_error(&carry_path(), &sets);
    assert!(
        e.contains("object.trajectory.start_time") && e.contains("detachment at 5.5 s"),
        "{e}"
    );
}
