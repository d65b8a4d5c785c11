//! Stopping any command on SIGINT or SIGTERM.
//!
//! The binary installs the handlers once, first thing ([`install`]); they
//! only record the signal. Work then stops at the next check:
//! * `run` checks [`Stop::requested`] before each chunk: chunks already
//!   being computed finish and are written atomically, no new chunk starts;
//!   its summary and report phases check like the commands below;
//! * every other long loop (reading parts for `summarize`, `report`,
//!   `verify`, `status`, drawing each figure, streaming a trajectory) calls
//!   [`check`] between units of work, which fails with
//!   [`Stopped`] (which every command's error wraps);
//! * a command that finished its work while a signal arrived still exits
//!   with the signal's code.
//!
//! Files are only ever written whole (see
//! `store::confined`), and the lease is released as the
//! error unwinds, so a stopped command leaves no lease and no temporary
//! file, and exits with 128 + the signal number (130 for SIGINT, 143 for
//! SIGTERM). A second signal ends the process at once with the same code;
//! what it leaves (a lease, a temporary file) is cleared by the next run.

use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

/// The process's stop, once [`install`] has run.
static PROCESS: OnceLock<Stop> = OnceLock::new();
/// Held while the handlers are installed (at most once).
static INSTALLING: Mutex<()> = Mutex::new(());

/// A request to stop, shared between signal handlers and a run.
#[derive(Clone, Debug, Default)]
pub struct Stop {
    /// The signal number received, or 0.
    signal: Arc<AtomicUsize>,
}

impl Stop {
    /// A stop that is never requested by a signal (only by [`Stop::request`]).
    pub fn never() -> Stop {
        Stop::default()
    }

    /// The process's stop, requested by SIGINT or SIGTERM; a second one of
    /// either ends the process at once with exit code 128 + its number.
    /// The handlers are installed on the first call; later calls return
    /// the same stop.
    pub fn on_signals() -> std::io::Result<Stop> {
        let _installing = INSTALLING.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(stop) = PROCESS.get() {
            return Ok(stop.clone());
        }
        let stop = Stop::default();
        let seen = Arc::new(AtomicBool::new(false));
        for sig in [SIGINT, SIGTERM] {
            // Registered first, so it runs first: exits if a signal was
            // already seen.
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, seen.clone())?;
            signal_hook::flag::register(sig, seen.clone())?;
            signal_hook::flag::register_usize(sig, stop.signal.clone(), sig as usize)?;
        }
        let _ = PROCESS.set(stop.clone());
        Ok(stop)
    }

    /// Ask the run to stop as if `signal` had arrived.
    pub fn request(&self, signal: i32) {
        self.signal.store(signal as usize, Ordering::SeqCst);
    }

    /// The signal that asked the run to stop, if any.
    pub fn requested(&self) -> Option<i32> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s as i32),
        }
    }
}

/// Install the process's signal handlers ([`Stop::on_signals`]).
pub fn install() -> std::io::Result<()> {
    Stop::on_signals().map(drop)
}

/// The signal that asked this process to stop, if the handlers are
/// installed and one has arrived.
pub fn signalled() -> Option<i32> {
    PROCESS.get().and_then(Stop::requested)
}

/// A signal asked this process to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("interrupted by {} before it finished; every file it wrote is complete and nothing half-written is left: rerun the same command", signal_name(*.signal))]
pub struct Stopped {
    /// The signal number.
    pub signal: i32,
}

/// Fail with [`Stopped`] if a signal asked this process to stop: the check
/// between units of work of every long loop.
pub fn check() -> Result<(), Stopped> {
    match signalled() {
        Some(signal) => Err(Stopped { signal }),
        None => Ok(()),
    }
}

/// The conventional name of a signal number (`SIGINT`, `SIGTERM`).
pub fn signal_name(signal: i32) -> String {
    match signal {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}
