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
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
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
}
