//! Beyond the paper: the closed loop in 3D (`scenarios/ball_carry.toml`). An arm-mounted
//! four-fingered hand carries a ball along a minimum-jerk trajectory of (26) in the equilibrium
//! grasp ball.toml's plan ends in, the controller (40) on each fingertip's position with a
//! posture PD on the finger joints, the simulator in the loop. And the same carry of an
//! ellipsoid (`scenarios/egg_carry.toml`), from egg.toml's equilibrium in force and moment.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::OnceLock;

mod common;

use ambidex::claims::{run_claims, Claim, ClaimSettings};
use ambidex::control::{
    evaluate_gain_conditions, GainConditionOptions, GainConditionReport, Measurement, Reference,
    TipForce,
};
use ambidex::kinematics::{forward_kinematics, KinematicsData};
use ambidex::planner::plan;
use ambidex::record::TimeSeries;
use ambidex::scenario::{FieldOverride, Scenario};
use ambidex::sim::closed_loop::{self, ClosedLoopOptions, ClosedLoopRecord};
use ambidex::sim::{forward, SimData, SimState};
use nalgebra::{DMatrix, DVector, Matrix6xX};

fn path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/ball_carry.toml")
}

fn carry() -> &'static Scenario {
    static S: OnceLock<Scenario> = OnceLock::new();
    S.get_or_init(|| Scenario::from_path(&path()).unwrap())
}

fn with(overrides: &[(&str, &str)]) -> Scenario {
    let o = common::overrides(overrides);
    Scenario::from_path_with(&path(), &o).unwrap()
}

fn run() -> &'static ClosedLoopRecord {
    static R: OnceLock<ClosedLoopRecord> = OnceLock::new();
    R.get_or_init(|| closed_loop::run(carry(), &ClosedLoopOptions::default()).unwrap())
}

fn egg_carry() -> &'static Scenario {
    static S: OnceLock<Scenario> = OnceLock::new();
    S.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/egg_carry.toml");
        Scenario::from_path(&path).unwrap()
    })
}

fn egg_run() -> &'static ClosedLoopRecord {
    static R: OnceLock<ClosedLoopRecord> = OnceLock::new();
    R.get_or_init(|| closed_loop::run(egg_carry(), &ClosedLoopOptions::default()).unwrap())
}

fn column(series: &TimeSeries, name: &str) -> Vec<f64> {
    series
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn abs_max(x: &[f64]) -> f64 {
    x.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

/// The largest |q_sim − q_d| over the finger joints (the wrist, joint 7, and the hand's 16).
fn finger_joint_drift(r: &ClosedLoopRecord) -> f64 {
    (7..=23)
        .map(|j| {
            let (sim, plan) = (
                column(&r.series, &format!("q_sim_{j}")),
                column(&r.series, &format!("q_{j}")),
            );
            sim.iter()
                .zip(&plan)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// The carry of `r` kept its object: no contact break and no saturation; the object moved
/// 94 mm (80 mm up, 49 mm sideways) and stayed within 5 mm and 10 mrad of x_od(t) (the pads'
/// compliance under its weight, no slip); every pad kept most of its 1 N, with the force
/// errors below 1 % in the last 0.5 s; the planner followed x_od(t) through every extended
/// finger to 1 µm.
fn assert_carried(r: &ClosedLoopRecord) {
    assert!(r.contact_breaks.is_empty(), "{:?}", r.contact_breaks);
    assert!(r.releases.is_empty());
    assert_eq!(r.saturated_steps, 0);
    let x = column(&r.series, "obj_sim_x");
    let y = column(&r.series, "obj_sim_y");
    let z = column(&r.series, "obj_sim_z");
    let n = x.len() - 1;
    let moved = ((x[n] - x[0]).powi(2) + (y[n] - y[0]).powi(2) + (z[n] - z[0]).powi(2)).sqrt();
    assert!((moved - 0.0938).abs() < 3e-3, "moved {moved} m");
    let (pos, ori) = (
        abs_max(&column(&r.series, "obj_sim_err_pos")),
        abs_max(&column(&r.series, "obj_sim_err_ori")),
    );
    assert!(pos < 5e-3 && ori < 1e-2, "object error {pos} m, {ori} rad");
    let t = column(&r.series, "t");
    for i in 1..=4 {
        let f = column(&r.series, &format!("f_n_{i}"));
        let least = f.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        assert!(least > 0.5, "finger {i}: f_n fell to {least} N");
        let err = column(&r.series, &format!("force_err_{i}"));
        let late: Vec<f64> = t
            .iter()
            .zip(&err)
            .filter(|(t, _)| **t >= 2.0)
            .map(|(_, e)| *e)
            .collect();
        assert!(abs_max(&late) < 0.01, "finger {i}: {} N", abs_max(&late));
    }
    for i in 1..=4 {
        let e = abs_max(&column(&r.series, &format!("obj_err_pos_{i}")));
        assert!(e < 1e-6, "finger {i}: planned object error {e} m");
    }
}

#[test]
fn the_hand_carries_the_ball_without_losing_it() {
    // Measured: object error 3.5 mm and 4.4 mrad at most, force errors 0.3-0.6 % late,
    // planned object error 0.27 µm while the ball moves at up to 0.11 m/s.
    assert_carried(run());
}

#[test]
fn the_hand_carries_the_egg_without_losing_it() {
    // Measured: object error 3.4 mm and 4.1 mrad at most, ending at 1.3 mm and 0.9 mrad;
    // force errors below 0.6 % late; every f_n above 0.71 N.
    assert_carried(egg_run());
}

#[test]
fn object_feedback_brings_the_carried_ball_to_its_goal() {
    let open = run().final_object_error;
    let fed = closed_loop::run(carry(), &ClosedLoopOptions::with_object_feedback())
        .unwrap()
        .final_object_error;
    // Measured: 1.6 mm and 3.0 mrad without, 0.21 mm and 0.36 mrad with.
    assert!(open.0 > 1e-3, "{open:?}");
    assert!(fed.0 < 0.5e-3 && fed.1 < 1e-3, "{fed:?}");
    assert!(fed.0 < open.0 / 4.0 && fed.1 < open.1 / 4.0);
    // The egg: 1.26 mm and 0.87 mrad without, 0.41 mm and 0.69 mrad with.
    let open = egg_run().final_object_error;
    let fed = closed_loop::run(egg_carry(), &ClosedLoopOptions::with_object_feedback())
        .unwrap()
        .final_object_error;
    assert!(open.0 > 1e-3, "{open:?}");
    assert!(fed.0 < 0.6e-3 && fed.1 < 1e-3, "{fed:?}");
    assert!(fed.0 < open.0 / 2.0, "{fed:?} against {open:?}");
}

#[test]
fn the_posture_pd_holds_the_joint_motions_the_position_rows_leave_free() {
    assert!(
        finger_joint_drift(run()) < 0.05,
        "{}",
        finger_joint_drift(run())
    );
    let free = with(&[
        ("controller.posture_kp", "0"),
        ("controller.posture_kd", "0"),
    ]);
    let r = closed_loop::run(&free, &ClosedLoopOptions::default()).unwrap();
    assert!(finger_joint_drift(&r) > 1.0, "{}", finger_joint_drift(&r));
}

fn gain_report(s: &Scenario, phi: &[f64]) -> GainConditionReport {
    let planner = s.planner().unwrap();
    let record = plan(&s.model, &s.grasp, &planner, &s.initial_state, 1_000_000).unwrap();
    evaluate_gain_conditions(
        &s.model,
        &s.grasp,
        &s.controller().unwrap(),
        &s.initial_state,
        &s.pad_references,
        &record.q_tilde,
        planner.period,
        &GainConditionOptions {
            phi: phi.to_vec(),
            rho: None,
            sample_every: 20,
        },
    )
    .unwrap()
}

#[test]
fn theorem_1_conditions_hold_in_3d_on_the_position_rows() {
    let phi = &run().max_tracking_norm;
    let report = gain_report(carry(), phi);
    assert!(report.conditions_hold(), "{report:#?}");
    assert!(report.sampled.spectral_radius < 1.0);
    // And on the egg, with its own run's Φ.
    let egg = gain_report(egg_carry(), &egg_run().max_tracking_norm);
    assert!(egg.conditions_hold(), "{egg:#?}");
    for f in &report.fingers {
        assert!(f.bounds.lambda_max.0.is_finite(), "{}", f.bounds.finger);
    }
    // With half the damping (and that run's Φ) the ring finger's (65) fails.
    let half = with(&[("controller.kd", "30")]);
    let phi_half = closed_loop::run(&half, &ClosedLoopOptions::default())
        .unwrap()
        .max_tracking_norm;
    let report = gain_report(&half, &phi_half);
    assert!(report.fingers[2].check.rho_interval.is_none());
    // On the full pose rows J̄ has more rows (6) than the finger joints (5), so M̄ does not
    // exist: the bounds must be taken on the law's own rows.
    let report = gain_report(&with(&[("controller.pose", "\"full\"")]), phi);
    assert!(report
        .fingers
        .iter()
        .all(|f| f.bounds.lambda_max.0.is_infinite()));
}

/// `steps` steps of the controller at the carry's initial grasp, at rest, with the planned
/// q_d = q + δ and q̇_d = `v_d`: the last torques, the first finger's pose rows and the number
/// of allocations the steps made.
fn control_steps(
    s: &Scenario,
    delta: &DVector<f64>,
    v_d: &DVector<f64>,
    steps: usize,
) -> (DVector<f64>, usize, usize) {
    let controller = s.controller().unwrap();
    let world = s.world().unwrap();
    let mut data = SimData::new(&world);
    let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
    forward(&world, &mut data, &mut state).unwrap();
    let tips: Vec<TipForce> = data.sensors.contacts.iter().map(TipForce::from).collect();
    let mut ws = controller.workspace(&s.model);
    let mut cs = controller.initial_state();
    let mut tau = DVector::zeros(s.model.nq());
    let q_d = &data.sensors.q + delta;
    let allocations = common::allocations_in(|| {
        for _ in 0..steps {
            let refs = Reference {
                q: &q_d,
                v: v_d,
                forces: None,
            };
            let measured = Measurement {
                q: &data.sensors.q,
                v: &data.sensors.v,
                tips: &tips,
            };
            controller
                .step(&s.model, &mut ws, &mut cs, &refs, &measured, &mut tau)
                .unwrap();
        }
    });
    (tau, ws.fingers[0].dim, allocations)
}

/// The controller's torques at the carry's initial grasp, at rest, with q_d = q + δ, and the
/// first finger's pose rows.
fn torques_for(s: &Scenario, delta: &DVector<f64>) -> (DVector<f64>, usize) {
    let (tau, dim, _) = control_steps(s, delta, &DVector::zeros(s.model.nq()), 1);
    (tau, dim)
}

/// A motion of the index finger's own four joints (not the wrist, which carries every finger)
/// that leaves its tip's position relative to Σ_h unchanged to first order: the null vector of
/// the position rows of J̄ on those joints.
fn index_null_motion(s: &Scenario, size: f64) -> DVector<f64> {
    let law = &s.controller().unwrap().fingers[0];
    let own = &law.joints[1..];
    let mut kin = KinematicsData::new(&s.model);
    forward_kinematics(&s.model, &mut kin, &s.initial_state.q).unwrap();
    let mut jac = Matrix6xX::zeros(s.model.nq());
    law.relative_jacobian(&s.model, &kin, &mut jac);
    let j_p = DMatrix::from_fn(3, own.len(), |r, c| jac[(r, own[c].0)]);
    let svd = (j_p.transpose() * &j_p).symmetric_eigen();
    let k = svd.eigenvalues.imin();
    let mut delta = DVector::zeros(s.model.nq());
    for (c, j) in own.iter().enumerate() {
        delta[j.0] = size * svd.eigenvectors[(c, k)];
    }
    delta
}

#[test]
fn the_position_rows_regulate_the_fingertip_position_only() {
    let s = with(&[
        ("controller.posture_kp", "0"),
        ("controller.posture_kd", "0"),
    ]);
    let full = with(&[
        ("controller.posture_kp", "0"),
        ("controller.posture_kd", "0"),
        ("controller.pose", "\"full\""),
    ]);
    let zero = DVector::zeros(s.model.nq());
    let delta = index_null_motion(&s, 1e-4);
    let (t0, dim) = torques_for(&s, &zero);
    let (t1, _) = torques_for(&s, &delta);
    assert_eq!(dim, 3);
    let (f0, dim_full) = torques_for(&full, &zero);
    let (f1, _) = torques_for(&full, &delta);
    assert_eq!(dim_full, 6);
    // A motion that keeps the tip's position changes the position law's torques only to second
    // order; the full pose law sees the tip turn.
    let (moved, moved_full) = ((&t1 - &t0).amax(), (&f1 - &f0).amax());
    assert!(moved < 1e-3 * moved_full, "{moved} vs {moved_full}");
    assert!(moved_full > 1e-6, "{moved_full}");
}

#[test]
fn the_posture_pd_adds_its_stiffness_on_the_finger_joints_alone() {
    let s = with(&[
        ("controller.posture_kp", "0"),
        ("controller.posture_kd", "0"),
    ]);
    let kp = 0.5;
    let stiff = with(&[
        ("controller.posture_kp", "0.5"),
        ("controller.posture_kd", "0"),
    ]);
    let delta = DVector::from_fn(s.model.nq(), |j, _| 1e-3 * (j as f64 + 1.0).sin());
    let (t, _) = torques_for(&s, &delta);
    let (t_posture, _) = torques_for(&stiff, &delta);
    for j in 0..s.model.nq() {
        // The arm joints (1-6) follow their joint PD; the wrist and the hand get k_p δ more.
        let expected = if j < 6 { 0.0 } else { kp * delta[j] };
        let got = t_posture[j] - t[j];
        assert!(
            (got - expected).abs() < 1e-12,
            "joint {}: {got} vs {expected}",
            j + 1
        );
    }
}

#[test]
fn a_bad_pose_selection_or_posture_gain_is_refused_with_the_field_and_the_fix() {
    for (field, value, fix) in [
        ("controller.pose", "\"orientation\"", "full"),
        ("controller.posture_kp", "-1.0", ">= 0"),
        ("controller.posture_kd", "nan", ">= 0"),
    ] {
        let o = [FieldOverride {
            path: field.into(),
            value: value.into(),
        }];
        let e = match Scenario::from_path_with(&path(), &o) {
            Ok(s) => s
                .controller()
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default(),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains(field) && e.contains(fix),
            "{field} = {value}: {e}"
        );
    }
}

#[test]
fn a_3d_control_step_on_the_position_rows_with_the_posture_pd_allocates_nothing() {
    let s = carry();
    let nq = s.model.nq();
    let (_, dim, n) = control_steps(
        s,
        &DVector::from_element(nq, 1e-3),
        &DVector::from_element(nq, 0.01),
        100,
    );
    assert_eq!(dim, 3);
    assert_eq!(n, 0, "{n} allocations in 100 control steps");
}

#[test]
fn the_claims_take_the_hands_own_joint_ranges_and_efforts() {
    let r = run();
    let own = run_claims(r, &ClaimSettings::for_scenario(carry()));
    let paper = run_claims(r, &ClaimSettings::paper());
    let find = |claims: &[Claim], figure: &str, what: &str| {
        claims
            .iter()
            .find(|c| c.figure == figure && c.statement.contains(what))
            .cloned()
            .unwrap_or_else(|| panic!("no {figure} claim on {what}"))
    };
    // The arm's joints reach 2.09 rad, inside their own ±2.8 rad but past the case study's
    // ±1.74; the arm's torques reach 22 N m, within its efforts but not an AX-12's 1.5 N m.
    for (figure, what) in [("no violation", "simulated"), ("Fig. 9", "torque")] {
        let (ours, theirs) = (find(&own, figure, what), find(&paper, figure, what));
        assert!(ours.pass, "{ours:?}");
        assert!(!theirs.pass, "{theirs:?}");
        assert!(ours.statement.contains("the model's limits"), "{ours:?}");
    }
    assert!(find(&own, "Fig. 8", "force").pass);
}

#[test]
fn a_trajectory_through_the_euler_singularity_is_refused() {
    let o = [FieldOverride {
        path: "object.trajectory".into(),
        value: r#"{ kind = "minimum_jerk", goal = { xyz = [0.59, 0.0, 0.55], rpy = [0.0, 1.56, 0.0] }, start_time = 0.5, end_time = 2.0 }"#.into(),
    }];
    let e = common::planner_setup_error(&path(), &o);
    assert!(
        e.contains("object.trajectory.goal.rpy") && e.contains("±π/2"),
        "{e}"
    );
}
