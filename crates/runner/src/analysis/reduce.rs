//! The one reduction over the rows of a partition, in the spirit of
//! DataFusion's `Accumulator`: [`Accumulator::update`] folds a batch of rows
//! (one part's) into a fresh accumulator ([`Accumulator::empty`]),
//! [`Accumulator::merge`] merges the accumulator of the rows that follow,
//! and each analysis finishes its merged accumulator into the rows of its
//! summary table. The shot statistics of a level and the sequence
//! statistics of a controller and level both reduce this way, through
//! [`Blocked`]: per-unit statistics kept per bootstrap block.
//!
//! Invariant: parts are folded one at a time into fresh accumulators and
//! merged in part order ([`reduce`] over the verified parts on disk, or a
//! run as it writes them), so the result is a function of the rows alone,
//! whatever the thread count, shard split or number of resumes.

use crate::analysis::bootstrap::Blocks;
use crate::store::schema::{PartRows, Rows};
use crate::store::{Dataset, DatasetError};
use std::ops::Range;
use std::sync::Arc;

/// A mergeable one-pass reduction of rows.
pub trait Accumulator: Send + Sized {
    /// A fresh accumulator of the same analysis, holding no rows.
    fn empty(&self) -> Self;
    /// Fold a batch of rows: the rows of one part, in unit order.
    fn update(&mut self, rows: &Rows);
    /// Merge the accumulator of rows that come after these.
    fn merge(&mut self, later: Self);

    /// A fresh accumulator of one part's `rows`.
    fn of_part(&self, rows: &Rows) -> Self {
        let mut part = self.empty();
        part.update(rows);
        part
    }
}

/// Several accumulators fed the same rows (one pass over the parts for
/// several analyses), merged element by element.
#[derive(Clone, Debug)]
pub struct Each<A>(pub Vec<A>);

impl<A: Accumulator> Accumulator for Each<A> {
    fn empty(&self) -> Self {
        Each(self.0.iter().map(A::empty).collect())
    }

    fn update(&mut self, rows: &Rows) {
        for a in &mut self.0 {
            a.update(rows);
        }
    }

    fn merge(&mut self, later: Self) {
        for (a, b) in self.0.iter_mut().zip(later.0) {
            a.merge(b);
        }
    }
}

/// `acc` with every part of the partition (`controller`, `level`) on disk
/// folded in, in part order: each part read and verified (as rows of `R`),
/// reduced to [`Accumulator::of_part`] in parallel, and merged in order.
/// Missing parts count as not present; a damaged or foreign part is an
/// error, never skipped.
pub fn reduce<R: PartRows + Sync, A: Accumulator + Sync>(
    ds: &Dataset,
    controller: usize,
    level: usize,
    acc: A,
) -> Result<A, DatasetError> {
    let template = acc.empty();
    ds.fold_partition(
        controller,
        level,
        acc,
        |rows: &R| template.of_part(rows.rows()),
        |acc, part| acc.merge(part),
    )
}

/// The statistics of a set of units (a shot, or a sequence of trials),
/// which [`Blocked`] keeps per bootstrap block.
pub trait UnitStats: Clone + Send {
    /// What every push needs besides the rows (the GEM geometry, say).
    type Context: Send + Sync;
    /// Add the unit in rows `r` of `rows`.
    fn push(&mut self, ctx: &Self::Context, rows: &Rows, r: Range<usize>);
    /// Merge the statistics of later units into these.
    fn merge(&mut self, later: &Self);
}

/// Per-unit statistics kept per block of consecutive units (see
/// [`bootstrap`](crate::analysis::bootstrap)): the state of every summary
/// that bootstraps over its units.
#[derive(Debug)]
pub struct Blocked<S: UnitStats> {
    ctx: Arc<S::Context>,
    blocks: Blocks,
    /// Rows per unit: 1 for shots, the trials of a sequence.
    unit_rows: usize,
    /// The statistics of no units.
    zero: S,
    /// The blocks that hold units, in block order.
    held: Vec<(usize, S)>,
}

impl<S: UnitStats> Clone for Blocked<S> {
    fn clone(&self) -> Self {
        Blocked {
            held: self.held.clone(),
            ..self.empty()
        }
    }
}

impl<S: UnitStats> Blocked<S> {
    /// No units yet, of a partition of `units` planned units of
    /// `unit_rows` rows each; `zero` is the statistics of no units, `ctx`
    /// what their pushes need.
    pub fn new(ctx: S::Context, units: u64, unit_rows: usize, zero: S) -> Blocked<S> {
        Blocked {
            ctx: Arc::new(ctx),
            blocks: Blocks::new(units),
            unit_rows: unit_rows.max(1),
            zero,
            held: Vec::new(),
        }
    }

    /// The block grouping.
    pub fn blocks(&self) -> &Blocks {
        &self.blocks
    }

    /// What the pushes are given.
    pub fn context(&self) -> &S::Context {
        &self.ctx
    }

    /// The statistics of every block in block order, the empty ones too
    /// (what the bootstrap resamples).
    pub fn dense(&self) -> Vec<S> {
        let mut out = vec![self.zero.clone(); self.blocks.count()];
        for (b, s) in &self.held {
            if let Some(t) = out.get_mut(*b) {
                *t = s.clone();
            }
        }
        out
    }

    /// The statistics of every unit: the blocks merged in block order.
    pub fn total(&self) -> S {
        let mut t = self.zero.clone();
        for s in &self.dense() {
            t.merge(s);
        }
        t
    }
}

impl<S: UnitStats> Accumulator for Blocked<S> {
    fn empty(&self) -> Self {
        Blocked {
            ctx: self.ctx.clone(),
            blocks: self.blocks,
            unit_rows: self.unit_rows,
            zero: self.zero.clone(),
            held: Vec::new(),
        }
    }

    fn update(&mut self, rows: &Rows) {
        for start in (0..rows.len()).step_by(self.unit_rows) {
            let b = self.blocks.of(rows.unit(start));
            if self.held.last().is_none_or(|(lb, _)| *lb != b) {
                self.held.push((b, self.zero.clone()));
            }
            if let Some((_, s)) = self.held.last_mut() {
                s.push(&self.ctx, rows, start..start + self.unit_rows);
            }
        }
    }

    fn merge(&mut self, later: Self) {
        for (b, s) in later.held {
            match self.held.binary_search_by_key(&b, |(k, _)| *k) {
                Ok(i) => self.held[i].1.merge(&s),
                Err(i) => {
                    let mut t = self.zero.clone();
                    t.merge(&s);
                    self.held.insert(i, (b, t));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::moments::Moments;

    #[derive(Clone, Debug, Default, PartialEq)]
    struct Normals(Moments);

    impl UnitStats for Normals {
        type Context = ();
        fn push(&mut self, _: &(), rows: &Rows, r: Range<usize>) {
            for i in r {
                self.0.push(rows.normal[i]);
            }
        }
        fn merge(&mut self, later: &Self) {
            self.0.merge(&later.0);
        }
    }

    fn rows(units: Range<u64>) -> Rows {
        let mut r = Rows::default();
        for u in units {
            r.shot.push(u);
            r.normal.push((u as f64 * 0.37).sin());
            r.status.push(airgem_core::status::Status::Ok);
        }
        r
    }

    #[test]
    fn parts_merged_in_part_order_give_the_same_bits_in_whatever_order_they_were_reduced() {
        let template = Blocked::new((), 5000, 1, Normals::default());
        let cuts = [0u64, 1234, 2500, 2501, 4999, 5000];
        let parts: Vec<Range<u64>> = cuts.windows(2).map(|w| w[0]..w[1]).collect();
        // Reduced first to last, and last to first (as threads may finish).
        let forward: Vec<Blocked<Normals>> = parts
            .iter()
            .map(|p| template.of_part(&rows(p.clone())))
            .collect();
        let mut backward: Vec<Blocked<Normals>> = parts
            .iter()
            .rev()
            .map(|p| template.of_part(&rows(p.clone())))
            .collect();
        backward.reverse();
        let fold = |states: Vec<Blocked<Normals>>| {
            let mut acc = template.empty();
            for s in states {
                acc.merge(s);
            }
            acc
        };
        let (a, b) = (fold(forward), fold(backward));
        assert_eq!(a.dense(), b.dense());
        assert_eq!(a.total(), b.total());
        // Another split of the same rows: the same statistics to rounding.
        let whole = fold(vec![template.of_part(&rows(0..5000))]);
        let (m1, m2) = (a.total().0, whole.total().0);
        assert_eq!(m1.count(), 5000);
        assert!((m1.mean().unwrap() - m2.mean().unwrap()).abs() < 1e-15);
        assert!((m1.variance().unwrap() - m2.variance().unwrap()).abs() < 1e-13);
        // Blocks of 5 units: 1000 blocks, each with its own moments.
        assert_eq!(whole.dense().len(), 1000);
        assert!(whole.dense().iter().all(|s| s.0.count() == 5));
        // A missing part leaves its blocks empty (and the bootstrap sees them).
        let gap = fold(vec![template.of_part(&rows(0..100))]);
        assert_eq!(gap.dense().iter().filter(|s| s.0.count() > 0).count(), 20);
    }
}
