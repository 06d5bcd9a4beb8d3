//! The binary's error: what went wrong and which exit code it maps to.

use std::fmt;

/// A failed command: bad input (exit 2) or a failed check (exit 1).
#[derive(Debug)]
pub struct CliError {
    code: u8,
    error: anyhow::Error,
    /// Nothing to tell the user: standard output was closed by its reader (`| head`).
    quiet: bool,
}

impl CliError {
    /// Bad input: a file, a value or a request the user can fix. Exit code 2.
    pub fn input(error: impl Into<anyhow::Error>) -> Self {
        Self {
            code: 2,
            error: error.into(),
            quiet: false,
        }
    }

    /// A run that finished but failed a check it was asked to make. Exit code 1.
    #[allow(dead_code)]
    pub fn check(error: impl Into<anyhow::Error>) -> Self {
        Self {
            code: 1,
            error: error.into(),
            quiet: false,
        }
    }

    /// Standard output could not be written. A reader that closed it (`ambidex ... | head`)
    /// ends the command quietly with the shell's code for SIGPIPE (141), as other tools end;
    /// any other failure (a full disk) is an error, exit code 2.
    pub fn stdout(e: std::io::Error) -> Self {
        let closed = e.kind() == std::io::ErrorKind::BrokenPipe;
        Self {
            code: if closed { 141 } else { 2 },
            error: anyhow::Error::new(e).context("cannot write to standard output"),
            quiet: closed,
        }
    }

    /// Whether the error has nothing to tell the user (see [`Self::stdout`]).
    pub fn is_quiet(&self) -> bool {
        self.quiet
    }

    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        self.code
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if f.alternate() {
            write!(f, "{:#}", self.error)
        } else {
            write!(f, "{}", self.error)
        }
    }
}

impl<E: std::error::Error + Send + Sync + 'static> From<E> for CliError {
    fn from(e: E) -> Self {
        Self::input(e)
    }
}
