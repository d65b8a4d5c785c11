//! `airgem eval`'s input table, whatever its format: its columns, each a
//! task component (its numbers; `None` for a cell that is no number) or a
//! column passed through (`--keep`, its text as written).

use airgem_core::task::TaskSpec;

/// What one input column is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnUse {
    /// The task component at this position of q.
    Component(usize),
    /// A column passed through to the output unchanged (`--keep`).
    Keep,
}

/// One input column's cells.
#[derive(Clone, Debug)]
pub enum Cells {
    /// A component's numbers (`None`: the cell is no number).
    Numbers(Vec<Option<f64>>),
    /// A kept column's text, as written.
    Text(Vec<String>),
}

/// The input table.
#[derive(Clone, Debug)]
pub struct Table {
    /// The header's names, in input order.
    pub names: Vec<String>,
    /// What each column is.
    pub uses: Vec<ColumnUse>,
    /// Each column's cells.
    pub cells: Vec<Cells>,
    /// Number of rows.
    pub rows: usize,
}

impl Table {
    /// An empty table of these columns.
    pub fn new(names: Vec<String>, uses: Vec<ColumnUse>) -> Table {
        let cells = uses
            .iter()
            .map(|u| match u {
                ColumnUse::Component(_) => Cells::Numbers(Vec::new()),
                ColumnUse::Keep => Cells::Text(Vec::new()),
            })
            .collect();
        Table {
            names,
            uses,
            cells,
            rows: 0,
        }
    }

    /// Append one row of CSV fields, each as written and as its value.
    pub fn push_row<'a>(&mut self, fields: impl Iterator<Item = (&'a str, &'a str)>) {
        for (cells, (raw, value)) in self.cells.iter_mut().zip(fields) {
            match cells {
                Cells::Numbers(v) => v.push(crate::cli::commands::eval_csv::number(value)),
                Cells::Text(v) => v.push(raw.to_string()),
            }
        }
        self.rows += 1;
    }

    /// Append the rows of `other`, a table of the same columns.
    pub fn append(&mut self, other: Table) {
        for (a, b) in self.cells.iter_mut().zip(other.cells) {
            match (a, b) {
                (Cells::Numbers(a), Cells::Numbers(b)) => a.extend(b),
                (Cells::Text(a), Cells::Text(b)) => a.extend(b),
                _ => unreachable!("tables of the same columns"),
            }
        }
        self.rows += other.rows;
    }

    /// The kept columns' names and cells, in input order.
    pub fn kept(&self) -> Vec<(&str, &[String])> {
        self.names
            .iter()
            .zip(&self.cells)
            .filter_map(|(n, c)| match c {
                Cells::Text(v) => Some((n.as_str(), v.as_slice())),
                Cells::Numbers(_) => None,
            })
            .collect()
    }

    /// The task vector of row `r`: `base` (q*) with the row's components
    /// (`None` where a cell is no number).
    pub fn q(&self, r: usize, base: &[f64]) -> Vec<Option<f64>> {
        let mut q: Vec<Option<f64>> = base.iter().copied().map(Some).collect();
        for (u, c) in self.uses.iter().zip(&self.cells) {
            if let (ColumnUse::Component(i), Cells::Numbers(v)) = (u, c) {
                q[*i] = v[r];
            }
        }
        q
    }
}

/// Classify the header `names` for the task `spec`: a component by its
/// canonical or short name; any other column is an error unless `keep`.
pub fn classify(
    spec: &'static TaskSpec,
    names: &[String],
    keep: bool,
    source: &str,
) -> Result<Vec<ColumnUse>, String> {
    let mut seen: Vec<Option<&str>> = vec![None; spec.n()];
    let mut uses = Vec::with_capacity(names.len());
    for name in names {
        match spec.index(name) {
            Ok(i) => {
                if let Some(first) = seen[i] {
                    return Err(format!(
                        "{source}: columns '{first}' and '{name}' are both the component {}",
                        spec.components[i].name
                    ));
                }
                seen[i] = Some(name);
                uses.push(ColumnUse::Component(i));
            }
            Err(_) if keep => uses.push(ColumnUse::Keep),
            Err(_) => {
                return Err(format!(
                    "{source}: unknown column '{name}': the {} task's components are {} (or {}); --keep passes other columns through",
                    spec.name,
                    spec.canonical_names(),
                    spec.short_names()
                ))
            }
        }
    }
    Ok(uses)
}
