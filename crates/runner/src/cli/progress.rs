//! Progress reporting: an indicatif bar on a terminal, plain periodic log
//! lines otherwise, nothing with `--quiet`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Debug)]
pub enum Progress {
    /// Nothing.
    Quiet,
    /// A live bar (stderr is a terminal).
    Bar(ProgressBar),
    /// A log line every `every` (stderr is not a terminal).
    Log {
        /// Shots done.
        done: AtomicU64,
        /// Shots to do (less those found complete on disk).
        total: AtomicU64,
        /// Start time.
        start: Instant,
        /// What a row is: `shots` or `trials`.
        unit: &'static str,
        /// Time of the last line.
        last: Mutex<Instant>,
        /// Interval between lines.
        every: Duration,
    },
}

impl Progress {
    /// Progress over `total` rows, named `unit` (`shots` or `trials`).
    pub fn new(total: u64, quiet: bool, unit: &'static str) -> Progress {
        if quiet {
            Progress::Quiet
        } else if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(total);
            if let Ok(style) = ProgressStyle::with_template(&format!(
                "{{bar:40}} {{pos}}/{{len}} {unit}  {{rate}}  ETA {{eta}}"
            )) {
                bar.set_style(style.with_key(
                    "rate",
                    move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = write!(w, "{:.0} {unit}/s", s.per_sec());
                    },
                ));
            }
            Progress::Bar(bar)
        } else {
            let now = Instant::now();
            Progress::Log {
                done: AtomicU64::new(0),
                total: AtomicU64::new(total),
                unit,
                start: now,
                last: Mutex::new(now),
                every: Duration::from_secs(5),
            }
        }
    }

    /// Record rows done. Rows found complete on disk (a resume) are taken
    /// off the work instead, so the rate and the ETA count only the rows
    /// this run computes.
    pub fn add(&self, d: crate::exec::execute::Done) {
        use crate::exec::execute::Done;
        let n = match (self, d) {
            (Progress::Quiet, _) => return,
            (Progress::Bar(b), Done::Found(n)) => {
                b.set_length(b.length().unwrap_or(0).saturating_sub(n));
                return;
            }
            (Progress::Log { total, .. }, Done::Found(n)) => {
                total.fetch_sub(n.min(total.load(Ordering::Relaxed)), Ordering::Relaxed);
                return;
            }
            (_, Done::Computed(n)) => n,
        };
        match self {
            Progress::Quiet => {}
            Progress::Bar(b) => b.inc(n),
            Progress::Log {
                done,
                total,
                unit,
                start,
                last,
                every,
            } => {
                let d = done.fetch_add(n, Ordering::Relaxed) + n;
                let total = &total.load(Ordering::Relaxed);
                // The last call always prints (it waits for the lock); the
                // others skip a line rather than wait.
                let guard = if d == *total {
                    last.lock().ok()
                } else {
                    last.try_lock().ok()
                };
                if let Some(mut l) = guard {
                    if l.elapsed() >= *every || d == *total {
                        *l = Instant::now();
                        let secs = start.elapsed().as_secs_f64();
                        let rate = d as f64 / secs.max(1e-9);
                        let eta = (*total - d) as f64 / rate.max(1e-9);
                        eprintln!(
                            "progress: {d}/{total} {unit} ({rate:.0} {unit}/s, ETA {eta:.0} s)"
                        );
                    }
                }
            }
        }
    }

    /// Finish the display.
    pub fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish();
        }
    }
}
