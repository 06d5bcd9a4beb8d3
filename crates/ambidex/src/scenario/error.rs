use thiserror::Error;

use crate::grasp::GraspSetupError;
use crate::model::ModelError;
use crate::surface::SurfaceError;

/// What is wrong with a scenario: the file, the place in it, and the fix.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read the scenario: {message}")]
    Io {
        /// The file.
        file: String,
        /// The system's message.
        message: String,
    },
    /// The TOML is malformed, has a wrong type, or a missing or unknown field.
    #[error("{file}:{line}:{column}: {message}{}", hint.as_ref().map(|h| format!(" ({h})")).unwrap_or_default())]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
        /// The nearest valid name, where a name was misspelled.
        hint: Option<String>,
    },
    /// A value is out of range, of the wrong length, or names something that does not exist.
    #[error("{file}: {field} = {value} is invalid: expected {expected}")]
    Invalid {
        /// The file.
        file: String,
        /// The TOML path of the field, e.g. `contacts[2].pad.stiffness`.
        field: String,
        /// The rejected value.
        value: String,
        /// What is accepted, and how to fix it.
        expected: String,
    },
    /// The robot model is invalid.
    #[error("{file}: robot: {source}")]
    Model {
        /// The file.
        file: String,
        /// The model's complaint.
        source: ModelError,
    },
    /// The object shape is invalid.
    #[error("{file}: object.shape: {source}")]
    Surface {
        /// The file.
        file: String,
        /// The surface's complaint.
        source: SurfaceError,
    },
    /// The initial grasp could not be set up.
    #[error("{file}: initial grasp: {source}")]
    Grasp {
        /// The file.
        file: String,
        /// What failed.
        source: GraspSetupError,
    },
}
