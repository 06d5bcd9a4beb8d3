//! The simulator, the controller and the whole closed loop on the paper's case study:
//! `sim/rk4_step` (one RK4 step of the world, four evaluations of the robot's and the object's
//! dynamics with the pads), `control/step` (one step of (40) for the four fingers and the arm
//! PD), `closed_loop/case_study` (the 4 s task: 4000 planner steps, 20 000 control and RK4 steps,
//! recording); and the same three on the 3D hand carrying a ball (`scenarios/ball_carry.toml`,
//! 23 joints, the general dynamics): `sim/rk4_step_3d`, `control/step_3d`,
//! `closed_loop/ball_carry` (2.5 s: 2500 planner, 12 500 control and RK4 steps); and
//! `sim/rk4_step_robot_arm_hand`, one RK4 step of the shared arm_hand.urdf alone
//! (`World::robot_only`, gravity, no torques; MuJoCo's counterpart in tools/speed). Run:
//! `cargo bench -p ambidex --bench sim`.

// `criterion_group!` defines an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use ambidex::control::{Measurement, Reference, TipForce};
use ambidex::model::model_from_urdf_file;
use ambidex::scenario::Scenario;
use ambidex::sim::closed_loop::{run, ClosedLoopOptions};
use ambidex::sim::{forward, step, SimData, SimState, World};
use ambidex::spatial::Placement;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Vector3};

fn benches(c: &mut Criterion) {
    let paper = match Scenario::paper() {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    bench_scenario(c, &paper, ["rk4_step", "step", "case_study"]);
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/ball_carry.toml");
    let carry = match Scenario::from_path(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    bench_scenario(c, &carry, ["rk4_step_3d", "step_3d", "ball_carry"]);
    bench_robot_alone(c);
}

/// `sim/rk4_step_robot_arm_hand`: the robot of scenarios/arm_hand.urdf (a copy of the shared
/// model) falling under gravity from q = 0, restarted every 1000 steps (0.2 s).
fn bench_robot_alone(c: &mut Criterion) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/arm_hand.urdf");
    let urdf = match model_from_urdf_file(&path) {
        Ok(u) => u,
        Err(e) => panic!("{e}"),
    };
    let world = match World::robot_only(urdf.model, Vector3::new(0.0, 0.0, -9.81), 2e-4) {
        Ok(w) => w,
        Err(e) => panic!("{e}"),
    };
    let nq = world.model.nq();
    let start = SimState::at_rest(&world, &DVector::zeros(nq), &Placement::identity());
    let tau = DVector::zeros(nq);
    rk4_bench(c, "rk4_step_robot_arm_hand", &world, &start, &tau);
}

/// `sim/{name}`: one RK4 step of `world` under the held torques `tau`, from `start`, restarted
/// every 1000 steps so the state stays near it.
fn rk4_bench(c: &mut Criterion, name: &str, world: &World, start: &SimState, tau: &DVector<f64>) {
    let mut data = SimData::new(world);
    let mut state = start.clone();
    if let Err(e) = forward(world, &mut data, &mut state) {
        panic!("{e}");
    }
    let mut group = c.benchmark_group("sim");
    let mut n = 0;
    group.bench_function(name, |b| {
        b.iter(|| {
            n += 1;
            if n % 1000 == 0 {
                state.clone_from(start);
                let _ = forward(world, &mut data, &mut state);
            }
            let _ = step(world, &mut data, black_box(&mut state), tau);
        })
    });
    group.finish();
}

/// The three benchmarks on scenario `s`, named `sim/{names[0]}`, `control/{names[1]}`,
/// `closed_loop/{names[2]}`.
fn bench_scenario(c: &mut Criterion, s: &Scenario, names: [&str; 3]) {
    let world = match s.world() {
        Ok(w) => w,
        Err(e) => panic!("{e}"),
    };
    let controller = match s.controller() {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };

    // sim: an RK4 step from the initial grasp, under the controller's torques at that state (held),
    // restarting every 1000 steps so the state stays in the grasp.
    let mut data = SimData::new(&world);
    let start = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
    let mut state = start.clone();
    if let Err(e) = forward(&world, &mut data, &mut state) {
        panic!("{e}");
    }
    let mut ws = controller.workspace(&s.model);
    let mut cs = controller.initial_state();
    let mut tau = DVector::zeros(s.model.nq());
    let tips: Vec<TipForce> = data.sensors.contacts.iter().map(TipForce::from).collect();
    let q_d = s.initial_state.q.clone();
    let v_d = DVector::zeros(s.model.nq());
    let reference = Reference {
        q: &q_d,
        v: &v_d,
        forces: None,
    };
    let measured_q = data.sensors.q.clone();
    let measured_v = data.sensors.v.clone();
    let measured = Measurement {
        q: &measured_q,
        v: &measured_v,
        tips: &tips,
    };
    if let Err(e) = controller.step(&s.model, &mut ws, &mut cs, &reference, &measured, &mut tau) {
        panic!("{e}");
    }
    rk4_bench(c, names[0], &world, &start, &tau);

    // control: the whole controller at the initial grasp.
    let mut group = c.benchmark_group("control");
    group.bench_function(names[1], |b| {
        b.iter(|| {
            let _ = controller.step(
                &s.model,
                &mut ws,
                &mut cs,
                black_box(&reference),
                black_box(&measured),
                &mut tau,
            );
        })
    });
    group.finish();

    // closed_loop: the whole run (set-up of the planner, controller and world
    // included, about 1 % of it).
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(8));
    group.bench_function(names[2], |b| {
        b.iter(|| {
            let r = run(black_box(s), &ClosedLoopOptions::default());
            assert!(r.is_ok());
        })
    });
    group.finish();
}

criterion_group!(sim_benches, benches);
criterion_main!(sim_benches);
