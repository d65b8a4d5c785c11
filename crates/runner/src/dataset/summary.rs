//! Per-level summaries: counts, goal-error statistics, GEM/UCM variance
//! split, and the delta-method predictions they are compared with.
//!
//! In scaled coordinates u over the subset (k components), with deviations
//! from the level mean e = u - mean(u), e_par = e - (e.n) n:
//! V_UCM = sum |e_par|^2 / ((k-1)(N-1)), V_ORT = sum (e.n)^2 / (N-1),
//! V_TOT = sum |e|^2 / (k (N-1)), dV = (V_UCM - V_ORT) / V_TOT and
//! dVz = 1/2 ln((k + dV) / (k/(k-1) - dV)) (Fisher-type z of dV, whose range
//! is [-k, k/(k-1)]).

use crate::dataset::write::write_bytes_atomic;
use crate::dataset::{Dataset, DatasetError};
use crate::dataset::record::Record;
use crate::dataset::schema::Rows;
use crate::dataset::stats::{CoMoments, Moments};
use airgem_core::error::ShotError;
use airgem_core::gem::moments::{linear_variance, mean_shift, second_order_variance};
use airgem_core::gem::Geometry;
use airgem_core::task::{TaskVector, N_TASK};
use arrow_array::{ArrayRef, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::file::properties::WriterProperties;
use std::fmt::Write as _;
use std::sync::Arc;

/// The summary of one level.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelSummary {
    /// Level index.
    pub level: u32,
    /// Noise multiplier.
    pub noise: f64,
    /// Planned shots.
    pub shots: u64,
    /// Rows found on disk.
    pub present: u64,
    /// `ok` rows.
    pub ok: u64,
    /// Rows per failure class, in [`ShotError::STATUSES`] order.
    pub failures: [u64; 4],
    /// Mean goal error of ok shots, m.
    pub mean_goal_error: Option<f64>,
    /// Std of goal error of ok shots, m.
    pub std_goal_error: Option<f64>,
    /// Mean y_final of ok shots, m.
    pub mean_y_final: Option<f64>,
    /// Std of the normal component over all rows (scaled).
    pub std_normal: Option<f64>,
    /// Variance of each subset component of the tangent vector (scaled).
    pub tangent_var: Vec<Option<f64>>,
    /// Linear prediction of the goal-error std, sqrt(g' Sigma g), m.
    pub linear_std: f64,
    /// linear_std / std_goal_error.
    pub linear_ratio: Option<f64>,
    /// Second-order mean shift of the goal error, m.
    pub second_order_mean_shift: f64,
    /// Second-order prediction of the goal-error std, m.
    pub second_order_std: f64,
    /// UCM variance per DOF (scaled).
    pub v_ucm: Option<f64>,
    /// Orthogonal variance per DOF (scaled).
    pub v_ort: Option<f64>,
    /// (V_UCM - V_ORT) / V_TOT.
    pub dv: Option<f64>,
    /// Fisher-type z of dV.
    pub dvz: Option<f64>,
}

/// The one-pass, mergeable state of one level's summary: fed part by part,
/// merged in part order, finished into a [`LevelSummary`].
#[derive(Clone, Debug, PartialEq)]
pub struct LevelAccumulator {
    present: u64,
    ok: u64,
    failures: [u64; 4],
    goal: Moments,
    y_final: Moments,
    normal: Moments,
    tangent: Vec<Moments>,
    u: CoMoments,
}

impl LevelAccumulator {
    /// An empty accumulator for a GEM subset of `k` components.
    pub fn new(k: usize) -> LevelAccumulator {
        LevelAccumulator {
            present: 0,
            ok: 0,
            failures: [0; 4],
            goal: Moments::default(),
            y_final: Moments::default(),
            normal: Moments::default(),
            tangent: vec![Moments::default(); k],
            u: CoMoments::new(k),
        }
    }

    /// Add the rows of one part, in row order.
    pub fn push_rows(&mut self, geo: &Geometry, rows: &Rows) {
        for i in 0..rows.len() {
            self.present += 1;
            if rows.is_ok(i) {
                self.ok += 1;
                if let (Some(g), Some(y)) = (rows.goal_error[i], rows.y_final[i]) {
                    self.goal.push(g);
                    self.y_final.push(y);
                }
            } else if let Some(j) = ShotError::STATUSES
                .iter()
                .position(|s| *s == rows.status[i])
            {
                self.failures[j] += 1;
            }
            self.normal.push(rows.normal[i]);
            let u = geo.scaled_deviation(&TaskVector(rows.q_at(i)));
            // Per-DOF tangent variance uses the tangent vector of u itself.
            let un: f64 = u.iter().zip(&geo.normal).map(|(a, b)| a * b).sum();
            for (j, t) in self.tangent.iter_mut().enumerate() {
                t.push(u[j] - un * geo.normal[j]);
            }
            self.u.push(&u);
        }
    }

    /// Merge the accumulator of the following parts into this one.
    pub fn merge(&mut self, o: &LevelAccumulator) {
        self.present += o.present;
        self.ok += o.ok;
        for (a, b) in self.failures.iter_mut().zip(o.failures) {
            *a += b;
        }
        self.goal.merge(&o.goal);
        self.y_final.merge(&o.y_final);
        self.normal.merge(&o.normal);
        for (a, b) in self.tangent.iter_mut().zip(&o.tangent) {
            a.merge(b);
        }
        self.u.merge(&o.u);
    }

    /// The level's summary.
    pub fn finish(&self, rec: &Record, level: usize) -> LevelSummary {
        let noise = rec.levels()[level];
        let geo = &rec.geometry;
        let k = geo.subset.len();
        let n = self.u.count();
        let tangent_var = self.tangent.iter().map(Moments::variance).collect();
        let (mut v_ucm, mut v_ort, mut dv, mut dvz) = (None, None, None, None);
        let s_tot = self.u.trace();
        if n > 1 && k >= 2 && s_tot > 0.0 {
            let s_ort = self.u.quadratic_form(&geo.normal);
            let s_par = s_tot - s_ort;
            let (kf, nf) = (k as f64, n as f64);
            let vu = s_par / ((kf - 1.0) * (nf - 1.0));
            let vo = s_ort / (nf - 1.0);
            let vt = s_tot / (kf * (nf - 1.0));
            let d = (vu - vo) / vt;
            v_ucm = Some(vu);
            v_ort = Some(vo);
            dv = Some(d);
            let z = 0.5 * ((kf + d) / (kf / (kf - 1.0) - d)).ln();
            dvz = z.is_finite().then_some(z);
        }
        let scale2 = noise * noise;
        let cov0 = rec.covariance();
        let cov: [[f64; N_TASK]; N_TASK] =
            std::array::from_fn(|i| std::array::from_fn(|j| cov0[i][j] * scale2));
        let mu = rec.mean_offset().map(|m| m * noise);
        let hessian = rec.hessian();
        let linear_std = linear_variance(&geo.gradient, &cov).sqrt();
        let std_goal_error = self.goal.std();
        LevelSummary {
            level: level as u32,
            noise,
            shots: rec.manifest.shots,
            present: self.present,
            ok: self.ok,
            failures: self.failures,
            mean_goal_error: self.goal.mean(),
            std_goal_error,
            mean_y_final: self.y_final.mean(),
            std_normal: self.normal.std(),
            tangent_var,
            linear_std,
            linear_ratio: std_goal_error.filter(|s| *s > 0.0).map(|s| linear_std / s),
            second_order_mean_shift: mean_shift(&geo.gradient, &hessian, &cov, &mu),
            second_order_std: second_order_variance(&geo.gradient, &hessian, &cov)
                .max(0.0)
                .sqrt(),
            v_ucm,
            v_ort,
            dv,
            dvz,
        }
    }
}

/// The summary of every level, streamed over the verified parts on disk
/// (missing parts count as not present; a damaged or foreign part is an
/// error, never skipped).
pub fn summarize(ds: &Dataset) -> Result<Vec<LevelSummary>, DatasetError> {
    let rec = ds.record();
    let k = rec.geometry.subset.len();
    (0..rec.levels().len())
        .map(|level| {
            let acc = ds.fold_level(
                level,
                || LevelAccumulator::new(k),
                |a, rows| a.push_rows(&rec.geometry, rows),
                |a, b| a.merge(&b),
            )?;
            Ok(acc.finish(rec, level))
        })
        .collect()
}

/// Write `summary.parquet` and `summary.md` atomically.
pub fn write_summary(ds: &Dataset, levels: &[LevelSummary]) -> Result<(), DatasetError> {
    let rec = ds.record();
    let pq = ds.layout().summary_parquet();
    let bytes = encode_parquet(rec, levels).map_err(DatasetError::io(&pq))?;
    write_bytes_atomic(&pq, &bytes).map_err(DatasetError::io(&pq))?;
    let md = ds.layout().summary_md();
    write_bytes_atomic(&md, markdown(rec, levels).as_bytes()).map_err(DatasetError::io(&md))
}

/// The bytes of `summary.parquet` (one row per level).
pub fn encode_parquet(rec: &Record, levels: &[LevelSummary]) -> std::io::Result<Vec<u8>> {
    let f = |n: String, nullable: bool| Field::new(n, DataType::Float64, nullable);
    let u = |n: &str| Field::new(n, DataType::UInt64, false);
    let mut fields = vec![
        Field::new("level", DataType::UInt32, false),
        f("noise".into(), false),
        u("shots"),
        u("present"),
        u("ok"),
    ];
    fields.extend(ShotError::STATUSES.iter().map(|s| u(s)));
    fields.extend(
        [
            "mean_goal_error",
            "std_goal_error",
            "mean_y_final",
            "std_normal",
        ]
        .map(|n| f(n.into(), true)),
    );
    fields.extend(
        rec.geometry
            .subset
            .iter()
            .map(|c| f(format!("tangent_var_{}", c.name()), true)),
    );
    fields.push(f("linear_std".into(), false));
    fields.push(f("linear_ratio".into(), true));
    fields.push(f("second_order_mean_shift".into(), false));
    fields.push(f("second_order_std".into(), false));
    fields.extend(["v_ucm", "v_ort", "dv", "dvz"].map(|n| f(n.into(), true)));
    let schema = Arc::new(Schema::new(fields));
    let col = |g: &dyn Fn(&LevelSummary) -> f64| {
        Arc::new(Float64Array::from(levels.iter().map(g).collect::<Vec<_>>())) as ArrayRef
    };
    let ocol = |g: &dyn Fn(&LevelSummary) -> Option<f64>| {
        Arc::new(Float64Array::from(levels.iter().map(g).collect::<Vec<_>>())) as ArrayRef
    };
    let ucol = |g: &dyn Fn(&LevelSummary) -> u64| {
        Arc::new(UInt64Array::from(levels.iter().map(g).collect::<Vec<_>>())) as ArrayRef
    };
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt32Array::from(
            levels.iter().map(|l| l.level).collect::<Vec<_>>(),
        )),
        col(&|l| l.noise),
        ucol(&|l| l.shots),
        ucol(&|l| l.present),
        ucol(&|l| l.ok),
    ];
    for j in 0..4 {
        cols.push(ucol(&|l| l.failures[j]));
    }
    cols.push(ocol(&|l| l.mean_goal_error));
    cols.push(ocol(&|l| l.std_goal_error));
    cols.push(ocol(&|l| l.mean_y_final));
    cols.push(ocol(&|l| l.std_normal));
    for j in 0..rec.geometry.subset.len() {
        cols.push(ocol(&|l| l.tangent_var[j]));
    }
    cols.push(col(&|l| l.linear_std));
    cols.push(ocol(&|l| l.linear_ratio));
    cols.push(col(&|l| l.second_order_mean_shift));
    cols.push(col(&|l| l.second_order_std));
    cols.push(ocol(&|l| l.v_ucm));
    cols.push(ocol(&|l| l.v_ort));
    cols.push(ocol(&|l| l.dv));
    cols.push(ocol(&|l| l.dvz));
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(std::io::Error::other)?;
    let props = WriterProperties::builder()
        .set_created_by(rec.engine.clone())
        .build();
    let mut buf = Vec::new();
    let mut w =
        ArrowWriter::try_new(&mut buf, schema, Some(props)).map_err(std::io::Error::other)?;
    w.write(&batch).map_err(std::io::Error::other)?;
    w.close().map_err(std::io::Error::other)?;
    Ok(buf)
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.4e}")).unwrap_or_else(|| "—".into())
}

/// The human-readable `summary.md`.
pub fn markdown(rec: &Record, levels: &[LevelSummary]) -> String {
    let name = &rec.manifest.name;
    let model = rec.manifest.model.name();
    let mut s = String::new();
    let _ = writeln!(s, "# Summary: {name}\n");
    let _ = writeln!(
        s,
        "model `{model}`, f(q*) = {:.9} m, target {} m, sensitivity {:.6e} m, manifest {}, {}\n",
        rec.y_star(), rec.target(), rec.geometry.sensitivity, rec.hash, rec.engine
    );
    let _ = writeln!(s, "| level | noise | present/planned | ok | failed | mean goal error (m) | std goal error (m) | linear std (m) | ratio | 2nd-order shift (m) | std normal | dV | dVz |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for l in levels {
        let _ = writeln!(
            s,
            "| {} | {:.3e} | {}/{} | {} | {} | {} | {} | {:.4e} | {} | {:.4e} | {} | {} | {} |",
            l.level,
            l.noise,
            l.present,
            l.shots,
            l.ok,
            l.failures.iter().sum::<u64>(),
            opt(l.mean_goal_error),
            opt(l.std_goal_error),
            l.linear_std,
            l.linear_ratio
                .map(|r| format!("{r:.4}"))
                .unwrap_or_else(|| "—".into()),
            l.second_order_mean_shift,
            opt(l.std_normal),
            l.dv.map(|r| format!("{r:.4}"))
                .unwrap_or_else(|| "—".into()),
            l.dvz
                .map(|r| format!("{r:.4}"))
                .unwrap_or_else(|| "—".into()),
        );
    }
    let fails: Vec<String> = levels
        .iter()
        .filter(|l| l.failures.iter().any(|c| *c > 0))
        .map(|l| {
            let parts: Vec<String> = ShotError::STATUSES
                .iter()
                .zip(l.failures)
                .filter(|(_, c)| *c > 0)
                .map(|(s, c)| format!("{s} {c}"))
                .collect();
            format!("level {}: {}", l.level, parts.join(", "))
        })
        .collect();
    if !fails.is_empty() {
        let _ = writeln!(
            s,
            "\nFailed shots (recorded as rows with null outcomes): {}",
            fails.join("; ")
        );
    }
    let missing: u64 = levels
        .iter()
        .map(|l| l.shots.saturating_sub(l.present))
        .sum();
    if missing > 0 {
        let _ = writeln!(s, "\n**Incomplete**: {missing} planned shots are not on disk (an interrupted or sharded run); rerun or merge the shards, then `airgem summarize`.");
    }
    let _ = writeln!(s, "\nNormal/tangent/UCM columns use scaled coordinates over the subset {:?}; goal-error statistics use ok shots.", rec.geometry.subset.iter().map(|c| c.name()).collect::<Vec<_>>());
    s
}
