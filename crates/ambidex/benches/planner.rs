//! Planner timings on the case study (`Scenario::paper()`): one CLIK step (39) with the
//! supervisor, the grasp kinematics (25) it starts from, and the whole 4 s planner-only run
//! (4001 steps, recorded). Target: 5 µs per step; measured 4.47-4.63 µs (median of each run,
//! 2026-12-13, interleaved with ae86301's 4.97-5.31 µs: ratio 0.90). And one step of the 3D
//! scenario `scenarios/ball.toml` (24 main-task rows, 23 joints, 16 contact variables): 11.1 µs
//! (2026-12-14, with clik_step at 4.49 µs in the same run). And of `scenarios/dual_hand.toml`
//! (49 joints, two hands, 24 main-task rows, 15 contact variables, two tasks, three
//! constraints): 26.1 µs (2026-12-22, with clik_step at 5.94 µs in the same run, on a machine
//! about 1.2 times slower than the one of the figures above). Run:
//! `cargo bench -p ambidex --bench planner -- --warm-up-time 1 --measurement-time 3`.

// `criterion_group!` defines an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use ambidex::grasp::GraspKinematics;
use ambidex::planner::{plan, Planner, PlannerState, PlannerWorkspace};
use ambidex::scenario::Scenario;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

/// Steps before the timed one: t = 0.1 s, every task in the stack and ρ still rising, after
/// the case study's removals and reinsertions (25-80 ms).
const WARM_UP_STEPS: usize = 100;

/// The scenario's planner, its workspace and its state after `WARM_UP_STEPS` steps.
fn warmed(s: &Scenario) -> (Planner, PlannerWorkspace, PlannerState) {
    let planner = match s.planner() {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    let (model, grasp) = (&s.model, &s.grasp);
    let mut ws = PlannerWorkspace::new(model, grasp, &planner);
    let mut warm = planner.initial_state(grasp, &s.initial_state);
    for _ in 0..WARM_UP_STEPS {
        if let Err(e) = planner.step(model, grasp, &mut ws, &mut warm) {
            panic!("{e}");
        }
    }
    assert!(
        warm.tasks.iter().all(|t| t.in_stack),
        "the warmed-up state should have every task in the stack"
    );
    (planner, ws, warm)
}

/// A scenario of `scenarios/`.
fn scenario_file(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    match Scenario::from_path(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// One planner step of `s` from its warmed-up state, as `name`.
fn bench_step(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    s: &Scenario,
) {
    let (planner, mut ws, warm) = warmed(s);
    group.bench_function(name, |b| {
        b.iter_batched(
            || warm.clone(),
            |mut st| {
                let r = planner.step(&s.model, &s.grasp, &mut ws, &mut st);
                (black_box(r), st)
            },
            BatchSize::SmallInput,
        )
    });
}

fn bench_planner(c: &mut Criterion) {
    let s = match Scenario::paper() {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let (model, grasp) = (&s.model, &s.grasp);
    let (planner, _, warm) = warmed(&s);
    let mut group = c.benchmark_group("planner");
    bench_step(&mut group, "clik_step", &s);
    bench_step(&mut group, "clik_step_ball_3d", &scenario_file("ball.toml"));
    bench_step(
        &mut group,
        "clik_step_dual_hand",
        &scenario_file("dual_hand.toml"),
    );
    let mut gk = GraspKinematics::new(model, grasp);
    group.bench_function("grasp_kinematics_update", |b| {
        b.iter(|| gk.update(model, grasp, black_box(&warm.grasp)))
    });
    group.sample_size(10);
    group.bench_function("plan_4s", |b| {
        b.iter(|| plan(model, grasp, &planner, black_box(&s.initial_state), 1))
    });
    group.finish();
}

criterion_group!(benches, bench_planner);
criterion_main!(benches);
