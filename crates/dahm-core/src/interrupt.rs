//! Stopping long work from outside: a process-wide request flag that the
//! core's loops check between units of work (one relaxed atomic load), and
//! an optional poll — the Python bindings install one that looks for Ctrl-C —
//! called every [`POLL_EVERY`] checks of a thread. SIGINT is process-wide,
//! so one flag for all work in flight is what a user means.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

use crate::error::{Error, Result};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static POLL: OnceLock<fn() -> bool> = OnceLock::new();

/// Checks of one thread between two polls: a poll may take a microsecond
/// (the bindings take the GIL), a check a nanosecond.
pub const POLL_EVERY: u32 = 1024;

thread_local! {
    static TICKS: Cell<u32> = const { Cell::new(0) };
}

/// Installs the poll (once per process): it returns true when the work
/// should stop.
pub fn set_poll(poll: fn() -> bool) {
    let _ = POLL.set(poll);
}

/// Asks all work in flight to stop at its next check.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Withdraws a request (before new work starts).
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
}

/// Whether a stop was requested.
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(Error::Interrupted)` once a stop was requested (or the poll asks
/// for one).
#[inline]
pub fn check() -> Result<()> {
    if requested() {
        return Err(Error::Interrupted);
    }
    if let Some(poll) = POLL.get() {
        let due = TICKS.with(|t| {
            let v = t.get().wrapping_add(1);
            t.set(v);
            v % POLL_EVERY == 0
        });
        if due && poll() {
            request();
            return Err(Error::Interrupted);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_stops_work_until_cleared() {
        clear();
        assert!(check().is_ok());
        request();
        assert_eq!(check(), Err(Error::Interrupted));
        clear();
        assert!(check().is_ok());
    }
}
