//! The numerical hazards of the method, each provoked on the case study, detected, reported
//! with its time and cause, and handled as the scenario's `[hazards]` says: logged ("continue",
//! the default) or stopping the run ("stop"). Chart exits always stop.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod fixtures;

use std::path::Path;

use ambidex::contact::{ContactMask, ContactVariable, ElasticPad, ExtendedFinger, PadReference};
use ambidex::grasp::{Grasp, GraspState};
use ambidex::hazards::{Hazard, HazardPolicy, HazardStop, OnHazard};
use ambidex::kinematics::MotionSpace;
use ambidex::model::Model;
use ambidex::planner::tasks::{SecondaryTask, TaskContext};
use ambidex::planner::{
    plan, ObjectTrajectory, Planner, PlannerError, PriorityScheme, SupervisorSettings,
    TransitionProfile,
};
use ambidex::scenario::{Scenario, PAPER_SCENARIO};
use ambidex::sim::closed_loop::{run, run_with, ClosedLoopError, ClosedLoopOptions, LoopParts};
use ambidex::spatial::placement;
use ambidex::surface::Shape;
use fixtures::{cartesian_fingers, XYZ};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector5};

/// The case study with its `[hazards]` line `old` replaced by `new`, or the error message.
fn paper_with(old: &str, new: &str) -> Result<Scenario, String> {
    assert!(
        PAPER_SCENARIO.contains(old),
        "the case study has no line {old}"
    );
    Scenario::from_toml(
        &PAPER_SCENARIO.replace(old, new),
        "hazards.toml",
        Path::new("."),
    )
    .map_err(|e| e.to_string())
}

/// The case study with j10's upper limit at 1.6 rad: the plan takes it to 1.63 rad at ~30 ms.
fn tight_j10() -> Scenario {
    let mut s = Scenario::paper().unwrap();
    s.model.joints[9].limits.upper = 1.6;
    s
}

#[test]
fn the_hazards_section_is_read_and_checked() {
    // Without a [hazards] table every hazard continues.
    let start = PAPER_SCENARIO.find("[hazards]").unwrap();
    let s =
        Scenario::from_toml(&PAPER_SCENARIO[..start], "no_hazards.toml", Path::new(".")).unwrap();
    assert_eq!(s.planner().unwrap().hazards, HazardPolicy::default());
    assert_eq!(HazardPolicy::default().joint_limit, OnHazard::Continue);
    let s = paper_with(
        "singular_step = \"continue\"\ntask_rank = \"continue\"\njoint_limit = \"continue\"",
        "singular_step = \"stop\"\ntask_rank = \"continue\"\njoint_limit = \"stop\"",
    )
    .unwrap();
    let p = s.planner().unwrap().hazards;
    assert_eq!(p.joint_limit, OnHazard::Stop);
    assert_eq!(p.singular_step, OnHazard::Stop);
    assert_eq!(p.task_rank, OnHazard::Continue);
    let e = paper_with("joint_limit = \"continue\"", "joint_limit = \"halt\"").unwrap_err();
    assert!(
        e.contains("hazards.toml") && e.contains("joint_limit"),
        "{e}"
    );
    assert!(e.contains("stop") && e.contains("continue"), "{e}");
    let e = paper_with("joint_limit = \"continue\"", "joint_limits = \"stop\"").unwrap_err();
    assert!(e.contains("joint_limit"), "no nearest-name hint: {e}");
}

#[test]
fn a_planned_joint_past_its_limit_is_logged_or_stops_the_plan() {
    let s = tight_j10();
    let mut planner = s.planner().unwrap();
    planner.duration = 0.1;
    let r = plan(&s.model, &s.grasp, &planner, &s.initial_state, 1).unwrap();
    assert!(r.hazards.joint_limits >= 1);
    let Some(Hazard::PlannedJointLimit { t, joint, q, limit }) = r
        .hazards
        .hazards
        .iter()
        .find(|h| matches!(h, Hazard::PlannedJointLimit { .. }))
    else {
        panic!("no joint-limit hazard in {:?}", r.hazards);
    };
    assert_eq!((joint.as_str(), *limit), ("j10", 1.6));
    assert!(*q > 1.6 && *t > 0.0 && *t < 0.05, "q = {q} at t = {t}");
    // Reported once per excursion, not at every step past the limit.
    assert!(r.hazards.joint_limits < 5, "{}", r.hazards.joint_limits);

    planner.hazards.joint_limit = OnHazard::Stop;
    match plan(&s.model, &s.grasp, &planner, &s.initial_state, 1) {
        Err(PlannerError::Stopped(HazardStop {
            hazard: Hazard::PlannedJointLimit {
                joint, t: t_stop, ..
            },
        })) => {
            assert_eq!(joint, "j10");
            assert_eq!(t_stop, *t);
        }
        other => panic!("expected a stop at the joint limit, got {other:?}"),
    }
    let message = PlannerError::Stopped(HazardStop {
        hazard: Hazard::PlannedJointLimit {
            t: 0.03,
            joint: "j10".into(),
            q: 1.62,
            limit: 1.6,
        },
    })
    .to_string();
    assert!(
        message.contains("t = 0.0300 s") && message.contains("'j10'"),
        "{message}"
    );
    assert!(message.contains("hazards.joint_limit"), "{message}");
}

#[test]
fn a_simulated_joint_at_its_end_stop_is_logged_or_stops_the_run() {
    let s = tight_j10();
    let options = ClosedLoopOptions {
        duration: Some(0.1),
        ..ClosedLoopOptions::default()
    };
    let r = run(&s, &options).unwrap();
    let sim: Vec<_> = r
        .hazards
        .hazards
        .iter()
        .filter_map(|h| match h {
            Hazard::SimulatedJointLimit { t, joint, q, limit } => {
                Some((*t, joint.clone(), *q, *limit))
            }
            _ => None,
        })
        .collect();
    assert!(!sim.is_empty(), "{:?}", r.hazards);
    let (t, joint, q, limit) = &sim[0];
    assert_eq!((joint.as_str(), *limit), ("j10", 1.6));
    assert!(*q > 1.6 && *t > 0.0 && *t < 0.1);
    // The end stop holds it: the simulated joint never goes far past the limit.
    let col = r.series.column("q_sim_10").unwrap();
    let max = col.iter().copied().fold(f64::MIN, f64::max);
    assert!(max < 1.6 + 0.05, "q_sim_10 reached {max}");

    // "stop" on joint limits stops at the plan's excursion first (the planner sees it before
    // the simulated joint gets there).
    let mut s = s;
    s.file.hazards.joint_limit = ambidex::scenario::file::OnHazardName::Stop;
    match run(&s, &options) {
        Err(ClosedLoopError::Planner(PlannerError::Stopped(HazardStop {
            hazard: Hazard::PlannedJointLimit { .. },
        }))) => {}
        other => panic!("expected the planner's stop, got {other:?}"),
    }
}

#[test]
fn a_lost_contact_is_logged_or_stops_the_run() {
    // A box 100 times heavier than the model's, its weight along the faces: friction cannot
    // hold it, it slides out of the grasp and the pads lose it.
    let s = Scenario::paper().unwrap();
    let run_heavy = |s: &Scenario| {
        let mut truth = s.clone();
        truth.file.object.mass *= 100.0;
        let parts = LoopParts {
            planner: s.planner().unwrap(),
            controller: s.controller().unwrap(),
            world: truth.world().unwrap(),
            settings: s.simulation_settings().unwrap(),
        };
        let options = ClosedLoopOptions {
            duration: Some(0.4),
            ..ClosedLoopOptions::default()
        };
        run_with(s, parts, &options)
    };
    let r = run_heavy(&s).unwrap();
    assert!(r.hazards.contacts_lost >= 1, "{:?}", r.hazards);
    assert_eq!(r.hazards.contacts_lost, r.contact_breaks.len());
    let first = r.contact_breaks[0].clone();
    let mut s = s;
    s.file.hazards.contact_lost = ambidex::scenario::file::OnHazardName::Stop;
    match run_heavy(&s) {
        Err(
            e @ ClosedLoopError::Stopped(HazardStop {
                hazard: Hazard::ContactLost { .. },
            }),
        ) => {
            let message = e.to_string();
            assert!(message.contains(&first.finger), "{message}");
            assert!(
                message.contains(&format!("t = {:.4} s", first.t)),
                "{message}"
            );
            assert!(message.contains("hazards.contact_lost"), "{message}");
        }
        other => panic!("expected a stop at the lost contact, got {other:?}"),
    }
}

/// Two Cartesian fingers (prismatic x, y) sliding (u) on the top and bottom faces of a box, in
/// the plane: neither a prismatic joint nor a slide on a flat face turns the object, so each
/// finger's orientation row of J̃ is zero — the main task is exactly singular (a finger that
/// has lost a direction, as a stretched one does).
fn cartesian_pair() -> (Model, Grasp, GraspState, Planner) {
    let bases = [-0.05, 0.05].map(|x| Vector3::new(x, 0.0, 0.0));
    let (model, tips) = cartesian_fingers("two-cartesian", &bases, &XYZ[..2]);
    let object = Shape::new_box(Vector3::new(0.05, 0.02, 0.02)).unwrap();
    let fingers = tips
        .iter()
        .zip(["+y", "-y"])
        .enumerate()
        .map(|(k, (tip, face))| ExtendedFinger {
            name: format!("f{k}"),
            tip_frame: *tip,
            palm_frame: *tip,
            alignment: Matrix3::identity(),
            chart: object.chart_by_name(face).unwrap(),
            pad: ElasticPad {
                rest_length: 0.0245,
                stiffness: 1000.0,
                damping: 20.0,
            },
            mask: ContactMask::new(&[ContactVariable::U]),
        })
        .collect();
    let grasp = Grasp {
        object,
        fingers,
        motion_space: MotionSpace::Planar,
        nq: model.nq(),
    };
    let state = GraspState {
        q: DVector::zeros(model.nq()),
        eta: vec![Vector5::zeros(); 2],
        delta_l: vec![0.002; 2],
    };
    let n = grasp.n_tilde();
    let planner = Planner {
        period: 1e-3,
        duration: 0.01,
        object_gain: 50.0,
        weights: DVector::from_element(n, 1.0),
        damping: 0.0,
        task_damping: 0.0,
        priority: PriorityScheme::Augmented,
        constraint_gain: 0.0,
        supervisor: SupervisorSettings {
            remove_threshold: 1.0,
            insert_threshold: 0.1,
            transition_rate: 20.0,
            transition_profile: TransitionProfile::Exponential,
        },
        tasks: Vec::new(),
        constraints: Vec::new(),
        trajectory: ObjectTrajectory::hold(
            MotionSpace::Planar,
            &placement(Matrix3::identity(), Vector3::new(0.0, 0.01, 0.0)),
        ),
        pad_references: grasp
            .fingers
            .iter()
            .map(|f| PadReference::constant(f.pad, f.pad.stiffness * 0.002))
            .collect(),
        hazards: HazardPolicy::default(),
    };
    (model, grasp, state, planner)
}

#[test]
fn a_singular_main_task_is_logged_and_stepped_over_or_stops_the_plan() {
    let (model, grasp, state, mut planner) = cartesian_pair();
    let r = plan(&model, &grasp, &planner, &state, 1).unwrap();
    // Every step is singular, every reference finite (the truncated step), and the position
    // rows are still met: the object's pose error through each finger converges in x, y.
    assert_eq!(r.hazards.singular_steps, 11, "{:?}", r.hazards);
    assert!(r.q_tilde.iter().all(|q| q.iter().all(|x| x.is_finite())));
    let Some(Hazard::SingularStep {
        t,
        ratio,
        sigma_min,
    }) = r.hazards.hazards.first()
    else {
        panic!("no singular step logged: {:?}", r.hazards);
    };
    assert_eq!(*t, 0.0);
    assert!(*ratio < 1e-12, "ratio {ratio}");
    assert_eq!(*sigma_min, 0.0, "the vanished orientation rows are dropped");
    let e0 = r.series.column("obj_err_pos_1").unwrap()[0];
    let e1 = r.series.last("obj_err_pos_1").unwrap();
    assert!(e1 < 0.7 * e0, "position error {e0} -> {e1}");

    planner.hazards.singular_step = OnHazard::Stop;
    match plan(&model, &grasp, &planner, &state, 1) {
        Err(
            e @ PlannerError::Stopped(HazardStop {
                hazard: Hazard::SingularStep { .. },
            }),
        ) => {
            let message = e.to_string();
            assert!(
                message.contains("t = 0.0000 s") && message.contains("singular"),
                "{message}"
            );
            assert!(message.contains("hazards.singular_step"), "{message}");
        }
        other => panic!("expected a stop at the singular step, got {other:?}"),
    }
}

/// A task with an error to correct and a Jacobian of zero rank: σ = 1 everywhere, σ_d = 0.
#[derive(Debug)]
struct Stuck;

impl SecondaryTask for Stuck {
    fn name(&self) -> &str {
        "stuck"
    }
    fn dim(&self) -> usize {
        1
    }
    fn evaluate(&self, _: &TaskContext, sigma: &mut [f64], _: &mut DMatrix<f64>) {
        sigma[0] = 1.0;
    }
    fn desired(&self) -> &[f64] {
        &[0.0]
    }
    fn gain(&self) -> &[f64] {
        &[10.0]
    }
    fn channels(&self) -> Vec<String> {
        vec!["stuck".into()]
    }
    fn record(&self, _: &TaskContext, out: &mut [f64]) {
        out[0] = 1.0;
    }
}

#[test]
fn a_task_of_zero_rank_is_logged_and_skipped_or_stops_the_plan() {
    // The case study with a fifth task that cannot move: logged at every step (it stays in the
    // stack), the plan otherwise the case study's; and the case study's own tasks never are.
    let s = Scenario::paper().unwrap();
    let mut planner = s.planner().unwrap();
    planner.duration = 0.05;
    let nominal = plan(&s.model, &s.grasp, &planner, &s.initial_state, 1).unwrap();
    assert_eq!(nominal.hazards.task_rank_losses, 0);
    planner.tasks.push(Box::new(Stuck));
    let r = plan(&s.model, &s.grasp, &planner, &s.initial_state, 1).unwrap();
    assert!(r.hazards.task_rank_losses > 40, "{:?}", r.hazards);
    let Some(Hazard::TaskRank { t, task }) = r.hazards.hazards.first() else {
        panic!("no rank-less task logged: {:?}", r.hazards);
    };
    assert_eq!((*t, *task), (0.0, 5));
    let q = |rec: &ambidex::planner::PlanRecord| rec.series.last("q_10").unwrap();
    assert!(
        (q(&r) - q(&nominal)).abs() < 1e-12,
        "the stuck task moved the plan"
    );

    planner.hazards.task_rank = OnHazard::Stop;
    match plan(&s.model, &s.grasp, &planner, &s.initial_state, 1) {
        Err(
            e @ PlannerError::Stopped(HazardStop {
                hazard: Hazard::TaskRank { task: 5, .. },
            }),
        ) => {
            let message = e.to_string();
            assert!(
                message.contains("task 5") && message.contains("rank zero"),
                "{message}"
            );
            assert!(message.contains("hazards.task_rank"), "{message}");
        }
        other => panic!("expected a stop at the rank-less task, got {other:?}"),
    }
}

#[test]
fn a_finger_sliding_off_its_face_stops_or_is_held_at_the_edge() {
    // Tip 3's symmetric place moved past the box's edge (u = -0.0545): it slides off the face.
    let off_face = PAPER_SCENARIO.replace("desired = [-0.03, 0.0845]", "desired = [-0.09, 0.0845]");
    let s = Scenario::from_toml(&off_face, "off_face.toml", Path::new(".")).unwrap();
    let planner = s.planner().unwrap();
    assert_eq!(planner.hazards.left_chart, OnHazard::Stop);
    match plan(&s.model, &s.grasp, &planner, &s.initial_state, 1) {
        Err(e @ PlannerError::LeftChart { .. }) => {
            let message = e.to_string();
            assert!(message.contains("finger3"), "{message}");
            assert!(message.contains("left its chart"), "{message}");
            assert!(message.contains("hazards.left_chart"), "{message}");
        }
        Ok(r) => panic!(
            "tip 3 stayed on its face: final {:?}",
            r.series.last("eta_finger3.u")
        ),
        Err(other) => panic!("expected LeftChart, got {other}"),
    }
    // "continue": the coordinate that would leave is locked at each such step, so tip 3 stays
    // on its face, stops at the edge, and every finger still sees the object where it should.
    let held = off_face.replace("left_chart = \"stop\"", "left_chart = \"continue\"");
    let s = Scenario::from_toml(&held, "held.toml", Path::new(".")).unwrap();
    let mut planner = s.planner().unwrap();
    planner.duration = 1.0;
    let r = plan(&s.model, &s.grasp, &planner, &s.initial_state, 1).unwrap();
    assert!(r.hazards.chart_holds > 100, "{:?}", r.hazards.chart_holds);
    let Some(Hazard::LeftChart { finger, .. }) = r
        .hazards
        .hazards
        .iter()
        .find(|h| matches!(h, Hazard::LeftChart { .. }))
    else {
        panic!("no chart hold logged: {:?}", r.hazards.hazards.first());
    };
    assert_eq!(finger, "finger3");
    let u = r.series.column("eta_finger3.u").unwrap();
    let lowest = u.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest >= -0.0545, "u went to {lowest}, past the edge");
    let last = r.series.last("eta_finger3.u").unwrap();
    assert!(
        last < -0.0535,
        "tip 3 stopped at u = {last}, short of the edge"
    );
    for i in 1..=4 {
        let e = r.series.last(&format!("obj_err_pos_{i}")).unwrap();
        assert!(e < 1e-6, "finger {i}'s object position error {e}");
    }
}

#[test]
fn a_planner_without_one_pad_reference_per_finger_is_refused() {
    let (model, grasp, state, mut planner) = cartesian_pair();
    planner.pad_references.pop();
    match plan(&model, &grasp, &planner, &state, 1) {
        Err(PlannerError::PadReferences {
            got: 1,
            expected: 2,
        }) => {}
        other => panic!("expected PadReferences {{ got: 1, expected: 2 }}, got {other:?}"),
    }
}
