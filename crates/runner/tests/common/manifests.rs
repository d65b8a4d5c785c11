//! Manifests: written into a folder, the shipped ones, prepared.

use airgem_runner::experiment::{Experiment, Manifest};
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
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
