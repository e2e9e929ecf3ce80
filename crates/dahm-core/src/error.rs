//! The one error type of the core: every bad input and impossible problem.

/// What went wrong, with the argument it concerns named in the message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// An argument has the wrong shape, range or value.
    #[error("{0}")]
    Invalid(String),
    /// The geometry of a module cannot be assembled.
    #[error("{0}")]
    Geometry(String),
    /// The problem has no answer of the kind asked for.
    #[error("{0}")]
    Infeasible(String),
    /// The work was asked to stop (Ctrl-C) before it finished.
    #[error("interrupted")]
    Interrupted,
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Shorthand for an [`Error::Invalid`] with a formatted message.
macro_rules! invalid {
    ($($arg:tt)*) => { $crate::error::Error::Invalid(format!($($arg)*)) };
}
pub(crate) use invalid;
