//! `airgem trajectory`: the motion on a uniform grid, as CSV or JSON (for
//! the plane task the puck's path to rest as well).

use crate::cli::commands::model_args::{
    impedance_only, ModelArgs, Resolved, ResolvedPlane, ResolvedTask,
};
use crate::cli::error::CliError;
use airgem_core::error::ShotError;
use airgem_core::goal::impedance;
use airgem_core::numfmt::{exact, sig};
use airgem_core::task::plane::{self, puck_at, X_P0, Y_P0};
use airgem_core::trajectory::{sample_each, trajectory_each, Sample};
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
    /// Task, model, task vector, target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// End time, s. Default 3 (line task), or the time the puck comes to
    /// rest (plane task).
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Sampling interval, s.
    #[arg(long, default_value_t = 0.001)]
    pub dt: f64,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: Format,
    /// Rotate the initial angles and theta_O0 by -beta first (the path
    /// through the puck; line task).
    #[arg(long)]
    pub rotate: bool,
}

/// A trajectory column: its name and how to read it off a sample (the
/// arm's sample and, for the plane task, the puck's position).
type Column = (&'static str, fn(&Sample, [f64; 2]) -> f64);

/// The arm's columns, in CSV order.
const COLUMNS: [Column; 7] = [
    ("t", |s, _| s.t),
    ("th1", |s, _| s.state[0]),
    ("w1", |s, _| s.state[1]),
    ("th2", |s, _| s.state[2]),
    ("w2", |s, _| s.state[3]),
    ("xB", |s, _| s.mallet[0]),
    ("yB", |s, _| s.mallet[1]),
];

/// The plane task's columns: the arm's and the puck's centre.
const PLANE_COLUMNS: [Column; 9] = [
    COLUMNS[0],
    COLUMNS[1],
    COLUMNS[2],
    COLUMNS[3],
    COLUMNS[4],
    COLUMNS[5],
    COLUMNS[6],
    ("xP", |_, p| p[0]),
    ("yP", |_, p| p[1]),
];

/// Sample the trajectory and write it to `w` as it is computed, so memory
/// stays flat however many samples there are: columns t, th1, w1, th2, w2,
/// xB, yB (and xP, yP for the plane task). A first pass integrates without
/// output, so a failing motion writes nothing; JSON, one array per column,
/// integrates once per column (the motion is deterministic, so every pass
/// gives the same samples).
pub fn run(a: &TrajectoryArgs, w: &mut dyn Write) -> Result<(), CliError> {
    let resolved = a.model.resolve_task()?;
    let t_end = match (a.t_end, &resolved) {
        (Some(t), _) => t,
        (None, ResolvedTask::Driven(_)) => 3.0,
        (None, ResolvedTask::Line(_)) => 3.0,
        (None, ResolvedTask::Plane(r)) => plane_rest_time(r)?,
    };
    if !(a.dt.is_finite() && a.dt > 0.0 && t_end.is_finite() && t_end > 0.0) {
        return Err(CliError::input(format!(
            "--t-end ({}) and --dt ({}) must be finite and > 0",
            exact(t_end),
            exact(a.dt)
        )));
    }
    if t_end / a.dt > 1e7 {
        return Err(CliError::input(format!(
            "--t-end/--dt = {} samples is more than 10^7",
            sig(t_end / a.dt, 6)
        )));
    }
    let input = |e: ShotError| CliError::input(format!("{} ({})", e, e.status()));
    match resolved {
        ResolvedTask::Driven(r) => Err(impedance_only("trajectory", &r)),
        ResolvedTask::Line(r) => {
            let Resolved { q, cfg, .. } = *r;
            let pass = |sink: &mut dyn FnMut(Sample, [f64; 2])| {
                trajectory_each(&q, &cfg, t_end, a.dt, a.rotate, &mut |s| sink(s, [0.0; 2]))
                    .map_err(input)
            };
            write(
                w,
                a.format,
                cfg.problem.model.name(),
                a.rotate,
                &COLUMNS,
                pass,
            )
        }
        ResolvedTask::Plane(r) => {
            let ResolvedPlane { q, cfg } = *r;
            if a.rotate {
                return Err(CliError::input(
                    "--rotate is the line task's (the plane task's puck stays where it is)",
                ));
            }
            plane::validate(&q, &cfg).map_err(input)?;
            let p0 = [q[X_P0], q[Y_P0]];
            // Before the contact the puck rests at P0; after it, it slides
            // along its legs. A mallet that never touches it leaves it at P0.
            let (contact, legs) = match plane::puck_legs(&q, &cfg) {
                Ok(v) => v,
                Err(ShotError::NoContact { .. }) => (f64::INFINITY, Vec::new()),
                Err(e) => return Err(input(e)),
            };
            let decel = cfg.problem.puck.friction * cfg.problem.puck.gravity;
            let law = impedance(&q);
            let p = &cfg.problem;
            let pass = |sink: &mut dyn FnMut(Sample, [f64; 2])| {
                sample_each(
                    p.model,
                    p.arm,
                    &law,
                    p.initial,
                    t_end,
                    a.dt,
                    &cfg.solver.ode,
                    &mut |s| {
                        let at = puck_at(p0, contact, &legs, decel, s.t);
                        sink(s, at)
                    },
                )
                .map_err(|e| input(airgem_core::goal::solver_error(e)))
            };
            write(w, a.format, p.model.name(), false, &PLANE_COLUMNS, pass)
        }
    }
}

/// The plane task's default end: the time the puck comes to rest (the
/// contact time plus the slide's duration), or 3 s if the mallet never
/// touches it.
fn plane_rest_time(r: &ResolvedPlane) -> Result<f64, CliError> {
    match plane::shoot(&r.q, &r.cfg) {
        Ok(s) => Ok(s.contact_time + s.slide_time),
        Err(ShotError::NoContact { .. }) => Ok(3.0),
        Err(e) => Err(CliError::input(format!("{} ({})", e, e.status()))),
    }
}

/// Write the samples of `pass` in `format` with `columns`.
fn write(
    w: &mut dyn Write,
    format: Format,
    model: &str,
    rotated: bool,
    columns: &[Column],
    pass: impl Fn(&mut dyn FnMut(Sample, [f64; 2])) -> Result<(), CliError>,
) -> Result<(), CliError> {
    pass(&mut |_, _| {})?;
    let mut out = Output { w, failed: None };
    match format {
        Format::Csv => {
            let names: Vec<&str> = columns.iter().map(|c| c.0).collect();
            out.put(format_args!("{}\n", names.join(",")));
            pass(&mut |s, p| {
                if out.failed.is_none() {
                    let v: Vec<String> = columns.iter().map(|c| exact(c.1(&s, p))).collect();
                    out.put(format_args!("{}\n", v.join(",")));
                }
            })?;
        }
        Format::Json => {
            out.put(format_args!(
                "{{\"model\":\"{model}\",\"rotated\":{rotated}"
            ));
            for (name, get) in columns {
                out.put(format_args!(",\"{name}\":["));
                let mut first = true;
                pass(&mut |s, p| {
                    if out.failed.is_none() {
                        let sep = if first { "" } else { "," };
                        first = false;
                        out.put(format_args!("{sep}{}", exact(get(&s, p))));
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
