//! `airgem eval --out FILE.parquet`: the same columns as the CSV output in
//! one Parquet file ([`crate::store::parquet_file::encode`]: one row group,
//! snappy pages), written whole or not at all.
//!
//! Invariant: every number is the CSV output's double, bit for bit; a cell
//! the CSV leaves empty is null; kept columns are UTF-8 text (their CSV
//! value, unquoted), `status` is UTF-8.

use crate::cli::commands::eval::{evaluate, outcome_names, Outcome, CHUNK};
use crate::cli::commands::eval_csv::unquote;
use crate::cli::commands::eval_table::Table;
use crate::cli::commands::model_args::ResolvedTask;
use crate::cli::error::CliError;
use crate::store::parquet_file::{encode, Values};
use airgem_core::status::Status;
use airgem_core::task::TaskSpec;
use rayon::prelude::*;
use std::path::Path;

/// One chunk's rows: each row's components (`None`: no number) and its
/// outcome.
type Chunk = (Vec<Vec<Option<f64>>>, Vec<Outcome>);

/// What the rows are evaluated for.
pub struct Task<'a> {
    /// The resolved task (model, q*, tolerances).
    pub task: &'a ResolvedTask,
    /// Its names.
    pub spec: &'static TaskSpec,
    /// q*, the value of the components the input lacks.
    pub base: &'a [f64],
    /// Add the Jacobian's columns.
    pub with_jacobian: bool,
}

/// Evaluate every row of `table` and write the Parquet file `path`.
pub fn write(
    path: &Path,
    t: &Task<'_>,
    table: &Table,
    pool: &rayon::ThreadPool,
) -> Result<String, CliError> {
    let starts: Vec<usize> = (0..table.rows).step_by(CHUNK).collect();
    let parts: Vec<Chunk> = pool.install(|| {
        starts
            .par_iter()
            .map(|&s| {
                let rows = s..(s + CHUNK).min(table.rows);
                let cells: Vec<Vec<Option<f64>>> = rows.map(|r| table.q(r, t.base)).collect();
                let qs: Vec<Option<Vec<f64>>> = cells
                    .iter()
                    .map(|c| c.iter().copied().collect::<Option<Vec<f64>>>())
                    .collect();
                let outcomes = evaluate(t.task, &qs, t.with_jacobian);
                (cells, outcomes)
            })
            .collect()
    });
    let (before, after) = outcome_names(t.spec, t.with_jacobian);
    let n = t.spec.n();
    // Numeric columns: the components, the goal values and errors, the
    // Jacobian's entries.
    let mut numbers: Vec<Vec<Option<f64>>> =
        vec![Vec::with_capacity(table.rows); n + before.len() + after.len()];
    let mut status: Vec<Status> = Vec::with_capacity(table.rows);
    for (cells, outcomes) in &parts {
        for (c, o) in cells.iter().zip(outcomes) {
            for (col, x) in numbers.iter_mut().zip(c) {
                col.push(*x);
            }
            for (k, col) in numbers[n..].iter_mut().enumerate() {
                col.push(o.values.get(k).copied());
            }
            status.push(o.status);
        }
    }
    let kept: Vec<(&str, Vec<String>)> = table
        .kept()
        .into_iter()
        .map(|(name, v)| (name, v.iter().map(|raw| unquote(raw)).collect()))
        .collect();
    let kept_refs: Vec<Vec<&str>> = kept
        .iter()
        .map(|(_, v)| v.iter().map(String::as_str).collect())
        .collect();
    let names: Vec<String> = t
        .spec
        .components
        .iter()
        .map(|c| c.name.to_string())
        .chain(before.iter().cloned())
        .chain(after.iter().cloned())
        .collect();
    let mut columns: Vec<(&str, Values<'_>)> = kept
        .iter()
        .zip(&kept_refs)
        .map(|((name, _), v)| (*name, Values::Utf8(v)))
        .collect();
    let numeric = |k: usize| (names[k].as_str(), Values::OptionalF64(&numbers[k]));
    columns.extend((0..n + before.len()).map(numeric));
    columns.push(("status", Values::Status(&status)));
    columns.extend((n + before.len()..names.len()).map(numeric));
    let bytes = encode(&columns, "airgem eval", Vec::new())
        .map_err(|e| CliError::runtime(format!("cannot encode {}: {e}", path.display())))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().unwrap_or_default();
    crate::store::confined::write_atomic(dir, &dir.join(name), &bytes)
        .map_err(|e| CliError::runtime(format!("cannot write {}: {e}", path.display())))?;
    Ok(format!("{}: {} rows\n", path.display(), table.rows))
}
