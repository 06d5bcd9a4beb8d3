//! `ambidex simulate`: the robot of a URDF alone under constant joint efforts, integrated by the
//! simulator's RK4, as JSON: the rigid-body part of the simulator, for comparison with another
//! engine's integrator (`tools/crosscheck` runs MuJoCo's RK4 on the same URDF).

use std::process::ExitCode;

use ambidex::input::number;
use ambidex::sim::{forward, step, EndStops, SimData, SimState, World};
use ambidex::spatial::placement;
use clap::Args;
use nalgebra::{DVector, Vector3};
use serde_json::json;

use ambidex::dynamics::DynamicsData;

use super::dynamics::{mass_matrix_and_bias, LoadedState, RobotState};
use super::finite::on_urdf;
use super::say;
use crate::cli_error::CliError;

/// Arguments of `ambidex simulate`.
#[derive(Debug, Args)]
#[command(
    after_help = "Prints {\"joints\": [...], \"step\": h, \"t\": [...], \"q\": [[...]], \"v\": [[...]]}: \
the robot's joint positions and velocities every --every steps (and at the end), joints in URDF \
file order, from M q'' + C q' + g = tau with tau held constant, RK4 with step h. No contacts; \
the joints' end stops act at their URDF limits unless --no-end-stops.\n\n\
Example:\n  ambidex simulate --urdf two_gripper.urdf --q=0.1,0,0,0,0,0,0,0,0,0,0,0,0,0 \
--v=0,0,0,0,0,0,0,0,0,0,0,0,0,0.5 --duration 0.1"
)]
pub struct SimulateArgs {
    /// The URDF and the initial state (q, v), gravity and armature.
    #[command(flatten)]
    robot: RobotState,
    /// Constant joint efforts (N m or N), same order as --q (default: zero).
    #[arg(long, allow_hyphen_values = true)]
    tau: Option<String>,
    /// Simulated time (s).
    #[arg(long)]
    duration: f64,
    /// The RK4 step (s).
    #[arg(long, default_value_t = 0.0002)]
    step: f64,
    /// Record every N-th step.
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// Let joints pass their limits freely (no end stops).
    #[arg(long)]
    no_end_stops: bool,
}

/// Runs `ambidex simulate`.
pub fn run(args: &SimulateArgs) -> Result<ExitCode, CliError> {
    let state = args.robot.load()?;
    let tau = state.values("tau", args.tau.as_ref())?;
    // M(q) and the bias at the initial state: an overflow is named here, not met as a
    // "not positive definite" pivot of NaN in the first step.
    mass_matrix_and_bias(&state, &mut DynamicsData::new(&state.urdf.model))?;
    let LoadedState {
        file,
        urdf,
        q,
        v,
        gravity: g,
    } = state;
    let tau = tau.unwrap_or_else(|| DVector::zeros(urdf.model.nq()));
    let steps = step_count(args)?;
    let sim_error = |e: ambidex::sim::SimError| CliError::input(anyhow::anyhow!("{e}"));
    let mut world = World::robot_only(urdf.model.clone(), g, args.step).map_err(sim_error)?;
    if args.no_end_stops {
        world = world.with_end_stops(EndStops::NONE).map_err(sim_error)?;
    }
    // What goes wrong while integrating (a mass matrix that is not positive definite, a state
    // that overflows) is the robot's: the message names its URDF file.
    let sim_error = |e: ambidex::sim::SimError| on_urdf(&file, e);
    let ball = placement(nalgebra::Matrix3::identity(), Vector3::new(0.0, 0.0, -10.0));
    let mut state = SimState::at_rest(&world, &q, &ball);
    state.v.copy_from(&v);
    let mut data = SimData::new(&world);
    forward(&world, &mut data, &mut state).map_err(sim_error)?;
    let (mut ts, mut qs, mut vs) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..=steps {
        if k % args.every == 0 || k == steps {
            ts.push(state.t);
            qs.push(urdf.to_file_order(&state.q));
            vs.push(urdf.to_file_order(&state.v));
        }
        if k < steps {
            step(&world, &mut data, &mut state, &tau).map_err(sim_error)?;
        }
    }
    let doc = json!({
        "joints": urdf.joint_names(),
        "step": args.step,
        "t": ts,
        "q": qs,
        "v": vs,
    });
    say!("{}", serde_json::to_string(&doc).map_err(CliError::input)?)?;
    Ok(ExitCode::SUCCESS)
}

/// The most RK4 steps and recorded rows one call takes.
const MAX_STEPS: f64 = 1e8;
const MAX_ROWS: usize = 1_000_000;

/// The number of steps `--duration` / `--step`: both finite and positive, the duration a whole
/// number of steps (at least one), within [`MAX_STEPS`] steps and [`MAX_ROWS`] recorded rows.
fn step_count(args: &SimulateArgs) -> Result<usize, CliError> {
    let bad = |text: String| Err(CliError::input(anyhow::anyhow!(text)));
    for (name, x) in [("duration", args.duration), ("step", args.step)] {
        if !(x.is_finite() && x > 0.0) {
            let x = number(x);
            return bad(format!(
                "--{name} {x} is invalid: expected a finite time > 0 (s)"
            ));
        }
    }
    if args.every == 0 {
        return bad("--every 0 is invalid: expected at least 1 (record every N-th step)".into());
    }
    let steps = args.duration / args.step;
    if steps > MAX_STEPS {
        return bad(format!(
            "--duration {} / --step {} is {steps:e} steps: at most {MAX_STEPS:e} per call",
            number(args.duration),
            number(args.step)
        ));
    }
    let whole = steps.round();
    if whole < 1.0 || (steps - whole).abs() > 1e-6 * whole {
        return bad(format!(
            "--duration {} is not a whole number of --step {} (it is {} steps): give a duration that is",
            number(args.duration),
            number(args.step),
            number(steps)
        ));
    }
    let steps = whole as usize;
    if steps / args.every + 2 > MAX_ROWS {
        return bad(format!(
            "--every {} records {} rows of {steps} steps: at most {MAX_ROWS}; record less often",
            args.every,
            steps / args.every + 2
        ));
    }
    Ok(steps)
}
