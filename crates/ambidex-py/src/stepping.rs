//! The closed loop's parts one step at a time, for loops composed in Python: the planner (39)
//! (`Planner`), the reference between its samples (`Reference`), the controller (40)
//! (`Controller`) and the simulator (`Simulator`). `ambidex run` composes the same parts in the
//! same order (`ambidex::sim::closed_loop`), so a Python loop of them gives its results bit for
//! bit, and any one part can be swapped for the user's own (another controller, another
//! simulator). Joints are in the scenario's q order (`Scenario.joint_names`).

use ambidex::control::{
    Controller as RsController, ControllerState, ControllerWorkspace, Measurement,
    Reference as ControlReference, TipForce,
};
use ambidex::grasp::Grasp;
use ambidex::hazards::HazardLog;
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
    hazards: HazardLog,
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
            hazards: HazardLog::new(planner.hazards),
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

    /// One planner step (39) from q̃_d(κ): a dict with `t` (κT, s), `q` (q_d(κ), the state the
    /// step started from), `v` (q̇_d(κ), the step's joint rates), `removed` and `inserted` (a
    /// task's priority number, or None) and `hazards` (what the step met, in words). These
    /// `t`, `q`, `v` are what `Reference.push` takes. A hazard the scenario says to stop on, or
    /// numerical trouble, raises ValueError naming it and its time.
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.before.copy_from(&self.state);
        let t0 = self.state.t;
        let report = self
            .planner
            .step(&self.model, &self.grasp, &mut self.ws, &mut self.state)
            .map_err(|e| value_error(format!("planner step at t = {t0} s: {e}")))?;
        let seen = self.hazards.hazards.len();
        log_step_hazards(
            &self.model,
            &self.grasp,
            &report,
            t0,
            &self.before.grasp.q,
            &mut self.past_limits,
            &mut self.hazards,
        )
        .map_err(value_error)?;
        let nq = self.model.nq();
        let d = PyDict::new(py);
        d.set_item("t", t0)?;
        d.set_item("q", self.before.grasp.q.as_slice().to_vec())?;
        d.set_item(
            "v",
            self.state
                .q_tilde_dot
                .rows(0, nq)
                .iter()
                .copied()
                .collect::<Vec<f64>>(),
        )?;
        d.set_item("removed", report.removed)?;
        d.set_item("inserted", report.inserted)?;
        let met: Vec<String> = self.hazards.hazards[seen..]
            .iter()
            .map(|h| h.to_string())
            .collect();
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
        })
    }
}

#[pymethods]
impl Reference {
    /// A planner sample: `t` (κT), `q` (q_d(κ)) and `v` (q̇_d(κ)), as `Planner.step` gives
    /// them; the active segment starts at `t`.
    fn push(&mut self, t: f64, q: Vec<f64>, v: Vec<f64>) -> PyResult<()> {
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!("t = {t} is not finite")));
        }
        read_joints("q", &q, &self.names, &mut self.q)?;
        read_joints("v", &v, &self.names, &mut self.v)?;
        self.generator.push(t, &self.q, &self.v);
        Ok(())
    }

    /// (q_d, q̇_d) at time `t` (s), on the active segment.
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
    names: Vec<String>,
    fingers: Vec<String>,
    buffers: [DVector<f64>; 4],
    tips: Vec<TipForce>,
    tau: DVector<f64>,
    saturated: usize,
}

impl Controller {
    pub(crate) fn new(s: &RsScenario) -> PyResult<Self> {
        let controller = s.controller().map_err(value_error)?;
        let nq = s.model.nq();
        Ok(Self {
            ws: controller.workspace(&s.model),
            state: controller.initial_state(),
            names: s.model.joints.iter().map(|j| j.name.clone()).collect(),
            fingers: s.grasp.fingers.iter().map(|f| f.name.clone()).collect(),
            buffers: std::array::from_fn(|_| DVector::zeros(nq)),
            tips: vec![TipForce::default(); s.grasp.fingers.len()],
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

    /// Back to the initial state (force integrals zero, filters empty).
    fn reset(&mut self) {
        self.state = self.controller.initial_state();
    }

    /// One control step: the joint torques τ from the references `q_d`, `v_d`, the measured `q`,
    /// `v` and, per finger, a contact dict with `force` (3, N, the tip's force on the object),
    /// `normal` (3, the object's outward unit normal) and `normal_force` (N): what
    /// `Simulator.contacts` gives. `forces`: |f_d| per finger (N) for a schedule of them (a
    /// passing); None, each law's constant f_d.
    #[pyo3(signature = (q_d, v_d, q, v, contacts, forces = None))]
    fn step(
        &mut self,
        q_d: Vec<f64>,
        v_d: Vec<f64>,
        q: Vec<f64>,
        v: Vec<f64>,
        contacts: Vec<Bound<'_, PyDict>>,
        forces: Option<Vec<f64>>,
    ) -> PyResult<Vec<f64>> {
        let [bq_d, bv_d, bq, bv] = &mut self.buffers;
        read_joints("q_d", &q_d, &self.names, bq_d)?;
        read_joints("v_d", &v_d, &self.names, bv_d)?;
        read_joints("q", &q, &self.names, bq)?;
        read_joints("v", &v, &self.names, bv)?;
        let n = self.fingers.len();
        if contacts.len() != n {
            return Err(PyValueError::new_err(format!(
                "contacts has {} entries, the controller has {n} fingers ({})",
                contacts.len(),
                self.fingers.join(", ")
            )));
        }
        for (i, (tip, d)) in self.tips.iter_mut().zip(&contacts).enumerate() {
            let item = d.get_item("normal_force")?.ok_or_else(|| {
                PyValueError::new_err(format!("contacts[{i}] has no \"normal_force\""))
            })?;
            let normal_force: f64 = item.extract()?;
            if !normal_force.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "contacts[{i}][\"normal_force\"] = {normal_force} is not finite"
                )));
            }
            *tip = TipForce {
                force: read_vector3(d, i, "force")?,
                normal: read_vector3(d, i, "normal")?,
                normal_force,
            };
        }
        if let Some(f) = &forces {
            if f.len() != n || !f.iter().all(|x| x.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "forces = {f:?}: expected {n} finite values, one per finger ({})",
                    self.fingers.join(", ")
                )));
            }
        }
        let reference = ControlReference {
            q: bq_d,
            v: bv_d,
            forces: forces.as_deref(),
        };
        let measured = Measurement {
            q: bq,
            v: bv,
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
    tau: DVector<f64>,
}

impl Simulator {
    pub(crate) fn new(s: &RsScenario) -> PyResult<Self> {
        let world = s.world().map_err(value_error)?;
        let mut data = SimData::new(&world);
        let mut state = SimState::at_rest(&world, &s.initial_state.q, &s.object_pose);
        forward(&world, &mut data, &mut state).map_err(value_error)?;
        Ok(Self {
            names: s.model.joints.iter().map(|j| j.name.clone()).collect(),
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

    /// What happened so far, in time order: dicts with `kind` ("made" or "lost", with `finger`;
    /// "at_limit", with `joint`) and `t` (s).
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.data
            .events
            .iter()
            .map(|e| {
                let d = PyDict::new(py);
                match *e {
                    SimEvent::Made { finger, t } | SimEvent::Lost { finger, t } => {
                        let kind = if matches!(e, SimEvent::Made { .. }) {
                            "made"
                        } else {
                            "lost"
                        };
                        d.set_item("kind", kind)?;
                        d.set_item("finger", &self.world.contacts[finger].name)?;
                        d.set_item("t", t)?;
                    }
                    SimEvent::AtLimit { joint, t, .. } => {
                        d.set_item("kind", "at_limit")?;
                        d.set_item("joint", &self.names[joint])?;
                        d.set_item("t", t)?;
                    }
                }
                Ok(d)
            })
            .collect()
    }

    /// Advances `steps` RK4 steps under the joint torques `tau` (N m or N), held over them.
    /// Numerical trouble (a non-finite state) raises ValueError with its time; the state stays
    /// at its last valid value.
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
        py.detach(|| {
            for _ in 0..steps {
                step(world, data, state, tau)?;
            }
            Ok::<_, ambidex::sim::SimError>(())
        })
        .map_err(value_error)
    }
}
