//! Beyond the paper: the case study's regrasp on a dual-arm humanoid in 3D
//! (`scenarios/dual_hand.toml`: 49 joints, two four-fingered hands, 24 main-task rows), the
//! closed loop of a two-handed hold (`scenarios/dual_hand_hold.toml`), whose idle fingers (in
//! no contact) keep the posture PD rather than the arms' gains, and a hand-to-hand passing
//! closed loop in 3D (`scenarios/dual_hand_passing.toml`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;

use ambidex::claims::{passing_claims, PassingSettings};
use ambidex::model::JointId;
use ambidex::planner::{plan, PlanRecord};
use ambidex::scenario::{FieldOverride, Scenario};
use ambidex::sim::closed_loop::{self, ClosedLoopOptions, ClosedLoopRecord};

fn path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file)
}

fn planned() -> &'static (Scenario, PlanRecord) {
    static RUN: OnceLock<(Scenario, PlanRecord)> = OnceLock::new();
    RUN.get_or_init(|| {
        let s = Scenario::from_path(&path("dual_hand.toml")).unwrap();
        let p = s.planner().unwrap();
        let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
        (s, r)
    })
}

fn column(r: &PlanRecord, name: &str) -> Vec<f64> {
    r.series
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn the_right_pinch_slides_to_the_symmetric_force_closure_placement() {
    let (s, r) = planned();
    assert_eq!((s.model.nq(), s.grasp.task_rows()), (49, 24));
    // Every extended finger agrees on the box's pose throughout (1e-4, the case study's bound)
    // and at the end to round-off; no step singular, no hazard, no stack change.
    for i in 1..=4 {
        for name in [format!("obj_err_pos_{i}"), format!("obj_err_ori_{i}")] {
            let v = column(r, &name);
            let peak = v.iter().copied().fold(0.0, f64::max);
            assert!(
                peak < 1e-4 && *v.last().unwrap() < 1e-9,
                "{name}: {peak}, {v:?}"
            );
        }
    }
    assert_eq!(r.hazards.singular_steps, 0);
    assert!(r.hazards.hazards.is_empty(), "{:?}", r.hazards.hazards);
    assert!(r.events.is_empty(), "{:?}", r.events);
    // ε_m (68) converges: the right index and thumb end on one line through the box.
    let eps_m = column(r, "eps_m");
    assert!(eps_m[0] > 1e-4, "{}", eps_m[0]);
    assert!(*eps_m.last().unwrap() < 1e-3 * eps_m[0], "{eps_m:?}");
    // (71): both end at u = ∓90 mm, the place symmetric to the left pinch about the centre;
    // they started 40 and 30 mm from it.
    for (name, target, start) in [
        ("eta_R_index.u", -0.09, -0.05),
        ("eta_R_thumb.u", 0.09, 0.06),
    ] {
        let u = column(r, name);
        assert!((u[0] - start).abs() < 1e-9, "{name} starts at {}", u[0]);
        assert!(
            (u.last().unwrap() - target).abs() < 5e-4,
            "{name} ends at {:?}",
            u.last()
        );
    }
    // And on one line across the box: the same height on both faces (v is +z on either face),
    // within ε_m's last 0.2 mm of moment arm.
    let (vi, vt) = (column(r, "eta_R_index.v"), column(r, "eta_R_thumb.v"));
    assert!(
        (vi[0] - vt[0]).abs() > 0.01,
        "the pinch starts off the line"
    );
    let gap = (vi.last().unwrap() - vt.last().unwrap()).abs();
    assert!(gap < 5e-4, "{gap}");
}

#[test]
fn the_joints_stay_in_range_and_the_finger_links_off_the_box() {
    let (s, r) = planned();
    for (k, j) in s.model.joints.iter().enumerate() {
        let q = column(r, &format!("q_{}", k + 1));
        assert!(
            q.iter()
                .all(|x| (j.limits.lower..=j.limits.upper).contains(x)),
            "{} leaves [{}, {}]",
            j.name,
            j.limits.lower,
            j.limits.upper
        );
    }
    // The object-clearance constraint keeps the links 4 mm off the box (without it, 1.1 mm).
    let clearance = column(r, "min_link_clearance");
    let least = clearance.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(least > 0.0039, "{least}");
}

/// A scenario of `scenarios/` and its closed-loop run, run once per test binary.
fn closed_loop_of(
    cell: &'static OnceLock<(Scenario, ClosedLoopRecord)>,
    file: &str,
) -> &'static (Scenario, ClosedLoopRecord) {
    cell.get_or_init(|| {
        let s = Scenario::from_path(&path(file)).unwrap();
        let r = closed_loop::run(&s, &ClosedLoopOptions::default()).unwrap();
        (s, r)
    })
}

fn hold() -> &'static (Scenario, ClosedLoopRecord) {
    static RUN: OnceLock<(Scenario, ClosedLoopRecord)> = OnceLock::new();
    closed_loop_of(&RUN, "dual_hand_hold.toml")
}

#[test]
fn the_idle_fingers_keep_the_posture_pd_not_the_arm_gains() {
    let (s, _) = hold();
    let c = s.controller().unwrap();
    let names = |ids: &[JointId]| -> Vec<&str> {
        ids.iter()
            .map(|j| s.model.joints[j.0].name.as_str())
            .collect()
    };
    let arm = names(&c.joint_pd.joints);
    // The torso and the two arms (the wrists, joint 7, carry the palms: they are finger joints).
    assert_eq!(arm.len(), 3 + 2 * 6, "{arm:?}");
    assert!(arm
        .iter()
        .all(|n| n.starts_with("torso") || n.contains("_joint")));
    assert!(!arm.contains(&"L_joint7") && !arm.contains(&"R_mf_j0"));
    // With the arm gains on a middle finger's phalanx (k_d T / I far above 2) the loop diverged
    // at 1.3 ms; the hold of 1 s below is the test that it no longer does. There the idle
    // joints follow the plan within 5 mrad.
    let (_, r) = hold();
    for (k, j) in s.model.joints.iter().enumerate() {
        if j.name.contains("_mf_") || j.name.contains("_rf_") {
            let (q_d, q) = (
                r.series.column(&format!("q_{}", k + 1)).unwrap(),
                r.series.column(&format!("q_sim_{}", k + 1)).unwrap(),
            );
            let off = q_d
                .iter()
                .zip(&q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(off < 5e-3, "{}: {off} rad off the plan", j.name);
        }
    }
}

/// `dual_hand_hold.toml` with `overrides`: the controller it would build, or why not.
fn hold_controller(overrides: &[(&str, &str)]) -> Result<(), String> {
    let o = common::overrides(overrides);
    let s =
        Scenario::from_path_with(&path("dual_hand_hold.toml"), &o).map_err(|e| e.to_string())?;
    s.controller().map(|_| ()).map_err(|e| e.to_string())
}

#[test]
fn light_joints_under_unstable_gains_are_refused_at_load() {
    // Idle fingers with no posture PD would hold on gravity compensation alone.
    let e = hold_controller(&[("controller.posture_kd", "0.0")]).unwrap_err();
    assert!(
        e.contains("controller.posture_kd = 0 is invalid")
            && e.contains("posture PD")
            && e.contains("'L_mf_j0'")
            && e.contains("'R_rf_j3'"),
        "{e}"
    );
    // A hand with no contact keeps the arm PD on its fingers: the lightest one's k_d T / M_jj
    // is far above 2 (it diverged at 1.5 ms).
    let left_only = r#"[
        { finger = "L_index", tip_frame = "L_ff_tip", palm_frame = "L_palm", chart = "-y", pad = { rest_length = 0.01, stiffness = 500.0, damping = 5.0 }, desired_force = 2.0, free = ["theta1", "theta2"], xi = [0.09, 0.0] },
        { finger = "L_thumb", tip_frame = "L_th_tip", palm_frame = "L_palm", chart = "+y", pad = { rest_length = 0.01, stiffness = 500.0, damping = 5.0 }, desired_force = 2.0, free = ["theta1", "theta2", "theta3"], xi = [-0.09, 0.0] }
    ]"#;
    let e = hold_controller(&[
        ("contacts", left_only),
        ("controller.force_gains", "[1.0, 1.0]"),
    ])
    .unwrap_err();
    assert!(
        e.contains("controller.arm_kd = 20 is invalid")
            && e.contains("joint 'R_")
            && e.contains("k_d T / M_jj"),
        "{e}"
    );
    // The same with arm gains the lightest finger joint tolerates builds.
    hold_controller(&[
        ("contacts", left_only),
        ("controller.force_gains", "[1.0, 1.0]"),
        ("controller.arm_kd", "0.001"),
    ])
    .unwrap();
}

#[test]
fn both_hands_hold_the_box_in_the_closed_loop() {
    let (s, r) = hold();
    assert!(r.contact_breaks.is_empty(), "{:?}", r.contact_breaks);
    let series = &r.series;
    let last = |name: &str| series.last(name).unwrap();
    // The box peaks below 3 mm and 50 mrad off its planned pose (the plan holds it still) and
    // ends within 1 mm and 20 mrad.
    let pos = series.column("obj_sim_err_pos").unwrap();
    let ori = series.column("obj_sim_err_ori").unwrap();
    let peak = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    assert!(
        peak(&pos) < 3e-3 && last("obj_sim_err_pos") < 1e-3,
        "{pos:?}"
    );
    assert!(
        peak(&ori) < 0.05 && last("obj_sim_err_ori") < 0.02,
        "{ori:?}"
    );
    // Every pad presses its f_d within 2 % at the end.
    for (i, f_d) in s.desired_forces.iter().enumerate() {
        let f = last(&format!("f_n_{}", i + 1));
        assert!(
            (f - f_d.abs()).abs() < 0.02 * f_d.abs(),
            "finger {i}: {f} N"
        );
    }
}

fn passing() -> &'static (Scenario, ClosedLoopRecord) {
    static RUN: OnceLock<(Scenario, ClosedLoopRecord)> = OnceLock::new();
    closed_loop_of(&RUN, "dual_hand_passing.toml")
}

#[test]
fn the_right_hand_takes_the_box_and_the_left_lets_go() {
    let (s, r) = passing();
    assert!(r.contact_breaks.is_empty(), "{:?}", r.contact_breaks);
    // Both left fingers let go while they unload (1-1.5 s) or just after, as releases, and
    // do not touch again; the right pinch ends at its 2 N.
    let released: Vec<(&str, f64)> = r
        .releases
        .iter()
        .map(|b| (b.finger.as_str(), b.t))
        .collect();
    assert_eq!(released.len(), 2, "{released:?}");
    for (finger, t) in &released {
        assert!(
            finger.starts_with("L_") && (1.0..1.6).contains(t),
            "{released:?}"
        );
    }
    let settings = PassingSettings::of(s).unwrap();
    let claims = passing_claims(r, &settings);
    let lets_go = claims
        .iter()
        .find(|c| c.statement.contains("lets go"))
        .unwrap();
    assert!(lets_go.pass, "{lets_go:?}");
    for i in [3, 4] {
        let f = r.series.last(&format!("f_n_{i}")).unwrap();
        assert!((f - 2.0).abs() < 0.02, "f_n_{i} = {f}");
    }
    // The box stays within 2 mm and 6 mrad of its planned pose throughout: the right pinch is
    // an undamped pendulum about the line through its tips, and the carry's acceleration
    // tilts it by a/g.
    let peak = |name: &str| {
        r.series
            .column(name)
            .unwrap()
            .into_iter()
            .fold(0.0, f64::max)
    };
    assert!(
        peak("obj_sim_err_pos") < 2e-3,
        "{}",
        peak("obj_sim_err_pos")
    );
    assert!(
        peak("obj_sim_err_ori") < 6e-3,
        "{}",
        peak("obj_sim_err_ori")
    );
    // It ends 40 mm away from the left hand and 30 mm lower, within 1.5 mm of the goal.
    let end = [
        r.series.last("obj_sim_x").unwrap(),
        r.series.last("obj_sim_y").unwrap(),
        r.series.last("obj_sim_z").unwrap(),
    ];
    let goal = [0.5, -0.04, 0.82];
    let miss = end
        .iter()
        .zip(goal)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(miss < 1.5e-3, "{end:?}");
    // The detached left fingertips stay where they let go while the box moves on: planned
    // exactly (the torso under them turns with the carry; their arm makes up for it), and
    // simulated within 3 mm (a free fingertip on the position law and the posture PD, 10 mm
    // off the faces it left).
    for finger in [0, 1] {
        let planned = common::tip_travel(s, &r.series, "q_", finger, 2.1);
        let simulated = common::tip_travel(s, &r.series, "q_sim_", finger, 2.1);
        assert!(
            planned < 1e-6 && simulated < 3e-3,
            "finger {finger}: {planned}, {simulated} m"
        );
    }
}

#[test]
fn a_symmetric_placement_on_v_places_the_pinch_height_from_the_file() {
    // The regrasp with a third task placing v (the height on both faces) at 10 mm: read from
    // TOML, recorded in its own columns, and reached. The moment task already fixes the two
    // heights' difference, so one of its rows is dependent: at task damping 1e-4 the successive
    // inverse of that row diverged (a tip left its face at 85 ms), at 1e-3 it converges.
    let task = r#"{ kind = "symmetric_placement", coordinate = "v", fingers = ["R_index", "R_thumb"], desired = [0.01, 0.01], thresholds = [0.0, 0.0], gain = 20.0 }"#;
    let o = [
        FieldOverride {
            path: "planner.tasks[2]".into(),
            value: task.into(),
        },
        FieldOverride {
            path: "planner.task_damping".into(),
            value: "1e-3".into(),
        },
    ];
    let s = Scenario::from_path_with(&path("dual_hand.toml"), &o).unwrap();
    let p = s.planner().unwrap();
    let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
    for (finger, sigma) in [("R_index", "sigma_s3_v"), ("R_thumb", "sigma_s4_v")] {
        let v = column(&r, &format!("eta_{finger}.v"));
        assert!(
            (v.last().unwrap() - 0.01).abs() < 1e-4,
            "{finger}: v ends at {:?}",
            v.last()
        );
        assert!(*column(&r, sigma).last().unwrap() < 1e-4);
    }
    // The task on u still reaches its targets beside it.
    assert!(*column(&r, "sigma_s3").last().unwrap() < 2e-3);
}
