//! Scenario files (TOML): the robot, the object, the contacts, the initial configuration and
//! the planner, controller and simulation settings; validated with errors that name the
//! file, the field and the fix. The paper's case study is built in.

mod build;
mod controller;
mod error;
pub mod file;
mod overrides;
mod planner;
mod syntax;

use std::path::Path;

use nalgebra::Vector3;

pub use build::origin_placement;
pub use error::ScenarioError;
pub use file::ScenarioFile;
pub use overrides::{apply_overrides, FieldOverride, Layered, PLAN_IGNORES};

use crate::contact::PadReference;
use crate::grasp::{classify, Grasp, GraspClass, GraspKinematics, GraspSetupError, GraspState};
use crate::model::Model;
use crate::sim::closed_loop::controls_per_plan;
use crate::spatial::Placement;

/// The reconstructed case study of the paper, Section IV (`scenarios/paper.toml`).
pub const PAPER_SCENARIO: &str = include_str!("../../../../scenarios/paper.toml");

/// The name messages give the built-in case study.
pub const PAPER_SCENARIO_NAME: &str = "scenarios/paper.toml (built in)";

/// A scenario ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file name it came from (for messages).
    pub name: String,
    /// The parsed file.
    pub file: ScenarioFile,
    /// The robot.
    pub model: Model,
    /// The grasp, with finger frames aligned at the initial configuration.
    pub grasp: Grasp,
    /// The initial configuration: q, η and Δl consistent with the object pose.
    pub initial_state: GraspState,
    /// The initial (and desired) object pose T_o.
    pub object_pose: Placement,
    /// Principal moments of inertia of the object (kg m²).
    pub object_inertia: Vector3<f64>,
    /// Desired normal forces f_d per finger (N), the paper's signs.
    pub desired_forces: Vec<f64>,
    /// Each finger's f_d(t) and stand-off (constant f_d unless the file schedules them).
    pub pad_references: Vec<PadReference>,
    /// Gravity in Σ_b (m/s²).
    pub gravity: Vector3<f64>,
}

/// How many `base` files a chain may have.
const MAX_LAYERS: usize = 8;

/// The scenario text with its `base` chain resolved (see [`Layered`]): the base's text with this
/// file's overrides applied, named `name (on base)`, relative paths from the base's folder. A
/// file without `base` is returned as it is.
fn flatten(
    text: &str,
    name: &str,
    dir: &Path,
    depth: usize,
) -> Result<(String, String, std::path::PathBuf), ScenarioError> {
    let Some(layered) = Layered::parse(text, name, dir)? else {
        return Ok((text.to_string(), name.to_string(), dir.to_path_buf()));
    };
    let base_name = layered.base_path.display().to_string();
    if depth >= MAX_LAYERS {
        return Err(ScenarioError::Invalid {
            file: name.to_string(),
            field: "base".into(),
            value: format!("\"{base_name}\""),
            expected: format!("a chain of at most {MAX_LAYERS} base files (does one name itself?)"),
        });
    }
    let (base_text, base_flat_name, base_dir) =
        flatten(&layered.base_text, &base_name, &layered.base_dir, depth + 1)?;
    let name = format!("{name} (on {base_flat_name})");
    let text = apply_overrides(&base_text, &name, &layered.overrides)?;
    Ok((text, name, base_dir))
}

impl Scenario {
    /// Parses and builds a scenario from TOML text; `name` names it in messages and
    /// `base_dir` resolves relative paths (a URDF). A file may instead name a `base` scenario
    /// and list `[overrides]` of its fields (see [`Layered`]).
    pub fn from_toml(text: &str, name: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        Self::from_toml_with(text, name, base_dir, &[])
    }

    /// [`Self::from_toml`] with fields overridden first (see [`FieldOverride`]); messages name
    /// the scenario `name (with path = value, ...)`.
    pub fn from_toml_with(
        text: &str,
        name: &str,
        base_dir: &Path,
        overrides: &[FieldOverride],
    ) -> Result<Self, ScenarioError> {
        let (mut text, mut name, base_dir) = flatten(text, name, base_dir, 0)?;
        if !overrides.is_empty() {
            text = apply_overrides(&text, &name, overrides)?;
            let list: Vec<String> = overrides.iter().map(ToString::to_string).collect();
            name = format!("{name} (with {})", list.join(", "));
        }
        let file: ScenarioFile = syntax::parse_toml(&text, &name)?;
        let scenario = build::build(file, &name, &base_dir)?;
        // Every table is checked on loading, so a command that reads only some of them
        // (`run --planner-only`, `classify`) still rejects a bad value in the others.
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads and builds a scenario file.
    pub fn from_path(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_path_with(path, &[])
    }

    /// [`Self::from_path`] with fields overridden first (see [`FieldOverride`]).
    pub fn from_path_with(path: &Path, overrides: &[FieldOverride]) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let text = crate::input::read_text(path).map_err(|message| ScenarioError::Io {
            file: name.clone(),
            message,
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_with(&text, &name, base, overrides)
    }

    /// The built-in case study.
    pub fn paper() -> Result<Self, ScenarioError> {
        Self::paper_with(&[])
    }

    /// The built-in case study with fields overridden first (see [`FieldOverride`]).
    pub fn paper_with(overrides: &[FieldOverride]) -> Result<Self, ScenarioError> {
        Self::from_toml_with(
            PAPER_SCENARIO,
            PAPER_SCENARIO_NAME,
            Path::new("."),
            overrides,
        )
    }

    /// Builds the parts of every table the file has (the planner; the controller; the
    /// simulated world and its timing), so each is checked: the first error found. Every
    /// loader ([`Self::from_toml_with`] and those built on it) has called it. A file
    /// without `[planner]` (or `[controller]`, `[simulation]`) is valid for what needs only
    /// the grasp (`ambidex classify`); a run asks for the missing table itself.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let planner = match self.file.planner {
            Some(_) => Some(self.planner()?),
            None => None,
        };
        if self.file.controller.is_some() {
            self.controller()?;
        }
        if self.file.simulation.is_some() {
            self.world()?;
        }
        if let (Some(planner), Some(_)) = (planner, &self.file.controller) {
            // The closed loop runs the planner at every P-th control instant.
            let control = self.simulation_settings()?.control_period;
            if controls_per_plan(planner.period, control).is_err() {
                return Err(build::Check { file: &self.name }.invalid(
                    "planner.period",
                    planner.period,
                    format!(
                        "a whole multiple (>= 1) of simulation.control_period = {control} s, \
                         as the closed loop runs the planner at every P-th control instant"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Whether some finger's |f_d| follows a schedule (a passing): the controller then takes
    /// |f_d(t)| from [`Scenario::pad_references`] instead of each law's constant f_d.
    pub fn schedules_forces(&self) -> bool {
        self.pad_references
            .iter()
            .any(|r| r.force.first_time().is_some())
    }

    /// The kinematic classification of the initial grasp (Section II-C).
    pub fn initial_class(&self) -> Result<GraspClass, ScenarioError> {
        let mut gk = GraspKinematics::new(&self.model, &self.grasp);
        gk.update(&self.model, &self.grasp, &self.initial_state)
            .map_err(|e| self.grasp_error(e.into()))?;
        Ok(classify(&self.model, &self.grasp, &gk))
    }

    /// The planner's precondition (Section III): a kinematically determinate initial grasp.
    /// An error naming the indeterminate motions' dimension and the fix otherwise.
    pub fn require_determinate(&self) -> Result<(), ScenarioError> {
        let class = self.initial_class()?;
        if class.indeterminate() {
            return Err(self.grasp_error(GraspSetupError::Indeterminate {
                dim: class.indeterminate_dim,
            }));
        }
        Ok(())
    }

    fn grasp_error(&self, source: GraspSetupError) -> ScenarioError {
        ScenarioError::Grasp {
            file: self.name.clone(),
            source,
        }
    }
}
