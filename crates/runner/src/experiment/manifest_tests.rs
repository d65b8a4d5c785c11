//! The unit tests of [`super`]: defaults, the canonical form's fixed point
//! and hash, FNV-1a reference values, logspace levels.

use super::*;
use airgem_core::task::{Component, TaskVector};

const MINIMAL: &str =
    r#"{"name": "t", "noise": {"sigma": {"kO": 1e-4}}, "levels": [1], "shots": 10, "seed": 1}"#;

#[test]
fn minimal_manifest_gets_defaults() {
    let m = Manifest::parse(MINIMAL).unwrap();
    assert_eq!(m.model, ModelKind::Lagrange);
    assert_eq!(m.q_star, TaskVector::TABLE3.0.to_vec());
    assert_eq!(m.subset, vec![Component::KappaO.index()]);
    assert_eq!(m.chunk, 10);
    assert_eq!(m.target, vec![7.0]);
    assert_eq!(m.task, TaskKind::Line);
}

#[test]
fn canonical_form_is_a_fixed_point_and_hash_is_stable() {
    let m = Manifest::parse(MINIMAL).unwrap();
    let again = Manifest::parse(&m.canonical_text()).unwrap();
    assert_eq!(m, again);
    assert_eq!(m.hash(), again.hash());
    // Short and long names mean the same experiment.
    let long = MINIMAL.replace("kO", "kappa_o");
    assert_eq!(Manifest::parse(&long).unwrap().hash(), m.hash());
}

#[test]
fn fnv_reference_values() {
    assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
    assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
}

#[test]
fn logspace_expands() {
    let m = Manifest::parse(&MINIMAL.replace("[1]", r#"{"logspace": [-6, -1, 11]}"#)).unwrap();
    assert_eq!(m.levels.len(), 11);
    assert!((m.levels[0] - 1e-6).abs() < 1e-21 && (m.levels[10] - 0.1).abs() < 1e-16);
    assert!((m.levels[2] - 1e-5).abs() < 1e-19);
}
