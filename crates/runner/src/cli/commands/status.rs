//! `airgem status OUT [--shards N] [--json]`: where a local or cluster run
//! stands. Exit 0 when every part is complete and the summary is current,
//! 3 when not (the text names what is missing and, for a sharded run, the
//! `--array=` list to resubmit), 1 on error.

use crate::cli::error::CliError;
use crate::cluster::status::{array_list, status, Counts, ShardSource, Status};
use crate::report::{report_state, ReportState};
use crate::store::lock::Claim;
use clap::Args;
use serde::Serialize;
use std::fmt::Write;
use std::num::NonZeroU64;
use std::path::PathBuf;

/// Exit code of `airgem status` for a folder that is not complete.
pub const EXIT_INCOMPLETE: u8 = 3;

/// `airgem status` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct StatusArgs {
    /// The results folder.
    pub out: PathBuf,
    /// Report per shard of a split into N (default: the N recorded by the
    /// last sharded run).
    #[arg(long, value_parser = crate::cli::parse::count_u64)]
    pub shards: Option<NonZeroU64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The JSON form: the status with its verdict and the `--array=` list.
#[derive(Serialize)]
struct Json<'a> {
    /// Exit code 0 (every part complete, the summary current, nothing in
    /// the way, the report not damaged).
    complete: bool,
    /// The `--array=` list of shards to resubmit, if any.
    array: Option<String>,
    #[serde(flatten)]
    status: &'a Status,
    /// Whether the report describes the parts on disk (a stale or absent
    /// report leaves the exit code alone; a damaged one makes it 3, as
    /// `verify` fails on it).
    report: ReportState,
}

/// The `airgem status` command.
pub fn run(a: &StatusArgs) -> Result<String, CliError> {
    // The exit codes of every command: 2 for a folder that is not an
    // airgem results folder, 1 for a failure of the environment; 3 is
    // reserved for "incomplete".
    let s = status(&a.out, a.shards)?;
    let report = report_state(&a.out).map_err(|e| match e {
        crate::report::ReportError::Dataset(d) => CliError::from(d),
        other => CliError::runtime(other.to_string()),
    })?;
    let text = if a.json {
        let array = s.shards.as_ref().map(|sh| array_list(&sh.resubmit));
        let v = Json {
            complete: complete(&s, report),
            array: array.filter(|l| !l.is_empty()),
            status: &s,
            report,
        };
        serde_json::to_string_pretty(&v)
            .map_err(|e| CliError::runtime(format!("cannot encode the status: {e}")))?
            + "\n"
    } else {
        render(&s, report)
    };
    if complete(&s, report) {
        return Ok(text);
    }
    Err(CliError {
        code: EXIT_INCOMPLETE,
        message: incomplete_message(&s, report),
        stdout: text,
    })
}

/// The exit-0 verdict: the folder is complete ([`Status::is_complete`])
/// and its report, if any, is not damaged (`verify` checks the report's
/// files too, and the two commands agree).
fn complete(s: &Status, report: ReportState) -> bool {
    s.is_complete() && report != ReportState::Damaged
}

/// The one-line message of an incomplete folder.
pub fn incomplete_message(s: &Status, report: ReportState) -> String {
    let t = &s.total;
    let mut m = format!("{}: incomplete", s.out.display());
    if !s.symlinks.is_empty() || !s.strays.is_empty() {
        let _ = write!(
            m,
            ": {} symbolic link(s) and {} stray file(s) in the way",
            s.symlinks.len(),
            s.strays.len()
        );
    } else if !t.is_complete() {
        let _ = write!(
            m,
            ": {} of {} parts missing, {} bad",
            t.missing, t.parts, t.bad
        );
        if let Some(sh) = &s.shards {
            if !sh.resubmit.is_empty() {
                let _ = write!(m, "; resubmit --array={}", array_list(&sh.resubmit));
            }
        }
    } else if !s.is_complete() {
        let _ = write!(m, ": the summary is {}", s.summary.describe());
    } else if report == ReportState::Damaged {
        let _ = write!(m, ": the report is {}", report.describe());
    }
    m
}

fn counts_row(label: &str, c: &Counts) -> String {
    format!(
        "{label:<8} {:>7} {:>9} {:>8} {:>5} {:>14}/{}",
        c.parts, c.complete, c.missing, c.bad, c.shots_done, c.shots_planned
    )
}

fn header(first: &str, unit: &str) -> String {
    format!(
        "{first:<8} {:>7} {:>9} {:>8} {:>5} {:>14}",
        "parts",
        "complete",
        "missing",
        "bad",
        format!("{unit} done/planned")
    )
}

/// The text form: per-level counts, shards, leases, the summary and report
/// states, and the verdict last.
pub fn render(s: &Status, report: ReportState) -> String {
    let mut o = String::new();
    let out = s.out.display();
    let _ = writeln!(
        o,
        "{out}: experiment '{}' ({}), {} levels, {} parts, {} {}",
        s.name,
        s.manifest_hash,
        s.levels.len(),
        s.total.parts,
        s.total.shots_planned,
        s.unit
    );
    let _ = writeln!(o, "{}", header("level", s.unit));
    for l in &s.levels {
        let _ = writeln!(o, "{}", counts_row(&l.level.to_string(), &l.counts));
    }
    let _ = writeln!(o, "{}", counts_row("all", &s.total));
    if let Some(sh) = &s.shards {
        let source = match sh.source {
            ShardSource::Given => "--shards",
            ShardSource::Recorded => "recorded by the last sharded run",
        };
        let done = sh.shards.iter().filter(|x| x.counts.is_complete()).count();
        let _ = writeln!(
            o,
            "shards: N = {} ({source}); {done} of {} shards owning parts complete",
            sh.n,
            sh.shards.len()
        );
        let open: Vec<_> = sh
            .shards
            .iter()
            .filter(|x| !x.counts.is_complete() || x.lease.as_ref().is_some_and(|l| l.live))
            .collect();
        if !open.is_empty() {
            let _ = writeln!(o, "{}  lease", header("shard", s.unit));
            for x in open {
                let lease = match &x.lease {
                    None => "none".to_string(),
                    Some(l) => format!(
                        "{}: {} pid {} on {} ({})",
                        if l.live { "running" } else { "stale" },
                        l.command.as_deref().unwrap_or("?"),
                        l.pid.map_or("?".to_string(), |p| p.to_string()),
                        l.host.as_deref().unwrap_or("?"),
                        l.reason
                    ),
                };
                let _ = writeln!(
                    o,
                    "{}  {lease}",
                    counts_row(&format!("{}/{}", x.shard, sh.n), &x.counts)
                );
            }
        }
    }
    let whole = Claim::All.to_string();
    for l in s.leases.iter().filter(|l| l.live && l.claim == whole) {
        let _ = writeln!(
            o,
            "running: `airgem {}` pid {} on {} holds {} ({})",
            l.command.as_deref().unwrap_or("?"),
            l.pid.map_or("?".to_string(), |p| p.to_string()),
            l.host.as_deref().unwrap_or("?"),
            l.claim,
            l.reason
        );
    }
    for b in &s.bad {
        let _ = writeln!(o, "bad: {}: {}", b.path.display(), b.problem);
    }
    if s.total.bad > s.bad.len() as u64 {
        let _ = writeln!(
            o,
            "bad: … {} more (airgem verify lists all)",
            s.total.bad - s.bad.len() as u64
        );
    }
    for p in &s.symlinks {
        let _ = writeln!(
            o,
            "in the way: {}: {}",
            p.display(),
            crate::store::SYMLINK_PROBLEM
        );
    }
    for p in &s.strays {
        let _ = writeln!(
            o,
            "in the way: {}: not a file of this experiment (readers of the data would pick it up)",
            p.display()
        );
    }
    let _ = writeln!(o, "summary: {}", s.summary.describe());
    if let Some(why) = &s.summary_problem {
        let _ = writeln!(o, "summary: {why}");
    }
    let _ = writeln!(o, "report: {}", report.describe());
    let _ = writeln!(o, "{}", verdict(s, report));
    o
}

/// The last line: complete, or what to do.
fn verdict(s: &Status, report: ReportState) -> String {
    let out = s.out.display();
    if complete(s, report) {
        return "complete".to_string();
    }
    if s.is_complete() {
        return format!("incomplete: the report is damaged; run `airgem report {out}`");
    }
    if !s.symlinks.is_empty() || !s.strays.is_empty() {
        return format!(
            "incomplete: remove the symbolic links and move the stray files listed above out of {out}; `run`, `summarize` and `report` refuse the folder until then"
        );
    }
    if s.total.is_complete() {
        return if s.is_running() {
            "incomplete: every part is done; a run is still at work".to_string()
        } else {
            format!("incomplete: every part is done; run `airgem summarize {out}`")
        };
    }
    match &s.shards {
        Some(sh) if !sh.resubmit.is_empty() => format!(
            "incomplete: shards to resubmit: --array={}\n  \
             (`airgem slurm --resubmit {out}`, or `airgem run MANIFEST --out {out} --shard K/{}` for each K listed)",
            array_list(&sh.resubmit),
            sh.n
        ),
        Some(_) => "incomplete: every unfinished shard is running".to_string(),
        None if s.is_running() => "incomplete: a run is at work".to_string(),
        None => format!(
            "incomplete: run `airgem run MANIFEST --out {out}` again to finish (it redoes only what is missing or bad)"
        ),
    }
}
