//! What the report needs from a results folder, read only through
//! [`Dataset`]: the run's record, the per-level summary (computed from the
//! verified parts, so it is never stale), and one level's shots streamed in
//! part order into bounded state (the first [`SCATTER_MAX`] shots for the
//! scatter figures, counts and moments, and fixed-bin histograms of the
//! deviations, of y_final and of the normal component).

use super::error::ReportError;
use super::util::{clipped_range, Density};
use crate::analysis::moments::Moments;
use crate::analysis::reduce::{reduce, Accumulator};
use crate::experiment::record::vector7;
use crate::store::schema::Rows;
use crate::store::Dataset;
use airgem_core::model::ModelKind;
use airgem_core::status::Status;
use airgem_core::task::{Component, TaskVector, N_TASK};
use std::sync::Arc;

/// What the report needs from `manifest.json`.
#[derive(Clone, Debug)]
pub(crate) struct RunInfo {
    /// `manifest.name`.
    pub name: String,
    /// The engine that wrote the folder (`manifest.json`'s `engine`).
    pub engine: String,
    /// The manifest's identity hash.
    pub manifest_hash: String,
    /// The dynamics model.
    pub model: ModelKind,
    /// `manifest.seed` as JSON text.
    pub seed: String,
    /// `manifest.noise` as compact JSON text.
    pub noise: String,
    /// Shots planned per level.
    pub shots_per_level: u64,
    /// The operating point q* (SI units per component).
    pub q_star: TaskVector,
    /// f(q*), m.
    pub y_star: f64,
    /// The target y_T, m.
    pub target: f64,
    /// Integrator tolerances of the run (`manifest.rtol`, `manifest.atol`).
    pub tolerances: (f64, f64),
    /// ∂f/∂q_i at q*, m per unit of each component.
    pub gradient: [f64; N_TASK],
    /// GEM scales s_i, in each component's unit.
    pub scales: [f64; N_TASK],
    /// The manifest's scaling name.
    pub scaling: String,
    pub subset: Vec<Component>,
    /// Unit normal over the subset, in subset order.
    pub normal: Vec<(Component, f64)>,
    /// Scaled gradient g_s,i = s_i ∂f/∂q_i over the subset, in subset order, m.
    pub scaled_gradient: Vec<f64>,
    /// The manifest's `report.gem_view`.
    pub gem_view: Option<[Component; 3]>,
    /// |g_s|, m per unit of the scaled coordinates.
    pub sensitivity: f64,
    /// Whether the UCM split's normal is taken at each level's sample mean.
    pub sample_mean_normal: bool,
    pub levels: Vec<f64>,
    pub sigma: [f64; N_TASK],
    /// The noise covariance at multiplier 1 when the noise is Gaussian (its
    /// covariance then scales with the multiplier squared), SI².
    pub gaussian_covariance: Option<[[f64; N_TASK]; N_TASK]>,
}

/// One row of a shot file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ShotRow {
    pub shot: u64,
    pub q: [f64; N_TASK],
    pub y_final: Option<f64>,
    pub status: Status,
}

impl ShotRow {
    /// An `ok` shot with a finite y_final.
    pub fn ok_y(&self) -> Option<f64> {
        if self.status.is_ok() {
            self.y_final.filter(|y| y.is_finite())
        } else {
            None
        }
    }
}

/// Most shots drawn as points (Figure 5): the first ones by shot index.
pub const SCATTER_MAX: usize = 10_000;

impl RunInfo {
    /// The run information of a dataset's record.
    pub fn of(ds: &Dataset) -> RunInfo {
        let r = ds.record();
        let m = &r.manifest;
        let d = &r.derived;
        RunInfo {
            name: m.name.clone(),
            engine: r.engine.clone(),
            manifest_hash: r.hash.clone(),
            model: m.model,
            seed: m.seed.to_string(),
            noise: m.canonical()["noise"].to_string(),
            shots_per_level: m.units(),
            q_star: TaskVector(vector7(&d.q_star.values())),
            y_star: r.y_star(),
            target: r.line_target(),
            tolerances: (m.rtol, m.atol),
            gradient: vector7(&d.gradient.as_ref().map(|g| g.values()).unwrap_or_default()),
            scales: vector7(&d.scales.values()),
            scaling: d.scaling.clone(),
            subset: r.line().subset.clone(),
            normal: r
                .line()
                .subset
                .iter()
                .copied()
                .zip(r.line().normal.iter().copied())
                .collect(),
            scaled_gradient: r.line().scaled_gradient.clone(),
            gem_view: m
                .report
                .gem_view
                .map(|v| v.map(|i| airgem_core::task::Component::ALL[i])),
            sensitivity: r.line().sensitivity,
            sample_mean_normal: m.linearization
                == crate::experiment::manifest::Linearization::SampleMean,
            levels: d.levels.clone(),
            sigma: r.sigma(),
            gaussian_covariance: (m.noise.distribution == airgem_sampler::Distribution::Gaussian)
                .then(|| r.covariance()),
        }
    }
}

/// Count, range and fixed-bin density of a stream of finite values: the
/// range comes from a first pass, the bins (about sqrt(n), 5 to 50, as
/// [`super::util::density`]) are filled in a second.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Sample {
    /// Finite values seen.
    pub count: u64,
    /// Smallest and largest finite value.
    pub range: Option<(f64, f64)>,
    /// The density histogram (None below two values or without spread).
    pub hist: Option<Density>,
    /// Finite values beyond the histogram's range (a clipped axis, see
    /// [`super::util::clipped_range`]); the density is normalized by
    /// `count`, so its area is the share inside.
    pub beyond: u64,
}

#[derive(Clone, Debug, Default)]
struct Range1 {
    count: u64,
    range: Option<(f64, f64)>,
}

impl Range1 {
    fn push(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        self.count += 1;
        self.range = Some(match self.range {
            None => (x, x),
            Some((a, b)) => (a.min(x), b.max(x)),
        });
    }
    fn merge(&mut self, o: &Range1) {
        self.count += o.count;
        if let Some((a, b)) = o.range {
            self.range = Some(match self.range {
                None => (a, b),
                Some((x, y)) => (x.min(a), y.max(b)),
            });
        }
    }
    fn bins(&self) -> Option<(f64, f64, usize)> {
        self.bins_within(self.range?)
    }

    /// Bins over `(lo, hi)` (all of the range, or a clipped part of it).
    fn bins_within(&self, (lo, hi): (f64, f64)) -> Option<(f64, f64, usize)> {
        (self.count >= 2 && hi > lo).then(|| {
            (
                lo,
                hi,
                ((self.count as f64).sqrt().ceil() as usize).clamp(5, 50),
            )
        })
    }
}

/// One level's shots, reduced to what Figures 5 and 6 draw.
#[derive(Clone, Debug, Default)]
pub(crate) struct LevelShots {
    /// The first [`SCATTER_MAX`] shots by index.
    pub first: Vec<ShotRow>,
    /// Rows on disk.
    pub present: u64,
    /// Ok shots with a finite y_final.
    pub ok: u64,
    /// Mean and spread of the ok shots' y_final, m.
    pub y: Moments,
    /// Deviations q_i − q*_i of each component in `components` order, SI.
    pub deviations: Vec<Sample>,
    /// y_final − f(q*) of the ok shots, m.
    pub y_dev: Sample,
    /// The normal component u·n of every row (scaled coordinates, [-]).
    pub normal: Sample,
}

/// What both passes over a level's rows compare the rows with.
#[derive(Debug)]
struct Reference {
    components: Vec<Component>,
    q_star: TaskVector,
    y_star: f64,
}

impl Reference {
    /// q_c − q*_c of row `i`, SI.
    fn dev(&self, r: &Rows, i: usize, c: Component) -> f64 {
        r.q[c.index()][i] - self.q_star.0[c.index()]
    }
}

/// The y_final of row `i` if it is an ok shot with a finite outcome.
fn ok_y(r: &Rows, i: usize) -> Option<f64> {
    if r.is_ok(i) {
        r.y_final()[i].filter(|y| y.is_finite())
    } else {
        None
    }
}

/// The first pass: the scatter sample, the counts, the moments of y_final
/// and the ranges the histograms are binned over.
#[derive(Clone, Debug)]
struct Pass1 {
    at: Arc<Reference>,
    first: Vec<ShotRow>,
    present: u64,
    ok: u64,
    y: Moments,
    ranges: Vec<Range1>,
    y_range: Range1,
    normal_range: Range1,
}

impl Pass1 {
    fn new(at: Arc<Reference>) -> Pass1 {
        Pass1 {
            first: Vec::new(),
            present: 0,
            ok: 0,
            y: Moments::default(),
            ranges: vec![Range1::default(); at.components.len()],
            y_range: Range1::default(),
            normal_range: Range1::default(),
            at,
        }
    }
}

impl Accumulator for Pass1 {
    fn empty(&self) -> Pass1 {
        Pass1::new(self.at.clone())
    }

    fn update(&mut self, r: &Rows) {
        for i in 0..r.len() {
            self.present += 1;
            if self.first.len() < SCATTER_MAX {
                self.first.push(ShotRow {
                    shot: r.shot[i],
                    q: vector7(&r.q_at(i)),
                    y_final: r.y_final()[i],
                    status: r.status[i],
                });
            }
            for (j, c) in self.at.components.iter().enumerate() {
                self.ranges[j].push(self.at.dev(r, i, *c));
            }
            self.normal_range.push(r.normal[i]);
            if let Some(y) = ok_y(r, i) {
                self.ok += 1;
                self.y.push(y);
                self.y_range.push(y - self.at.y_star);
            }
        }
    }

    fn merge(&mut self, b: Pass1) {
        let room = SCATTER_MAX - self.first.len();
        self.first.extend(b.first.into_iter().take(room));
        self.present += b.present;
        self.ok += b.ok;
        self.y.merge(&b.y);
        for (x, y) in self.ranges.iter_mut().zip(&b.ranges) {
            x.merge(y);
        }
        self.y_range.merge(&b.y_range);
        self.normal_range.merge(&b.normal_range);
    }
}

/// The bins of the second pass: per component, y_final − f(q*), normal.
#[derive(Debug)]
struct Bins {
    components: Vec<Option<(f64, f64, usize)>>,
    y: Option<(f64, f64, usize)>,
    normal: Option<(f64, f64, usize)>,
}

/// The second pass: the histogram counts over the first pass's bins.
#[derive(Clone, Debug)]
struct Pass2 {
    at: Arc<Reference>,
    bins: Arc<Bins>,
    counts: Vec<Vec<u64>>,
    y_counts: Vec<u64>,
    y_beyond: u64,
    normal_counts: Vec<u64>,
}

impl Pass2 {
    fn new(at: Arc<Reference>, bins: Arc<Bins>) -> Pass2 {
        let zeros = |s: &Option<(f64, f64, usize)>| vec![0u64; s.map_or(0, |s| s.2)];
        Pass2 {
            at,
            counts: bins.components.iter().map(zeros).collect(),
            y_counts: zeros(&bins.y),
            y_beyond: 0,
            normal_counts: zeros(&bins.normal),
            bins,
        }
    }
}

impl Accumulator for Pass2 {
    fn empty(&self) -> Pass2 {
        Pass2::new(self.at.clone(), self.bins.clone())
    }

    fn update(&mut self, r: &Rows) {
        let (at, bins) = (&self.at, &self.bins);
        for i in 0..r.len() {
            for (j, c) in at.components.iter().enumerate() {
                if let Some(k) = bins.components[j].and_then(|s| bin(at.dev(r, i, *c), s)) {
                    self.counts[j][k] += 1;
                }
            }
            if let (Some(y), Some(s)) = (ok_y(r, i), bins.y) {
                match bin(y - at.y_star, s) {
                    Some(k) => self.y_counts[k] += 1,
                    None => self.y_beyond += u64::from((y - at.y_star).is_finite()),
                }
            }
            if let Some(k) = bins.normal.and_then(|s| bin(r.normal[i], s)) {
                self.normal_counts[k] += 1;
            }
        }
    }

    fn merge(&mut self, b: Pass2) {
        for (x, y) in self.counts.iter_mut().zip(&b.counts) {
            x.iter_mut().zip(y).for_each(|(p, q)| *p += q);
        }
        self.y_counts
            .iter_mut()
            .zip(&b.y_counts)
            .for_each(|(p, q)| *p += q);
        self.y_beyond += b.y_beyond;
        self.normal_counts
            .iter_mut()
            .zip(&b.normal_counts)
            .for_each(|(p, q)| *p += q);
    }
}

/// The bin of `x`; `None` if it is not finite or outside [lo, hi].
fn bin(x: f64, (lo, hi, bins): (f64, f64, usize)) -> Option<usize> {
    if !(x.is_finite() && (lo..=hi).contains(&x)) {
        return None;
    }
    let w = (hi - lo) / bins as f64;
    Some((((x - lo) / w).floor() as usize).min(bins - 1))
}

fn density_of(counts: &[u64], spec: (f64, f64, usize), n: u64) -> Density {
    let (lo, hi, bins) = spec;
    let w = (hi - lo) / bins as f64;
    Density {
        edges: (0..=bins).map(|k| lo + w * k as f64).collect(),
        density: counts.iter().map(|c| *c as f64 / (n as f64 * w)).collect(),
    }
}

/// Stream the parts of `level` twice and reduce them to [`LevelShots`]:
/// deviations of `components` from `q_star`, and y_final − `y_star`.
pub(crate) fn level_shots(
    ds: &Dataset,
    level: usize,
    components: &[Component],
    q_star: &TaskVector,
    y_star: f64,
) -> Result<LevelShots, ReportError> {
    let at = Arc::new(Reference {
        components: components.to_vec(),
        q_star: *q_star,
        y_star,
    });
    let p1 = reduce::<Rows, _>(ds, 0, level, Pass1::new(at.clone()))?;
    let specs: Vec<Option<(f64, f64, usize)>> = p1.ranges.iter().map(Range1::bins).collect();
    // y_final may jump far (the thesis model's pieces of f): clip its
    // axis to the bulk of the first shots when a few stretch it.
    let mut first_y: Vec<f64> = p1
        .first
        .iter()
        .filter_map(|r| r.ok_y().map(|y| y - y_star))
        .collect();
    let y_spec = match p1.y_range.range {
        Some(full) => p1
            .y_range
            .bins_within(clipped_range(&mut first_y, full).unwrap_or(full)),
        None => None,
    };
    let normal_spec = p1.normal_range.bins();
    let bins = Arc::new(Bins {
        components: specs.clone(),
        y: y_spec,
        normal: normal_spec,
    });
    let none = Pass2::new(at, bins);
    let p2 = if specs
        .iter()
        .chain([&y_spec, &normal_spec])
        .any(Option::is_some)
    {
        reduce::<Rows, _>(ds, 0, level, none)?
    } else {
        none
    };
    let sample = |r: &Range1, spec: Option<(f64, f64, usize)>, counts: &[u64]| Sample {
        count: r.count,
        range: r.range,
        hist: spec.map(|s| density_of(counts, s, r.count)),
        beyond: 0,
    };
    let nc = components.len();
    Ok(LevelShots {
        first: p1.first,
        present: p1.present,
        ok: p1.ok,
        y: p1.y,
        deviations: (0..nc)
            .map(|j| sample(&p1.ranges[j], specs[j], p2.counts.get(j).map_or(&[], |v| v)))
            .collect(),
        y_dev: Sample {
            beyond: p2.y_beyond,
            ..sample(&p1.y_range, y_spec, &p2.y_counts)
        },
        normal: sample(&p1.normal_range, normal_spec, &p2.normal_counts),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_histogram_integrates_to_one_with_the_sqrt_rule() {
        let v: Vec<f64> = (0..100).map(|i| (i as f64 * 0.37).sin()).collect();
        let (mut a, mut b) = (Range1::default(), Range1::default());
        v[..40].iter().for_each(|x| a.push(*x));
        v[40..].iter().for_each(|x| b.push(*x));
        a.push(f64::NAN);
        a.merge(&b);
        assert_eq!(a.count, 100);
        let spec = a.bins().unwrap();
        assert_eq!(spec.2, 10);
        let mut counts = vec![0u64; spec.2];
        for x in &v {
            counts[bin(*x, spec).unwrap()] += 1;
        }
        assert_eq!(counts.iter().sum::<u64>(), 100);
        let d = density_of(&counts, spec, a.count);
        let w = d.edges[1] - d.edges[0];
        let total: f64 = d.density.iter().map(|p| p * w).sum();
        assert!((total - 1.0).abs() < 1e-12);
        let mut same = Range1::default();
        same.push(1.0);
        same.push(1.0);
        assert!(same.bins().is_none());
    }
}
