//! Per-level summaries: counts, goal-error statistics, GEM/UCM variance
//! split, and the delta-method predictions they are compared with.
//!
//! In scaled coordinates u over the subset (k components), with deviations
//! from the level mean e = u - mean(u), e_par = e - (e.n) n:
//! V_UCM = sum |e_par|^2 / ((k-1)(N-1)), V_ORT = sum (e.n)^2 / (N-1),
//! V_TOT = sum |e|^2 / (k (N-1)), dV = (V_UCM - V_ORT) / V_TOT and
//! dVz = 1/2 ln((k + dV) / (k/(k-1) - dV)) (Fisher-type z of dV, whose range
//! is [-k, k/(k-1)]).

use crate::record::Record;
use crate::shots::Rows;
use airgem_core::error::ShotError;
use airgem_core::gem::moments::{linear_variance, mean_shift, second_order_variance};
use airgem_core::task::{TaskVector, N_TASK};
use arrow::array::{ArrayRef, Float64Array, UInt32Array, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::ArrowWriter;
use parquet::file::properties::WriterProperties;
use std::fmt::Write as _;
use std::path::Path;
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

fn mean_std(v: &[f64]) -> (Option<f64>, Option<f64>) {
    let n = v.len();
    if n == 0 {
        return (None, None);
    }
    let m = v.iter().sum::<f64>() / n as f64;
    let s = if n > 1 {
        Some((v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64).sqrt())
    } else {
        None
    };
    (Some(m), s)
}

/// Summarize the rows of one level (any order: they are sorted by shot).
pub fn summarize_level(rec: &Record, level: usize, rows: &Rows) -> LevelSummary {
    let noise = rec.levels[level];
    let geo = &rec.geometry;
    let k = geo.subset.len();
    // Sort by shot so that sums are taken in one order whatever the file split.
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by_key(|&i| rows.shot[i]);
    let mut ok = 0u64;
    let mut failures = [0u64; 4];
    let mut goal = Vec::new();
    let mut yf = Vec::new();
    let mut normals = Vec::with_capacity(order.len());
    let mut us: Vec<Vec<f64>> = Vec::with_capacity(order.len());
    for &i in &order {
        if rows.status[i] == "ok" {
            ok += 1;
            if let (Some(g), Some(y)) = (rows.goal_error[i], rows.y_final[i]) {
                goal.push(g);
                yf.push(y);
            }
        } else if let Some(j) = ShotError::STATUSES
            .iter()
            .position(|s| *s == rows.status[i])
        {
            failures[j] += 1;
        }
        normals.push(rows.normal[i]);
        let q = TaskVector(std::array::from_fn(|c| rows.q[c][i]));
        us.push(geo.scaled_deviation(&q));
    }
    let (mean_goal_error, std_goal_error) = mean_std(&goal);
    let (mean_y_final, _) = mean_std(&yf);
    let (_, std_normal) = mean_std(&normals);
    let n = us.len();
    let mut tangent_var = vec![None; k];
    let (mut v_ucm, mut v_ort, mut dv, mut dvz) = (None, None, None, None);
    if n > 1 {
        let mean_u: Vec<f64> = (0..k)
            .map(|j| us.iter().map(|u| u[j]).sum::<f64>() / n as f64)
            .collect();
        let (mut s_par, mut s_ort, mut s_tot) = (0.0, 0.0, 0.0);
        let mut tan_sum = vec![0.0; k];
        let mut tan_sq = vec![0.0; k];
        for u in &us {
            // Per-DOF tangent variance uses the tangent vector of u itself.
            let un: f64 = u.iter().zip(&geo.normal).map(|(a, b)| a * b).sum();
            for j in 0..k {
                let t = u[j] - un * geo.normal[j];
                tan_sum[j] += t;
                tan_sq[j] += t * t;
            }
            let e: Vec<f64> = u.iter().zip(&mean_u).map(|(a, m)| a - m).collect();
            let en: f64 = e.iter().zip(&geo.normal).map(|(a, b)| a * b).sum();
            let ee: f64 = e.iter().map(|a| a * a).sum();
            s_ort += en * en;
            s_par += ee - en * en;
            s_tot += ee;
        }
        let nf = n as f64;
        for j in 0..k {
            let m = tan_sum[j] / nf;
            tangent_var[j] = Some(((tan_sq[j] - nf * m * m) / (nf - 1.0)).max(0.0));
        }
        if k >= 2 && s_tot > 0.0 {
            let kf = k as f64;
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
    }
    let scale2 = noise * noise;
    let cov: [[f64; N_TASK]; N_TASK] =
        std::array::from_fn(|i| std::array::from_fn(|j| rec.covariance[i][j] * scale2));
    let mu = rec.mean_offset.map(|m| m * noise);
    let linear_std = linear_variance(&geo.gradient, &cov).sqrt();
    LevelSummary {
        level: level as u32,
        noise,
        shots: rec.shots_per_level,
        present: n as u64,
        ok,
        failures,
        mean_goal_error,
        std_goal_error,
        mean_y_final,
        std_normal,
        tangent_var,
        linear_std,
        linear_ratio: std_goal_error.filter(|s| *s > 0.0).map(|s| linear_std / s),
        second_order_mean_shift: mean_shift(&geo.gradient, &rec.hessian, &cov, &mu),
        second_order_std: second_order_variance(&geo.gradient, &rec.hessian, &cov)
            .max(0.0)
            .sqrt(),
        v_ucm,
        v_ort,
        dv,
        dvz,
    }
}

/// Write `summary.parquet` (one row per level).
pub fn write_parquet(path: &Path, rec: &Record, levels: &[LevelSummary]) -> std::io::Result<()> {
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
    let tmp = crate::output::temp_path(path);
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let props = WriterProperties::builder()
            .set_created_by(crate::experiment::ENGINE.to_string())
            .build();
        let mut w =
            ArrowWriter::try_new(file, schema, Some(props)).map_err(std::io::Error::other)?;
        w.write(&batch).map_err(std::io::Error::other)?;
        let file = w.into_inner().map_err(std::io::Error::other)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.4e}")).unwrap_or_else(|| "—".into())
}

/// The human-readable `summary.md`.
pub fn markdown(rec: &Record, levels: &[LevelSummary]) -> String {
    let name = rec
        .json
        .pointer("/manifest/name")
        .and_then(|v| v.as_str())
        .unwrap_or("?");
    let model = rec
        .json
        .pointer("/manifest/model")
        .and_then(|v| v.as_str())
        .unwrap_or("?");
    let mut s = String::new();
    let _ = writeln!(s, "# Summary: {name}\n");
    let _ = writeln!(
        s,
        "model `{model}`, f(q*) = {:.9} m, target {} m, sensitivity {:.6e} m, manifest {}, {}\n",
        rec.y_star, rec.target, rec.geometry.sensitivity, rec.hash, rec.engine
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
