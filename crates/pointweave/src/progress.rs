//! Progress reporting and cancellation for long operations.
//!
//! Library stages take `&dyn Progress`; the CLI renders it with a progress bar on stderr, library
//! users pass [`NoProgress`]. Implementations must be cheap and thread-safe: stages call
//! [`Progress::advance`] from worker threads in chunks (not once per point).

use std::sync::atomic::{AtomicBool, Ordering};

/// Receives progress of a long operation.
pub trait Progress: Sync {
    /// A new stage starts with `total` units of work (`0` when unknown).
    fn start(&self, _stage: &str, _total: u64) {}
    /// `units` more units of work of the current stage are done.
    fn advance(&self, _units: u64) {}
    /// The current stage is done.
    fn finish(&self) {}
    /// Whether the caller asked to stop; stages check it between chunks and return early.
    fn is_cancelled(&self) -> bool {
        false
    }
}

/// Ignores all progress.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}

/// A cancellation flag that reports no progress.
#[derive(Debug, Default)]
pub struct CancelFlag(pub AtomicBool);

impl CancelFlag {
    /// Asks the running operation to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

impl Progress for CancelFlag {
    fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
