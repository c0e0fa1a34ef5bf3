//! One error type for the whole tool; its kind decides the process exit code.
//!
//! Exit codes (documented in the README): 0 success, 1 a check failed (`validate`),
//! 2 bad input or a failed run, 130 interrupted by Ctrl-C / SIGTERM.

use std::fmt;
use std::path::Path;

/// What went wrong, at the level a user acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The user's input (file, key, value, flag) is wrong: fix it and run again.
    Input,
    /// The input was fine but the work failed (I/O, GPU device, numerical failure).
    Failed,
    /// A check (`validate`) ran and found a difference beyond its tolerance.
    Check,
    /// The run was interrupted by a signal; finished parts were kept.
    Interrupted,
}

/// An error with a message that names the file, key or value it is about.
#[derive(Debug, Clone)]
pub struct Error {
    pub kind: ErrorKind,
    pub message: String,
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn input(message: impl Into<String>) -> Self {
        Self { kind: ErrorKind::Input, message: message.into() }
    }

    pub fn failed(message: impl Into<String>) -> Self {
        Self { kind: ErrorKind::Failed, message: message.into() }
    }

    pub fn check(message: impl Into<String>) -> Self {
        Self { kind: ErrorKind::Check, message: message.into() }
    }

    pub fn interrupted(message: impl Into<String>) -> Self {
        Self { kind: ErrorKind::Interrupted, message: message.into() }
    }

    /// An I/O error about `path`; a missing or unreadable input file is the user's to fix.
    pub fn io(path: &Path, action: &str, err: std::io::Error) -> Self {
        let kind = match err.kind() {
            std::io::ErrorKind::NotFound | std::io::ErrorKind::PermissionDenied => ErrorKind::Input,
            _ => ErrorKind::Failed,
        };
        Self { kind, message: format!("{}: cannot {action}: {err}", path.display()) }
    }

    /// Prefix the message with where it happened (a file, a scenario, a shard).
    pub fn context(mut self, what: impl fmt::Display) -> Self {
        self.message = format!("{what}: {}", self.message);
        self
    }

    pub fn exit_code(&self) -> i32 {
        match self.kind {
            ErrorKind::Check => 1,
            ErrorKind::Input | ErrorKind::Failed => 2,
            ErrorKind::Interrupted => 130,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

impl From<parquet::errors::ParquetError> for Error {
    fn from(err: parquet::errors::ParquetError) -> Self {
        Error::failed(format!("parquet: {err}"))
    }
}

impl From<arrow_schema::ArrowError> for Error {
    fn from(err: arrow_schema::ArrowError) -> Self {
        Error::failed(format!("arrow: {err}"))
    }
}
