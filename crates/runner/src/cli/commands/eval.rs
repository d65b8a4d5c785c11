//! `airgem eval`: the goal function (and with `--jacobian` its exact
//! Jacobian) at every row of a table of task vectors.
//!
//! Invariant: each row's numbers are the one-shot commands' (`shot`'s goal
//! through the core's batch of SIMD lanes, which gives the one-shot path's
//! bits; `gem`'s Jacobian through the same dual-number function), in input
//! order, whatever `--threads` and however the rows are split; a bad cell
//! is its row's `invalid_input`, never an abort.

use crate::cli::commands::eval_parquet;
use crate::cli::commands::eval_table::{classify, Table};
use crate::cli::commands::model_args::{ModelArgs, ResolvedTask};
use crate::cli::error::CliError;
use airgem_core::batch::shoot_batch_of;
use airgem_core::gem::jacobian;
use airgem_core::numfmt::exact;
use airgem_core::status::Status;
use airgem_core::task::plane::{Plane, N as PLANE_N};
use airgem_core::task::{Line, Task, TaskSpec, TaskVector, N_TASK};
use clap::Args;
use rayon::prelude::*;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Rows evaluated together by one thread (one batch of SIMD lanes).
pub(super) const CHUNK: usize = 512;
/// Rows formatted before they are written (bounds the output's memory on
/// standard output).
const WINDOW: usize = 1 << 15;

/// `airgem eval` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// The task vectors: a CSV file with a header line (one column per
    /// component, canonical or short name), a Parquet file (by its
    /// .parquet name or its bytes), or `-` for CSV on standard input.
    #[arg(long = "in", value_name = "FILE")]
    pub input: PathBuf,
    /// Where to write the table: a CSV file, a .parquet file, or `-` for
    /// CSV on standard output (the default).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Add the exact Jacobian's columns d_<goal>__d_<component>.
    #[arg(long)]
    pub jacobian: bool,
    /// Pass columns that are no task component through to the output
    /// (without it such a column is an error).
    #[arg(long)]
    pub keep: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = crate::cli::parse::count)]
    pub threads: Option<usize>,
    /// Task, model, q* (the value of every component the input lacks),
    /// target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// One row's outcome: its status and, if it is ok, its numbers (the goal,
/// the goal errors, then the Jacobian row by row).
pub(super) struct Outcome {
    pub(super) status: Status,
    pub(super) values: Vec<f64>,
}

impl Outcome {
    fn failed(status: Status) -> Outcome {
        Outcome {
            status,
            values: Vec::new(),
        }
    }
}

/// The task's spec, q* and the output's outcome column names.
fn spec_of(task: &ResolvedTask) -> (&'static TaskSpec, Vec<f64>) {
    match task {
        ResolvedTask::Line(r) => (Line::SPEC, r.q.0.to_vec()),
        ResolvedTask::Plane(r) => (Plane::SPEC, r.q.to_vec()),
        ResolvedTask::Driven(r) => (r.task.spec(), r.q.clone()),
    }
}

/// The outcome columns: goals, goal errors, status, and the Jacobian's.
pub(super) fn outcome_names(spec: &TaskSpec, with_jacobian: bool) -> (Vec<String>, Vec<String>) {
    let mut before: Vec<String> = spec.goals.iter().map(|g| g.name.to_string()).collect();
    if spec.m() == 1 {
        before.push("goal_error".into());
    } else {
        before.extend(["goal_error_x", "goal_error_y", "goal_error"].map(String::from));
    }
    let mut after = Vec::new();
    if with_jacobian {
        for g in spec.goals {
            for c in spec.components {
                after.push(format!("d_{}__d_{}", g.name, c.name));
            }
        }
    }
    (before, after)
}

/// Evaluate the rows `qs` (`None`: a cell is no number) of the task.
pub(super) fn evaluate(
    task: &ResolvedTask,
    qs: &[Option<Vec<f64>>],
    with_jacobian: bool,
) -> Vec<Outcome> {
    let valid: Vec<usize> = (0..qs.len()).filter(|&i| qs[i].is_some()).collect();
    let mut out: Vec<Outcome> = (0..qs.len())
        .map(|_| Outcome::failed(Status::InvalidInput))
        .collect();
    let q = |i: usize| qs[i].as_deref().expect("a valid row");
    match task {
        ResolvedTask::Driven(r) => {
            // Through the experiment's task: the same SIMD lanes and
            // Jacobian as a run of the scheme.
            let vs: Vec<Vec<f64>> = valid.iter().map(|&i| q(i).to_vec()).collect();
            let mut shots = Vec::with_capacity(vs.len());
            r.task.shoot(&vs, &mut shots);
            let m = r.task.spec().m();
            for ((&i, v), shot) in valid.iter().zip(&vs).zip(shots) {
                out[i] = match shot {
                    Err(e) => Outcome::failed(e.status()),
                    Ok(o) => {
                        let mut values = o.goal[..m].to_vec();
                        values.extend_from_slice(&o.goal_error[..m]);
                        if m > 1 {
                            values.push(o.goal_error[0].hypot(o.goal_error[1]));
                        }
                        with_derivatives(values, with_jacobian, || {
                            r.task.jacobian(v).map(|(_, j)| j.concat())
                        })
                    }
                };
            }
        }
        ResolvedTask::Line(r) => {
            let vs: Vec<TaskVector> = valid
                .iter()
                .map(|&i| TaskVector(q(i).try_into().expect("n = 7")))
                .collect();
            let mut shots = Vec::with_capacity(vs.len());
            shoot_batch_of::<Line>(&r.cfg, &vs, &mut shots);
            for ((&i, v), shot) in valid.iter().zip(&vs).zip(shots) {
                out[i] = match shot {
                    Err(e) => Outcome::failed(e.status()),
                    Ok(s) => with_derivatives(vec![s.y_final, s.goal_error], with_jacobian, || {
                        jacobian::<Line, N_TASK, 1>(&v.0, &r.cfg).map(|j| j.jacobian.concat())
                    }),
                };
            }
        }
        ResolvedTask::Plane(r) => {
            let vs: Vec<[f64; PLANE_N]> = valid
                .iter()
                .map(|&i| q(i).try_into().expect("n = 8"))
                .collect();
            let mut shots = Vec::with_capacity(vs.len());
            shoot_batch_of::<Plane>(&r.cfg, &vs, &mut shots);
            for ((&i, v), shot) in valid.iter().zip(&vs).zip(shots) {
                out[i] = match shot {
                    Err(e) => Outcome::failed(e.status()),
                    Ok(s) => {
                        let [ex, ey] = s.goal_error;
                        let values = vec![s.rest[0], s.rest[1], ex, ey, ex.hypot(ey)];
                        with_derivatives(values, with_jacobian, || {
                            jacobian::<Plane, PLANE_N, 2>(v, &r.cfg).map(|j| j.jacobian.concat())
                        })
                    }
                };
            }
        }
    }
    out
}

/// An ok row's outcome: `values`, and the Jacobian's if asked for (a
/// derivative solve that fails is the row's failure).
fn with_derivatives(
    mut values: Vec<f64>,
    with_jacobian: bool,
    jac: impl FnOnce() -> Result<Vec<f64>, airgem_core::error::ShotError>,
) -> Outcome {
    if with_jacobian {
        match jac() {
            Ok(j) => values.extend(j),
            Err(e) => return Outcome::failed(e.status()),
        }
    }
    Outcome {
        status: Status::Ok,
        values,
    }
}

/// Read the input: a file, or standard input for `-`.
fn read_input(path: &Path) -> Result<(Vec<u8>, String), CliError> {
    if path.as_os_str() == "-" {
        let mut bytes = Vec::new();
        std::io::stdin()
            .read_to_end(&mut bytes)
            .map_err(|e| CliError::runtime(format!("cannot read standard input: {e}")))?;
        return Ok((bytes, "standard input".into()));
    }
    let bytes = std::fs::read(path)
        .map_err(|e| CliError::input(format!("cannot read {}: {e}", path.display())))?;
    Ok((bytes, path.display().to_string()))
}

/// Read the table of task vectors for the task `spec`: Parquet if the
/// file's name ends in `.parquet` or its bytes start with `PAR1`, else CSV.
fn read_table(a: &EvalArgs, spec: &'static TaskSpec) -> Result<Table, CliError> {
    let (bytes, name) = read_input(&a.input)?;
    let mut classify = |names: &[String]| classify(spec, names, a.keep, &name);
    let by_name = a
        .input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    if by_name || bytes.starts_with(eval_parquet::MAGIC) {
        return eval_parquet::read(bytes, &name, &mut classify).map_err(CliError::input);
    }
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        CliError::input(format!(
            "{name}: not UTF-8 text at byte {} (CSV input is UTF-8)",
            e.valid_up_to()
        ))
    })?;
    crate::cli::commands::eval_csv::read(text, &name, &mut classify).map_err(CliError::input)
}

/// A CSV field: as is, or quoted if it holds a comma, a quote or a line
/// break.
pub(super) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The output's column counts: goal values and errors before `status`,
/// Jacobian entries after it.
#[derive(Clone, Copy)]
struct Widths {
    before: usize,
    after: usize,
}

/// The CSV lines of rows `rows` of `table`.
fn csv_rows(
    task: &ResolvedTask,
    table: &Table,
    base: &[f64],
    rows: std::ops::Range<usize>,
    with_jacobian: bool,
    w: Widths,
) -> String {
    let kept = table.kept();
    let cells: Vec<Vec<Option<f64>>> = rows.clone().map(|r| table.q(r, base)).collect();
    let qs: Vec<Option<Vec<f64>>> = cells
        .iter()
        .map(|c| c.iter().copied().collect::<Option<Vec<f64>>>())
        .collect();
    let outcomes = evaluate(task, &qs, with_jacobian);
    let mut out = String::with_capacity(cells.len() * 24 * (base.len() + w.before + w.after));
    let cell = |out: &mut String, x: Option<f64>| {
        if let Some(x) = x {
            out.push_str(&exact(x));
        }
        out.push(',');
    };
    for ((r, c), o) in rows.zip(&cells).zip(&outcomes) {
        for (_, v) in &kept {
            out.push_str(&v[r]);
            out.push(',');
        }
        for x in c {
            cell(&mut out, *x);
        }
        for k in 0..w.before {
            cell(&mut out, o.values.get(k).copied());
        }
        out.push_str(o.status.as_str());
        for k in w.before..w.before + w.after {
            out.push(',');
            if let Some(x) = o.values.get(k) {
                out.push_str(&exact(*x));
            }
        }
        out.push('\n');
    }
    out
}

/// Where the output goes: standard output as it is computed, or a
/// temporary file beside the output file, renamed into place once it is
/// whole (removed if the command fails).
enum Sink {
    Stdout(std::io::BufWriter<std::io::Stdout>),
    File {
        w: std::io::BufWriter<std::fs::File>,
        tmp: PathBuf,
        path: PathBuf,
    },
}

impl Sink {
    /// A sink for `--out` (None or `-`: standard output).
    fn open(out: Option<&Path>) -> Result<Sink, CliError> {
        let Some(path) = out.filter(|p| p.as_os_str() != "-") else {
            return Ok(Sink::Stdout(std::io::BufWriter::with_capacity(
                1 << 20,
                std::io::stdout(),
            )));
        };
        let name = path
            .file_name()
            .ok_or_else(|| CliError::input(format!("--out {}: not a file name", path.display())))?;
        let tmp = path.with_file_name(format!(
            ".{}.{}.tmp",
            name.to_string_lossy(),
            std::process::id()
        ));
        // create_new: never through a link or over a file already there.
        let f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| CliError::runtime(format!("cannot write {}: {e}", tmp.display())))?;
        Ok(Sink::File {
            w: std::io::BufWriter::with_capacity(1 << 20, f),
            tmp,
            path: path.to_path_buf(),
        })
    }

    fn write(&mut self, s: &str) -> std::io::Result<()> {
        match self {
            Sink::Stdout(w) => w.write_all(s.as_bytes()),
            Sink::File { w, .. } => w.write_all(s.as_bytes()),
        }
    }

    /// Flush standard output, or sync and rename the file into place.
    fn finish(self) -> std::io::Result<()> {
        match self {
            Sink::Stdout(mut w) => w.flush(),
            Sink::File { w, tmp, path } => {
                let f = w.into_inner().map_err(|e| e.into_error())?;
                f.sync_all()?;
                drop(f);
                if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir()) {
                    return Err(std::io::Error::other(format!(
                        "{} is a folder",
                        path.display()
                    )));
                }
                std::fs::rename(&tmp, &path)
            }
        }
    }

    /// The temporary file, if any (removed when the command fails).
    fn tmp(&self) -> Option<PathBuf> {
        match self {
            Sink::Stdout(_) => None,
            Sink::File { tmp, .. } => Some(tmp.clone()),
        }
    }
}

/// The header line.
fn header(table: &Table, spec: &TaskSpec, before: &[String], after: &[String]) -> String {
    let mut header: Vec<String> = table.kept().iter().map(|(n, _)| csv_field(n)).collect();
    header.extend(spec.components.iter().map(|c| c.name.to_string()));
    header.extend(before.iter().cloned());
    header.push("status".into());
    header.extend(after.iter().cloned());
    header.join(",") + "\n"
}

/// The `airgem eval` command.
pub fn run(a: &EvalArgs) -> Result<String, CliError> {
    let task = a.model.resolve_task()?;
    let (spec, base) = spec_of(&task);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::runtime(format!("cannot start the worker threads: {e}")))?;
    let table = pool.install(|| read_table(a, spec))?;
    let (before, after) = outcome_names(spec, a.jacobian);
    let w = Widths {
        before: before.len(),
        after: after.len(),
    };
    if let Some(path) = a.out.as_deref().filter(|p| {
        p.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
    }) {
        let t = super::eval_parquet_out::Task {
            task: &task,
            spec,
            base: &base,
            with_jacobian: a.jacobian,
        };
        return super::eval_parquet_out::write(path, &t, &table, &pool);
    }
    let mut sink = Sink::open(a.out.as_deref())?;
    let tmp = sink.tmp();
    let window = |start: usize| -> Vec<String> {
        let end = (start + WINDOW).min(table.rows);
        let starts: Vec<usize> = (start..end).step_by(CHUNK).collect();
        starts
            .par_iter()
            .map(|&s| csv_rows(&task, &table, &base, s..(s + CHUNK).min(end), a.jacobian, w))
            .collect()
    };
    let written = (|| -> std::io::Result<()> {
        sink.write(&header(&table, spec, &before, &after))?;
        // Each window is written while the next one is computed.
        let mut done: Vec<String> = Vec::new();
        for start in (0..table.rows).step_by(WINDOW) {
            let (wrote, next) = pool.install(|| {
                rayon::join(
                    || done.iter().try_for_each(|c| sink.write(c)),
                    || window(start),
                )
            });
            wrote?;
            done = next;
        }
        done.iter().try_for_each(|c| sink.write(c))?;
        sink.finish()
    })();
    if written.is_err() {
        if let Some(t) = &tmp {
            let _ = std::fs::remove_file(t);
        }
    }
    match (written, &a.out) {
        (Err(e), _) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(String::new()),
        (Err(e), _) => Err(CliError::runtime(format!("cannot write output: {e}"))),
        (Ok(()), Some(path)) if tmp.is_some() => {
            Ok(format!("{}: {} rows\n", path.display(), table.rows))
        }
        (Ok(()), _) => Ok(String::new()),
    }
}
