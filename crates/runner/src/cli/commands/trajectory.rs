//! `airgem trajectory`: the motion on a uniform grid, as CSV or JSON.

use crate::cli::commands::model_args::{ModelArgs, Resolved};
use crate::cli::error::CliError;
use airgem_core::numfmt::{exact, sig};
use airgem_core::trajectory::{trajectory_each, Sample};
use clap::{Args, ValueEnum};
use std::io::{self, Write};

/// Output format of the trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated values with a header line.
    Csv,
    /// One JSON object with an array per column.
    Json,
}

/// `airgem trajectory` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct TrajectoryArgs {
    /// Model, task vector, target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// End time, s.
    #[arg(long, default_value_t = 3.0)]
    pub t_end: f64,
    /// Sampling interval, s.
    #[arg(long, default_value_t = 0.001)]
    pub dt: f64,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: Format,
    /// Rotate the initial angles and theta_O0 by -beta first (the path through the puck).
    #[arg(long)]
    pub rotate: bool,
}

/// A trajectory column: its name and how to read it off a sample.
type Column = (&'static str, fn(&Sample) -> f64);

/// The columns, in CSV order.
const COLUMNS: [Column; 7] = [
    ("t", |s| s.t),
    ("th1", |s| s.state[0]),
    ("w1", |s| s.state[1]),
    ("th2", |s| s.state[2]),
    ("w2", |s| s.state[3]),
    ("xB", |s| s.mallet[0]),
    ("yB", |s| s.mallet[1]),
];

/// Sample the trajectory and write it to `w` as it is computed, so memory
/// stays flat however many samples there are: columns t, th1, w1, th2, w2,
/// xB, yB. A first pass integrates without output, so a failing motion
/// writes nothing; JSON, one array per column, integrates once per column
/// (the motion is deterministic, so every pass gives the same samples).
pub fn run(a: &TrajectoryArgs, w: &mut dyn Write) -> Result<(), CliError> {
    if !(a.dt.is_finite() && a.dt > 0.0 && a.t_end.is_finite() && a.t_end > 0.0) {
        return Err(CliError::input(format!(
            "--t-end ({}) and --dt ({}) must be finite and > 0",
            exact(a.t_end),
            exact(a.dt)
        )));
    }
    if a.t_end / a.dt > 1e7 {
        return Err(CliError::input(format!(
            "--t-end/--dt = {} samples is more than 10^7",
            sig(a.t_end / a.dt, 6)
        )));
    }
    let Resolved { q, cfg, .. } = a.model.resolve()?;
    let pass = |sink: &mut dyn FnMut(Sample)| {
        trajectory_each(&q, &cfg, a.t_end, a.dt, a.rotate, sink)
            .map_err(|e| CliError::input(format!("{} ({})", e, e.status())))
    };
    pass(&mut |_| {})?;
    let mut out = Output { w, failed: None };
    match a.format {
        Format::Csv => {
            let names: Vec<&str> = COLUMNS.iter().map(|c| c.0).collect();
            out.put(format_args!("{}\n", names.join(",")));
            pass(&mut |s| {
                if out.failed.is_none() {
                    let v = COLUMNS.map(|c| exact(c.1(&s)));
                    out.put(format_args!("{}\n", v.join(",")));
                }
            })?;
        }
        Format::Json => {
            out.put(format_args!(
                "{{\"model\":\"{}\",\"rotated\":{}",
                cfg.problem.model.name(),
                a.rotate
            ));
            for (name, get) in COLUMNS {
                out.put(format_args!(",\"{name}\":["));
                let mut first = true;
                pass(&mut |s| {
                    if out.failed.is_none() {
                        let sep = if first { "" } else { "," };
                        first = false;
                        out.put(format_args!("{sep}{}", exact(get(&s))));
                    }
                })?;
                out.put(format_args!("]"));
            }
            out.put(format_args!("}}\n"));
        }
    }
    out.finish()
}

/// The output stream; the first write error stops it (later samples are
/// not formatted).
struct Output<'a> {
    w: &'a mut dyn Write,
    failed: Option<io::Error>,
}

impl Output<'_> {
    fn put(&mut self, text: std::fmt::Arguments) {
        if self.failed.is_none() && crate::interrupt::signalled().is_some() {
            // Stopped: no more output (the command exits with the signal's
            // code).
            self.failed = Some(io::ErrorKind::Interrupted.into());
        }
        if self.failed.is_none() {
            self.failed = self.w.write_fmt(text).err();
        }
    }

    /// Flush; a reader that closed the pipe (`| head`) ended the output,
    /// which is fine.
    fn finish(mut self) -> Result<(), CliError> {
        if self.failed.is_none() {
            self.failed = self.w.flush().err();
        }
        match self.failed {
            Some(e)
                if !matches!(
                    e.kind(),
                    io::ErrorKind::BrokenPipe | io::ErrorKind::Interrupted
                ) =>
            {
                Err(CliError::runtime(format!("cannot write output: {e}")))
            }
            _ => Ok(()),
        }
    }
}
