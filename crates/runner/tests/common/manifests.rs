//! Manifests: written into a folder, the shipped ones, prepared.

use airgem_runner::experiment::{Experiment, Manifest};
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The path of `tests/fixtures/<rel>` (the runner's test data: folders
/// written by earlier engines and their manifests).
pub fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(rel)
}

/// The shipped manifests' folder, `experiments/`.
pub fn experiments_dir() -> PathBuf {
    repo().join("experiments")
}

/// The path of the shipped manifest `experiments/<name>`.
pub fn shipped_manifest(name: &str) -> PathBuf {
    experiments_dir().join(name)
}

/// The shipped manifest `experiments/<name>`, parsed as JSON.
pub fn shipped_json(name: &str) -> Value {
    let text = fs::read_to_string(experiments_dir().join(name)).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Write `m` pretty-printed to `dir/file` (creating `dir`); its path.
pub fn write_manifest(dir: &Path, file: &str, m: &Value) -> PathBuf {
    write_text(dir, file, &serde_json::to_string_pretty(m).unwrap())
}

/// Write `m` on one line to `dir/file` (creating `dir`); its path. (Tests
/// of messages that name line 1 need the one-line form.)
pub fn write_manifest_one_line(dir: &Path, file: &str, m: &Value) -> PathBuf {
    write_text(dir, file, &m.to_string())
}

fn write_text(dir: &Path, file: &str, text: &str) -> PathBuf {
    fs::create_dir_all(dir).unwrap();
    let p = dir.join(file);
    fs::write(&p, text).unwrap();
    p
}

/// `m` parsed and prepared by the library.
pub fn prepare(m: &Value) -> Experiment {
    prepare_text(&m.to_string())
}

/// The manifest text `text` parsed and prepared by the library.
pub fn prepare_text(text: &str) -> Experiment {
    Experiment::prepare(Manifest::parse(text).unwrap()).unwrap()
}

/// The hash the binary will compute for this manifest.
pub fn hash_of(m: &Value) -> String {
    Manifest::parse(&m.to_string()).unwrap().hash()
}

/// A valid minimal manifest: one level of 10 shots, noise on kappa_o.
pub fn minimal_manifest() -> Value {
    serde_json::json!({
        "name": "t",
        "noise": {"sigma": {"kappa_o": 1e-4}},
        "levels": [1.0],
        "shots": 10,
        "seed": 1
    })
}

/// `m` with the JSON-pointer `ptr` set to `v` (objects created as needed).
pub fn set_field(mut m: Value, ptr: &str, v: Value) -> Value {
    let mut cur = &mut m;
    let keys: Vec<&str> = ptr.trim_start_matches('/').split('/').collect();
    for k in &keys[..keys.len() - 1] {
        cur = cur
            .as_object_mut()
            .unwrap()
            .entry(k.to_string())
            .or_insert_with(|| serde_json::json!({}));
    }
    cur[keys[keys.len() - 1]] = v;
    m
}

/// [`minimal_manifest`] with `ptr` set to `v`.
pub fn with_field(ptr: &str, v: Value) -> Value {
    set_field(minimal_manifest(), ptr, v)
}

/// `m` without the field at `ptr`.
pub fn without_field(mut m: Value, ptr: &str) -> Value {
    let (parent, key) = ptr.rsplit_once('/').unwrap();
    let parent = if parent.is_empty() {
        &mut m
    } else {
        m.pointer_mut(parent).unwrap()
    };
    parent.as_object_mut().unwrap().remove(key);
    m
}

/// [`minimal_manifest`] with noise on y_p0, kappa_a and c_a (sigma keys in
/// that non-task order) and the given correlation.
pub fn correlated_manifest(corr: Value) -> Value {
    with_field(
        "/noise",
        serde_json::json!({"sigma": {"y_p0": 1e-4, "kappa_a": 1e-4, "c_a": 1e-4}, "correlation": corr}),
    )
}

/// 2 levels x 1200 shots in chunks of 150: 16 parts.
pub fn sixteen_parts(name: &str, seed: u64) -> Value {
    serde_json::json!({
        "name": name,
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0, 3.0],
        "shots": 1200,
        "seed": seed,
        "chunk": 150
    })
}

/// The plane task's version of a line manifest `v`: the same name with
/// `-plane`, design, levels, shots, seed and chunk, the target (1.5, 5.0) m
/// solved by varying kappa_a and theta_o0, and noise on kappa_o, kappa_a,
/// x_p0 and y_p0 (the line noise's σ = 1e-3, relative as `v`'s is).
pub fn as_plane(mut v: Value) -> Value {
    let name = format!("{}-plane", v["name"].as_str().unwrap_or("test"));
    v["name"] = Value::from(name);
    v["goal"] = serde_json::json!("plane");
    v["target"] = serde_json::json!([1.5, 5.0]);
    v["solve"] = serde_json::json!({"vary": ["kappa_a", "theta_o0"]});
    v["noise"]["sigma"] =
        serde_json::json!({"kappa_o": 1e-3, "kappa_a": 1e-3, "x_p0": 1e-3, "y_p0": 1e-3});
    v
}
