//! The closed-loop run of Section IV-D: planner (39) → controller (40) → simulator, for the
//! task's duration (Figs. 7-9).
//!
//! The planner runs online, one [`Planner::step`] per planner period, exactly as
//! [`crate::planner::plan`] does offline; between its samples the reference is filled in by
//! [`ReferenceGenerator`]: by default a cubic Hermite segment through the planner's samples with
//! continuous q̇_d, one planner period late ([`Interpolation::Hermite`]), or the planner's own
//! Euler segment `q_d(t) = q_d(κ) + (t − κT) q̇_d(κ)` ([`Interpolation::Segment`]). Without
//! feedback the planner's samples are therefore the offline plan's, sample for sample. With
//! object feedback ([`ClosedLoopOptions::object_feedback`]) the simulated object's pose closes the
//! planner's loop: the planner's desired object pose becomes `x_od + c`, with `ċ = k_o (x_od − x_o,sim)`
//! integrated at the planner period, so the main task of (26) drives the *measured* error to
//! zero (an integral outer loop around the planner, slower than its K_o so the two do not fight);
//! this removes the constant offset of Fig. 7, which comes from the pads' and the friction
//! springs' deflection that the kinematic planner cannot see.

use std::time::{Duration, Instant};

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use super::reference::{Interpolation, ReferenceGenerator};
use super::{forward, step, SimData, SimError, SimEvent, SimState, SimulationSettings, World};
use crate::control::{ControlError, Controller, Measurement, Reference, TipForce};
use crate::hazards::{Hazard, HazardLog, HazardStop};
use crate::input::number;
use crate::kinematics::MotionSpace;
use crate::planner::{desired_placement, log_step_hazards, Planner, PlannerError, StackEvent};
use crate::record::TimeSeries;
use crate::scenario::{Scenario, ScenarioError};
use crate::spatial::Placement;

/// The default gain k_o of the object-feedback loop (1/s): a 0.1 s time constant, 45 times
/// slower than the planner's K_o = 450 s⁻¹ and several times faster than the task.
pub const OBJECT_FEEDBACK_GAIN: f64 = 10.0;

/// Options of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClosedLoopOptions {
    /// Close the planner's loop on the simulated object pose with this gain k_o (1/s); `None`
    /// runs the paper's open-loop (off-line equivalent) planner.
    pub object_feedback: Option<f64>,
    /// Run for this long (s) instead of the planner's task duration: a whole number of planner
    /// periods, as [`Scenario::task_duration`] checks.
    pub duration: Option<f64>,
    /// Record every this many control periods instead of the scenario's `record_every`.
    pub record_every: Option<usize>,
    /// How the reference is filled in between planner samples.
    pub interpolation: Interpolation,
    /// A fault of the fingertip force sensors the controller reads (the simulator is exact).
    pub sensor_fault: Option<SensorFault>,
    /// A fault of the joint encoders the controller reads.
    pub encoder_fault: Option<EncoderFault>,
    /// Late or dropped control samples.
    pub timing_fault: Option<TimingFault>,
    /// Seed of every random fault (same seed, same run).
    pub fault_seed: u64,
}

/// Fingertip force-sensor errors: every measured normal force reads
/// `max(0, f_n + bias + noise)`, noise white and Gaussian with standard deviation `noise`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFault {
    /// Bias added to every normal force (N).
    pub bias: f64,
    /// Standard deviation of the noise (N).
    pub noise: f64,
}

/// Joint-encoder errors: the controller reads `q + n_q` and `q̇ + n_v`, white Gaussian noise
/// drawn independently per joint and control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderFault {
    /// Standard deviation of the position noise (rad or m).
    pub position_noise: f64,
    /// Standard deviation of the velocity noise (rad/s or m/s).
    pub velocity_noise: f64,
}

/// Control-timing faults between the controller and the actuators (zero-order hold).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingFault {
    /// Every torque reaches the actuators this many control periods late (0: on time).
    pub delay: usize,
    /// Each sample is lost with this probability; the actuators then hold the last torque
    /// they received.
    pub drop_probability: f64,
}

impl ClosedLoopOptions {
    /// The paper's run with object feedback at [`OBJECT_FEEDBACK_GAIN`].
    pub fn with_object_feedback() -> Self {
        Self {
            object_feedback: Some(OBJECT_FEEDBACK_GAIN),
            ..Self::default()
        }
    }
}

/// A contact that broke during a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactBreak {
    /// The finger.
    pub finger: String,
    /// When (s).
    pub t: f64,
}

/// The outcome of a closed-loop run.
#[derive(Debug, Clone)]
pub struct ClosedLoopRecord {
    /// The time history (columns in [`columns`]), one row every `record_every` control periods
    /// and the last instant.
    pub series: TimeSeries,
    /// The planner's stack changes.
    pub stack_events: Vec<StackEvent>,
    /// The simulator's events: every contact made and lost, every joint entering its end stop.
    pub contact_events: Vec<SimEvent>,
    /// The contacts lost, by finger name, except the planned releases.
    pub contact_breaks: Vec<ContactBreak>,
    /// The contacts lost as planned: a finger letting go once its force schedule has unloaded
    /// it (see [`crate::contact::PadReference::released_at`]).
    pub releases: Vec<ContactBreak>,
    /// Largest applied |τ_j| per joint (N m).
    pub max_abs_tau: Vec<f64>,
    /// Largest commanded |τ_j| per joint, before the torque limit (N m).
    pub max_abs_tau_command: Vec<f64>,
    /// Control steps in which the limit clipped at least one joint.
    pub saturated_steps: usize,
    /// Per finger, the largest `|(Δẋ̄, Δx̄)|` of (40) over the run (m, m/s): an estimate of the Φ
    /// the gain conditions need.
    pub max_tracking_norm: Vec<f64>,
    /// Per finger, `|f_d| − f_n` at the end (N).
    pub final_force_errors: Vec<f64>,
    /// The simulated object's position (m) and orientation (rad) error at the end.
    pub final_object_error: (f64, f64),
    /// The hazards met (singular or rank-less planner steps, contacts held at a chart's edge,
    /// joints at their limits, contacts lost), each logged under the scenario's `[hazards]`
    /// "continue".
    pub hazards: HazardLog,
    /// Integration steps taken.
    pub steps: usize,
    /// The wall time of the loop (s of real time, set-up excluded).
    pub wall_time: Duration,
}

/// What stopped a closed-loop run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ClosedLoopError {
    /// The scenario's tables.
    #[error(transparent)]
    Scenario(Box<ScenarioError>),
    /// The planner failed.
    #[error("planner: {0}")]
    Planner(#[from] PlannerError),
    /// The simulator failed.
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    /// The controller failed.
    #[error("t = {t:.4} s: controller: {source}")]
    Control {
        /// When (s).
        t: f64,
        /// What failed.
        source: ControlError,
    },
    /// The periods do not nest.
    #[error("the planner period {} s is not a whole multiple of the control period {} s; hint: make planner.period a multiple of simulation.control_period", number(*.planner), number(*.control))]
    Periods {
        /// Planner period (s).
        planner: f64,
        /// Control period (s).
        control: f64,
    },
    /// A simulator hazard the policy says to stop on (planner hazards stop as
    /// [`PlannerError::Stopped`]).
    #[error(transparent)]
    Stopped(#[from] HazardStop),
    /// An option of the run is out of range.
    #[error("closed-loop option {field} = {} is invalid: expected {expected}", number(*.value))]
    BadOption {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// The record asked for would not fit in memory (see [`MAX_RECORDED_VALUES`]).
    #[error("the record would hold {rows} rows of {columns} columns, more than {max:e} values; hint: shorten the duration or record less often (simulation.record_every = {every} control periods now)", max = MAX_RECORDED_VALUES)]
    RecordTooLarge {
        /// Rows the run would record.
        rows: usize,
        /// Columns per row.
        columns: usize,
        /// Control periods per recorded row.
        every: usize,
    },
    /// The run would take more integration steps than [`MAX_INTEGRATION_STEPS`].
    #[error("the run would take {steps} RK4 steps of {step} s, more than {max:e}; hint: shorten the duration or lengthen simulation.step", max = MAX_INTEGRATION_STEPS)]
    TooManySteps {
        /// Steps the run would take.
        steps: usize,
        /// The integration step (s).
        step: f64,
    },
    /// The planner's trajectory is not of the kind it was planned with, so object feedback
    /// cannot shift it.
    #[error("object feedback needs the planner's object trajectory to keep its kind and size")]
    Feedback,
}

impl From<ScenarioError> for ClosedLoopError {
    fn from(e: ScenarioError) -> Self {
        Self::Scenario(Box::new(e))
    }
}

/// A standard normal sample (Box-Muller), from two uniform draws.
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The column names of a closed-loop record for `scenario` and `planner`.
///
/// From the online planner, every column of a planner-only run
/// ([`crate::planner::plan_columns`]: the object pose error of each extended finger, the
/// stack and the gains ρ, the constraint costs, the tasks' values, the planned q̃_d and q̇_d,
/// the smallest tip distance), `t` being the control instant. From the simulation: `q_sim_j`
/// (rad), `tau_j` (N m, applied), `f_n_i` (N, measured normal force), `force_err_i` (N,
/// |f_d| − f_n), `track_err_i` (m, |Δx̄| of (40)), `obj_sim_x`, `obj_sim_y`, `obj_sim_z` (m),
/// `obj_sim_err_pos` (m), `obj_sim_err_ori` (rad): the simulated object's position and its
/// pose error w.r.t. the desired pose.
pub fn columns(scenario: &Scenario, planner: &Planner) -> Vec<String> {
    let n = scenario.grasp.fingers.len();
    let nq = scenario.model.nq();
    let mut c = crate::planner::plan_columns(&scenario.model, &scenario.grasp, planner);
    c.extend((1..=nq).map(|j| format!("q_sim_{j}")));
    c.extend((1..=nq).map(|j| format!("tau_{j}")));
    c.extend((1..=n).map(|i| format!("f_n_{i}")));
    c.extend((1..=n).map(|i| format!("force_err_{i}")));
    c.extend((1..=n).map(|i| format!("track_err_{i}")));
    for name in [
        "obj_sim_x",
        "obj_sim_y",
        "obj_sim_z",
        "obj_sim_err_pos",
        "obj_sim_err_ori",
    ] {
        c.push(name.to_string());
    }
    c
}

/// Runs the scenario's task in closed loop: the planner online at its period, the controller at
/// the control period, the simulator at its RK4 step. Fails on the first numerical trouble
/// (with its time); lost contacts are recorded, not errors.
pub fn run(
    scenario: &Scenario,
    options: &ClosedLoopOptions,
) -> Result<ClosedLoopRecord, ClosedLoopError> {
    let parts = LoopParts {
        planner: scenario.planner()?,
        controller: scenario.controller()?,
        world: scenario.world()?,
        settings: scenario.simulation_settings()?,
    };
    run_with(scenario, parts, options)
}

/// The pieces of a closed-loop run, for runs that change one of them (another controller, a
/// world without friction, ...). [`run`] builds them all from the scenario.
#[derive(Debug)]
pub struct LoopParts {
    /// The planner (39).
    pub planner: Planner,
    /// The controller (40).
    pub controller: Controller,
    /// The simulated world.
    pub world: World,
    /// The timing.
    pub settings: SimulationSettings,
}

/// [`run`] with the given parts; the scenario supplies the robot model, the grasp, the initial
/// state and the desired object pose.
pub fn run_with(
    scenario: &Scenario,
    parts: LoopParts,
    options: &ClosedLoopOptions,
) -> Result<ClosedLoopRecord, ClosedLoopError> {
    run_with_progress(scenario, parts, options, &mut |_| {})
}

/// [`run`], calling `progress` with the simulated time (s) at every planner instant (for a
/// progress display; the library itself prints nothing).
pub fn run_reporting(
    scenario: &Scenario,
    options: &ClosedLoopOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<ClosedLoopRecord, ClosedLoopError> {
    let parts = LoopParts {
        planner: scenario.planner()?,
        controller: scenario.controller()?,
        world: scenario.world()?,
        settings: scenario.simulation_settings()?,
    };
    run_with_progress(scenario, parts, options, progress)
}

/// [`run_with`], calling `progress` with the simulated time (s) at every planner instant.
pub fn run_with_progress(
    scenario: &Scenario,
    parts: LoopParts,
    options: &ClosedLoopOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<ClosedLoopRecord, ClosedLoopError> {
    check_options(options)?;
    // The planner's precondition (Section III).
    scenario.require_determinate()?;
    let LoopParts {
        mut planner,
        controller,
        world,
        settings,
    } = parts;
    let model = &scenario.model;
    let grasp = &scenario.grasp;
    let nq = model.nq();
    let n_fingers = grasp.fingers.len();

    // Timing: planner period = P control periods, control period = S integration steps.
    let controls_per_plan = controls_per_plan(planner.period, settings.control_period)?;
    let steps_per_control = settings.steps_per_control();
    let duration = match options.duration {
        Some(d) => scenario.task_duration(d, planner.period)?,
        None => planner.duration,
    };
    let controls = (duration / settings.control_period).round() as usize;
    let every = options.record_every.unwrap_or(settings.record_every).max(1);
    let steps = controls.saturating_mul(steps_per_control);
    if steps > MAX_INTEGRATION_STEPS {
        return Err(ClosedLoopError::TooManySteps {
            steps,
            step: settings.step,
        });
    }

    // The simulated world at rest in the initial grasp.
    let mut data = SimData::new(&world);
    let mut state = SimState::at_rest(&world, &scenario.initial_state.q, &scenario.object_pose);
    forward(&world, &mut data, &mut state)?;

    // The controller and the online planner.
    let mut ctrl_ws = controller.workspace(model);
    let mut ctrl_state = controller.initial_state();
    let mut plan_ws = crate::planner::PlannerWorkspace::new(model, grasp, &planner);
    let mut plan_state = planner.initial_state(grasp, &scenario.initial_state);
    // The state each planner step starts from (the record's planned q̃_d, costs and tasks).
    let mut plan_before = plan_state.clone();
    let mut plan_row = crate::planner::PlanRow::new(model, grasp, &planner);
    // Whether the record row's planner columns predate the last planner step.
    let mut plan_row_stale = true;
    let space = grasp.motion_space;
    let dim = space.dim();
    // The desired object motion as planned; object feedback shifts the planner's copy.
    let nominal = planner.trajectory.clone();
    // T_od(t), the pose the simulated object's error is measured against.
    let desired_at = |t: f64, x: &mut [f64], x_dot: &mut [f64]| {
        nominal.sample(t, x, x_dot);
        desired_placement(space, x, &scenario.object_pose)
    };
    let mut x_od = vec![0.0; dim];
    let mut x_od_dot = vec![0.0; dim];
    let mut correction = vec![0.0; dim];
    let mut x_sim = vec![0.0; dim];
    let mut x_err = vec![0.0; dim];

    // Buffers, all allocated here.
    let columns = columns(scenario, &planner);
    let rows = controls / every + 2;
    if rows.saturating_mul(columns.len()) > MAX_RECORDED_VALUES {
        return Err(ClosedLoopError::RecordTooLarge {
            rows,
            columns: columns.len(),
            every,
        });
    }
    let mut row = vec![0.0; columns.len()];
    let mut series = TimeSeries::new(columns, rows);
    let mut v_plan = DVector::zeros(nq);
    let mut reference = ReferenceGenerator::new(
        options.interpolation,
        planner.period,
        &scenario.initial_state.q,
    );
    let mut q_ref = DVector::zeros(nq);
    let mut v_ref = DVector::zeros(nq);
    let mut tau = DVector::zeros(nq);
    let mut tips = vec![TipForce::default(); n_fingers];
    let mut desired_forces = vec![0.0; n_fingers];
    let scheduled_forces = scenario.schedules_forces();
    let mut rng = ChaCha8Rng::seed_from_u64(options.fault_seed);
    let mut q_read = DVector::zeros(nq);
    let mut v_read = DVector::zeros(nq);
    let mut actuators = Actuators::new(nq, options.timing_fault);
    let mut tau_command = DVector::zeros(nq);
    let mut stack_events = Vec::with_capacity(64);
    let mut max_abs_tau = vec![0.0_f64; nq];
    let mut max_abs_tau_command = vec![0.0_f64; nq];
    let mut max_tracking_norm = vec![0.0_f64; n_fingers];
    let mut saturated_steps = 0;
    let mut steps = 0;
    let mut hazards = HazardLog::new(planner.hazards);
    let mut past_limits = vec![false; nq];

    let started = Instant::now();
    for c in 0..=controls {
        let t = state.t;
        // Planner instant: (feedback), then one planner step from q̃_d(κ).
        if c % controls_per_plan == 0 {
            progress(t);
            if let Some(gain) = options.object_feedback {
                nominal.sample(t, &mut x_od, &mut x_od_dot);
                space.pose_coordinates(&data.sensors.object_pose, &mut x_sim);
                space.pose_error(&x_od, &x_sim, &mut x_err);
                for k in 0..dim {
                    correction[k] += planner.period * gain * x_err[k];
                }
                if !planner.trajectory.shift_from(&nominal, &correction) {
                    return Err(ClosedLoopError::Feedback);
                }
            }
            plan_before.copy_from(&plan_state);
            let plan_t0 = plan_state.t;
            let report = planner.step(model, grasp, &mut plan_ws, &mut plan_state)?;
            log_step_hazards(
                model,
                grasp,
                &report,
                plan_t0,
                &plan_before.grasp.q,
                &mut past_limits,
                &mut hazards,
            )
            .map_err(PlannerError::from)?;
            if let Some(task) = report.removed {
                stack_events.push(StackEvent {
                    task,
                    t: plan_t0,
                    removed: true,
                });
            }
            if let Some(task) = report.inserted {
                stack_events.push(StackEvent {
                    task,
                    t: plan_t0,
                    removed: false,
                });
            }
            v_plan.copy_from(&plan_state.q_tilde_dot.rows(0, nq));
            reference.push(plan_t0, &plan_before.grasp.q, &v_plan);
            plan_row_stale = true;
        }
        // The reference on the planner's segment, the measurements, the control law.
        reference.sample(t, &mut q_ref, &mut v_ref);
        for (tip, s) in tips.iter_mut().zip(&data.sensors.contacts) {
            *tip = TipForce::from(s);
            if let Some(fault) = &options.sensor_fault {
                let reading = s.normal_force + fault.bias + fault.noise * gaussian(&mut rng);
                tip.normal_force = reading.max(0.0);
            }
        }
        q_read.copy_from(&data.sensors.q);
        v_read.copy_from(&data.sensors.v);
        if let Some(fault) = &options.encoder_fault {
            for j in 0..nq {
                q_read[j] += fault.position_noise * gaussian(&mut rng);
                v_read[j] += fault.velocity_noise * gaussian(&mut rng);
            }
        }
        for (f, r) in desired_forces.iter_mut().zip(&scenario.pad_references) {
            *f = r.force_magnitude(t);
        }
        let refs = Reference {
            q: &q_ref,
            v: &v_ref,
            // The controller's own constant f_d unless the scenario schedules them.
            forces: scheduled_forces.then_some(desired_forces.as_slice()),
        };
        let measured = Measurement {
            q: &q_read,
            v: &v_read,
            tips: &tips,
        };
        let report = controller
            .step(
                model,
                &mut ctrl_ws,
                &mut ctrl_state,
                &refs,
                &measured,
                &mut tau_command,
            )
            .map_err(|source| ClosedLoopError::Control { t, source })?;
        actuators.apply(&tau_command, &mut rng, &mut tau);
        saturated_steps += usize::from(report.saturated > 0);
        for j in 0..nq {
            max_abs_tau[j] = max_abs_tau[j].max(tau[j].abs());
            max_abs_tau_command[j] = max_abs_tau_command[j].max(ctrl_ws.command[j].abs());
        }
        for (m, f) in max_tracking_norm.iter_mut().zip(&ctrl_ws.fingers) {
            *m = m.max(f.tracking_norm());
        }
        if c % every == 0 || c == controls {
            // The planner's columns once per planner step (the rows between its instants
            // repeat them), `t` the control instant.
            let planned = plan_row.columns();
            if plan_row_stale {
                plan_row.fill(
                    model,
                    grasp,
                    &planner,
                    &plan_ws,
                    &plan_before,
                    &plan_state,
                    &mut row[..planned],
                );
                plan_row_stale = false;
            }
            row[0] = t;
            let desired = desired_at(t, &mut x_od, &mut x_od_dot);
            fill_sim_columns(
                &data,
                &ctrl_ws,
                &tau,
                scenario,
                &desired,
                &mut row[planned..],
            );
            series.push_row(&row);
        }
        if c == controls {
            break;
        }
        for _ in 0..steps_per_control {
            let seen = data.events.len();
            step(&world, &mut data, &mut state, &tau)?;
            log_sim_hazards(scenario, &world, &data.events[seen..], &mut hazards)?;
            steps += 1;
        }
    }
    let wall_time = started.elapsed();

    let final_force_errors = ctrl_ws.fingers.iter().map(|f| f.force_error).collect();
    let desired = desired_at(state.t, &mut x_od, &mut x_od_dot);
    let final_object_error = object_error(space, &desired, &data.sensors.object_pose);
    let contact_events = data.events.clone();
    let (mut releases, mut contact_breaks) = (Vec::new(), Vec::new());
    for e in &contact_events {
        if let SimEvent::Lost { finger, t } = *e {
            let lost = ContactBreak {
                finger: world.contacts[finger].name.clone(),
                t,
            };
            if is_release(scenario, finger, t) {
                releases.push(lost);
            } else {
                contact_breaks.push(lost);
            }
        }
    }
    Ok(ClosedLoopRecord {
        series,
        stack_events,
        contact_events,
        contact_breaks,
        releases,
        max_abs_tau,
        max_abs_tau_command,
        saturated_steps,
        max_tracking_norm,
        final_force_errors,
        final_object_error,
        hazards,
        steps,
        wall_time,
    })
}

/// The control periods in one planner period: the planner runs at every P-th control instant,
/// so its period must be a whole number P ≥ 1 of control periods, else
/// [`ClosedLoopError::Periods`].
pub fn controls_per_plan(
    planner_period: f64,
    control_period: f64,
) -> Result<usize, ClosedLoopError> {
    super::whole_multiple(planner_period, control_period).ok_or(ClosedLoopError::Periods {
        planner: planner_period,
        control: control_period,
    })
}

/// Whether finger `finger` losing its contact at `t` is its planned release
/// ([`crate::contact::PadReference::released_at`]).
fn is_release(scenario: &Scenario, finger: usize, t: f64) -> bool {
    scenario
        .pad_references
        .get(finger)
        .is_some_and(|r| r.released_at(t))
}

/// Logs the simulator's new `events` that are hazards (contacts lost, except planned releases;
/// joints entering their end stops) under `log`'s policy. Fails where the policy says stop.
fn log_sim_hazards(
    scenario: &Scenario,
    world: &World,
    events: &[SimEvent],
    log: &mut HazardLog,
) -> Result<(), HazardStop> {
    for e in events {
        match *e {
            SimEvent::Lost { finger, t } if is_release(scenario, finger, t) => {}
            SimEvent::Lost { finger, t } => log.report(Hazard::ContactLost {
                t,
                finger: world.contacts[finger].name.clone(),
            })?,
            SimEvent::AtLimit { joint, t, q, limit } => {
                log.report(Hazard::SimulatedJointLimit {
                    t,
                    joint: world.model.joints[joint].name.clone(),
                    q,
                    limit,
                })?
            }
            SimEvent::Made { .. } => {}
        }
    }
    Ok(())
}

/// The most RK4 steps a closed-loop run takes (the case study takes 20,000; about 15 minutes
/// of computing at the case study's 9 µs a step), as `ambidex simulate` allows.
pub const MAX_INTEGRATION_STEPS: usize = 100_000_000;

/// The most values a closed-loop record holds (8 bytes each: 400 MB), allocated at the start.
/// The case study records 4,000 rows of about 200 columns.
pub const MAX_RECORDED_VALUES: usize = 50_000_000;

/// The longest control delay a run takes, in control periods (its delay line is allocated).
const MAX_DELAY: usize = 10_000;

/// Every fault size finite and non-negative, a delay at most [`MAX_DELAY`], a probability in
/// [0, 1], a gain positive.
fn check_options(options: &ClosedLoopOptions) -> Result<(), ClosedLoopError> {
    let bad = |field, value, expected| {
        Err(ClosedLoopError::BadOption {
            field,
            value,
            expected,
        })
    };
    let mut sizes: Vec<(&'static str, f64)> = Vec::new();
    if let Some(f) = options.sensor_fault {
        sizes.push(("sensor_fault.noise", f.noise));
        if !f.bias.is_finite() {
            return bad("sensor_fault.bias", f.bias, "a finite force (N)");
        }
    }
    if let Some(f) = options.encoder_fault {
        sizes.push(("encoder_fault.position_noise", f.position_noise));
        sizes.push(("encoder_fault.velocity_noise", f.velocity_noise));
    }
    for (field, value) in sizes {
        if !(value.is_finite() && value >= 0.0) {
            return bad(field, value, "a finite standard deviation >= 0");
        }
    }
    if let Some(f) = options.timing_fault {
        if f.delay > MAX_DELAY {
            return bad(
                "timing_fault.delay",
                f.delay as f64,
                "at most 10 000 control periods",
            );
        }
        if !(0.0..=1.0).contains(&f.drop_probability) {
            return bad(
                "timing_fault.drop_probability",
                f.drop_probability,
                "a probability in [0, 1]",
            );
        }
    }
    if let Some(k) = options.object_feedback {
        if !(k.is_finite() && k > 0.0) {
            return bad("object_feedback", k, "a finite gain > 0 (1/s)");
        }
    }
    Ok(())
}

/// The path from the controller's torques to the actuators: a delay line of whole control
/// periods and lost samples (the actuators hold the last torque they received). Without a
/// [`TimingFault`] the torques pass straight through. Buffers allocated once.
struct Actuators {
    fault: Option<TimingFault>,
    /// The commands in flight, oldest at `head` (`delay` of them), each with whether it was
    /// received.
    queue: Vec<(DVector<f64>, bool)>,
    head: usize,
}

impl Actuators {
    fn new(nq: usize, fault: Option<TimingFault>) -> Self {
        let delay = fault.map_or(0, |f| f.delay);
        Self {
            fault,
            queue: vec![(DVector::zeros(nq), false); delay],
            head: 0,
        }
    }

    /// Sends `command` and writes what the actuators apply over the next period into `tau`
    /// (which holds the torque applied over the last one).
    fn apply(&mut self, command: &DVector<f64>, rng: &mut ChaCha8Rng, tau: &mut DVector<f64>) {
        let Some(fault) = self.fault else {
            tau.copy_from(command);
            return;
        };
        let received = !(fault.drop_probability > 0.0 && rng.random_bool(fault.drop_probability));
        if self.queue.is_empty() {
            if received {
                tau.copy_from(command);
            }
            return;
        }
        let (oldest, oldest_received) = &mut self.queue[self.head];
        if *oldest_received {
            tau.copy_from(oldest);
        }
        oldest.copy_from(command);
        *oldest_received = received;
        self.head = (self.head + 1) % self.queue.len();
    }
}

/// The simulated object's position (m) and orientation (rad) error w.r.t. the desired pose:
/// `|o_o − o_od|` and the angle of `R_odᵀ R_o` (planar: |ψ − ψ_d| wrapped).
pub fn object_error(space: MotionSpace, desired: &Placement, actual: &Placement) -> (f64, f64) {
    let pos = (actual.translation.vector - desired.translation.vector).norm();
    let rel = desired.rotation.inverse() * actual.rotation;
    let ori = match space {
        MotionSpace::Planar => {
            let m = rel.matrix();
            m[(1, 0)].atan2(m[(0, 0)]).abs()
        }
        MotionSpace::Spatial => rel.angle(),
    };
    (pos, ori)
}

/// The simulation's columns of a record row (after the planner's, [`columns`]).
fn fill_sim_columns(
    data: &SimData,
    ctrl_ws: &crate::control::ControllerWorkspace,
    tau: &DVector<f64>,
    scenario: &Scenario,
    desired: &Placement,
    row: &mut [f64],
) {
    let grasp = &scenario.grasp;
    let mut c = 0;
    let mut put = |x: f64| {
        row[c] = x;
        c += 1;
    };
    let nq = tau.len();
    let sensors = &data.sensors;
    for j in 0..nq {
        put(sensors.q[j]);
    }
    for j in 0..nq {
        put(tau[j]);
    }
    for s in &sensors.contacts {
        put(s.normal_force);
    }
    for f in &ctrl_ws.fingers {
        put(f.force_error);
    }
    for f in &ctrl_ws.fingers {
        put(f.pose_error[..f.dim]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt());
    }
    let p = sensors.object_pose.translation.vector;
    put(p.x);
    put(p.y);
    put(p.z);
    let (pos, ori) = object_error(grasp.motion_space, desired, &sensors.object_pose);
    put(pos);
    put(ori);
}
