//! Manifest acceptance tests: every rejection rule through the binary (exit
//! code 2, the field's path in the one-line message, no output folder), and
//! the accepted side (shipped manifests, short component names, canonical
//! form as a fixed point).

use airgem_runner::experiment::Experiment;
use airgem_runner::experiment::Manifest;
use serde_json::{json, Value};
use std::fs;
use std::process::{Command, Stdio};
use tempfile::TempDir;

use crate::common::{
    bin, correlated_manifest, experiments_dir, minimal_manifest, with_field, without_field,
};

/// [`with_field`] as manifest text.
fn with(ptr: &str, v: Value) -> String {
    with_field(ptr, v).to_string()
}

/// [`minimal_manifest`] without the field at `ptr`, as text.
fn without(ptr: &str) -> String {
    without_field(minimal_manifest(), ptr).to_string()
}

/// Run `airgem run` on `text` into a fresh `--out`; return (code, stderr,
/// whether the output folder exists afterwards).
fn run_text(text: &str) -> (Option<i32>, String, bool) {
    let tmp = TempDir::new().unwrap();
    let m = tmp.path().join("manifest.json");
    fs::write(&m, text).unwrap();
    let out = tmp.path().join("out");
    let o = Command::new(bin())
        .arg("run")
        .arg(&m)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out.exists(),
    )
}

/// The manifest is refused with exit code 2, a one-line message containing
/// `needle` (normally `'field.path'`), and no output folder.
fn assert_rejected(text: &str, needle: &str) -> String {
    let (code, err, exists) = run_text(text);
    assert_eq!(code, Some(2), "manifest {text}\nstderr: {err}");
    assert!(
        err.contains(needle),
        "manifest {text}\nmessage does not contain {needle:?}: {err}"
    );
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!exists, "manifest {text}: the output folder was created");
    err
}

/// Rejected with the field path `path` quoted in the message, and the
/// library agrees on the path (at parse time or at preparation time).
fn assert_rejected_at(text: &str, path: &str) {
    assert_rejected(text, &format!("manifest field '{path}'"));
    match Manifest::parse(text) {
        Err(e) => assert_eq!(e.path, path, "{e}"),
        Ok(m) => {
            let e = Experiment::prepare(m).expect_err("prepare accepted it");
            assert_eq!(e.path, path, "{e}");
        }
    }
}

macro_rules! rejected {
    ($($name:ident: $text:expr => $path:expr;)*) => {
        $(
            #[test]
            fn $name() {
                let text: String = $text.into();
                assert_rejected_at(&text, $path);
            }
        )*
    };
}

fn long_name() -> String {
    "n".repeat(101)
}

rejected! {
    // Structure and types.
    unknown_top_level_field: with("/bogus", json!(1)) => "bogus";
    unknown_nested_field_noise_sigmas:
        json!({"name": "t", "noise": {"sigmas": {"kappa_o": 1e-4}}, "levels": [1], "shots": 10, "seed": 1}).to_string()
        => "noise.sigmas";
    unknown_component_in_sigma: with("/noise/sigma/kappa_x", json!(1e-4)) => "noise.sigma.kappa_x";
    unknown_component_in_q_star: with("/q_star/elbow", json!(1.0)) => "q_star.elbow";
    unknown_component_in_subset: with("/subset", json!(["shoulder"])) => "subset[0]";
    unknown_component_in_subset_second: with("/subset", json!(["kO", "zz"])) => "subset[1]";
    unknown_component_in_solve_vary: with("/solve", json!({"vary": "elbow"})) => "solve.vary";
    unknown_field_in_solve: with("/solve", json!({"vary": "kA", "tgt": 7})) => "solve.tgt";
    unknown_field_in_logspace: with("/levels", json!({"logspace": [-1, 0, 2], "base": 10})) => "levels";
    shots_as_string: with("/shots", json!("10")) => "shots";
    shots_fractional: with("/shots", json!(2.5)) => "shots";
    levels_as_string: with("/levels", json!("x")) => "levels";
    levels_list_of_strings: with("/levels", json!(["1"])) => "levels";
    seed_negative: with("/seed", json!(-1)) => "seed";
    relative_not_bool: with("/noise/relative", json!("yes")) => "noise.relative";
    description_not_string: with("/description", json!(3)) => "description";
    duplicate_key: r#"{"name":"t","noise":{"sigma":{"kappa_o":1e-4}},"levels":[1],"shots":10,"seed":1,"seed":2}"# => "(root)";
    same_component_twice_short_and_long: with("/noise/sigma/kO", json!(2e-4)) => "noise.sigma";
    missing_name: without("/name") => "(root)";
    missing_seed: without("/seed") => "(root)";
    missing_sigma: without("/noise/sigma") => "noise";
    // Numbers.
    shots_negative: with("/shots", json!(-5)) => "shots";
    shots_zero: with("/shots", json!(0)) => "shots";
    shots_over_10_to_12: with("/shots", json!(1_000_000_000_001u64)) => "shots";
    shots_huge_1e999: with("/shots", json!(0)).replace("\"shots\":0", "\"shots\":1e999") => "shots";
    sigma_huge_1e999: with("/noise/sigma/kappa_o", json!(0)).replace("\"kappa_o\":0", "\"kappa_o\":1e999") => "noise.sigma.kappa_o";
    target_huge_1e999: with("/target", json!(0)).replace("\"target\":0", "\"target\":1e999") => "target";
    chunk_zero: with("/chunk", json!(0)) => "chunk";
    // Caps: a part is held in memory while written, and the number of part
    // files (levels x chunks per level) is bounded.
    chunk_over_10_to_6: with("/chunk", json!(1_000_001)).replace("\"shots\":10", "\"shots\":2000000") => "chunk";
    chunk_10_to_12: with("/chunk", json!(1_000_000_000_000u64)).replace("\"shots\":10", "\"shots\":1000000000000") => "chunk";
    too_many_parts_by_default_chunk: with("/shots", json!(1_000_000_000_000u64)) => "shots";
    too_many_parts_with_chunk_1: with("/shots", json!(1_000_000_000u64)).replace("\"seed\":1", "\"seed\":1,\"chunk\":1") => "chunk";
    too_many_parts_over_levels: with("/levels", json!({"logspace": [-2, 2, 200]})).replace("\"seed\":1", "\"seed\":1,\"chunk\":1").replace("\"shots\":10", "\"shots\":5001") => "chunk";
    more_than_10_to_4_levels_logspace: with("/levels", json!({"logspace": [-2, 2, 10_001]})) => "levels.logspace[2]";
    more_than_10_to_4_levels_list: with("/levels", json!(vec![1.0; 10_001])) => "levels";
    sigma_negative: with("/noise/sigma/kappa_o", json!(-1e-4)) => "noise.sigma.kappa_o";
    sigma_negative_short_name: with("/noise/sigma", json!({"yP0": -1.0})) => "noise.sigma.y_p0";
    no_sigma_at_all: with("/noise/sigma", json!({})) => "noise.sigma";
    only_null_sigmas: with("/noise/sigma", json!({"kO": null})) => "noise.sigma";
    empty_levels: with("/levels", json!([])) => "levels";
    negative_level: with("/levels", json!([1.0, -0.5])) => "levels[1]";
    logspace_non_integer_count: with("/levels", json!({"logspace": [-3, -1, 2.5]})) => "levels.logspace[2]";
    logspace_zero_count: with("/levels", json!({"logspace": [-3, -1, 0]})) => "levels.logspace[2]";
    logspace_two_numbers: with("/levels", json!({"logspace": [-3, -1]})) => "levels";
    logspace_underflows_to_zero: with("/levels", json!({"logspace": [-400, -300, 2]})) => "levels.logspace";
    rtol_zero: with("/rtol", json!(0.0)) => "rtol";
    rtol_one: with("/rtol", json!(1.0)) => "rtol";
    atol_zero: with("/atol", json!(0.0)) => "atol";
    // Names.
    bad_model: with("/model", json!("newton")) => "model";
    bad_distribution: with("/noise/distribution", json!("cauchy")) => "noise.distribution";
    bad_scale_name: with("/scale", json!("log")) => "scale";
    explicit_scale_with_6_numbers: with("/scale", json!([1, 1, 1, 1, 1, 1])) => "scale";
    explicit_scale_with_a_zero: with("/scale", json!([1, 1, 1, 0, 1, 1, 1])) => "scale[3]";
    explicit_scale_negative: with("/scale", json!([-1, 1, 1, 1, 1, 1, 1])) => "scale[0]";
    name_with_parent_dir: with("/name", json!("../x")) => "name";
    name_empty: with("/name", json!("")) => "name";
    name_with_slash: with("/name", json!("a/b")) => "name";
    name_hidden: with("/name", json!(".hidden")) => "name";
    name_too_long: with("/name", json!(long_name())) => "name";
    duplicate_subset_entry: with("/subset", json!(["kO", "kappa_o"])) => "subset[1]";
    empty_subset: with("/subset", json!([])) => "subset";
    // Found while preparing the experiment (still before any output).
    correlation_not_square: {
        let mut m = minimal_manifest();
        m["noise"] = json!({"sigma": {"kO": 1e-4, "kA": 1e-4}, "correlation": [[1.0, 0.5], [0.5]]});
        m.to_string()
    } => "noise.correlation";
    solve_without_solution: with("/solve", json!({"vary": "y_p0", "target": 7.0})) => "solve";
    sigma_scaling_with_a_zero_sigma_subset_component:
        with("/noise/sigma", json!({"kappa_o": 1e-4, "c_o": 0.0}))
            .replace("\"seed\":1", "\"seed\":1,\"scale\":\"sigma\"")
        => "scale";
    subset_on_an_unperturbed_component: with("/subset", json!(["kO", "cO"])) => "subset[1]";
    duplicate_levels: with("/levels", json!([1.0, 2.0, 1.0])) => "levels[2]";
    repeated_logspace_levels: with("/levels", json!({"logspace": [-1, -1, 3]})) => "levels.logspace";
    conflicting_targets: with("/solve", json!({"vary": "kappa_a", "target": 7.0}))
        .replace("\"seed\":1", "\"seed\":1,\"target\":6")
        => "solve.target";
    unknown_linearization: with("/linearization", json!("mean")) => "linearization";
    lognormal_with_relative_sigma: with("/noise", json!({"distribution": "lognormal", "relative": true, "sigma": {"kappa_o": 0.1}}))
        => "noise.relative";
    q_star_that_cannot_be_shot: with("/q_star/y_p0", json!(2.5)) => "q_star";
}

#[test]
fn malformed_json_is_rejected() {
    let err = assert_rejected(r#"{"name": "t", "noise": "#, "EOF while parsing");
    assert!(err.contains("line 1"), "{err}");
    assert_rejected(r#"{"name": "t",, }"#, "line 1");
    assert_rejected("", "EOF while parsing");
}

#[test]
fn a_missing_manifest_file_is_an_input_error() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("out");
    let o = Command::new(bin())
        .args(["run", "/nonexistent/airgem/manifest.json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/airgem/manifest.json"));
    assert!(!out.exists());
}

/// The correlation checks done by the noise model: refused with exit 2 and
/// no output folder (the path quoted is checked by the ignored test below).
fn correlation_cases() -> Vec<(&'static str, String)> {
    let two = |corr: Value| {
        let mut m = minimal_manifest();
        m["noise"] = json!({"sigma": {"kO": 1e-4, "kA": 1e-4}, "correlation": corr});
        m.to_string()
    };
    let mut uniform = minimal_manifest();
    uniform["noise"] = json!({
        "distribution": "uniform01",
        "sigma": {"kO": 1e-4, "kA": 1e-4},
        "correlation": [[1.0, 0.0], [0.0, 1.0]]
    });
    vec![
        ("not symmetric", two(json!([[1.0, 0.5], [0.4, 1.0]]))),
        (
            "not positive definite",
            two(json!([[1.0, 1.0], [1.0, 1.0]])),
        ),
        ("indefinite", two(json!([[1.0, 1.5], [1.5, 1.0]]))),
        (
            "wrong dimension",
            two(json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])),
        ),
        ("diagonal not 1", two(json!([[2.0, 0.0], [0.0, 1.0]]))),
        ("with uniform01", uniform.to_string()),
    ]
}

#[test]
fn bad_correlation_matrices_are_rejected() {
    for (what, text) in correlation_cases() {
        let err = assert_rejected(&text, "correlation");
        assert!(err.contains("manifest field 'noise"), "{what}: {err}");
    }
}

#[test]
fn bad_correlation_matrices_name_noise_correlation() {
    for (what, text) in correlation_cases() {
        let (_, err, _) = run_text(&text);
        assert!(
            err.contains("manifest field 'noise.correlation'"),
            "{what}: {err}"
        );
    }
}

#[test]
fn trailing_characters_after_the_manifest_are_rejected() {
    let text = format!("{} x", minimal_manifest());
    assert!(Manifest::parse(&text).is_err(), "accepted {text}");
    let two = format!("{}{}", minimal_manifest(), json!({"name": "other"}));
    assert!(Manifest::parse(&two).is_err(), "accepted {two}");
    assert_rejected(&text, "trailing characters");
}

#[test]
fn a_manifest_must_be_an_object() {
    let positional = r#"["t", null, null, null, null, null, ["gaussian", {"kO": 1e-4}, false, null], [1], 10, 1, null, null, null, null, null]"#;
    assert!(
        Manifest::parse(positional).is_err(),
        "accepted {positional}"
    );
    let nested = with("/noise", json!(["gaussian", {"kO": 1e-4}, false, null]));
    assert!(Manifest::parse(&nested).is_err(), "accepted {nested}");
}

#[test]
fn a_top_level_array_of_the_wrong_length_is_rejected() {
    assert_rejected("[1, 2]", "manifest field '");
    assert_rejected("42", "manifest field '(root)'");
}

// ---------------------------------------------------------------- accepted

fn assert_canonical_fixed_point(m: &Manifest, what: &str) {
    let text = m.canonical_text();
    let again = Manifest::parse(&text)
        .unwrap_or_else(|e| panic!("{what}: canonical form rejected: {e}\n{text}"));
    assert_eq!(
        &again, m,
        "{what}: canonical form parses to another manifest"
    );
    assert_eq!(again.hash(), m.hash(), "{what}");
    assert_eq!(
        again.canonical_text(),
        text,
        "{what}: canonical text not stable"
    );
    assert!(m.hash().starts_with("fnv1a64:") && m.hash().len() == 8 + 16);
}

#[test]
fn shipped_manifests_parse_prepare_and_round_trip() {
    let mut found = Vec::new();
    for e in fs::read_dir(experiments_dir()).expect("no experiments/ folder") {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("json") {
            continue;
        }
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        let text = fs::read_to_string(&p).unwrap();
        let m = Manifest::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(
            m.name,
            name,
            "{}: name differs from the file name",
            p.display()
        );
        assert_canonical_fixed_point(&m, &name);
        let exp = Experiment::prepare(m.clone()).unwrap_or_else(|e| panic!("{name}: {e}"));
        if m.solve.is_some() {
            // The goal at q* is the target, every component of it.
            for (g, t) in exp.goal_star.iter().zip(&m.target) {
                assert!((g - t).abs() < 1e-8, "{name}: goal at q* {g}, target {t}");
            }
            assert_eq!(exp.goal_star.len(), m.target.len(), "{name}");
        }
        found.push(name);
    }
    found.sort();
    for want in [
        "ci-small",
        "sweep",
        "thesis-appendix-c",
        "thesis-fig5",
        "plane",
        "ci-plane",
        "predictive",
    ] {
        assert!(
            found.iter().any(|f| f == want),
            "experiments/{want}.json missing: {found:?}"
        );
    }
}

#[test]
fn ci_small_is_what_ci_expects() {
    let text = fs::read_to_string(experiments_dir().join("ci-small.json")).unwrap();
    let m = Manifest::parse(&text).unwrap();
    assert_eq!(m.name, "ci-small");
    assert_eq!(m.model.name(), "lagrange");
    assert_eq!(m.levels.len(), 3);
    assert_eq!((m.units(), m.chunk), (2000, 500));
}

#[test]
fn short_component_names_mean_the_same_experiment() {
    let short = json!({
        "name": "names",
        "q_star": {"kO": 10.0, "cO": 5.0, "kA": 11.0, "cA": 5.0, "thO0": 0.7227, "thA0": -1.4454, "yP0": 0.4466},
        "solve": {"vary": "kA"},
        "noise": {
            "sigma": {"kO": 1e-4, "cO": 1e-4, "kA": 1e-4, "cA": 1e-4, "thO0": 1e-4, "thA0": 1e-4, "yP0": 1e-4},
            "relative": true
        },
        "levels": [1.0],
        "shots": 10,
        "seed": 1,
        "subset": ["yP0", "kO", "kA"]
    });
    let long = json!({
        "name": "names",
        "q_star": {"kappa_o": 10.0, "c_o": 5.0, "kappa_a": 11.0, "c_a": 5.0, "theta_o0": 0.7227, "theta_a0": -1.4454, "y_p0": 0.4466},
        "solve": {"vary": "kappa_a"},
        "noise": {
            "sigma": {"kappa_o": 1e-4, "c_o": 1e-4, "kappa_a": 1e-4, "c_a": 1e-4, "theta_o0": 1e-4, "theta_a0": 1e-4, "y_p0": 1e-4},
            "relative": true
        },
        "levels": [1.0],
        "shots": 10,
        "seed": 1,
        "subset": ["kappa_o", "kappa_a", "y_p0"]
    });
    let a = Manifest::parse(&short.to_string()).unwrap();
    let b = Manifest::parse(&long.to_string()).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.hash(), b.hash());
    assert!(a.noise.sigma.iter().all(|s| *s == Some(1e-4)));
    assert_eq!(
        a.line_subset().iter().map(|c| c.name()).collect::<Vec<_>>(),
        ["kappa_o", "kappa_a", "y_p0"]
    );
    // The canonical form uses the long names only.
    let text = a.canonical_text();
    for short in ["\"kO\"", "\"yP0\"", "\"thA0\""] {
        assert!(!text.contains(short), "{text}");
    }
    assert_canonical_fixed_point(&a, "short names");
}

#[test]
fn defaults_are_filled_and_explicit_defaults_hash_the_same() {
    let m = Manifest::parse(&minimal_manifest().to_string()).unwrap();
    let explicit = json!({
        "name": "t",
        "description": null,
        "model": "lagrange",
        "target": 7.0,
        "noise": {"distribution": "gaussian", "sigma": {"kappa_o": 1e-4}, "relative": false},
        "levels": [1.0],
        "shots": 10,
        "seed": 1,
        "scale": "nominal",
        "subset": ["kappa_o"],
        "rtol": 1e-10,
        "atol": 1e-10,
        "chunk": 10
    });
    let e = Manifest::parse(&explicit.to_string()).unwrap();
    assert_eq!(m, e);
    assert_eq!(m.hash(), e.hash());
    assert_canonical_fixed_point(&m, "minimal");
    // Anything that changes the experiment changes the hash.
    for (ptr, v) in [
        ("/seed", json!(2)),
        ("/shots", json!(11)),
        ("/chunk", json!(5)),
        ("/levels", json!([1.0, 2.0])),
        ("/noise/sigma/kappa_o", json!(2e-4)),
        ("/model", json!("thesis")),
    ] {
        let other = Manifest::parse(&with(ptr, v)).unwrap();
        assert_ne!(other.hash(), m.hash(), "{ptr}");
    }
}

#[test]
fn edge_values_that_are_allowed() {
    for text in [
        with("/noise/sigma/kappa_o", json!(0.0)),
        with("/levels", json!([0.0, 1e-12, 1e3])),
        with("/levels", json!({"logspace": [-2, -2, 1]})),
        // 10^12 shots in files of 10^6: exactly the cap of 10^6 part files.
        with("/shots", json!(1_000_000_000_000u64))
            .replace("\"seed\":1", "\"seed\":1,\"chunk\":1000000"),
        with("/chunk", json!(1_000_000)),
        // 10^4 levels (the cap) of one shot: 10^4 part files.
        with("/levels", json!({"logspace": [-2, 2, 10_000]}))
            .replace("\"shots\":10", "\"shots\":1"),
        with("/name", json!("a.b_c-D9")),
        with("/noise/correlation", json!([[1.0]])),
        with("/rtol", json!(0.5)),
    ] {
        let m = Manifest::parse(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_canonical_fixed_point(&m, &text);
    }
    let m = Manifest::parse(&with("/levels", json!({"logspace": [-6, -1, 11]}))).unwrap();
    assert_eq!(m.levels.len(), 11);
    assert_canonical_fixed_point(&m, "logspace");
}

/// Manifests at the edges of what is accepted are not only parsed but
/// prepared and run: one perturbed component, a level of multiplier 0, one
/// or two shots per level (nothing about an accepted manifest may fail
/// later, and nothing that is valid may be refused while preparing it).
#[test]
fn edge_manifests_prepare_and_run() {
    let three = |ptr: &str, v: Value| {
        let mut m: Value = serde_json::from_str(&with(ptr, v)).unwrap();
        m["noise"]["sigma"] = json!({"kO": 1e-3, "kA": 1e-3, "yP0": 1e-3});
        m.to_string()
    };
    let cases = [
        ("one perturbed component", minimal_manifest().to_string()),
        (
            "three components, a level of multiplier 0",
            three("/levels", json!([1.0, 0.0])),
        ),
        ("three components, one shot", three("/shots", json!(1))),
        ("three components, two shots", three("/shots", json!(2))),
        ("three components, ten shots", three("/shots", json!(10))),
    ];
    let mut failed = Vec::new();
    for (what, text) in &cases {
        let m = Manifest::parse(text).unwrap_or_else(|e| panic!("{what}: {e}"));
        if let Err(e) = Experiment::prepare(m) {
            failed.push(format!("{what}: prepare: {e}"));
            continue;
        }
        let tmp = TempDir::new().unwrap();
        let p = tmp.path().join("m.json");
        fs::write(&p, text).unwrap();
        let out = tmp.path().join("out");
        let o = Command::new(bin())
            .arg("run")
            .arg(&p)
            .arg("--out")
            .arg(&out)
            .args(["--quiet", "--no-report"])
            .stdin(Stdio::null())
            .output()
            .unwrap();
        if !o.status.success() {
            failed.push(format!(
                "{what}: airgem run: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
    }
    assert!(
        failed.is_empty(),
        "valid manifests refused:\n{}",
        failed.join("\n")
    );
}

/// [`correlated_manifest`] as text.
fn correlated(corr: Value) -> String {
    correlated_manifest(corr).to_string()
}

#[test]
fn a_keyed_correlation_names_its_pair_whatever_the_order_of_the_sigma_keys() {
    let keyed = Manifest::parse(&correlated(json!({"y_p0": {"kappa_a": 0.8}}))).unwrap();
    // Task order is kappa_a, c_a, y_p0: the pair sits in slots (0, 2).
    let matrix = vec![
        vec![1.0, 0.0, 0.8],
        vec![0.0, 1.0, 0.0],
        vec![0.8, 0.0, 1.0],
    ];
    assert_eq!(keyed.noise.correlation, Some(matrix.clone()));
    let named: Vec<&str> = keyed
        .perturbed()
        .iter()
        .map(|&c| airgem_core::task::Component::ALL[c].name())
        .collect();
    assert_eq!(named, ["kappa_a", "c_a", "y_p0"]);
    // The same experiment as the matrix form: same canonical form and hash.
    let m = Manifest::parse(&correlated(json!(matrix))).unwrap();
    assert_eq!(keyed.canonical_text(), m.canonical_text());
    // The drawn noise has that correlation (independently of the parser:
    // sample correlations of the drawn task vectors).
    let exp = Experiment::prepare(keyed).unwrap();
    let n = 20000;
    let draws: Vec<[f64; 7]> = (0..n)
        .map(|j| {
            exp.noise
                .line()
                .unwrap()
                .draw(&exp.line().q_star, 1.0, 1, 0, j)
                .0
        })
        .collect();
    let corr = |a: usize, b: usize| {
        let mean = |c: usize| draws.iter().map(|q| q[c]).sum::<f64>() / n as f64;
        let (ma, mb) = (mean(a), mean(b));
        let cov = |x: usize, mx: f64, y: usize, my: f64| {
            draws.iter().map(|q| (q[x] - mx) * (q[y] - my)).sum::<f64>()
        };
        cov(a, ma, b, mb) / (cov(a, ma, a, ma) * cov(b, mb, b, mb)).sqrt()
    };
    // kappa_a = 2, c_a = 3, y_p0 = 6; sampling sd of r ~ (1 - r²)/sqrt(n).
    assert!(
        (corr(6, 2) - 0.8).abs() < 0.01,
        "y_p0-kappa_a {}",
        corr(6, 2)
    );
    assert!(corr(2, 3).abs() < 0.03, "kappa_a-c_a {}", corr(2, 3));
}

#[test]
fn bad_keyed_correlations_name_their_field() {
    for (corr, path) in [
        (
            json!({"y_p0": {"kappa_x": 0.5}}),
            "noise.correlation.y_p0.kappa_x",
        ),
        (
            json!({"kappa_o": {"y_p0": 0.5}}),
            "noise.correlation.kappa_o",
        ),
        (json!({"y_p0": {"c_o": 0.5}}), "noise.correlation.y_p0.c_o"),
        (
            json!({"y_p0": {"y_p0": 0.5}}),
            "noise.correlation.y_p0.y_p0",
        ),
        (
            json!({"y_p0": {"kappa_a": 0.5}, "kappa_a": {"y_p0": 0.4}}),
            "noise.correlation.y_p0.kappa_a",
        ),
        (json!({"y_p0": {"kappa_a": 1.5}}), "noise.correlation"),
    ] {
        let text = correlated(corr.clone());
        let (code, err, exists) = run_text(&text);
        assert_eq!(code, Some(2), "{corr}: {err}");
        assert!(
            err.contains(&format!("manifest field '{path}'")),
            "{corr}: {err}"
        );
        assert!(!exists, "{corr}");
    }
}

#[test]
fn run_prints_the_task_order_of_a_correlation() {
    let tmp = TempDir::new().unwrap();
    let m = tmp.path().join("m.json");
    fs::write(
        &m,
        correlated(json!([[1.0, 0.0, 0.8], [0.0, 1.0, 0.0], [0.8, 0.0, 1.0]])),
    )
    .unwrap();
    let o = Command::new(bin())
        .args([
            "run",
            m.to_str().unwrap(),
            "--quiet",
            "--no-report",
            "--out",
        ])
        .arg(tmp.path().join("out"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("noise.correlation: rows and columns in task order kappa_a, c_a, y_p0"),
        "{stdout}"
    );
}
