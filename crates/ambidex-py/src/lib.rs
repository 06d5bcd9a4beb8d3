//! Python bindings of ambidex (PyO3, built with maturin; see `crates/ambidex-py/README.md`).
//!
//! - `Scenario`: a scenario file (or the built-in case study), its planner-only run
//!   (`plan`) and its closed-loop run (`run`), each returning a `Run`.
//! - `Run`: the recorded time histories by column name (the README's columns), the stack
//!   changes, the case study's claims, the contact breaks and the wall time.
//! - `Model`: a robot (from a URDF, or a scenario's) and its forward kinematics, frame
//!   Jacobians, mass matrix, inverse dynamics, bias and gravity torques, joints in URDF file
//!   order as `ambidex fk` and `ambidex dynamics` give them.
//!
//! Every error a user can cause (a bad file, a wrong length, a failed run) is a `ValueError`
//! (or `KeyError` for an unknown column or frame) with the library's message. The runs release
//! the GIL, so a batch of runs can use threads.

use std::path::{Path, PathBuf};

use ambidex::claims::{planner_claims, run_claims, Claim, ClaimSettings};
use ambidex::dynamics::{bias, crba, rnea, DynamicsData};
use ambidex::kinematics::{forward_kinematics, frame_jacobian, KinematicsData};
use ambidex::model::{model_from_urdf_file, model_to_urdf, FrameId, UrdfModel};
use ambidex::planner::{plan, StackEvent};
use ambidex::record::TimeSeries;
use ambidex::scenario::{FieldOverride, Scenario as RsScenario};
use ambidex::sim::closed_loop::{
    self, ClosedLoopError, ClosedLoopOptions, ContactBreak, OBJECT_FEEDBACK_GAIN,
};
use ambidex::sim::gain_check::{check_gains, GainCheckOptions, DEFAULT_SAMPLE_EVERY};
use nalgebra::{DVector, Matrix6xX, Vector3};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod stepping;

/// Gravity (m/s²) as given, or a ValueError if it is not finite.
fn gravity_vector(g: [f64; 3]) -> PyResult<Vector3<f64>> {
    if g.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(g))
    } else {
        Err(PyValueError::new_err(format!(
            "gravity = {g:?} is not finite: give three finite numbers (m/s²)"
        )))
    }
}

/// `x` (model order) in file order, or a ValueError if it overflowed f64.
fn finite(urdf: &UrdfModel, what: &str, x: &DVector<f64>) -> PyResult<Vec<f64>> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(urdf.to_file_order(x))
    } else {
        Err(overflow(what))
    }
}

/// The ValueError of a result that overflowed f64.
fn overflow(what: &str) -> PyErr {
    PyValueError::new_err(format!(
        "the {what} is not finite: the inputs overflow f64 (values far beyond physical sizes)"
    ))
}

/// Standard gravity along −z (m/s²), the default of `ambidex dynamics`.
const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A scenario ready to run: the robot, the object, the contacts, the initial configuration and
/// the planner, controller and simulation settings (the TOML format of the README).
#[pyclass(module = "ambidex", frozen)]
struct Scenario {
    inner: RsScenario,
}

#[pymethods]
impl Scenario {
    /// The built-in case study (`scenarios/paper.toml`), with the fields in `set` overridden
    /// (`{"controller.kp": 2e4, "contacts[2].pad.stiffness": 800}`, as `ambidex sweep --set`).
    #[staticmethod]
    #[pyo3(signature = (set = None))]
    fn paper(set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let overrides = overrides(set)?;
        RsScenario::paper_with(&overrides)
            .map(|inner| Self { inner })
            .map_err(value_error)
    }

    /// Reads a scenario file (relative paths in it, a URDF, resolve against its folder), with
    /// the fields in `set` overridden.
    #[staticmethod]
    #[pyo3(signature = (path, set = None))]
    fn from_file(path: PathBuf, set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let overrides = overrides(set)?;
        RsScenario::from_path_with(&path, &overrides)
            .map(|inner| Self { inner })
            .map_err(value_error)
    }

    /// Builds a scenario from TOML text; `name` names it in messages, `base_dir` resolves
    /// relative paths (default: the current folder) and the fields in `set` are overridden.
    #[staticmethod]
    #[pyo3(signature = (text, name = "scenario.toml", base_dir = None, set = None))]
    fn from_toml(
        text: &str,
        name: &str,
        base_dir: Option<PathBuf>,
        set: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let base = base_dir.unwrap_or_else(|| PathBuf::from("."));
        RsScenario::from_toml_with(text, name, &base, &overrides(set)?)
            .map(|inner| Self { inner })
            .map_err(value_error)
    }

    /// The scenario's name (its `name` field).
    #[getter]
    fn name(&self) -> String {
        self.inner.file.name.clone()
    }

    /// The robot's joint names, in the order of q.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner
            .model
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// The initial configuration q (rad or m), solved onto the contacts.
    #[getter]
    fn initial_q(&self) -> Vec<f64> {
        self.inner.initial_state.q.iter().copied().collect()
    }

    /// The task duration of the planner (s).
    #[getter]
    fn duration(&self) -> PyResult<f64> {
        Ok(self.inner.planner().map_err(value_error)?.duration)
    }

    /// The kinematic classification of the initial grasp (Section II-C), as `ambidex classify
    /// --json` gives it: `redundant`, `indeterminate`, `indeterminate_dim` (0 for a determinate
    /// grasp, which the planner needs), `indeterminate_motions` and per finger `finger`,
    /// `columns`, `rank`, `null_space_dim`, `redundant`, `j_eta_rank`.
    fn classify<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let class = self.inner.initial_class().map_err(value_error)?;
        let text = serde_json::to_string(&class).map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// The resolved scenario as TOML text (defaults filled in, overrides applied): what
    /// `ambidex scenario show` prints.
    fn resolved_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner.file).map_err(value_error)
    }

    /// Writes the scenario's robot as URDF (`ambidex scenario export --urdf`), so Pinocchio or
    /// MuJoCo load the same model; its movable joints are in q's order.
    fn export_urdf(&self, path: PathBuf) -> PyResult<()> {
        std::fs::write(&path, model_to_urdf(&self.inner.model))
            .map_err(|e| value_error(format!("cannot write {}: {e}", path.display())))
    }

    /// The scenario's robot (joints in the order of q).
    fn model(&self) -> Model {
        Model {
            urdf: UrdfModel::in_model_order(self.inner.model.clone()),
        }
    }

    /// The planner alone (Figs. 5-6): integrates q̃_d over the task (or `duration` s) at the
    /// planner period and records every sample.
    #[pyo3(signature = (duration = None))]
    fn plan(&self, py: Python<'_>, duration: Option<f64>) -> PyResult<Run> {
        let scenario = &self.inner;
        scenario.require_determinate().map_err(value_error)?;
        let planner = scenario.planner_for(duration).map_err(value_error)?;
        let started = std::time::Instant::now();
        let record = py
            .detach(|| {
                plan(
                    &scenario.model,
                    &scenario.grasp,
                    &planner,
                    &scenario.initial_state,
                    1,
                )
            })
            .map_err(|e| value_error(format!("{}: planner: {e}", scenario.name)))?;
        let claims = planner_claims(
            &record.series,
            &record.events,
            &ClaimSettings::for_scenario(scenario),
        );
        Ok(Run {
            series: record.series,
            events: record.events,
            claims,
            contact_breaks: Vec::new(),
            releases: Vec::new(),
            wall_time: started.elapsed().as_secs_f64(),
        })
    }

    /// The closed loop (Figs. 5-9): the planner online, the controller (40) and the simulator,
    /// for the task (or `duration` s); `object_feedback` closes the planner's loop on the
    /// simulated object pose (beyond the paper).
    #[pyo3(signature = (duration = None, object_feedback = false))]
    fn run(&self, py: Python<'_>, duration: Option<f64>, object_feedback: bool) -> PyResult<Run> {
        let scenario = &self.inner;
        // The closed loop checks the grasp's determinacy and the duration itself.
        let options = ClosedLoopOptions {
            object_feedback: object_feedback.then_some(OBJECT_FEEDBACK_GAIN),
            duration,
            ..ClosedLoopOptions::default()
        };
        let record = py
            .detach(|| closed_loop::run(scenario, &options))
            .map_err(|e| match e {
                // A scenario's error names the file itself.
                ClosedLoopError::Scenario(e) => value_error(e),
                e => value_error(format!("{}: closed loop: {e}", scenario.name)),
            })?;
        let claims = run_claims(&record, &ClaimSettings::for_scenario(scenario));
        let pairs = |v: &[ContactBreak]| v.iter().map(|b| (b.finger.clone(), b.t)).collect();
        Ok(Run {
            contact_breaks: pairs(&record.contact_breaks),
            releases: pairs(&record.releases),
            wall_time: record.wall_time.as_secs_f64(),
            series: record.series,
            events: record.stack_events,
            claims,
        })
    }

    /// Theorem 1's sufficient gain conditions (56) and (65) per finger, and the sampled-data
    /// check, as `ambidex check-gains --json` gives them: a dict with `scenario`,
    /// `phi_source`, `conditions_hold`, `fingers` (per finger `gains`, `bounds`, `rho`,
    /// `condition_56`, `condition_65`, `rho_interval`, `required_kd`), `sampled` and `holds`
    /// (both conditions for every finger and a stable sampled loop). Φ comes from a closed-loop
    /// run unless `phi` (m) is given; `rho` fixes ρ; the bounds use every `every`-th planner
    /// sample (default 20, as `ambidex check-gains --every`). Other gains: override them
    /// (`Scenario.paper(set={"controller.kd": 30})`).
    #[pyo3(signature = (phi = None, rho = None, every = DEFAULT_SAMPLE_EVERY))]
    fn check_gains<'py>(
        &self,
        py: Python<'py>,
        phi: Option<f64>,
        rho: Option<f64>,
        every: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let s = &self.inner;
        let controller = s.controller().map_err(value_error)?;
        let options = GainCheckOptions {
            phi,
            rho,
            sample_every: every,
        };
        let checked = py
            .detach(|| check_gains(s, &controller, &options))
            .map_err(value_error)?;
        let mut doc = checked.to_json();
        doc["holds"] = checked.holds().into();
        let text = serde_json::to_string(&doc).map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// How the closed loop's periods nest: a dict with `planner_period`, `control_period` and
    /// `step_size` (the RK4 step, s), `controls_per_plan` (the planner steps at every such
    /// control instant), `steps_per_control` (RK4 steps per control period) and
    /// `record_every` (`ambidex run` records every such control instant). A planner period
    /// that is no whole multiple of the control period raises ValueError, as `run` does.
    fn timing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        let planner = s.planner().map_err(value_error)?;
        let settings = s.simulation_settings().map_err(value_error)?;
        let per_plan = closed_loop::controls_per_plan(planner.period, settings.control_period)
            .map_err(|e| value_error(format!("{}: {e}", s.name)))?;
        let d = PyDict::new(py);
        d.set_item("planner_period", planner.period)?;
        d.set_item("control_period", settings.control_period)?;
        d.set_item("step_size", settings.step)?;
        d.set_item("controls_per_plan", per_plan)?;
        d.set_item("steps_per_control", settings.steps_per_control())?;
        d.set_item("record_every", settings.record_every.max(1))?;
        Ok(d)
    }

    /// The planner (39), to step by hand (`Planner.step`), from the initial grasp.
    fn planner(&self) -> PyResult<stepping::Planner> {
        stepping::Planner::new(&self.inner)
    }

    /// The controller's reference generator (`kind` "hermite" or "segment"), at rest at the
    /// initial q, with the planner's period.
    #[pyo3(signature = (kind = "hermite"))]
    fn reference(&self, kind: &str) -> PyResult<stepping::Reference> {
        stepping::Reference::new(&self.inner, kind)
    }

    /// The controller (40) with the arms' joint PD, to step by hand (`Controller.step`).
    fn controller(&self) -> PyResult<stepping::Controller> {
        stepping::Controller::new(&self.inner)
    }

    /// The simulated world at rest in the initial grasp, to step by hand (`Simulator.step`).
    fn simulator(&self) -> PyResult<stepping::Simulator> {
        stepping::Simulator::new(&self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, {} joints, {} fingers)",
            self.inner.file.name,
            self.inner.model.nq(),
            self.inner.grasp.fingers.len()
        )
    }
}

/// The overrides of a `set` dict: field path to value.
fn overrides(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<FieldOverride>> {
    let Some(d) = set else {
        return Ok(Vec::new());
    };
    d.iter()
        .map(|(k, v)| {
            Ok(FieldOverride {
                path: k.extract()?,
                value: toml_text(&v)?,
            })
        })
        .collect()
}

/// A Python value as TOML text: bool, int and float as TOML writes them, a str as TOML text
/// itself (so a TOML string needs its quotes: `'"stop"'`).
fn toml_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = v.extract::<bool>() {
        return Ok(b.to_string());
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(i.to_string());
    }
    if let Ok(x) = v.extract::<f64>() {
        // TOML spells the non-finite values nan, inf and -inf.
        return Ok(if x.is_nan() {
            "nan".into()
        } else {
            format!("{x:?}")
        });
    }
    v.extract::<String>().map_err(|_| {
        PyValueError::new_err(format!(
            "override value {v}: expected a bool, an int, a float or TOML text in a str"
        ))
    })
}

/// A finished run: its time histories by column, its stack changes and the case study's claims.
#[pyclass(module = "ambidex", frozen)]
struct Run {
    series: TimeSeries,
    events: Vec<StackEvent>,
    claims: Vec<Claim>,
    contact_breaks: Vec<(String, f64)>,
    releases: Vec<(String, f64)>,
    wall_time: f64,
}

#[pymethods]
impl Run {
    /// The recorded columns (the README documents each, with its unit).
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.series.columns().to_vec()
    }

    /// The number of recorded samples.
    fn __len__(&self) -> usize {
        self.series.len()
    }

    fn __contains__(&self, name: &str) -> bool {
        self.series.index(name).is_some()
    }

    /// One column's values, one per sample.
    fn __getitem__(&self, name: &str) -> PyResult<Vec<f64>> {
        self.series.column(name).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "no column {name:?}; the run recorded: {}",
                self.series.columns().join(", ")
            ))
        })
    }

    /// Every removal and insertion: dicts with `task` (priority number), `t` (s) and `kind`
    /// ("removal" or "insertion").
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.events
            .iter()
            .map(|e| {
                let d = PyDict::new(py);
                d.set_item("task", e.task)?;
                d.set_item("t", e.t)?;
                d.set_item("kind", if e.removed { "removal" } else { "insertion" })?;
                Ok(d)
            })
            .collect()
    }

    /// The case study's claims on this run: dicts with `figure`, `claim`, `measured`, `pass`.
    #[getter]
    fn claims<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.claims
            .iter()
            .map(|c| {
                let d = PyDict::new(py);
                d.set_item("figure", c.figure)?;
                d.set_item("claim", &c.statement)?;
                d.set_item("measured", &c.measured)?;
                d.set_item("pass", c.pass)?;
                Ok(d)
            })
            .collect()
    }

    /// The contacts that broke, as (finger, t) pairs (none in a planner-only run); planned
    /// releases are in `releases`.
    #[getter]
    fn contact_breaks(&self) -> Vec<(String, f64)> {
        self.contact_breaks.clone()
    }

    /// The contacts let go as planned (a hand-to-hand passing), as (finger, t) pairs.
    #[getter]
    fn releases(&self) -> Vec<(String, f64)> {
        self.releases.clone()
    }

    /// The run's wall time (s).
    #[getter]
    fn wall_time(&self) -> f64 {
        self.wall_time
    }

    /// Writes the time histories as CSV (the same file as `ambidex run`'s `timeseries.csv`).
    fn write_csv(&self, path: PathBuf) -> PyResult<()> {
        let fail = |e: std::io::Error| value_error(format!("cannot write {}: {e}", path.display()));
        let file = std::fs::File::create(&path).map_err(fail)?;
        self.series
            .write_csv(std::io::BufWriter::new(file))
            .map_err(fail)
    }

    fn __repr__(&self) -> String {
        format!(
            "Run({} samples, {} columns, {} stack changes, {}/{} claims met)",
            self.series.len(),
            self.series.columns().len(),
            self.events.len(),
            self.claims.iter().filter(|c| c.pass).count(),
            self.claims.len()
        )
    }
}

/// A robot: a kinematic tree with its inertias, joints in the user's order (a URDF's file
/// order, or a scenario's q order).
#[pyclass(module = "ambidex", frozen)]
struct Model {
    urdf: UrdfModel,
}

#[pymethods]
impl Model {
    /// Reads a URDF (fixed joints merged); joints in the order the movable joints appear in
    /// the file.
    #[staticmethod]
    fn from_urdf(path: PathBuf) -> PyResult<Self> {
        let urdf = model_from_urdf_file(Path::new(&path)).map_err(value_error)?;
        Ok(Self { urdf })
    }

    /// The joint names, in the order of q.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.urdf.joint_names()
    }

    /// The frame names (a URDF's links, a scenario's palms and tips).
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.urdf
            .model
            .frames
            .iter()
            .map(|f| f.name.clone())
            .collect()
    }

    /// The number of joints.
    #[getter]
    fn nq(&self) -> usize {
        self.urdf.model.nq()
    }

    /// The same robot with each joint's armature (reflected actuator inertia, kg m² or kg,
    /// each ≥ 0) added to M's diagonal and as armature · q̈ to the inverse dynamics.
    fn with_armature(&self, armature: Vec<f64>) -> PyResult<Model> {
        let values = self.to_model_order("armature", &armature)?;
        let urdf = self.urdf.with_armature(&values).map_err(value_error)?;
        Ok(Model { urdf })
    }

    /// Forward kinematics: for each frame (default: all), a dict with `position` (3), `rotation`
    /// (3 x 3) and `jacobian` (6 x n: linear then angular velocity, root-frame axes).
    #[pyo3(signature = (q, frames = None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
        frames: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = &self.urdf.model;
        let q = self.to_model_order("q", &q)?;
        let ids: Vec<FrameId> = match frames {
            None => (0..model.frames.len()).map(FrameId).collect(),
            Some(names) => names
                .iter()
                .map(|n| {
                    model
                        .frame_id(n)
                        .map_err(|e| PyKeyError::new_err(e.to_string()))
                })
                .collect::<PyResult<_>>()?,
        };
        let mut data = KinematicsData::new(model);
        forward_kinematics(model, &mut data, &q).map_err(value_error)?;
        let mut jac = Matrix6xX::zeros(model.nq());
        let out = PyDict::new(py);
        for f in ids {
            frame_jacobian(model, &data, f, &mut jac);
            let placement = &data.frame_placements[f.0];
            let r = placement.rotation.matrix();
            let entry = PyDict::new(py);
            entry.set_item("position", placement.translation.vector.as_slice().to_vec())?;
            entry.set_item(
                "rotation",
                (0..3)
                    .map(|i| (0..3).map(|j| r[(i, j)]).collect())
                    .collect::<Vec<Vec<f64>>>(),
            )?;
            entry.set_item(
                "jacobian",
                (0..6)
                    .map(|row| {
                        self.urdf
                            .file_order
                            .iter()
                            .map(|id| jac[(row, id.0)])
                            .collect()
                    })
                    .collect::<Vec<Vec<f64>>>(),
            )?;
            out.set_item(&model.frame(f).name, entry)?;
        }
        Ok(out)
    }

    /// The joint-space mass matrix M(q) (CRBA), n x n.
    fn mass_matrix(&self, q: Vec<f64>) -> PyResult<Vec<Vec<f64>>> {
        let q = self.to_model_order("q", &q)?;
        let mut data = DynamicsData::new(&self.urdf.model);
        crba(&self.urdf.model, &mut data, &q).map_err(value_error)?;
        if !data.mass_matrix.iter().all(|x| x.is_finite()) {
            return Err(overflow("mass matrix M(q)"));
        }
        Ok(self.urdf.matrix_to_file_order(&data.mass_matrix))
    }

    /// Inverse dynamics (RNEA): τ = M(q) a + C(q, v) v + g(q), gravity (m/s²) in the root
    /// frame.
    #[pyo3(signature = (q, v, a, gravity = DEFAULT_GRAVITY))]
    fn rnea(&self, q: Vec<f64>, v: Vec<f64>, a: Vec<f64>, gravity: [f64; 3]) -> PyResult<Vec<f64>> {
        let (q, v) = (self.to_model_order("q", &q)?, self.to_model_order("v", &v)?);
        let a = self.to_model_order("a", &a)?;
        let model = &self.urdf.model;
        let mut data = DynamicsData::new(model);
        rnea(model, &mut data, &q, &v, &a, &gravity_vector(gravity)?).map_err(value_error)?;
        finite(&self.urdf, "inverse dynamics tau", &data.tau)
    }

    /// Forward dynamics: q̈ = M(q)⁻¹ (τ − C(q, v) v − g(q)), the simulator's (tree-sparse LᵀDL of
    /// M), gravity (m/s²) in the root frame.
    #[pyo3(signature = (q, v, tau, gravity = DEFAULT_GRAVITY))]
    fn forward_dynamics(
        &self,
        q: Vec<f64>,
        v: Vec<f64>,
        tau: Vec<f64>,
        gravity: [f64; 3],
    ) -> PyResult<Vec<f64>> {
        let (q, v) = (self.to_model_order("q", &q)?, self.to_model_order("v", &v)?);
        let tau = self.to_model_order("tau", &tau)?;
        let model = &self.urdf.model;
        let mut data = DynamicsData::new(model);
        ambidex::dynamics::forward_dynamics(
            model,
            &mut data,
            &q,
            &v,
            &tau,
            &gravity_vector(gravity)?,
        )
        .map_err(value_error)?;
        finite(&self.urdf, "forward dynamics acceleration", &data.ddq)
    }

    /// The bias b = C(q, v) v + g(q).
    #[pyo3(signature = (q, v, gravity = DEFAULT_GRAVITY))]
    fn bias(&self, q: Vec<f64>, v: Vec<f64>, gravity: [f64; 3]) -> PyResult<Vec<f64>> {
        let (q, v) = (self.to_model_order("q", &q)?, self.to_model_order("v", &v)?);
        let model = &self.urdf.model;
        let mut data = DynamicsData::new(model);
        bias(model, &mut data, &q, &v, &gravity_vector(gravity)?).map_err(value_error)?;
        finite(&self.urdf, "bias", &data.bias)
    }

    /// The gravity torques g(q) of (40).
    #[pyo3(signature = (q, gravity = DEFAULT_GRAVITY))]
    fn gravity_torques(&self, q: Vec<f64>, gravity: [f64; 3]) -> PyResult<Vec<f64>> {
        let q = self.to_model_order("q", &q)?;
        let model = &self.urdf.model;
        let mut data = DynamicsData::new(model);
        ambidex::dynamics::gravity(model, &mut data, &q, &gravity_vector(gravity)?)
            .map_err(value_error)?;
        finite(&self.urdf, "gravity torques g(q)", &data.gravity)
    }

    fn __repr__(&self) -> String {
        let model = &self.urdf.model;
        format!(
            "Model({:?}, {} joints, {} frames)",
            model.name,
            model.nq(),
            model.frames.len()
        )
    }
}

impl Model {
    /// Per-joint values given in the user's order, in model order; an error naming `what` and
    /// the joints on a wrong length or a non-finite value.
    fn to_model_order(&self, what: &str, values: &[f64]) -> PyResult<DVector<f64>> {
        if let Some(k) = values.iter().position(|x| !x.is_finite()) {
            let joint = self.joint_names().get(k).cloned().unwrap_or_default();
            return Err(PyValueError::new_err(format!(
                "{what}[{k}] (joint '{joint}') = {} is not finite",
                values[k]
            )));
        }
        self.urdf.to_model_order(values).ok_or_else(|| {
            PyValueError::new_err(format!(
                "{what} has {} values, the model has {} joints ({})",
                values.len(),
                self.urdf.model.nq(),
                self.joint_names().join(", ")
            ))
        })
    }
}

/// ambidex: planning and parallel force/position control of redundant dual-arm/hand
/// manipulation (Caccavale et al., Robotica 2013).
#[pymodule]
#[pyo3(name = "ambidex")]
fn ambidex_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Scenario>()?;
    m.add_class::<Run>()?;
    m.add_class::<Model>()?;
    m.add_class::<stepping::Planner>()?;
    m.add_class::<stepping::Reference>()?;
    m.add_class::<stepping::Controller>()?;
    m.add_class::<stepping::Simulator>()?;
    Ok(())
}
