//! The planner half of the paper's case study (Figs. 5-6), as assertions on the recorded time
//! history of the built-in scenario (`scenarios/paper.toml`); the claims are
//! ../shared/CASE-STUDY.md's.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::OnceLock;

use ambidex::planner::{plan, PlanRecord};
use ambidex::scenario::Scenario;

fn case_study() -> &'static (Scenario, PlanRecord) {
    static RUN: OnceLock<(Scenario, PlanRecord)> = OnceLock::new();
    RUN.get_or_init(|| {
        let s = Scenario::paper().unwrap();
        let p = s.planner().unwrap();
        let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
        (s, r)
    })
}

fn column(name: &str) -> Vec<f64> {
    case_study()
        .1
        .series
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn last(name: &str) -> f64 {
    *column(name).last().unwrap()
}

fn peak(name: &str) -> (usize, f64) {
    column(name)
        .into_iter()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |b, (i, x)| if x > b.1 { (i, x) } else { b },
        )
}

/// Times of stack changes, with the insertion of every task at t = 0 (38).
fn change_times() -> Vec<f64> {
    let mut t = vec![0.0];
    t.extend(case_study().1.events.iter().map(|e| e.t));
    t
}

#[test]
fn fig5_object_pose_error_of_every_extended_finger_vanishes() {
    let t = column("t");
    for i in 1..=4 {
        for kind in ["pos", "ori"] {
            let name = format!("obj_err_{kind}_{i}");
            let (k, max) = peak(&name);
            assert!(max < 1e-4, "{name} peaks at {max}");
            assert!(last(&name) < 1e-6, "{name} ends at {}", last(&name));
            // A peak above round-off sits at a stack change (within 30 ms).
            if max < 1e-12 {
                continue;
            }
            let near = change_times().iter().any(|c| (t[k] - c).abs() < 0.03);
            assert!(
                near,
                "{name} peaks at t = {} away from any stack change",
                t[k]
            );
        }
    }
}

#[test]
fn fig6a_supervisor_removes_tasks_2_and_4_and_reinserts_them_task_3_never() {
    let events = &case_study().1.events;
    let removed = |h: usize| events.iter().filter(|e| e.task == h && e.removed).count();
    let inserted = |h: usize| events.iter().filter(|e| e.task == h && !e.removed).count();
    assert!(removed(2) >= 1 && inserted(2) == removed(2), "{events:?}");
    assert!(removed(4) >= 1 && inserted(4) == removed(4), "{events:?}");
    assert_eq!(removed(3), 0, "{events:?}");
    // Every task is back in the stack at the end, at full gain.
    for h in 2..=4 {
        assert_eq!(last(&format!("stack_{h}")), 1.0);
        assert!(last(&format!("rho_{h}")) > 0.999);
    }
    // Each removal happened because a constraint was about to be violated: the constraint cost
    // was positive then.
    let t = column("t");
    let cost: Vec<f64> = column("cost_joint_limits")
        .iter()
        .zip(column("cost_collision"))
        .map(|(a, b)| a + b)
        .collect();
    for e in events.iter().filter(|e| e.removed) {
        let k = t.iter().position(|x| (x - e.t).abs() < 1e-9).unwrap();
        assert!(
            cost[k] > 0.0,
            "task {} removed at {} with no constraint active",
            e.task,
            e.t
        );
    }
}

#[test]
fn fig6b_joint_limit_cost_rises_then_falls_to_zero() {
    let (k, max) = peak("cost_joint_limits");
    assert!(
        max > 0.0 && k > 0,
        "the joint-limit cost never rises (peak {max} at sample {k})"
    );
    assert_eq!(column("cost_joint_limits")[0], 0.0);
    assert!(last("cost_joint_limits") < 1e-3 * max);
}

#[test]
fn fig6c_collision_cost_falls_to_zero() {
    // Tips 3 and 4 start inside the safety distance of tips 1 and 2; see the README for why a
    // tip-to-tip cost cannot first rise in this reconstruction.
    let (_, max) = peak("cost_collision");
    assert!(max > 0.0);
    assert!(last("cost_collision") < 1e-3 * max);
}

#[test]
fn fig6d_moment_residual_converges() {
    let eps = column("eps_m");
    assert!(eps[0] > 1e-6, "ε_m starts at {}", eps[0]);
    assert!(last("eps_m") < 1e-3 * eps[0]);
    assert!(
        column("eps_f").iter().all(|x| x.abs() < 1e-20),
        "ε_f is identically zero for the box"
    );
}

#[test]
fn fig6e_symmetric_placement_is_reached() {
    assert!(last("sigma_s3") < 5e-4, "{}", last("sigma_s3"));
    assert!(last("sigma_s4") < 5e-4, "{}", last("sigma_s4"));
    assert!(column("sigma_s3")[0] > 0.01);
}

#[test]
fn fig6f_every_manipulability_ends_at_or_above_its_target() {
    for (i, w_d) in [1.80, 1.30, 1.80, 1.30].iter().enumerate() {
        let w = last(&format!("w_{}", i + 1));
        assert!(w >= w_d - 0.01, "w_{} = {w} below {w_d}", i + 1);
    }
}

#[test]
fn no_constraint_is_violated() {
    for j in 1..=14 {
        let max = column(&format!("q_{j}"))
            .iter()
            .map(|q| q.abs())
            .fold(0.0, f64::max);
        assert!(max < 1.74, "q_{j} reaches {max} rad");
    }
    let clearance = case_study()
        .0
        .file
        .planner
        .as_ref()
        .unwrap()
        .physical_clearance
        .unwrap();
    let min = column("min_finger_distance")
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!(min > clearance, "tips come within {min} m");
}

#[test]
fn final_tips_3_and_4_lie_on_one_line_symmetric_to_tips_1_and_2() {
    // Fig. 10: x3 = x4 = -x1 = -x2 on the box (top face u = -x, bottom face u = x - 0.0545).
    let s = &case_study().0;
    let x1 = -s.initial_state.eta[0][0];
    let x2 = s.initial_state.eta[1][0] - 0.0545;
    let x3 = -last("eta_finger3.u");
    let x4 = last("eta_finger4.u") - 0.0545;
    assert!((x1 - x2).abs() < 1e-12);
    assert!((x3 - x4).abs() < 5e-4, "{x3} {x4}");
    assert!((x3 + x1).abs() < 5e-4, "{x3} {x1}");
}

#[test]
fn the_claims_table_agrees_with_these_tests() {
    use ambidex::claims::{planner_claims, ClaimSettings};
    let (_, r) = case_study();
    let claims = planner_claims(&r.series, &r.events, &ClaimSettings::paper());
    assert_eq!(claims.len(), 9, "{claims:#?}");
    for c in &claims {
        // Fig. 6(c)'s "first rises" is the one claim this start does not give (see the README;
        // scenarios/paper_collision.toml gives it): its "returns to zero" half is asserted above.
        let expected = c.figure != "Fig. 6(c)";
        assert_eq!(c.pass, expected, "{c:?}");
    }
}
