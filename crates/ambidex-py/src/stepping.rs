//! The closed loop's parts one step at a time, for loops composed in Python: the planner (39)
//! (`Planner`), the reference between its samples (`Reference`), the controller (40)
//! (`Controller`) and the simulator (`Simulator`), with `Scenario.timing()` saying how their
//! periods nest. `ambidex run` composes the same parts in the same order
//! (`ambidex::sim::closed_loop`), so a Python loop of them gives its results bit for bit
//! (without `object_feedback`, which shifts the planner's trajectory inside the loop), and any
//! one part can be swapped for the user's own (another controller, another simulator). Joints
//! are in the scenario's q order (`Scenario.joint_names`). The planner applies the scenario's
//! hazard policy as `Scenario.plan` does; the simulator reports its events and never stops.

use ambidex::contact::PadReference;
use ambidex::control::{
    Controller as RsController, ControllerState, ControllerWorkspace, Measurement,
    Reference as ControlReference, TipForce,
};
use ambidex::grasp::Grasp;
use ambidex::hazards::HazardLog;
use ambidex::input::number;
use ambidex::model::Model as RsModel;
use ambidex::planner::{log_step_hazards, Planner as RsPlanner, PlannerState, PlannerWorkspace};
use ambidex::scenario::Scenario as RsScenario;
use ambidex::sim::reference::{Interpolation, ReferenceGenerator};
use ambidex::sim::{forward, step, SimData, SimEvent, SimState, World};
use nalgebra::{DVector, Vector3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::value_error;

/// Checks a per-joint list (length `n`, every value finite) and copies it into `out`; the
/// error names `what` and the joint.
fn read_joints(
    what: &str,
    values: &[f64],
    names: &[String],
    out: &mut DVector<f64>,
) -> PyResult<()> {
    if values.len() != names.len() {
        return Err(PyValueError::new_err(format!(
            "{what} has {} values, the scenario has {} joints ({})",
            values.len(),
            names.len(),
            names.join(", ")
        )));
    }
    if let Some(k) = values.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{k}] (joint '{}') = {} is not finite",
            names[k], values[k]
        )));
    }
    out.copy_from_slice(values);
    Ok(())
}

/// A 3-vector from a dict entry `key` of contact `i`.
fn read_vector3(d: &Bound<'_, PyDict>, i: usize, key: &str) -> PyResult<Vector3<f64>> {
    let item = d.get_item(key)?.ok_or_else(|| {
        PyValueError::new_err(format!(
            "contacts[{i}] has no {key:?} (expected force, normal, normal_force)"
        ))
    })?;
    let v: Vec<f64> = item.extract()?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|e| e.is_finite()) => Ok(Vector3::new(*x, *y, *z)),
        _ => Err(PyValueError::new_err(format!(
            "contacts[{i}][{key:?}] = {v:?}: expected 3 finite values"
        ))),
    }
}

/// The keys of a contact dict `Controller.step` takes: those `Simulator.contacts` gives
/// (`in_contact` and `compression` are accepted and not read).
const CONTACT_KEYS: [&str; 6] = [
    "finger",
    "in_contact",
    "force",
    "normal",
    "normal_force",
    "compression",
];

/// Contact `i`'s dict (finger `name`) as the controller reads it: `force`, `normal` (unit),
/// `normal_force` (≥ 0) and, if given, `finger` (must be `name`); any key not in
/// [`CONTACT_KEYS`] (a misspelling) is refused.
fn read_contact(d: &Bound<'_, PyDict>, i: usize, name: &str) -> PyResult<TipForce> {
    for key in d.keys() {
        if !key
            .extract::<String>()
            .is_ok_and(|k| CONTACT_KEYS.contains(&k.as_str()))
        {
            return Err(PyValueError::new_err(format!(
                "contacts[{i}] has the key {}: expected only {} (those of Simulator.contacts)",
                key.repr()?,
                CONTACT_KEYS.join(", ")
            )));
        }
    }
    if let Some(finger) = d.get_item("finger")? {
        let finger: String = finger.extract()?;
        if finger != name {
            return Err(PyValueError::new_err(format!(
                "contacts[{i}] is finger {finger:?}, expected {name:?}: give the contacts in the \
                 controller's finger order"
            )));
        }
    }
    let item = d
        .get_item("normal_force")?
        .ok_or_else(|| PyValueError::new_err(format!("contacts[{i}] has no \"normal_force\"")))?;
    let normal_force: f64 = item.extract()?;
    if !(normal_force.is_finite() && normal_force >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "contacts[{i}][\"normal_force\"] = {}: expected a finite value ≥ 0 (N)",
            number(normal_force)
        )));
    }
    let normal = read_vector3(d, i, "normal")?;
    if (normal.norm() - 1.0).abs() > UNIT_TOLERANCE {
        return Err(PyValueError::new_err(format!(
            "contacts[{i}][\"normal\"] has length {}: expected a unit vector",
            number(normal.norm())
        )));
    }
    Ok(TipForce {
        force: read_vector3(d, i, "force")?,
        normal,
        normal_force,
    })
}

/// The planner (39) of a scenario, stepped by hand: each `step()` plans one period from
/// q̃_d(κ), under the scenario's hazard policy, as `Scenario.plan` does.
#[pyclass(module = "ambidex")]
pub(crate) struct Planner {
    model: RsModel,
    grasp: Grasp,
    planner: RsPlanner,
    ws: PlannerWorkspace,
    state: PlannerState,
    /// The state the last step started from.
    before: PlannerState,
    /// Per joint, whether q_d is past its limits (a hazard is logged when it passes one).
    past_limits: Vec<bool>,
}

impl Planner {
    pub(crate) fn new(s: &RsScenario) -> PyResult<Self> {
        s.require_determinate().map_err(value_error)?;
        let planner = s.planner().map_err(value_error)?;
        let ws = PlannerWorkspace::new(&s.model, &s.grasp, &planner);
        let state = planner.initial_state(&s.grasp, &s.initial_state);
        Ok(Self {
            model: s.model.clone(),
            grasp: s.grasp.clone(),
            past_limits: vec![false; s.model.nq()],
            before: state.clone(),
            state,
            ws,
            planner,
        })
    }
}

#[pymethods]
impl Planner {
    /// The planner period T (s).
    #[getter]
    fn period(&self) -> f64 {
        self.planner.period
    }

    /// The planned time (s): the next step starts here.
    #[getter]
    fn t(&self) -> f64 {
        self.state.t
    }

    /// The planned joints q_d at `t` (the joint part of q̃_d).
    #[getter]
    fn q(&self) -> Vec<f64> {
        self.state.grasp.q.as_slice().to_vec()
    }

    /// The task duration (s): `done` once the planned time reaches it.
    #[getter]
    fn duration(&self) -> f64 {
        self.planner.duration
    }

    /// Whether the planned time has reached the task duration (the planner still steps on).
    #[getter]
    fn done(&self) -> bool {
        self.state.t >= self.planner.duration - 0.5 * self.planner.period
    }

    /// One planner step (39) from q̃_d(κ): a dict with `t` (κT, s), `q` (q_d(κ), the state the
    /// step started from), `v` (q̇_d(κ), the step's joint rates), `removed` and `inserted` (a
    /// task's priority number, or None) and `hazards` (what the step met, in words). These
    /// `t`, `q`, `v` are what `Reference.push` takes. A hazard the scenario says to stop on, or
    /// numerical trouble, raises ValueError naming it and its time, and leaves the planner at
    /// q̃_d(κ).
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.before.copy_from(&self.state);
        let t0 = self.state.t;
        let mut log = HazardLog::new(self.planner.hazards);
        let past = self.past_limits.clone();
        let stepped = self
            .planner
            .step(&self.model, &self.grasp, &mut self.ws, &mut self.state)
            .map_err(|e| value_error(format!("planner step at t = {t0} s: {e}")))
            .and_then(|report| {
                log_step_hazards(
                    &self.model,
                    &self.grasp,
                    &report,
                    t0,
                    &self.before.grasp.q,
                    &mut self.past_limits,
                    &mut log,
                )
                .map_err(value_error)?;
                Ok(report)
            });
        let report = match stepped {
            Ok(report) => report,
            Err(e) => {
                self.state.copy_from(&self.before);
                self.past_limits = past;
                return Err(e);
            }
        };
        let nq = self.model.nq();
        let d = PyDict::new(py);
        d.set_item("t", t0)?;
        d.set_item("q", self.before.grasp.q.as_slice().to_vec())?;
        let v: Vec<f64> = self.state.q_tilde_dot.rows(0, nq).iter().copied().collect();
        d.set_item("v", v)?;
        d.set_item("removed", report.removed)?;
        d.set_item("inserted", report.inserted)?;
        let met: Vec<String> = log.hazards.iter().map(|h| h.to_string()).collect();
        d.set_item("hazards", met)?;
        Ok(d)
    }
}

/// The controller's reference between planner samples (q_d, q̇_d at any instant of the active
/// segment), as the closed loop fills it in: `kind` "hermite" (the default: a cubic through the
/// samples, one planner period late, with continuous q̇_d) or "segment" (the planner's own Euler
/// segment).
#[pyclass(module = "ambidex")]
pub(crate) struct Reference {
    generator: ReferenceGenerator,
    names: Vec<String>,
    q: DVector<f64>,
    v: DVector<f64>,
    /// The time of the last push, which the next must follow.
    last_push: Option<f64>,
}

impl Reference {
    pub(crate) fn new(s: &RsScenario, kind: &str) -> PyResult<Self> {
        let kind = match kind {
            "hermite" => Interpolation::Hermite,
            "segment" => Interpolation::Segment,
            other => {
                return Err(PyValueError::new_err(format!(
                    "reference kind {other:?}: expected \"hermite\" or \"segment\""
                )))
            }
        };
        let period = s.planner().map_err(value_error)?.period;
        let q0 = &s.initial_state.q;
        Ok(Self {
            generator: ReferenceGenerator::new(kind, period, q0),
            names: s.model.joints.iter().map(|j| j.name.clone()).collect(),
            q: q0.clone(),
            v: DVector::zeros(q0.len()),
            last_push: None,
        })
    }
}

#[pymethods]
impl Reference {
    /// A planner sample: `t` (κT), `q` (q_d(κ)) and `v` (q̇_d(κ)), as `Planner.step` gives
    /// them, each later than the last; the active segment starts at `t`.
    fn push(&mut self, t: f64, q: Vec<f64>, v: Vec<f64>) -> PyResult<()> {
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!("t = {t} is not finite")));
        }
        if let Some(last) = self.last_push.filter(|last| t <= *last) {
            return Err(PyValueError::new_err(format!(
                "t = {} is not after the last push (t = {}): push the planner's samples in \
                 order, one per period",
                number(t),
                number(last)
            )));
        }
        read_joints("q", &q, &self.names, &mut self.q)?;
        read_joints("v", &v, &self.names, &mut self.v)?;
        self.generator.push(t, &self.q, &self.v);
        self.last_push = Some(t);
        Ok(())
    }

    /// (q_d, q̇_d) at time `t` (s), on the active segment [t_push, t_push + T). Outside it,
    /// "hermite" holds the segment's end values and "segment" extrapolates its line.
    fn sample(&mut self, t: f64) -> PyResult<(Vec<f64>, Vec<f64>)> {
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!("t = {t} is not finite")));
        }
        self.generator.sample(t, &mut self.q, &mut self.v);
        Ok((self.q.as_slice().to_vec(), self.v.as_slice().to_vec()))
    }
}

/// The scenario's controller, stepped by hand: (40) on the finger joints, the joint PD on the
/// arms, gravity compensation and the torque limit, with its own state (the force integrals
/// and filters), advanced by one control period per `step`.
#[pyclass(module = "ambidex")]
pub(crate) struct Controller {
    model: RsModel,
    controller: RsController,
    ws: ControllerWorkspace,
    state: ControllerState,
    /// The joint names, for the errors.
    names: Vec<String>,
    /// The finger names, in the order `step` takes their contacts.
    fingers: Vec<String>,
    /// The last step's inputs: q_d, q̇_d, q, q̇.
    inputs: StepInputs,
    /// The last step's contact readings, per finger.
    tips: Vec<TipForce>,
    /// The scenario's |f_d(t)| schedules, if any finger has one (a passing).
    schedules: Option<Vec<PadReference>>,
    /// |f_d(t)| per finger, read from the schedules.
    forces: Vec<f64>,
    /// The last step's torques.
    tau: DVector<f64>,
    /// Joints the torque limit clipped at the last step.
    saturated: usize,
}

/// The joint vectors one control step reads.
struct StepInputs {
    q_d: DVector<f64>,
    v_d: DVector<f64>,
    q: DVector<f64>,
    v: DVector<f64>,
}

/// How far a measured normal's length may be from 1.
const UNIT_TOLERANCE: f64 = 1e-6;

impl Controller {
    pub(crate) fn new(s: &RsScenario) -> PyResult<Self> {
        let controller = s.controller().map_err(value_error)?;
        let nq = s.model.nq();
        Ok(Self {
            ws: controller.workspace(&s.model),
            state: controller.initial_state(),
            names: s.model.joints.iter().map(|j| j.name.clone()).collect(),
            fingers: s.grasp.fingers.iter().map(|f| f.name.clone()).collect(),
            inputs: StepInputs {
                q_d: DVector::zeros(nq),
                v_d: DVector::zeros(nq),
                q: DVector::zeros(nq),
                v: DVector::zeros(nq),
            },
            tips: vec![TipForce::default(); s.grasp.fingers.len()],
            schedules: s.schedules_forces().then(|| s.pad_references.clone()),
            forces: vec![0.0; s.grasp.fingers.len()],
            tau: DVector::zeros(nq),
            saturated: 0,
            model: s.model.clone(),
            controller,
        })
    }
}

#[pymethods]
impl Controller {
    /// The control period (s): the step of the force integrals.
    #[getter]
    fn period(&self) -> f64 {
        self.controller.period
    }

    /// The fingers, in the order `step` takes their contacts.
    #[getter]
    fn fingers(&self) -> Vec<String> {
        self.fingers.clone()
    }

    /// ∫ Δf_n per finger (N s).
    #[getter]
    fn force_integrals(&self) -> Vec<f64> {
        self.state.force_integrals.clone()
    }

    /// Joints whose command the torque limit clipped at the last step.
    #[getter]
    fn saturated(&self) -> usize {
        self.saturated
    }

    /// Whether the scenario schedules |f_d(t)| (a passing): `step` then needs `t`.
    #[getter]
    fn scheduled_forces(&self) -> bool {
        self.schedules.is_some()
    }

    /// Back to the initial state (force integrals zero, filters empty, nothing saturated).
    fn reset(&mut self) {
        self.state = self.controller.initial_state();
        self.saturated = 0;
    }

    /// One control step: the joint torques τ from the references `q_d`, `v_d`, the measured `q`,
    /// `v` and, per finger in `fingers` order, a contact dict with `force` (3, N, the tip's force
    /// on the object), `normal` (3, the object's outward unit normal), `normal_force` (N, ≥ 0)
    /// and optionally `finger` (checked against the order): what `Simulator.contacts` gives
    /// (its `in_contact` and `compression` are accepted and not read; any other key is
    /// refused). The desired forces: `forces` (|f_d| per finger, N) if given; else the scenario's
    /// schedule at `t` (s) if it has one (`scheduled_forces`; `t` is then required); else each
    /// law's constant f_d.
    #[pyo3(signature = (q_d, v_d, q, v, contacts, t = None, forces = None))]
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        q_d: Vec<f64>,
        v_d: Vec<f64>,
        q: Vec<f64>,
        v: Vec<f64>,
        contacts: Vec<Bound<'_, PyDict>>,
        t: Option<f64>,
        forces: Option<Vec<f64>>,
    ) -> PyResult<Vec<f64>> {
        let inputs = &mut self.inputs;
        read_joints("q_d", &q_d, &self.names, &mut inputs.q_d)?;
        read_joints("v_d", &v_d, &self.names, &mut inputs.v_d)?;
        read_joints("q", &q, &self.names, &mut inputs.q)?;
        read_joints("v", &v, &self.names, &mut inputs.v)?;
        let n = self.fingers.len();
        if contacts.len() != n {
            return Err(PyValueError::new_err(format!(
                "contacts has {} entries, the controller has {n} fingers ({})",
                contacts.len(),
                self.fingers.join(", ")
            )));
        }
        for (i, (tip, d)) in self.tips.iter_mut().zip(&contacts).enumerate() {
            *tip = read_contact(d, i, &self.fingers[i])?;
        }
        let desired = match (&forces, &self.schedules, t) {
            (Some(f), _, _) => {
                if f.len() != n || !f.iter().all(|x| x.is_finite() && *x >= 0.0) {
                    return Err(PyValueError::new_err(format!(
                        "forces = {f:?}: expected {n} finite values ≥ 0 (N), one per finger ({})",
                        self.fingers.join(", ")
                    )));
                }
                Some(f.as_slice())
            }
            (None, Some(schedules), Some(t)) if t.is_finite() => {
                for (f, r) in self.forces.iter_mut().zip(schedules) {
                    *f = r.force_magnitude(t);
                }
                Some(self.forces.as_slice())
            }
            (None, Some(_), t) => {
                return Err(PyValueError::new_err(format!(
                    "t = {t:?}: the scenario schedules the desired forces, so step needs the \
                     time t (s), finite, or forces=[...]"
                )))
            }
            (None, None, _) => None,
        };
        let reference = ControlReference {
            q: &self.inputs.q_d,
            v: &self.inputs.v_d,
            forces: desired,
        };
        let measured = Measurement {
            q: &self.inputs.q,
            v: &self.inputs.v,
            tips: &self.tips,
        };
        let report = self
            .controller
            .step(
                &self.model,
                &mut self.ws,
                &mut self.state,
                &reference,
                &measured,
                &mut self.tau,
            )
            .map_err(value_error)?;
        self.saturated = report.saturated;
        Ok(self.tau.as_slice().to_vec())
    }
}

/// The scenario's simulated world (the robot, the object, the elastic pads with friction), at
/// rest in the initial grasp, advanced by RK4 steps under torques held over each step.
#[pyclass(module = "ambidex")]
pub(crate) struct Simulator {
    world: World,
    data: SimData,
    state: SimState,
    names: Vec<String>,
    /// The scenario's pad references: which lost contacts are planned releases.
    pads: Vec<PadReference>,
    tau: DVector<f64>,
}

/// RK4 steps between two checks for Ctrl-C in `Simulator.step`.
const STEPS_PER_SIGNAL_CHECK: usize = 5000;

impl Simulator {
    pub(crate) fn new(s: &RsScenario) -> PyResult<Self> {
        let world = s.world().map_err(value_error)?;
        let mut data = SimData::new(&world);
        let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
        forward(&world, &mut data, &mut state).map_err(value_error)?;
        Ok(Self {
            names: s.model.joints.iter().map(|j| j.name.clone()).collect(),
            pads: s.pad_references.clone(),
            tau: DVector::zeros(s.model.nq()),
            world,
            data,
            state,
        })
    }
}

#[pymethods]
impl Simulator {
    /// The integration step h (s).
    #[getter]
    fn step_size(&self) -> f64 {
        self.world.step
    }

    /// Simulated time (s).
    #[getter]
    fn t(&self) -> f64 {
        self.data.sensors.t
    }

    /// Joint positions q.
    #[getter]
    fn q(&self) -> Vec<f64> {
        self.data.sensors.q.as_slice().to_vec()
    }

    /// Joint velocities q̇.
    #[getter]
    fn v(&self) -> Vec<f64> {
        self.data.sensors.v.as_slice().to_vec()
    }

    /// The object's position (m).
    #[getter]
    fn object_position(&self) -> [f64; 3] {
        self.data.sensors.object_pose.translation.vector.into()
    }

    /// The object's rotation matrix (rows).
    #[getter]
    fn object_rotation(&self) -> [[f64; 3]; 3] {
        let r = self.data.sensors.object_pose.rotation.matrix();
        std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]))
    }

    /// The object's linear (m/s) and angular (rad/s) velocity.
    #[getter]
    fn object_velocity(&self) -> ([f64; 3], [f64; 3]) {
        let s = &self.data.sensors;
        (s.object_velocity.into(), s.object_angular_velocity.into())
    }

    /// Per finger, its force sensor: a dict with `finger`, `in_contact`, `force` (3, N, the
    /// tip's force on the object), `normal` (3), `normal_force` (N) and `compression` (m, the
    /// pad's Δl): what `Controller.step` takes.
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.world
            .contacts
            .iter()
            .zip(&self.data.sensors.contacts)
            .map(|(c, s)| {
                let d = PyDict::new(py);
                d.set_item("finger", &c.name)?;
                d.set_item("in_contact", s.in_contact)?;
                d.set_item("force", <[f64; 3]>::from(s.force))?;
                d.set_item("normal", <[f64; 3]>::from(s.normal))?;
                d.set_item("normal_force", s.normal_force)?;
                d.set_item("compression", s.compression)?;
                Ok(d)
            })
            .collect()
    }

    /// What happened so far, in time order: dicts with `kind` and `t` (s). "made" and "lost"
    /// name the `finger`; a "lost" says whether it is the scenario's planned `release` (a
    /// passing) or a break. "at_limit" names the `joint`, its position `q` at that step's end
    /// and the `limit` it passed.
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.data
            .events
            .iter()
            .map(|e| {
                let d = PyDict::new(py);
                match *e {
                    SimEvent::Made { finger, t } => {
                        d.set_item("kind", "made")?;
                        d.set_item("finger", &self.world.contacts[finger].name)?;
                        d.set_item("t", t)?;
                    }
                    SimEvent::Lost { finger, t } => {
                        d.set_item("kind", "lost")?;
                        d.set_item("finger", &self.world.contacts[finger].name)?;
                        d.set_item("t", t)?;
                        let release = self.pads.get(finger).is_some_and(|r| r.released_at(t));
                        d.set_item("release", release)?;
                    }
                    SimEvent::AtLimit { joint, t, q, limit } => {
                        d.set_item("kind", "at_limit")?;
                        d.set_item("joint", &self.names[joint])?;
                        d.set_item("t", t)?;
                        d.set_item("q", q)?;
                        d.set_item("limit", limit)?;
                    }
                }
                Ok(d)
            })
            .collect()
    }

    /// Advances `steps` RK4 steps under the joint torques `tau` (N m or N), held over them.
    /// Numerical trouble (a non-finite state) raises ValueError with its time; the state stays
    /// at its last valid value. Ctrl-C interrupts a long call between steps.
    #[pyo3(signature = (tau, steps = 1))]
    fn step(&mut self, py: Python<'_>, tau: Vec<f64>, steps: usize) -> PyResult<()> {
        read_joints("tau", &tau, &self.names, &mut self.tau)?;
        let Self {
            world,
            data,
            state,
            tau,
            ..
        } = self;
        let mut left = steps;
        while left > 0 {
            let chunk = left.min(STEPS_PER_SIGNAL_CHECK);
            py.detach(|| {
                for _ in 0..chunk {
                    step(world, data, state, tau)?;
                }
                Ok::<_, ambidex::sim::SimError>(())
            })
            .map_err(value_error)?;
            left -= chunk;
            py.check_signals()?;
        }
        Ok(())
    }
}
