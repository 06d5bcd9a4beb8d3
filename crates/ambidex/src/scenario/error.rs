use std::fmt;

use crate::grasp::GraspSetupError;
use crate::model::ModelError;
use crate::surface::SurfaceError;

/// What is wrong with a scenario: the file, the place in it, and the fix.
///
/// The message of a wrapped error (`Model`, `Surface`, `Grasp`) is part of this error's own
/// message, and [`std::error::Error::source`] returns `None`, so that printing the chain (as
/// `anyhow`'s `{:#}` does) says each thing once.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioError {
    /// The file could not be read.
    Io {
        /// The file.
        file: String,
        /// The system's message.
        message: String,
    },
    /// The TOML is malformed, has a wrong type, or a missing or unknown field.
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
    Model {
        /// The file.
        file: String,
        /// The model's complaint.
        source: ModelError,
    },
    /// The object shape is invalid.
    Surface {
        /// The file.
        file: String,
        /// The surface's complaint.
        source: SurfaceError,
    },
    /// The initial grasp could not be set up.
    Grasp {
        /// The file.
        file: String,
        /// What failed.
        source: GraspSetupError,
    },
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { file, message } => write!(
                f,
                "{file}: cannot read the scenario: {message} (expected a readable UTF-8 TOML \
                 file; check the path)"
            ),
            Self::Syntax {
                file,
                line,
                column,
                message,
                hint,
            } => {
                write!(f, "{file}:{line}:{column}: {message}")?;
                match hint {
                    Some(h) => write!(f, " ({h})"),
                    None => Ok(()),
                }
            }
            Self::Invalid {
                file,
                field,
                value,
                expected,
            } => write!(
                f,
                "{file}: {field} = {value} is invalid: expected {expected}"
            ),
            Self::Model { file, source } => write!(f, "{file}: robot: {source}"),
            Self::Surface { file, source } => write!(f, "{file}: object.shape: {source}"),
            Self::Grasp { file, source } => write!(f, "{file}: initial grasp: {source}"),
        }
    }
}

impl std::error::Error for ScenarioError {}
