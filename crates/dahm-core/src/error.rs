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

/// An empty vector with room for `len` elements, asked of the allocator
/// without aborting. Rust aborts the process (and the Python interpreter
/// with it) when an allocation fails, so every buffer whose size a user
/// chooses (grid cells, batches, tables) is reserved here: a failure is an
/// error naming `what` and the bytes it needed.
pub fn reserve<T>(len: usize, what: &dyn Fn() -> String) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| {
        let bytes =
            len.checked_mul(std::mem::size_of::<T>()).map_or_else(|| "more than 2^64".to_string(), |b| b.to_string());
        Error::Invalid(format!("{} needs {bytes} bytes, more memory than could be had", what()))
    })?;
    Ok(v)
}

/// `len` copies of `value`, reserved as by [`reserve`].
pub fn filled<T: Clone>(len: usize, value: T, what: &dyn Fn() -> String) -> Result<Vec<T>> {
    let mut v = reserve(len, what)?;
    v.resize(len, value);
    Ok(v)
}

/// The items of `items` (whose length is known) collected into memory
/// reserved as by [`reserve`].
pub fn collected<T>(items: impl ExactSizeIterator<Item = T>, what: &dyn Fn() -> String) -> Result<Vec<T>> {
    let mut v = reserve(items.len(), what)?;
    v.extend(items);
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_buffer_too_large_is_an_error_not_an_abort() {
        let e = filled(usize::MAX / 2, 0u64, &|| "a test buffer".to_string()).unwrap_err();
        assert!(e.to_string().starts_with("a test buffer needs more than 2^64 bytes"), "{e}");
        let e = reserve::<u8>(isize::MAX as usize, &|| "a test buffer".to_string()).unwrap_err();
        assert!(e.to_string().contains(&format!("needs {} bytes", isize::MAX)), "{e}");
        assert_eq!(filled(3, 7u8, &|| unreachable!()).unwrap(), vec![7, 7, 7]);
    }
}
