//! Typed errors of the core; mapped to Python exceptions in one place (`python.rs`).

/// Everything that can go wrong in the core.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// An argument is malformed: wrong shape, non-finite values, out-of-range parameter.
    #[error("{0}")]
    InvalidInput(String),
    /// The core's own state is unusable (e.g. a planner poisoned by an earlier panic).
    #[error("{0}")]
    Internal(String),
    /// A file could not be read or written; `kind` says why (not found, permission, ...).
    #[error("{path}: {message}")]
    Io {
        path: String,
        message: String,
        kind: std::io::ErrorKind,
    },
    /// A file was read but its content is not what it should be.
    #[error("{path}: {message}")]
    Format { path: String, message: String },
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, CoreError>;

impl CoreError {
    /// Shorthand for [`CoreError::InvalidInput`].
    pub fn invalid(message: impl Into<String>) -> Self {
        CoreError::InvalidInput(message.into())
    }

    /// The [`CoreError::Io`] of an I/O error on `path`.
    pub fn io(path: &std::path::Path, error: &std::io::Error) -> Self {
        CoreError::Io {
            path: path.display().to_string(),
            message: error.to_string(),
            kind: error.kind(),
        }
    }
}
