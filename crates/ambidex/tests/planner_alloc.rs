//! `Planner::step` "allocates nothing" (clik.rs): checked with a counting global allocator on
//! the case study. Counting is per thread (the test harness allocates on its own threads), and
//! when a step does allocate, the public pieces a step is made of are counted one by one so
//! the message says which one.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ambidex::grasp::GraspKinematics;
use ambidex::planner::tasks::TaskContext;
use ambidex::planner::{
    MainTaskQr, Planner, PlannerState, PlannerWorkspace, PriorityScheme, RowSpace, RANK_TOLERANCE,
};
use ambidex::scenario::Scenario;
use nalgebra::{DMatrix, DVector};

mod common;

use common::allocations;

/// Per-phase allocation counts of one step's ingredients at `st`, for the failure message.
fn phases(s: &Scenario, p: &Planner, st: &PlannerState) -> String {
    let (model, grasp) = (&s.model, &s.grasp);
    let n = grasp.n_tilde();
    let mut gk = GraspKinematics::new(model, grasp);
    gk.update(model, grasp, &st.grasp).unwrap();
    let mut out = Vec::new();
    let (a, _) = allocations(|| gk.update(model, grasp, &st.grasp).unwrap());
    out.push(format!("GraspKinematics::update: {a}"));
    let mut x = [0.0; 6];
    let mut xd = [0.0; 6];
    let d = grasp.motion_space.dim();
    let (a, _) = allocations(|| p.trajectory.sample(st.t, &mut x[..d], &mut xd[..d]));
    out.push(format!("ObjectTrajectory::sample: {a}"));
    let mut e = vec![0.0; d];
    let (a, _) = allocations(|| {
        grasp
            .motion_space
            .pose_error(&x[..d], &gk.x_o.as_slice()[..d], &mut e);
        grasp.motion_space.pose_rate_map(&gk.x_o.as_slice()[..d])
    });
    out.push(format!("MotionSpace::pose_error + pose_rate_map: {a}"));
    let ctx = TaskContext {
        model,
        grasp,
        state: &st.grasp,
        kinematics: &gk,
        object_targets: &[],
    };
    for t in &p.tasks {
        let mut sigma = vec![0.0; t.dim()];
        let mut j = DMatrix::zeros(t.dim(), n);
        let (a, _) = allocations(|| {
            t.evaluate(&ctx, &mut sigma, &mut j);
            t.desired().len() + t.gain().len()
        });
        out.push(format!("task '{}' evaluate/desired/gain: {a}", t.name()));
    }
    let mut g = DVector::zeros(n);
    for c in &p.constraints {
        let (a, _) = allocations(|| {
            c.add_gradient(&ctx, c.weight(), &mut g);
            c.cost(&ctx)
        });
        out.push(format!("constraint '{}' cost/add_gradient: {a}", c.name()));
    }
    let mut rs = RowSpace::new(n, 32, RANK_TOLERANCE);
    let j = gk.j_tilde.clone();
    let b = DVector::from_element(j.nrows(), 0.1);
    let mut y = DVector::zeros(n);
    let (a, _) = allocations(|| {
        rs.clear(n);
        rs.add_rows(&j, j.nrows(), true, 0.0, 1.0);
        rs.add_rows(&j, 3, false, 1e-3, 0.5);
        rs.solve_first_block(&b, &mut y);
        rs.project_out(y.as_mut_slice());
    });
    out.push(format!(
        "RowSpace clear/add_rows/solve_first_block/project_out: {a}"
    ));
    let mut qr = MainTaskQr::new(model, grasp, RANK_TOLERANCE);
    let w = DVector::from_element(n, 1.0);
    let mut z = DVector::zeros(n);
    let (a, _) = allocations(|| {
        qr.factorize(&j, &w);
        qr.solve(&b, &mut y);
        qr.reduce(y.as_slice(), z.as_mut_slice());
        qr.expand_add(z.as_slice(), y.as_mut_slice());
    });
    out.push(format!("MainTaskQr factorize/solve/reduce/expand_add: {a}"));
    let mut q = DVector::zeros(n);
    let mut gs = st.grasp.clone();
    let (a, _) = allocations(|| {
        grasp.pack(&st.grasp, &mut q);
        grasp.unpack(&q, &mut gs);
        gs.copy_from(&st.grasp);
    });
    out.push(format!("Grasp::pack/unpack + GraspState::copy_from: {a}"));
    let mut tasks = st.tasks.clone();
    let (a, _) = allocations(|| {
        for t in &mut tasks {
            t.advance(
                p.supervisor.transition_rate,
                p.supervisor.transition_profile,
                p.period,
            );
        }
    });
    out.push(format!("TaskStatus::advance: {a}"));
    out.join("\n  ")
}

/// Warm up 5 steps, then count the allocations of `steps` more; returns the number of stack
/// changes among them.
fn check(p: &Planner, steps: usize) -> usize {
    let s = Scenario::paper().unwrap();
    let mut ws = PlannerWorkspace::new(&s.model, &s.grasp, p);
    let mut st = p.initial_state(&s.grasp, &s.initial_state);
    for _ in 0..5 {
        p.step(&s.model, &s.grasp, &mut ws, &mut st).unwrap();
    }
    let mut events = 0;
    let mut per_step = Vec::with_capacity(steps);
    for _ in 0..steps {
        let before = st.clone();
        let (a, report) = allocations(|| p.step(&s.model, &s.grasp, &mut ws, &mut st).unwrap());
        events += usize::from(report.removed.is_some()) + usize::from(report.inserted.is_some());
        per_step.push((a, before));
    }
    let total: usize = per_step.iter().map(|(a, _)| a).sum();
    if total > 0 {
        let (k, (a, at)) = per_step
            .iter()
            .enumerate()
            .find(|(_, (a, _))| *a > 0)
            .unwrap();
        panic!(
            "{steps} planner steps ({:?}, damping {}) allocated {total} times; first at step {} (t = {:.3} s, {a} allocations). Per phase at that state:\n  {}",
            p.priority,
            p.damping,
            k + 5,
            at.t,
            phases(&s, p, at)
        );
    }
    events
}

#[test]
fn planner_step_allocates_nothing_on_the_case_study() {
    let s = Scenario::paper().unwrap();
    let p = s.planner().unwrap();
    assert_eq!(p.priority, PriorityScheme::Successive);
    // Steps 5-205 span the stack changes at t = 24, 25, 67, 68 ms: the removal and
    // reinsertion paths (predictions (32), (36), the metric (35)) are counted too.
    let events = check(&p, 200);
    assert!(
        events >= 4,
        "only {events} stack changes in the counted steps"
    );
}

#[test]
fn planner_step_allocates_nothing_with_the_augmented_scheme() {
    let s = Scenario::paper().unwrap();
    let mut p = s.planner().unwrap();
    p.priority = PriorityScheme::Augmented;
    check(&p, 200);
}

#[test]
fn the_counter_sees_allocations() {
    let (a, v) = allocations(|| vec![1u8; 100]);
    assert!(a >= 1 && v.len() == 100);
    let (a, _) = allocations(|| 1 + 1);
    assert_eq!(a, 0);
}

/// `Planner::damping > 0` (the damped main-task inverse) goes through clik.rs
/// `damped_rows_solve`, a Cholesky factor of the Gram matrix in the workspace.
#[test]
fn planner_step_allocates_nothing_with_a_damped_main_task() {
    let s = Scenario::paper().unwrap();
    let mut p = s.planner().unwrap();
    p.damping = 1e-4;
    check(&p, 50);
}
