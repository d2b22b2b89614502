//! Errors as values, with the exit code each kind maps to on the command line.

use std::path::Path;

/// Everything that can go wrong in the library.
///
/// The command line maps [`Error::BadInput`] to exit code 2 (bad input or usage) and every
/// other kind to exit code 1 (failure while computing or writing).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input (a file, a vertex list, a parameter) is unusable. The message names the
    /// file and, where it applies, the line or element.
    #[error("{0}")]
    BadInput(String),
    /// A computation failed (a singular system, a non-finite result, an interrupted run).
    #[error("{0}")]
    Compute(String),
    /// Writing an output failed.
    #[error("{0}")]
    Output(String),
    /// The run was interrupted (Ctrl-C or a termination signal).
    #[error("{0}")]
    Interrupted(String),
}

impl Error {
    /// Exit code for the command line: 2 for bad input, 130 (128 + SIGINT, the shell's
    /// convention) for an interrupted run, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::BadInput(_) => 2,
            Error::Interrupted(_) => 130,
            Error::Compute(_) | Error::Output(_) => 1,
        }
    }

    /// A bad-input error whose message is prefixed by the file's path.
    pub fn input(path: &Path, msg: impl std::fmt::Display) -> Self {
        Error::BadInput(format!("{}: {}", path.display(), msg))
    }
}

/// Result alias used throughout the crate.
pub type Result<T> = std::result::Result<T, Error>;
