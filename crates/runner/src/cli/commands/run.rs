//! `airgem run`: execute a manifest into a results folder, resumably.

use crate::cli::error::CliError;
use crate::cli::progress::Progress;
use crate::exec::execute::{execute, planned_shots, RunOptions};
use crate::experiment::manifest::Manifest;
use crate::experiment::Experiment;
use crate::interrupt::Stop;
use clap::Args;
use std::fs;
use std::path::{Path, PathBuf};

/// Most worker threads per core that `--threads` accepts.
pub const MAX_THREADS_PER_CORE: usize = 4;

/// The embedded default experiment (`experiments/sweep.json`).
pub const DEFAULT_MANIFEST: &str = include_str!("../../../../../experiments/sweep.json");

/// `airgem run` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Manifest file (JSON); default: the embedded experiments/sweep.json.
    pub manifest: Option<PathBuf>,
    /// Output folder; default results/<name>.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = crate::cli::parse::count)]
    pub threads: Option<usize>,
    /// Run only chunks whose global index % N == K, given as K/N.
    #[arg(long, value_parser = crate::cli::parse::shard, allow_hyphen_values = true)]
    pub shard: Option<(u64, u64)>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Do not write figures and the report at the end.
    #[arg(long)]
    pub no_report: bool,
}

/// Read a manifest file or the embedded default.
pub fn load_manifest(path: Option<&Path>) -> Result<Manifest, CliError> {
    let bytes = match path {
        Some(p) => fs::read(p)
            .map_err(|e| CliError::input(format!("cannot read manifest {}: {e}", p.display())))?,
        None => DEFAULT_MANIFEST.as_bytes().to_vec(),
    };
    let where_ = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "embedded sweep.json".into());
    Manifest::parse_bytes(&bytes).map_err(|e| CliError::input(format!("{where_}: {e}")))
}

/// The `airgem run` command.
pub fn run(a: &RunArgs) -> Result<String, CliError> {
    if a.threads == Some(0) {
        return Err(CliError::input("--threads must be >= 1"));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if let Some(t) = a.threads.filter(|t| *t > MAX_THREADS_PER_CORE * cores) {
        return Err(CliError::input(format!(
            "--threads {t} is more than {MAX_THREADS_PER_CORE} per core ({cores} cores here): give at most {}",
            MAX_THREADS_PER_CORE * cores
        )));
    }
    let manifest = load_manifest(a.manifest.as_deref())?;
    let where_ = a
        .manifest
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "embedded sweep.json".into());
    let exp =
        Experiment::prepare(manifest).map_err(|e| CliError::input(format!("{where_}: {e}")))?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&exp.manifest.name));
    let stop = Stop::on_signals()
        .map_err(|e| CliError::runtime(format!("cannot install signal handlers: {e}")))?;
    let opts = RunOptions {
        threads: a.threads,
        shard: a.shard,
        stop,
    };
    let unit = if exp.manifest.sequence().is_some() {
        "trials"
    } else {
        "shots"
    };
    let progress = Progress::new(planned_shots(&exp, a.shard), a.quiet, unit);
    let r = execute(&exp, &out, opts, &|n| progress.add(n));
    progress.finish();
    let r = r?;
    let mut text = String::new();
    if exp.manifest.noise.correlation.is_some() {
        let order: Vec<&str> = exp
            .manifest
            .perturbed()
            .iter()
            .map(|&c| exp.spec().components[c].name)
            .collect();
        text += &format!(
            "noise.correlation: rows and columns in task order {}\n",
            order.join(", ")
        );
    }
    text += &lq_gains(&exp);
    let rows = unit;
    text += &format!(
        "{}: wrote {} files ({} {rows}) in {:.2} s ({:.0} {rows}/s), {} already complete",
        exp.manifest.name,
        r.written,
        r.shots,
        r.seconds,
        r.shots as f64 / r.seconds.max(1e-9),
        r.skipped,
    );
    if r.redone > 0 {
        text += &format!(
            " ({} files on disk did not match their place and were redone: damaged, unreadable, foreign, or the partial last part of a grown level; listed below)",
            r.redone
        );
    }
    text += &match (&r.summary, a.shard) {
        (Some(_), _) => format!(
            "; summary in {} ({:.2} s)\n",
            r.out.join("summary.md").display(),
            r.summary_seconds
        ),
        (None, Some((k, n))) => format!(
            "; shard {k}/{n} done: run `airgem summarize {}` once every shard has finished\n",
            r.out.display()
        ),
        (None, None) => "\n".to_string(),
    };
    for (path, problem) in &r.redone_parts {
        text += &format!("redone: {}: {problem}\n", path.display());
    }
    if r.redone > r.redone_parts.len() as u64 {
        text += &format!(
            "redone: … {} more\n",
            r.redone - r.redone_parts.len() as u64
        );
    }
    let draws = crate::report::draws(&crate::experiment::Record::of(&exp));
    if let (false, None, Err(e)) = (a.no_report, a.shard, &draws) {
        text += &format!("report: not drawn: {e}\n");
    } else if !a.no_report && a.shard.is_none() {
        text += &super::report::write(&out, None)?;
    } else if a.shard.is_none() {
        let state = crate::report::report_state(&out)
            .map_err(|e| CliError::runtime(format!("report: {e}")))?;
        if state == crate::report::ReportState::Stale {
            text += &format!(
                "report: {}: the report is {}; draw it again with `airgem report {}`\n",
                out.join("report.md").display(),
                state.describe(),
                out.display()
            );
        }
    }
    Ok(text)
}

/// One line per `lq` controller of a sequence experiment: the gains its
/// weights imply (one per normal direction for a goal of m > 1).
fn lq_gains(exp: &Experiment) -> String {
    let mut text = String::new();
    if let Some(d) = &exp.derived.sequence {
        for g in d.gains.iter().filter(|g| g.law == "lq") {
            let normal = match &g.normal_gains {
                // One gain per normal direction v_1 .. v_m.
                Some(v) => v
                    .iter()
                    .enumerate()
                    .map(|(i, x)| format!("gamma_P,{} = {x:.6}", i + 1))
                    .collect::<Vec<_>>()
                    .join(", "),
                None => format!("gamma_P = {:.6}", g.normal_gain),
            };
            text += &format!(
                "controller {} (lq): implied gains {normal}, gamma_T = {:.6}\n",
                g.controller, g.tangent_gain
            );
        }
    }
    text
}
