//! The case study from a start outside the fingers' safety distance
//! (`scenarios/paper_collision.toml`): the collision cost of Fig. 6(c) first rises, the
//! supervisor removes tasks 2 and 3 and reinserts them, and every other claim of Figs. 5-10
//! holds, planner and closed loop, except Fig. 6(a)'s exact pattern (task 3 is removed, not 4:
//! the README says why).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::OnceLock;

mod common;

use ambidex::claims::{closed_loop_claims, planner_claims, ClaimSettings};
use ambidex::planner::{plan, PlanRecord, StackEvent};
use ambidex::scenario::{FieldOverride, Scenario};
use ambidex::sim::closed_loop::{self, ClosedLoopOptions};

fn load(sets: &[FieldOverride]) -> (Scenario, PlanRecord) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper_collision.toml");
    let s = Scenario::from_path_with(&path, sets).unwrap();
    let p = s.planner().unwrap();
    let r = plan(&s.model, &s.grasp, &p, &s.initial_state, 1).unwrap();
    (s, r)
}

fn planned() -> &'static (Scenario, PlanRecord) {
    static RUN: OnceLock<(Scenario, PlanRecord)> = OnceLock::new();
    RUN.get_or_init(|| load(&[]))
}

fn column(r: &PlanRecord, name: &str) -> Vec<f64> {
    r.series
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn peak(v: &[f64]) -> (usize, f64) {
    v.iter().copied().enumerate().fold(
        (0, f64::NEG_INFINITY),
        |b, (i, x)| if x > b.1 { (i, x) } else { b },
    )
}

/// The distance from tip 4 to tip 2 along the bottom face at every sample (m): tip 2 is held
/// at x = -30 mm, and the face's chart is u = x + 54.5 mm.
fn tip_4_to_tip_2(r: &PlanRecord) -> Vec<f64> {
    column(r, "eta_finger4.u")
        .iter()
        .map(|u| u - 0.0545 + 0.03)
        .collect()
}

#[test]
fn fig6c_the_collision_cost_starts_at_zero_rises_then_returns_to_zero() {
    let (s, r) = planned();
    let cost = column(r, "cost_collision");
    assert_eq!(cost[0], 0.0, "the tips start outside d_s");
    let (k, max) = peak(&cost);
    // The rise is tip 4 closing on tip 2 to 44 mm, inside d_s = 50 mm.
    assert!(k > 0 && max > 1.0, "peak {max} at sample {k}");
    let gap = tip_4_to_tip_2(r);
    assert!(gap[0] > 0.05, "tip 4 starts {} m from tip 2", gap[0]);
    let closest = gap.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(closest < 0.045, "{closest}");
    assert!(*cost.last().unwrap() < 1e-3 * max);
    // The rise reached C̄: C_Σ = γ_JL C_JL + γ_CA C_CA of (30), recorded as `c_sigma`, passed
    // the removal threshold.
    let planner = s.planner().unwrap();
    let (limits, collision) = (&planner.constraints[0], &planner.constraints[1]);
    assert_eq!(
        (limits.name(), collision.name()),
        ("joint_limits", "collision")
    );
    let c_sigma = column(r, "c_sigma");
    for ((c, jl), ca) in c_sigma
        .iter()
        .zip(column(r, "cost_joint_limits"))
        .zip(&cost)
    {
        let sum = limits.weight() * jl + collision.weight() * ca;
        assert!((c - sum).abs() <= 1e-15 * sum, "{c} vs {sum}");
    }
    assert!(peak(&c_sigma).1 > planner.supervisor.remove_threshold);
}

#[test]
fn the_rise_is_task_4s_doing_without_it_the_cost_stays_zero() {
    // The manipulability task moves gripper 2's joints; with the box held that slides tip 4
    // towards tip 2 while the moment and symmetric-placement tasks would move it away.
    assert!(peak(&column(&planned().1, "cost_collision")).1 > 1.0);
    let (_, r) = load(&common::overrides(&[("planner.tasks[2].gain", "1e-9")]));
    let cost = column(&r, "cost_collision");
    assert!(cost.iter().all(|c| *c == 0.0), "{:?}", peak(&cost));
}

#[test]
fn fig6a_tasks_2_and_3_are_removed_while_the_collision_cost_is_up_and_reinserted() {
    let (_, r) = planned();
    let count = |h: usize, removed: bool| {
        r.events
            .iter()
            .filter(|e: &&StackEvent| e.task == h && e.removed == removed)
            .count()
    };
    for h in [2, 3] {
        assert_eq!((count(h, true), count(h, false)), (1, 1), "{:?}", r.events);
    }
    assert_eq!(count(4, true), 0, "{:?}", r.events);
    let t = column(r, "t");
    let cost = column(r, "cost_collision");
    for e in r.events.iter().filter(|e| e.removed) {
        let k = t.iter().position(|x| (x - e.t).abs() < 1e-9).unwrap();
        assert!(cost[k] > 0.0, "task {} removed at {}", e.task, e.t);
    }
    for h in 2..=4 {
        assert_eq!(*column(r, &format!("stack_{h}")).last().unwrap(), 1.0);
    }
}

#[test]
fn fig6b_the_joint_limit_cost_rises_from_zero_and_returns_to_zero() {
    let (_, r) = planned();
    let cost = column(r, "cost_joint_limits");
    let (k, max) = peak(&cost);
    assert_eq!(cost[0], 0.0);
    assert!(k > 0 && max > 1e-4, "peak {max} at sample {k}");
    assert!(*cost.last().unwrap() < 1e-3 * max);
}

#[test]
fn the_planner_claims_table_meets_all_but_the_exact_pattern_of_fig6a() {
    let (s, r) = planned();
    let claims = planner_claims(&r.series, &r.events, &ClaimSettings::for_scenario(s));
    assert_eq!(claims.len(), 9, "{claims:#?}");
    for c in &claims {
        assert_eq!(c.pass, c.figure != "Fig. 6(a) pattern", "{c:?}");
    }
}

#[test]
fn every_closed_loop_claim_holds() {
    let (s, _) = planned();
    let r = closed_loop::run(s, &ClosedLoopOptions::default()).unwrap();
    let claims = closed_loop_claims(
        &r.series,
        r.contact_breaks.len(),
        r.saturated_steps,
        &ClaimSettings::for_scenario(s),
    );
    assert_eq!(claims.len(), 5, "{claims:#?}");
    for c in &claims {
        assert!(c.pass, "{c:?}");
    }
}
