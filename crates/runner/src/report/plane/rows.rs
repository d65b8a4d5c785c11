//! One level's plane shots streamed in part order into bounded state: the
//! first [`SCATTER_MAX`] shots for the scatter figures (rest point,
//! distance, normal and tangent coordinates) and, over every row, the
//! stick/slide and bounce counts of the ok shots.

use crate::analysis::reduce::{reduce, Accumulator};
use crate::report::data::SCATTER_MAX;
use crate::report::ReportError;
use crate::store::schema::Rows;
use crate::store::Dataset;
use std::collections::BTreeMap;

/// One shot of the scatter figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PlanePoint {
    /// The rest point (x_final, y_final), m; `None` for a failed shot.
    pub rest: Option<[f64; 2]>,
    /// The distance from the target, m; `None` for a failed shot.
    pub distance: Option<f64>,
    /// The normal coordinates (n1, n2), dimensionless.
    pub n: [f64; 2],
    /// The first two tangent coordinates (t1, t2), if the GEM has two.
    pub t: Option<[f64; 2]>,
}

/// How the ok shots of a level met the puck and the rails.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Regimes {
    /// Ok shots whose contact stuck.
    pub stick: u64,
    /// Ok shots whose contact slid.
    pub slide: u64,
    /// Ok shots per number of rail bounces.
    pub bounces: BTreeMap<u32, u64>,
}

impl Regimes {
    fn merge(&mut self, o: &Regimes) {
        self.stick += o.stick;
        self.slide += o.slide;
        for (k, v) in &o.bounces {
            *self.bounces.entry(*k).or_default() += v;
        }
    }

    /// Ok shots counted.
    pub fn ok(&self) -> u64 {
        self.stick + self.slide
    }
}

/// A level's plane shots, reduced.
#[derive(Clone, Debug, Default)]
pub(crate) struct PlaneRows {
    /// Keep the scatter sample (only for the level of the figures).
    keep: bool,
    /// The first [`SCATTER_MAX`] shots by index.
    pub first: Vec<PlanePoint>,
    /// Rows on disk.
    pub present: u64,
    /// Ok shots.
    pub ok: u64,
    /// Stick/slide and bounces of the ok shots.
    pub regimes: Regimes,
}

fn finite2(a: Option<f64>, b: Option<f64>) -> Option<[f64; 2]> {
    match (a, b) {
        (Some(x), Some(y)) if x.is_finite() && y.is_finite() => Some([x, y]),
        _ => None,
    }
}

fn col(c: &[Vec<f64>], j: usize, i: usize) -> f64 {
    c.get(j).and_then(|v| v.get(i)).copied().unwrap_or(f64::NAN)
}

fn opt_col(c: &[Vec<Option<f64>>], j: usize, i: usize) -> Option<f64> {
    c.get(j).and_then(|v| v.get(i)).copied().flatten()
}

impl Accumulator for PlaneRows {
    fn empty(&self) -> PlaneRows {
        PlaneRows {
            keep: self.keep,
            ..PlaneRows::default()
        }
    }

    fn update(&mut self, r: &Rows) {
        for i in 0..r.len() {
            self.present += 1;
            let ok = r.is_ok(i);
            let rest = if ok {
                finite2(opt_col(&r.goal, 0, i), opt_col(&r.goal, 1, i))
            } else {
                None
            };
            if ok {
                self.ok += 1;
                match r.stick.get(i).copied().flatten() {
                    Some(1) => self.regimes.stick += 1,
                    _ => self.regimes.slide += 1,
                }
                let b = r.bounces.get(i).copied().flatten().unwrap_or(0);
                *self.regimes.bounces.entry(b).or_default() += 1;
            }
            if self.keep && self.first.len() < SCATTER_MAX {
                let t = (r.tangent_coords.len() >= 2)
                    .then(|| [col(&r.tangent_coords, 0, i), col(&r.tangent_coords, 1, i)]);
                self.first.push(PlanePoint {
                    rest,
                    distance: rest.and(r.goal_error.get(i).copied().flatten()),
                    n: [col(&r.normal_coords, 0, i), col(&r.normal_coords, 1, i)],
                    t,
                });
            }
        }
    }

    fn merge(&mut self, b: PlaneRows) {
        let room = SCATTER_MAX - self.first.len();
        self.first.extend(b.first.into_iter().take(room));
        self.present += b.present;
        self.ok += b.ok;
        self.regimes.merge(&b.regimes);
    }
}

/// The rows of `level`, with the scatter sample if `keep`.
pub(crate) fn level_rows(ds: &Dataset, level: usize, keep: bool) -> Result<PlaneRows, ReportError> {
    let empty = PlaneRows {
        keep,
        ..PlaneRows::default()
    };
    Ok(reduce::<Rows, _>(ds, 0, level, empty)?)
}
