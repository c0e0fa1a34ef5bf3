//! One error type for the whole tool; its kind decides the process exit code.
//!
//! Exit codes (documented in the README): 0 success, 1 a check failed (`validate`),
//! 2 bad input or a failed run, 130 interrupted by Ctrl-C / SIGTERM.

use std::fmt;
use std::path::Path;
use std::sync::Arc;

/// What went wrong, at the level a user acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ErrorKind {
    /// The user's input (file, key, value, flag) is wrong: fix it and run again.
    Input,
    /// The input was fine but the work failed (I/O, GPU device, numerical failure).
    Failed,
    /// A check (`validate`) ran and found a difference beyond its tolerance.
    Check,
    /// The run was interrupted by a signal; finished parts were kept.
    Interrupted,
}

/// An error with a message that names the file, key or value it is about, and the lower-level
/// error that caused it, if any. The message is the whole sentence a user reads (the cause's
/// text included, so `Display` alone tells the story); [`source`](std::error::Error::source)
/// gives the cause itself to a caller that branches on it (an `io::ErrorKind`, say).
#[derive(Debug, Clone)]
pub struct Error {
    pub(crate) kind: ErrorKind,
    pub(crate) message: String,
    cause: Option<Arc<dyn std::error::Error + Send + Sync + 'static>>,
}

pub(crate) type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Self { kind, message: message.into(), cause: None }
    }

    /// Whether the user's input is wrong (a file, key, value or flag), not the work.
    pub fn is_input(&self) -> bool {
        self.kind == ErrorKind::Input
    }

    /// Whether a stop request ended the work (finished parts kept).
    pub fn is_interrupted(&self) -> bool {
        self.kind == ErrorKind::Interrupted
    }

    /// The user's input is wrong (exit 2).
    pub(crate) fn input(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Input, message)
    }

    /// The work failed (exit 2).
    pub(crate) fn failed(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Failed, message)
    }

    /// A check found a difference (exit 1).
    pub(crate) fn check(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Check, message)
    }

    /// Stopped by a signal (exit 130).
    pub(crate) fn interrupted(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Interrupted, message)
    }

    /// The same error, caused by `cause` (whose text the message should already carry).
    pub(crate) fn caused_by(mut self, cause: impl std::error::Error + Send + Sync + 'static) -> Self {
        self.cause = Some(Arc::new(cause));
        self
    }

    /// An I/O error about `path`; a missing or unreadable input file is the user's to fix.
    pub(crate) fn io(path: &Path, action: &str, err: std::io::Error) -> Self {
        let kind = match err.kind() {
            std::io::ErrorKind::NotFound | std::io::ErrorKind::PermissionDenied => ErrorKind::Input,
            _ => ErrorKind::Failed,
        };
        Self::new(kind, format!("{}: cannot {action}: {err}", path.display())).caused_by(err)
    }

    /// Prefix the message with where it happened (a file, a scenario, a shard).
    pub(crate) fn context(mut self, what: impl fmt::Display) -> Self {
        self.message = format!("{what}: {}", self.message);
        self
    }

    /// The process exit code of this kind of error (README, "Exit codes").
    pub(crate) fn exit_code(&self) -> i32 {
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

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.cause.as_deref().map(|c| c as &(dyn std::error::Error + 'static))
    }
}

impl From<parquet::errors::ParquetError> for Error {
    fn from(err: parquet::errors::ParquetError) -> Self {
        Error::failed(format!("parquet: {err}")).caused_by(err)
    }
}

impl From<arrow_schema::ArrowError> for Error {
    fn from(err: arrow_schema::ArrowError) -> Self {
        Error::failed(format!("arrow: {err}")).caused_by(err)
    }
}

/// Refuse the user's input unless `cond` holds: `ensure!(n > 0, "{key} = {n}: expected a
/// positive count")` returns [`Error::input`] of the formatted message from the enclosing
/// function.
macro_rules! ensure {
    ($cond:expr, $($message:tt)+) => {
        if !$cond {
            return Err($crate::error::Error::input(format!($($message)+)));
        }
    };
}
pub(crate) use ensure;

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::*;

    #[test]
    fn an_io_error_keeps_its_cause_and_its_kind() {
        let err = Error::io(Path::new("x.toml"), "read", std::io::Error::from(std::io::ErrorKind::NotFound));
        assert_eq!(err.kind, ErrorKind::Input);
        let cause = err.source().and_then(|c| c.downcast_ref::<std::io::Error>()).expect("the io::Error");
        assert_eq!(cause.kind(), std::io::ErrorKind::NotFound);
        assert!(err.to_string().starts_with("x.toml: cannot read: "), "{err}");
        let wrapped = err.context("scenario 3");
        assert!(wrapped.source().is_some() && wrapped.to_string().starts_with("scenario 3: x.toml"));
    }

    fn positive(n: i64) -> Result<i64> {
        ensure!(n > 0, "n = {n}: expected a positive count");
        Ok(n)
    }

    #[test]
    fn ensure_refuses_as_input_with_its_message() {
        assert_eq!(positive(2).unwrap(), 2);
        let err = positive(-1).unwrap_err();
        assert_eq!((err.kind, err.message.as_str()), (ErrorKind::Input, "n = -1: expected a positive count"));
    }
}
