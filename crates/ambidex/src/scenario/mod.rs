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
pub use overrides::{apply_overrides, FieldOverride};

use crate::grasp::{classify, Grasp, GraspClass, GraspKinematics, GraspSetupError, GraspState};
use crate::model::Model;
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
    /// Δl_d = |f_d| / k per finger (m).
    pub desired_compressions: Vec<f64>,
    /// Gravity in Σ_b (m/s²).
    pub gravity: Vector3<f64>,
}

impl Scenario {
    /// Parses and builds a scenario from TOML text; `name` names it in messages and
    /// `base_dir` resolves relative paths (a URDF).
    pub fn from_toml(text: &str, name: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = syntax::parse_toml(text, name)?;
        build::build(file, name, base_dir)
    }

    /// [`Self::from_toml`] with fields overridden first (see [`FieldOverride`]); messages name
    /// the scenario `name (with path = value, ...)`.
    pub fn from_toml_with(
        text: &str,
        name: &str,
        base_dir: &Path,
        overrides: &[FieldOverride],
    ) -> Result<Self, ScenarioError> {
        if overrides.is_empty() {
            return Self::from_toml(text, name, base_dir);
        }
        let text = apply_overrides(text, name, overrides)?;
        let list: Vec<String> = overrides.iter().map(ToString::to_string).collect();
        Self::from_toml(
            &text,
            &format!("{name} (with {})", list.join(", ")),
            base_dir,
        )
    }

    /// Reads and builds a scenario file.
    pub fn from_path(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_path_with(path, &[])
    }

    /// [`Self::from_path`] with fields overridden first (see [`FieldOverride`]).
    pub fn from_path_with(path: &Path, overrides: &[FieldOverride]) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            file: name.clone(),
            message: e.to_string(),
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
    /// simulated world and its timing), so each is checked: the first error found. A file
    /// without `[planner]` (or `[controller]`, `[simulation]`) is valid for what needs only
    /// the grasp (`ambidex classify`); a run asks for the missing table itself.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.file.planner.is_some() {
            self.planner()?;
        }
        if self.file.controller.is_some() {
            self.controller()?;
        }
        if self.file.simulation.is_some() {
            self.world()?;
        }
        Ok(())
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
