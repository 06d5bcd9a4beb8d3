//! The closed loop of `ambidex run`, composed by hand from the library's parts: the planner (39)
//! at its period, the reference between its samples, the controller (40) at the control period
//! and the simulator's RK4 steps, each with its workspace allocated once. Swap one part for your
//! own (a controller, a simulator or the real robot) and keep the rest.
//!
//! ```sh
//! cargo run --release --example closed_loop_by_hand [SCENARIO]
//! ```
//!
//! It runs 0.5 s of the scenario (default: the case study) and prints the normal forces every
//! 0.1 s. Then it runs `closed_loop::run` for the same time and says whether the two histories
//! are the same bit for bit (exit code 1 if not). `tests/loop_by_hand.rs` checks that too.
//!
//! The scenario's hazard policy (`hazards.*`) is not applied here: this loop stops on errors
//! only, where `closed_loop::run` also stops on a hazard the scenario says to stop on
//! (`ambidex::planner::log_step_hazards`).

use std::error::Error;
use std::process::ExitCode;

use ambidex::control::{Measurement, Reference, TipForce};
use ambidex::planner::PlannerWorkspace;
use ambidex::scenario::Scenario;
use ambidex::sim::closed_loop::{self, controls_per_plan, ClosedLoopOptions};
use ambidex::sim::reference::{Interpolation, ReferenceGenerator};
use ambidex::sim::{forward, step, SimData, SimState};
use nalgebra::DVector;

/// One recorded control instant: what `ambidex run` records as `t`, `q_sim_*`, `tau_*` and
/// `f_n_*`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// The simulated joints.
    pub q: DVector<f64>,
    /// The torques applied over the next control period.
    pub tau: DVector<f64>,
    /// Each fingertip's normal force (N).
    pub normal_forces: Vec<f64>,
}

/// Runs `duration` s of `scenario` in closed loop, part by part, and records every
/// `simulation.record_every`-th control instant (and the last), as `closed_loop::run` does.
pub fn loop_by_hand(scenario: &Scenario, duration: f64) -> Result<Vec<Sample>, Box<dyn Error>> {
    scenario.require_determinate()?;
    let (model, grasp) = (&scenario.model, &scenario.grasp);
    let planner = scenario.planner()?;
    let controller = scenario.controller()?;
    let world = scenario.world()?;
    let settings = scenario.simulation_settings()?;

    // How the periods nest: the planner every P control periods, S RK4 steps per control.
    let per_plan = controls_per_plan(planner.period, settings.control_period)?;
    let steps = settings.steps_per_control();
    let every = settings.record_every.max(1);
    let controls = (duration / settings.control_period).round() as usize;

    // The parts' states and workspaces, allocated once.
    let mut plan_ws = PlannerWorkspace::new(model, grasp, &planner);
    let mut plan = planner.initial_state(grasp, &scenario.initial_state);
    let mut before = plan.clone();
    let mut reference = ReferenceGenerator::new(
        Interpolation::Hermite,
        planner.period,
        &scenario.initial_state.q,
    );
    let mut ctrl_ws = controller.workspace(model);
    let mut ctrl = controller.initial_state();
    let mut data = SimData::new(&world);
    let mut state = SimState::at_rest(&world, &scenario.initial_state.q, &scenario.object_pose);
    forward(&world, &mut data, &mut state)?;

    let nq = model.nq();
    let (mut q_d, mut v_d, mut v_plan) =
        (DVector::zeros(nq), DVector::zeros(nq), DVector::zeros(nq));
    let mut tau = DVector::zeros(nq);
    let mut tips = vec![TipForce::default(); grasp.fingers.len()];
    // |f_d(t)| when the scenario schedules the forces (a passing); else each law's own f_d.
    let scheduled = scenario.schedules_forces();
    let mut forces = vec![0.0; grasp.fingers.len()];
    let mut record = Vec::with_capacity(controls / every + 2);

    for c in 0..=controls {
        let t = state.t;
        if c % per_plan == 0 {
            // One planner step from q̃_d(κ); the reference takes q_d(κ) and its rate.
            before.copy_from(&plan);
            planner.step(model, grasp, &mut plan_ws, &mut plan)?;
            v_plan.copy_from(&plan.q_tilde_dot.rows(0, nq));
            reference.push(before.t, &before.grasp.q, &v_plan);
        }
        reference.sample(t, &mut q_d, &mut v_d);
        for (tip, sensor) in tips.iter_mut().zip(&data.sensors.contacts) {
            *tip = TipForce::from(sensor);
        }
        for (f, r) in forces.iter_mut().zip(&scenario.pad_references) {
            *f = r.force_magnitude(t);
        }
        let refs = Reference {
            q: &q_d,
            v: &v_d,
            forces: scheduled.then_some(forces.as_slice()),
        };
        let measured = Measurement {
            q: &data.sensors.q,
            v: &data.sensors.v,
            tips: &tips,
        };
        controller.step(model, &mut ctrl_ws, &mut ctrl, &refs, &measured, &mut tau)?;
        if c % every == 0 || c == controls {
            record.push(Sample {
                t,
                q: data.sensors.q.clone(),
                tau: tau.clone(),
                normal_forces: data
                    .sensors
                    .contacts
                    .iter()
                    .map(|s| s.normal_force)
                    .collect(),
            });
        }
        if c == controls {
            break;
        }
        for _ in 0..steps {
            step(&world, &mut data, &mut state, &tau)?;
        }
    }
    Ok(record)
}

/// The closed-loop run's record as [`Sample`]s, for the comparison.
pub fn closed_loop_samples(
    scenario: &Scenario,
    duration: f64,
) -> Result<Vec<Sample>, Box<dyn Error>> {
    let options = ClosedLoopOptions {
        duration: Some(duration),
        ..ClosedLoopOptions::default()
    };
    let run = closed_loop::run(scenario, &options)?;
    let column = |name: String| {
        run.series
            .column(&name)
            .ok_or_else(|| format!("the closed loop recorded no column {name}"))
    };
    let t = column("t".into())?;
    let (nq, nf) = (scenario.model.nq(), scenario.grasp.fingers.len());
    let q: Vec<Vec<f64>> = (1..=nq)
        .map(|j| column(format!("q_sim_{j}")))
        .collect::<Result<_, _>>()?;
    let tau: Vec<Vec<f64>> = (1..=nq)
        .map(|j| column(format!("tau_{j}")))
        .collect::<Result<_, _>>()?;
    let f_n: Vec<Vec<f64>> = (1..=nf)
        .map(|i| column(format!("f_n_{i}")))
        .collect::<Result<_, _>>()?;
    Ok((0..t.len())
        .map(|k| Sample {
            t: t[k],
            q: DVector::from_iterator(nq, q.iter().map(|c| c[k])),
            tau: DVector::from_iterator(nq, tau.iter().map(|c| c[k])),
            normal_forces: f_n.iter().map(|c| c[k]).collect(),
        })
        .collect())
}

fn main() -> ExitCode {
    let scenario = match std::env::args().nth(1) {
        Some(path) => Scenario::from_path(std::path::Path::new(&path)),
        None => Scenario::paper(),
    };
    let result = scenario.map_err(Box::<dyn Error>::from).and_then(|s| {
        let duration = 0.5;
        let mine = loop_by_hand(&s, duration)?;
        for sample in mine.iter().step_by(100) {
            let forces: Vec<String> = sample
                .normal_forces
                .iter()
                .map(|f| format!("{f:.3}"))
                .collect();
            println!(
                "t = {:.3} s: normal forces [{}] N",
                sample.t,
                forces.join(", ")
            );
        }
        let same = mine == closed_loop_samples(&s, duration)?;
        println!(
            "{} samples; the same as closed_loop::run bit for bit: {}",
            mine.len(),
            if same { "yes" } else { "NO" }
        );
        Ok(same)
    });
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
