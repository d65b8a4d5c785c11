//! Stopping a run on SIGINT or SIGTERM.
//!
//! [`Stop::on_signals`] installs handlers that only record the signal. A run
//! checks [`Stop::requested`] before each chunk: chunks already being
//! computed finish and are written atomically, no new chunk starts, the
//! lease is released, and the command exits with 128 + the signal number
//! (130 for SIGINT, 143 for SIGTERM). A second signal ends the process at
//! once with the same code; its temporary files are removed by the next run.

use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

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

    /// A stop requested by SIGINT or SIGTERM; a second one of either ends
    /// the process at once with exit code 128 + its number.
    pub fn on_signals() -> std::io::Result<Stop> {
        let stop = Stop::default();
        let seen = Arc::new(AtomicBool::new(false));
        for sig in [SIGINT, SIGTERM] {
            // Registered first, so it runs first: exits if a signal was
            // already seen.
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, seen.clone())?;
            signal_hook::flag::register(sig, seen.clone())?;
            signal_hook::flag::register_usize(sig, stop.signal.clone(), sig as usize)?;
        }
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

/// The conventional name of a signal number (`SIGINT`, `SIGTERM`).
pub fn signal_name(signal: i32) -> String {
    match signal {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}
