//! Stopping long work from outside: a process-wide request flag that the
//! core's loops check between units of work (one relaxed atomic load), and
//! an optional poll — the Python bindings install one that looks for Ctrl-C —
//! called every [`POLL_EVERY`] checks of a thread. SIGINT is process-wide,
//! so one flag for all work in flight is what a user means; a stop meant for
//! one call only (a caller's own signal handler's exception, which Python
//! raises in its main thread alone) stops the polling thread's work.

use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use crate::error::{Error, Result};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static POLL: OnceLock<fn() -> Poll> = OnceLock::new();

/// What a poll found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Poll {
    /// Nothing: the work goes on.
    Go,
    /// Stop all work in flight (Ctrl-C).
    StopAll,
    /// Stop the polling thread's work only, until its next [`clear`].
    StopThread,
}

/// Checks of one thread between two polls: a poll may take a microsecond
/// (the bindings take the GIL), a check a nanosecond.
pub const POLL_EVERY: u32 = 1024;

thread_local! {
    static TICKS: Cell<u32> = const { Cell::new(0) };
    static THREAD_STOPPED: Cell<bool> = const { Cell::new(false) };
    /// The stop of the call whose unit of work this worker thread runs
    /// ([`within`]): its watch's, which no other call sets or withdraws.
    static CALL_STOPPED: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Runs `work` (a unit of one call's work on a worker thread) with `stop`,
/// the call's own stop, seen by its checks.
pub fn within<T>(stop: &Arc<AtomicBool>, work: impl FnOnce() -> T) -> T {
    /// Puts the outer stop back also when `work` unwinds: a worker thread
    /// is reused by later calls, which must not see this call's stop.
    struct Restore(Option<Arc<AtomicBool>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            CALL_STOPPED.set(self.0.take());
        }
    }
    let _restore = Restore(CALL_STOPPED.replace(Some(Arc::clone(stop))));
    work()
}

/// Installs the poll (once per process): what it finds decides which work
/// stops.
pub fn set_poll(poll: fn() -> Poll) {
    let _ = POLL.set(poll);
}

/// Asks all work in flight to stop at its next check.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Withdraws a request, and this thread's own stop (before new work starts).
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
    THREAD_STOPPED.with(|t| t.set(false));
}

/// Whether a stop was requested (of all work, or of this thread's).
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
        || THREAD_STOPPED.with(Cell::get)
        || CALL_STOPPED.with_borrow(|s| s.as_ref().is_some_and(|s| s.load(Ordering::Relaxed)))
}

/// For a thread that waits while workers do its call's work: polls at once
/// (it wakes seldom, so no count of checks); whether the work goes on. A
/// stop of all work (Ctrl-C) is requested of all; one of this thread's
/// (its caller's own handler) stops this thread's work, and the pool that
/// called the watch stops the call's workers (their call's stop), no other
/// call's.
pub fn watching() -> bool {
    if requested() {
        return false;
    }
    !POLL.get().is_some_and(|poll| stops(poll()))
}

/// Carries out what a poll found; true when this thread's work stops.
fn stops(found: Poll) -> bool {
    match found {
        Poll::Go => false,
        Poll::StopAll => {
            request();
            true
        }
        Poll::StopThread => {
            THREAD_STOPPED.with(|t| t.set(true));
            true
        }
    }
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
        if due && stops(poll()) {
            return Err(Error::Interrupted);
        }
    }
    Ok(())
}

/// Runs `work`, a library call that never checks for a stop, on a thread of
/// its own while this one waits for it, polling every [`WAIT_POLL`]. On a
/// stop this returns at once; the work finishes unseen and its result is
/// dropped. A panic of the work is resumed here, as if it had run inline.
pub fn unpolled<T: Send + 'static>(work: impl FnOnce() -> T + Send + 'static) -> Result<T> {
    let (done, result) = std::sync::mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = done.send(work());
    });
    loop {
        match result.recv_timeout(WAIT_POLL) {
            Ok(value) => return Ok(value),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
                Err(panic) => std::panic::resume_unwind(panic),
                Ok(()) => unreachable!("the worker sends its result before it ends"),
            },
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if requested() || POLL.get().is_some_and(|poll| stops(poll())) {
                    return Err(Error::Interrupted);
                }
            }
        }
    }
}

/// How often [`unpolled`] looks for a stop while it waits.
pub const WAIT_POLL: std::time::Duration = std::time::Duration::from_millis(20);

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

    #[test]
    fn a_thread_stop_stops_that_thread_only_until_cleared() {
        clear();
        assert!(stops(Poll::StopThread));
        assert_eq!(check(), Err(Error::Interrupted));
        assert!(std::thread::spawn(|| check().is_ok() && !requested()).join().unwrap());
        clear();
        assert!(check().is_ok());
    }

    #[test]
    fn unpolled_work_returns_its_value_or_resumes_its_panic() {
        assert_eq!(unpolled(|| 6 * 7), Ok(42));
        let panicked = std::panic::catch_unwind(|| unpolled(|| -> u8 { panic!("inside") }));
        assert_eq!(panicked.unwrap_err().downcast_ref::<&str>(), Some(&"inside"));
    }
}
