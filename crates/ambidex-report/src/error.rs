use std::path::PathBuf;

use thiserror::Error;

/// What went wrong while reading a run or writing its figures, animation or report.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason (in the message, so not also a `source`: an error
        /// chain would print it twice).
        reason: std::io::Error,
    },
    /// A time-history CSV is malformed.
    #[error("{file}, line {line}: {message}; hint: the file should be a `timeseries.csv` written by `ambidex run`")]
    Csv {
        /// The file (or `"<text>"`).
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong there.
        message: String,
    },
    /// A `summary.json` is malformed.
    #[error(
        "{file}: {message}; hint: the file should be a `summary.json` written by `ambidex run`"
    )]
    Summary {
        /// The file (or `"<text>"`).
        file: String,
        /// What is wrong.
        message: String,
    },
    /// The time history lacks a column a drawing cannot do without.
    #[error("the time history has no column `{column}` (needed for {needed_for}); hint: {hint}")]
    MissingColumn {
        /// The column.
        column: String,
        /// The figure or drawing that needs it.
        needed_for: String,
        /// How to get it.
        hint: String,
    },
    /// The time history has no rows.
    #[error("the time history is empty (needed for {needed_for})")]
    EmptySeries {
        /// The figure or drawing that needs rows.
        needed_for: String,
    },
    /// The plotting backend failed.
    #[error("drawing {figure}: {message}")]
    Draw {
        /// The figure being drawn.
        figure: String,
        /// The backend's message.
        message: String,
    },
    /// The bundled font could not be registered.
    #[error("the bundled font assets/DejaVuSans.ttf could not be registered with plotters")]
    Font,
    /// The scene geometry does not match the time history.
    #[error("scene geometry: {message}")]
    Geometry {
        /// What does not match.
        message: String,
    },
}

impl ReportError {
    /// An I/O error on `path`.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            reason: source,
        }
    }

    /// A drawing error of `figure`.
    pub(crate) fn draw(figure: &str, message: impl std::fmt::Display) -> Self {
        Self::Draw {
            figure: figure.to_string(),
            message: message.to_string(),
        }
    }
}
