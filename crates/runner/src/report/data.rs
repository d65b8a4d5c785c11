//! Reading a results directory (`docs/output-format.md`): `manifest.json`,
//! the Hive-partitioned shot files and `summary.parquet`.
//!
//! Everything here is read in a fixed order (components in task order, shot
//! files by (level, part) number, rows by shot index) so that the same OUT
//! content always gives the same report, however it was sharded or resumed.

use super::error::ReportError;
use airgem_core::model::ModelKind;
use airgem_core::task::{Component, TaskVector, N_TASK};
use arrow::array::{Array, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow::datatypes::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use serde_json::Value;
use std::fs::File;
use std::path::{Path, PathBuf};

/// A 7 x 7 matrix over the task vector, indexed by [`Component::index`].
pub(crate) type Mat7 = [[f64; N_TASK]; N_TASK];

/// What the report needs from `manifest.json`.
#[derive(Clone, Debug)]
pub(crate) struct RunInfo {
    pub name: Option<String>,
    pub engine: Option<String>,
    pub manifest_hash: Option<String>,
    pub model: ModelKind,
    /// `manifest.seed` as JSON text.
    pub seed: Option<String>,
    /// `manifest.noise` as compact JSON text.
    pub noise: Option<String>,
    pub shots_per_level: Option<u64>,
    pub q_star: TaskVector,
    pub y_star: f64,
    pub target: Option<f64>,
    /// Integrator tolerances of the run (`manifest.rtol`, `manifest.atol`).
    pub tolerances: (Option<f64>, Option<f64>),
    pub gradient: [f64; N_TASK],
    pub hessian: Option<Mat7>,
    pub scales: Option<[f64; N_TASK]>,
    pub scaling: Option<String>,
    pub subset: Vec<Component>,
    /// Unit normal over the subset, in subset order.
    pub normal: Vec<(Component, f64)>,
    pub sensitivity: Option<f64>,
    pub levels: Vec<f64>,
    pub sigma: [f64; N_TASK],
    pub covariance: Option<Mat7>,
    pub mean_offset: Option<[f64; N_TASK]>,
}

/// One row of a shot file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ShotRow {
    pub shot: u64,
    pub q: [f64; N_TASK],
    pub y_final: Option<f64>,
    pub status: String,
}

impl ShotRow {
    /// An `ok` shot with a finite y_final.
    pub fn ok_y(&self) -> Option<f64> {
        if self.status == "ok" {
            self.y_final.filter(|y| y.is_finite())
        } else {
            None
        }
    }
}

/// One row of `summary.parquet`.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct SummaryRow {
    pub level: u64,
    pub noise: Option<f64>,
    pub shots: Option<u64>,
    pub present: Option<u64>,
    pub ok: Option<u64>,
    pub invalid_input: Option<u64>,
    pub no_strike: Option<u64>,
    pub diverged: Option<u64>,
    pub solver_failure: Option<u64>,
    pub mean_goal_error: Option<f64>,
    pub std_goal_error: Option<f64>,
    pub mean_y_final: Option<f64>,
    pub std_normal: Option<f64>,
    /// `tangent_var_<component>` columns, in file order: (component name, value).
    pub tangent_var: Vec<(String, Option<f64>)>,
    pub linear_std: Option<f64>,
    pub linear_ratio: Option<f64>,
    pub second_order_mean_shift: Option<f64>,
    pub second_order_std: Option<f64>,
    pub v_ucm: Option<f64>,
    pub v_ort: Option<f64>,
    pub dv: Option<f64>,
    pub dvz: Option<f64>,
}

fn field_err(field: &str, reason: impl Into<String>) -> ReportError {
    ReportError::ManifestField {
        field: field.to_string(),
        reason: reason.into(),
    }
}

fn get<'a>(v: &'a Value, path: &[&str]) -> Option<&'a Value> {
    let mut cur = v;
    for p in path {
        cur = cur.get(p)?;
    }
    if cur.is_null() {
        None
    } else {
        Some(cur)
    }
}

fn req_f64(v: &Value, path: &[&str]) -> Result<f64, ReportError> {
    let name = path.join(".");
    let x = get(v, path).ok_or_else(|| field_err(&name, "is missing"))?;
    x.as_f64()
        .ok_or_else(|| field_err(&name, format!("must be a number, found {x}")))
}

fn opt_f64(v: &Value, path: &[&str]) -> Result<Option<f64>, ReportError> {
    match get(v, path) {
        None => Ok(None),
        Some(_) => req_f64(v, path).map(Some),
    }
}

fn opt_string(v: &Value, path: &[&str]) -> Option<String> {
    get(v, path).map(|x| match x {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    })
}

/// A per-component object `{kappa_o: .., ...}`; missing components are an
/// error when `required`, else `default`.
fn comp_vec(
    v: &Value,
    path: &[&str],
    required: bool,
    default: f64,
) -> Result<Option<[f64; N_TASK]>, ReportError> {
    let name = path.join(".");
    let Some(obj) = get(v, path) else {
        return if required {
            Err(field_err(&name, "is missing"))
        } else {
            Ok(None)
        };
    };
    if !obj.is_object() {
        return Err(field_err(
            &name,
            "must be an object keyed by component name",
        ));
    }
    let mut out = [default; N_TASK];
    for c in Component::ALL {
        match obj.get(c.name()).filter(|x| !x.is_null()) {
            Some(x) => {
                out[c.index()] = x
                    .as_f64()
                    .ok_or_else(|| field_err(&format!("{name}.{}", c.name()), "must be a number"))?
            }
            None if required => {
                return Err(field_err(&format!("{name}.{}", c.name()), "is missing"))
            }
            None => {}
        }
    }
    Ok(Some(out))
}

fn comp_mat(v: &Value, path: &[&str]) -> Result<Option<Mat7>, ReportError> {
    let name = path.join(".");
    let Some(obj) = get(v, path) else {
        return Ok(None);
    };
    if !obj.is_object() {
        return Err(field_err(&name, "must be an object of objects"));
    }
    let mut m = [[0.0; N_TASK]; N_TASK];
    for r in Component::ALL {
        let Some(row) = obj.get(r.name()) else {
            continue;
        };
        for c in Component::ALL {
            if let Some(x) = row.get(c.name()).filter(|x| !x.is_null()) {
                m[r.index()][c.index()] = x.as_f64().ok_or_else(|| {
                    field_err(
                        &format!("{name}.{}.{}", r.name(), c.name()),
                        "must be a number",
                    )
                })?;
            }
        }
    }
    Ok(Some(m))
}

/// Read and check `OUT/manifest.json`.
pub(crate) fn read_manifest(out: &Path) -> Result<RunInfo, ReportError> {
    let path = out.join("manifest.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(ReportError::MissingManifest { path })
        }
        Err(source) => return Err(ReportError::Read { path, source }),
    };
    let v: Value =
        serde_json::from_str(&text).map_err(|source| ReportError::ManifestJson { path, source })?;
    if get(&v, &["manifest"]).is_none() {
        return Err(field_err("manifest", "is missing"));
    }
    if get(&v, &["derived"]).is_none() {
        return Err(field_err("derived", "is missing"));
    }
    let model_v =
        get(&v, &["manifest", "model"]).ok_or_else(|| field_err("manifest.model", "is missing"))?;
    let model_s = model_v
        .as_str()
        .ok_or_else(|| field_err("manifest.model", "must be a string"))?;
    let model: ModelKind = model_s
        .parse()
        .map_err(|e: String| field_err("manifest.model", e))?;

    let q_star = TaskVector(comp_vec(&v, &["derived", "q_star"], true, 0.0)?.unwrap_or_default());
    let gradient = comp_vec(&v, &["derived", "gradient"], true, 0.0)?.unwrap_or_default();
    let sigma = comp_vec(&v, &["derived", "sigma"], false, 0.0)?.unwrap_or([0.0; N_TASK]);
    let y_star = req_f64(&v, &["derived", "y_star"])?;
    let levels_v =
        get(&v, &["derived", "levels"]).ok_or_else(|| field_err("derived.levels", "is missing"))?;
    let levels: Vec<f64> = levels_v
        .as_array()
        .ok_or_else(|| field_err("derived.levels", "must be an array of numbers"))?
        .iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .ok_or_else(|| field_err(&format!("derived.levels[{i}]"), "must be a number"))
        })
        .collect::<Result<_, _>>()?;

    let mut subset = Vec::new();
    if let Some(s) = get(&v, &["derived", "subset"]) {
        let arr = s
            .as_array()
            .ok_or_else(|| field_err("derived.subset", "must be an array of component names"))?;
        for x in arr {
            let name = x.as_str().ok_or_else(|| {
                field_err("derived.subset", "must be an array of component names")
            })?;
            let c: Component = name
                .parse()
                .map_err(|e: airgem_core::task::UnknownComponent| {
                    field_err("derived.subset", e.to_string())
                })?;
            subset.push(c);
        }
    }
    let normal = match comp_vec(&v, &["derived", "normal"], false, f64::NAN)? {
        Some(n) => subset
            .iter()
            .map(|c| (*c, n[c.index()]))
            .filter(|(_, x)| !x.is_nan())
            .collect(),
        None => Vec::new(),
    };
    let shots_per_level = match get(&v, &["derived", "shots_per_level"]) {
        Some(x) => Some(x.as_u64().ok_or_else(|| {
            field_err("derived.shots_per_level", "must be a non-negative integer")
        })?),
        None => None,
    };

    Ok(RunInfo {
        name: opt_string(&v, &["manifest", "name"]),
        engine: opt_string(&v, &["engine"]),
        manifest_hash: opt_string(&v, &["manifest_hash"]),
        model,
        seed: get(&v, &["manifest", "seed"]).map(|x| x.to_string()),
        noise: get(&v, &["manifest", "noise"]).map(|x| x.to_string()),
        shots_per_level,
        q_star,
        y_star,
        target: opt_f64(&v, &["manifest", "target"])?,
        tolerances: (
            opt_f64(&v, &["manifest", "rtol"])?,
            opt_f64(&v, &["manifest", "atol"])?,
        ),
        gradient,
        hessian: comp_mat(&v, &["derived", "hessian"])?,
        scales: comp_vec(&v, &["derived", "scales"], false, 0.0)?,
        scaling: opt_string(&v, &["derived", "scaling"]),
        subset,
        normal,
        sensitivity: opt_f64(&v, &["derived", "sensitivity"])?,
        levels,
        sigma,
        covariance: comp_mat(&v, &["derived", "covariance"])?,
        mean_offset: comp_vec(&v, &["derived", "mean_offset"], false, 0.0)?,
    })
}

fn read_dir_sorted(dir: &Path) -> Result<Vec<(String, PathBuf)>, ReportError> {
    let rd = std::fs::read_dir(dir).map_err(|source| ReportError::Read {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut out = Vec::new();
    for e in rd {
        let e = e.map_err(|source| ReportError::Read {
            path: dir.to_path_buf(),
            source,
        })?;
        if let Some(name) = e.file_name().to_str() {
            out.push((name.to_string(), e.path()));
        }
    }
    out.sort();
    Ok(out)
}

/// The shot files of one level, `shots/level=<i>/part-<k>.parquet`, sorted by
/// k. In-progress `.part-<k>.parquet.tmp` files and anything else are ignored.
pub(crate) fn part_files(out: &Path, level: usize) -> Result<Vec<PathBuf>, ReportError> {
    let dir = out.join("shots").join(format!("level={level}"));
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let mut parts: Vec<(u64, PathBuf)> = read_dir_sorted(&dir)?
        .into_iter()
        .filter_map(|(name, p)| {
            let k = name.strip_prefix("part-")?.strip_suffix(".parquet")?;
            if k.is_empty() || !k.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            Some((k.parse().ok()?, p))
        })
        .collect();
    parts.sort();
    Ok(parts.into_iter().map(|(_, p)| p).collect())
}

fn parquet_err(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn read_batches(path: &Path) -> Result<Vec<RecordBatch>, ReportError> {
    let file = File::open(path).map_err(|source| ReportError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| parquet_err(path, e))?
        .build()
        .map_err(|e| parquet_err(path, e))?;
    reader
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| parquet_err(path, e))
}

fn column<'a>(
    batch: &'a RecordBatch,
    name: &str,
    path: &Path,
) -> Result<&'a arrow::array::ArrayRef, ReportError> {
    batch
        .column_by_name(name)
        .ok_or_else(|| ReportError::Column {
            path: path.to_path_buf(),
            column: name.to_string(),
            reason: "is missing".to_string(),
        })
}

fn cast_err(path: &Path, name: &str, e: impl std::fmt::Display) -> ReportError {
    ReportError::Column {
        path: path.to_path_buf(),
        column: name.to_string(),
        reason: format!("has the wrong type: {e}"),
    }
}

fn f64_col(batch: &RecordBatch, name: &str, path: &Path) -> Result<Vec<Option<f64>>, ReportError> {
    let col = column(batch, name, path)?;
    if !col.data_type().is_numeric() && col.data_type() != &DataType::Null {
        return Err(cast_err(
            path,
            name,
            format!("{} is not numeric", col.data_type()),
        ));
    }
    let c = arrow::compute::cast(col, &DataType::Float64).map_err(|e| cast_err(path, name, e))?;
    let a = c
        .as_any()
        .downcast_ref::<Float64Array>()
        .ok_or_else(|| cast_err(path, name, "not castable to f64"))?;
    Ok(a.iter().collect())
}

fn u64_col(batch: &RecordBatch, name: &str, path: &Path) -> Result<Vec<Option<u64>>, ReportError> {
    let col = column(batch, name, path)?;
    if !col.data_type().is_integer() && col.data_type() != &DataType::Null {
        return Err(cast_err(
            path,
            name,
            format!("{} is not an integer type", col.data_type()),
        ));
    }
    let c = arrow::compute::cast(col, &DataType::UInt64).map_err(|e| cast_err(path, name, e))?;
    let a = c
        .as_any()
        .downcast_ref::<UInt64Array>()
        .ok_or_else(|| cast_err(path, name, "not castable to u64"))?;
    Ok(a.iter().collect())
}

fn str_col(
    batch: &RecordBatch,
    name: &str,
    path: &Path,
) -> Result<Vec<Option<String>>, ReportError> {
    let col = column(batch, name, path)?;
    let c = arrow::compute::cast(col, &DataType::Utf8).map_err(|e| cast_err(path, name, e))?;
    let a = c
        .as_any()
        .downcast_ref::<StringArray>()
        .ok_or_else(|| cast_err(path, name, "not castable to utf8"))?;
    Ok(a.iter().map(|s| s.map(str::to_string)).collect())
}

/// All shots of one level, in shot order (stable for equal indices, which
/// keep (part, row) order).
pub(crate) fn read_level_shots(out: &Path, level: usize) -> Result<Vec<ShotRow>, ReportError> {
    let mut rows = Vec::new();
    for path in part_files(out, level)? {
        for batch in read_batches(&path)? {
            let shot = u64_col(&batch, "shot", &path)?;
            let mut q: Vec<Vec<Option<f64>>> = Vec::with_capacity(N_TASK);
            for c in Component::ALL {
                q.push(f64_col(&batch, c.name(), &path)?);
            }
            let y_final = f64_col(&batch, "y_final", &path)?;
            let status = str_col(&batch, "status", &path)?;
            for i in 0..batch.num_rows() {
                let mut qi = [f64::NAN; N_TASK];
                for (k, col) in q.iter().enumerate() {
                    qi[k] = col[i].unwrap_or(f64::NAN);
                }
                rows.push(ShotRow {
                    shot: shot[i].unwrap_or(u64::MAX),
                    q: qi,
                    y_final: y_final[i],
                    status: status[i].clone().unwrap_or_default(),
                });
            }
        }
    }
    rows.sort_by_key(|r| r.shot);
    Ok(rows)
}

/// `OUT/summary.parquet`, rows sorted by level; `None` if the file is absent.
pub(crate) fn read_summary(out: &Path) -> Result<Option<Vec<SummaryRow>>, ReportError> {
    let path = out.join("summary.parquet");
    if !path.exists() {
        return Ok(None);
    }
    let mut rows = Vec::new();
    for batch in read_batches(&path)? {
        let opt_f = |name: &str| -> Result<Vec<Option<f64>>, ReportError> {
            if batch.column_by_name(name).is_some() {
                f64_col(&batch, name, &path)
            } else {
                Ok(vec![None; batch.num_rows()])
            }
        };
        let opt_u = |name: &str| -> Result<Vec<Option<u64>>, ReportError> {
            if batch.column_by_name(name).is_some() {
                u64_col(&batch, name, &path)
            } else {
                Ok(vec![None; batch.num_rows()])
            }
        };
        let level = u64_col(&batch, "level", &path)?;
        let noise = opt_f("noise")?;
        let shots = opt_u("shots")?;
        let present = opt_u("present")?;
        let ok = opt_u("ok")?;
        let invalid_input = opt_u("invalid_input")?;
        let no_strike = opt_u("no_strike")?;
        let diverged = opt_u("diverged")?;
        let solver_failure = opt_u("solver_failure")?;
        let mean_goal_error = opt_f("mean_goal_error")?;
        let std_goal_error = opt_f("std_goal_error")?;
        let mean_y_final = opt_f("mean_y_final")?;
        let std_normal = opt_f("std_normal")?;
        let linear_std = opt_f("linear_std")?;
        let linear_ratio = opt_f("linear_ratio")?;
        let so_shift = opt_f("second_order_mean_shift")?;
        let so_std = opt_f("second_order_std")?;
        let v_ucm = opt_f("v_ucm")?;
        let v_ort = opt_f("v_ort")?;
        let dv = opt_f("dv")?;
        let dvz = opt_f("dvz")?;
        let mut tangent = Vec::new();
        for f in batch.schema().fields() {
            if let Some(c) = f.name().strip_prefix("tangent_var_") {
                tangent.push((c.to_string(), f64_col(&batch, f.name(), &path)?));
            }
        }
        for i in 0..batch.num_rows() {
            rows.push(SummaryRow {
                level: level[i].unwrap_or(u64::MAX),
                noise: noise[i],
                shots: shots[i],
                present: present[i],
                ok: ok[i],
                invalid_input: invalid_input[i],
                no_strike: no_strike[i],
                diverged: diverged[i],
                solver_failure: solver_failure[i],
                mean_goal_error: mean_goal_error[i],
                std_goal_error: std_goal_error[i],
                mean_y_final: mean_y_final[i],
                std_normal: std_normal[i],
                tangent_var: tangent.iter().map(|(n, v)| (n.clone(), v[i])).collect(),
                linear_std: linear_std[i],
                linear_ratio: linear_ratio[i],
                second_order_mean_shift: so_shift[i],
                second_order_std: so_std[i],
                v_ucm: v_ucm[i],
                v_ort: v_ort[i],
                dv: dv[i],
                dvz: dvz[i],
            });
        }
    }
    rows.sort_by_key(|r| r.level);
    Ok(Some(rows))
}
