//! The manifest's JSON Schema against the parser: `airgem schema` prints
//! the committed docs/manifest.schema.json byte for byte; the shipped
//! manifests name it in `"$schema"`, which the parser ignores; every
//! manifest the parser accepts is valid under the schema, the schema
//! refuses unknown fields, wrong types, unknown names and the rules it
//! states, and the rules it cannot state are listed (the parser stays the
//! authority). The schema is checked here by a small validator of exactly
//! the keywords it uses (CI also validates the shipped manifests with
//! Python's `jsonschema`, scripts/check_manifests.py).

use airgem_runner::experiment::{
    manifest_schema, Experiment, Manifest, NAME_PATTERN, SHIPPED_SCHEMA_PATH,
};
// The shared manifest builders, under this file's short names (the case
// lists below use them, one manifest a line).
use crate::common::{
    airgem, correlated_manifest as correlated, minimal_manifest as base, repo, set_field as set,
    set_field, text, with_field as with, without_field as drop_field,
};
use serde_json::{json, Value};
use std::fs;

/// A sequence experiment with the given controllers.
fn sequence(controllers: Value) -> Value {
    json!({
        "name": "s",
        "noise": {"sigma": {"kappa_o": 1e-4, "kappa_a": 1e-4}},
        "levels": [1.0],
        "sequence": {"trials": 10, "sequences": 2, "controllers": controllers},
        "seed": 1
    })
}

fn gem() -> Value {
    json!([{"name": "mip", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0}])
}

/// What `airgem run` does with the manifest before anything is written:
/// `Ok` if it parses and prepares, else the field path of the error.
fn parser(m: &Value) -> Result<(), String> {
    let manifest = Manifest::parse(&m.to_string()).map_err(|e| e.path)?;
    Experiment::prepare(manifest).map_err(|e| e.path.to_string())?;
    Ok(())
}

// ------------------------------------------------------------- validator

/// JSON equality with numbers compared by value (1 == 1.0), as JSON
/// Schema's `enum`, `const` and `uniqueItems` compare.
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, a)| y.get(k).is_some_and(|b| same(a, b)))
        }
        _ => a == b,
    }
}

fn has_type(v: &Value, t: &str) -> bool {
    match t {
        "null" => v.is_null(),
        "boolean" => v.is_boolean(),
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "number" => v.is_number(),
        "integer" => v.as_f64().is_some_and(|x| x.fract() == 0.0),
        other => panic!("unknown type {other}"),
    }
}

/// The keywords [`check`] evaluates, and the annotations it may skip.
const KEYWORDS: [&str; 29] = [
    "$ref",
    "type",
    "enum",
    "const",
    "properties",
    "additionalProperties",
    "required",
    "propertyNames",
    "minProperties",
    "items",
    "prefixItems",
    "minItems",
    "maxItems",
    "uniqueItems",
    "minimum",
    "maximum",
    "exclusiveMinimum",
    "exclusiveMaximum",
    "minLength",
    "maxLength",
    "pattern",
    "allOf",
    "anyOf",
    "oneOf",
    "not",
    "if",
    "then",
    "else",
    "$defs",
];
const ANNOTATIONS: [&str; 7] = [
    "description",
    "title",
    "default",
    "format",
    "$comment",
    "$id",
    "$schema",
];

/// The name rule that [`NAME_PATTERN`] states, without a regex engine.
fn matches_name_pattern(s: &str) -> bool {
    !s.starts_with('.')
        && !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
}

/// Errors of instance `v` (at `at`) under `schema` (a part of `root`).
fn check(root: &Value, schema: &Value, v: &Value, at: &str, out: &mut Vec<String>) {
    let s = match schema {
        Value::Bool(true) => return,
        Value::Bool(false) => return out.push(format!("{at}: false schema")),
        Value::Object(s) => s,
        other => panic!("not a schema: {other}"),
    };
    let ok = |schema: &Value, v: &Value| {
        let mut e = Vec::new();
        check(root, schema, v, at, &mut e);
        e.is_empty()
    };
    let num = |k: &str| s.get(k).and_then(Value::as_f64);
    macro_rules! fail {
        ($($t:tt)*) => { out.push(format!("{at}: {}", format!($($t)*))) };
    }
    if let Some(r) = s.get("$ref").and_then(Value::as_str) {
        let target = root
            .pointer(r.trim_start_matches('#'))
            .unwrap_or_else(|| panic!("unresolved {r}"));
        check(root, target, v, at, out);
    }
    match s.get("type") {
        Some(Value::String(t)) if !has_type(v, t) => fail!("not {t}: {v}"),
        Some(Value::Array(ts)) if !ts.iter().any(|t| has_type(v, t.as_str().unwrap())) => {
            fail!("not {ts:?}: {v}")
        }
        _ => {}
    }
    if let Some(Value::Array(e)) = s.get("enum") {
        if !e.iter().any(|x| same(x, v)) {
            fail!("{v} not in {e:?}");
        }
    }
    if let Some(c) = s.get("const") {
        if !same(c, v) {
            fail!("{v} is not {c}");
        }
    }
    if let Some(x) = v.as_f64() {
        if num("minimum").is_some_and(|m| x < m)
            || num("maximum").is_some_and(|m| x > m)
            || num("exclusiveMinimum").is_some_and(|m| x <= m)
            || num("exclusiveMaximum").is_some_and(|m| x >= m)
        {
            fail!("{x} out of range");
        }
    }
    if let Some(t) = v.as_str() {
        let n = t.chars().count() as f64;
        if num("minLength").is_some_and(|m| n < m) || num("maxLength").is_some_and(|m| n > m) {
            fail!("length of {t:?}");
        }
        if let Some(p) = s.get("pattern").and_then(Value::as_str) {
            assert_eq!(p, NAME_PATTERN, "a pattern this validator does not know");
            if !matches_name_pattern(t) {
                fail!("{t:?} does not match {p}");
            }
        }
    }
    if let Some(items) = v.as_array() {
        let n = items.len() as f64;
        if num("minItems").is_some_and(|m| n < m) || num("maxItems").is_some_and(|m| n > m) {
            fail!("{n} items");
        }
        if s.get("uniqueItems") == Some(&json!(true)) {
            for (i, a) in items.iter().enumerate() {
                if items[..i].iter().any(|b| same(a, b)) {
                    fail!("item {i} repeats");
                }
            }
        }
        let prefix = s.get("prefixItems").and_then(Value::as_array);
        for (i, item) in items.iter().enumerate() {
            let sub = match prefix {
                Some(p) if i < p.len() => Some(&p[i]),
                _ => s.get("items"),
            };
            if let Some(sub) = sub {
                check(root, sub, item, &format!("{at}[{i}]"), out);
            }
        }
    }
    if let Some(obj) = v.as_object() {
        if let Some(Value::Array(req)) = s.get("required") {
            for r in req {
                if !obj.contains_key(r.as_str().unwrap()) {
                    fail!("missing {r}");
                }
            }
        }
        if num("minProperties").is_some_and(|m| (obj.len() as f64) < m) {
            fail!("too few properties");
        }
        let properties = s.get("properties").and_then(Value::as_object);
        for (k, x) in obj {
            let path = format!("{at}.{k}");
            if let Some(names) = s.get("propertyNames") {
                check(root, names, &json!(k), &path, out);
            }
            match (
                properties.and_then(|p| p.get(k)),
                s.get("additionalProperties"),
            ) {
                (Some(sub), _) | (None, Some(sub)) => check(root, sub, x, &path, out),
                (None, None) => {}
            }
        }
    }
    if let Some(Value::Array(all)) = s.get("allOf") {
        for sub in all {
            check(root, sub, v, at, out);
        }
    }
    if let Some(Value::Array(any)) = s.get("anyOf") {
        if !any.iter().any(|sub| ok(sub, v)) {
            fail!("no anyOf branch matches");
        }
    }
    if let Some(Value::Array(one)) = s.get("oneOf") {
        let n = one.iter().filter(|sub| ok(sub, v)).count();
        if n != 1 {
            fail!("{n} oneOf branches match");
        }
    }
    if let Some(not) = s.get("not") {
        if ok(not, v) {
            fail!("matches a 'not'");
        }
    }
    if let Some(cond) = s.get("if") {
        let branch = if ok(cond, v) {
            s.get("then")
        } else {
            s.get("else")
        };
        if let Some(b) = branch {
            check(root, b, v, at, out);
        }
    }
}

fn errors(schema: &Value, m: &Value) -> Vec<String> {
    let mut out = Vec::new();
    check(schema, schema, m, "(root)", &mut out);
    out
}

/// Every key of every schema object in `s` is a keyword [`check`]
/// evaluates or an annotation.
fn assert_known_keywords(s: &Value, at: &str) {
    let Value::Object(obj) = s else { return };
    for (k, v) in obj {
        assert!(
            KEYWORDS.contains(&k.as_str()) || ANNOTATIONS.contains(&k.as_str()),
            "{at}: keyword {k} is not checked by this test's validator"
        );
        match k.as_str() {
            "properties" | "$defs" => {
                for (name, sub) in v.as_object().unwrap() {
                    assert_known_keywords(sub, &format!("{at}/{k}/{name}"));
                }
            }
            "allOf" | "anyOf" | "oneOf" | "prefixItems" => {
                for (i, sub) in v.as_array().unwrap().iter().enumerate() {
                    assert_known_keywords(sub, &format!("{at}/{k}/{i}"));
                }
            }
            "items" | "additionalProperties" | "propertyNames" | "not" | "if" | "then" | "else" => {
                assert_known_keywords(v, &format!("{at}/{k}"))
            }
            _ => {}
        }
    }
}

// ----------------------------------------------------------------- cases

/// `(what, manifest)` pairs, one a line (`"what" => manifest;`).
macro_rules! cases {
    ($($what:literal => $m:expr;)*) => {
        vec![$(($what, $m)),*]
    };
}

/// Manifests the parser accepts (most from manifest.rs).
fn accepted() -> Vec<(&'static str, Value)> {
    cases! {
        "minimal" => base();
        "sigma 0" => with("/noise/sigma/kappa_o", json!(0.0));
        "level 0 and tiny" => with("/levels", json!([0.0, 1e-12, 1e3]));
        "one-level logspace" => with("/levels", json!({"logspace": [-2, -2, 1]}));
        "logspace count 2.0" => with("/levels", json!({"logspace": [-3, -1, 2.0]}));
        "10^4 levels" => set(with("/levels", json!({"logspace": [-2, 2, 10_000]})), "/shots", json!(1));
        "10^12 shots" => set(with("/shots", json!(1_000_000_000_000u64)), "/chunk", json!(1_000_000));
        "chunk 10^6" => with("/chunk", json!(1_000_000));
        "name characters" => with("/name", json!("a.b_c-D9"));
        "name of 100" => with("/name", json!("n".repeat(100)));
        "1x1 correlation" => with("/noise/correlation", json!([[1.0]]));
        "rtol 0.5 (parse only; prepare refuses)" => with("/rtol", json!(0.5));
        "explicit defaults" => json!({"name": "t", "description": null, "model": "lagrange", "target": 7.0, "noise": {"distribution": "gaussian", "sigma": {"kappa_o": 1e-4}, "relative": false, "correlation": null}, "levels": [1.0], "shots": 10, "seed": 1, "scale": "nominal", "subset": ["kappa_o"], "linearization": "q_star", "rtol": 1e-10, "atol": 1e-10, "chunk": 10});
        "short names" => json!({"name": "names", "q_star": {"kO": 10.0, "cO": 5.0, "kA": 11.0, "cA": 5.0, "thO0": 0.7227, "thA0": -1.4454, "yP0": 0.4466}, "solve": {"vary": "kA"}, "noise": {"sigma": {"kO": 1e-4, "cO": 1e-4, "kA": 1e-4, "cA": 1e-4, "thO0": 1e-4, "thA0": 1e-4, "yP0": 1e-4}, "relative": true}, "levels": [1.0], "shots": 10, "seed": 1, "subset": ["yP0", "kO", "kA"]});
        "nulls for defaults" => json!({"name": "t", "description": null, "model": null, "q_star": null, "solve": null, "target": null, "noise": {"sigma": {"kappa_o": 1e-4, "c_o": null}, "correlation": null}, "execution_noise": null, "levels": [1.0], "shots": 10, "sequence": null, "seed": 1, "scale": null, "subset": null, "linearization": null, "rtol": null, "atol": null, "chunk": null, "report": null});
        "$schema" => with("/$schema", json!(SHIPPED_SCHEMA_PATH));
        "$schema any string" => with("/$schema", json!("https://example.invalid/s.json"));
        "thesis model" => with("/model", json!("thesis"));
        "uniform01" => with("/noise/distribution", json!("uniform01"));
        "lognormal, not relative" => with("/noise", json!({"distribution": "lognormal", "relative": false, "sigma": {"kO": 0.1}}));
        "truncated_gaussian" => with("/noise/distribution", json!("truncated_gaussian"));
        "explicit scale" => with("/scale", json!([1, 2, 3, 4, 0.5, 0.5, 1e-3]));
        "nominal_angles_rad" => with("/scale", json!("nominal_angles_rad"));
        "unit scale" => with("/scale", json!("unit"));
        "sample_mean" => with("/linearization", json!("sample_mean"));
        "solve" => with("/solve", json!({"vary": "kappa_a", "target": 7.0}));
        "keyed correlation" => correlated(json!({"y_p0": {"kappa_a": 0.8}}));
        "keyed pair twice, agreeing" => correlated(json!({"y_p0": {"kappa_a": 0.8}, "kA": {"yP0": 0.8}}));
        "matrix correlation" => correlated(json!([[1.0, 0.0, 0.8], [0.0, 1.0, 0.0], [0.8, 0.0, 1.0]]));
        "gem_view" => set(correlated(Value::Null), "/report", json!({"gem_view": ["yP0", "kappa_a", "c_a"]}));
        "sequence: gem" => sequence(gem());
        "sequence: every law" => sequence(json!([{"name": "mip", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0}, {"name": "opt", "law": "lq", "alpha": 1.0, "beta": 0.0, "lambda": 5.0}, {"name": "walk", "law": "none", "alpha": null}]));
        "sequence with shots null and execution noise" => set(set(sequence(gem()), "/shots", Value::Null), "/execution_noise", json!({"sigma": {"kappa_o": 1e-5}}));
        "sequence at q_star" => set(sequence(gem()), "/linearization", json!("q_star"));
        "the gains' lower edge" => sequence(json!([{"name": "z", "law": "gem", "normal_gain": 0.0, "tangent_gain": 1.999}]));
    }
}

/// Manifests both the parser (or `prepare`) and the schema refuse.
fn refused() -> Vec<(&'static str, Value)> {
    let long = |c: usize| "n".repeat(c);
    cases! {
        // Unknown fields.
        "unknown top-level field" => with("/bogus", json!(1));
        "noise.sigmas" => set(drop_field(base(), "/noise/sigma"), "/noise/sigmas", json!({"kappa_o": 1e-4}));
        "unknown field in solve" => with("/solve", json!({"vary": "kA", "tgt": 7}));
        "unknown field in logspace" => with("/levels", json!({"logspace": [-1, 0, 2], "base": 10}));
        "unknown field in report" => with("/report", json!({"view": ["kO"]}));
        "unknown field in sequence" => set(sequence(gem()), "/sequence/repeat", json!(1));
        "unknown field in a controller" => sequence(json!([{"name": "w", "law": "none", "gain": 1}]));
        // Unknown names.
        "unknown component in sigma" => with("/noise/sigma/kappa_x", json!(1e-4));
        "unknown component in q_star" => with("/q_star/elbow", json!(1.0));
        "unknown component in subset" => with("/subset", json!(["shoulder"]));
        "unknown second subset component" => with("/subset", json!(["kO", "zz"]));
        "unknown component in solve.vary" => with("/solve", json!({"vary": "elbow"}));
        "unknown component in a keyed correlation" => correlated(json!({"y_p0": {"kappa_x": 0.5}}));
        "unknown component in gem_view" => set(correlated(Value::Null), "/report/gem_view", json!(["y_p0", "kappa_a", "elbow"]));
        "unknown model" => with("/model", json!("newton"));
        "unknown distribution" => with("/noise/distribution", json!("cauchy"));
        "unknown scale" => with("/scale", json!("log"));
        "unknown linearization" => with("/linearization", json!("mean"));
        "unknown law" => sequence(json!([{"name": "p", "law": "pid"}]));
        // Wrong types.
        "shots as a string" => with("/shots", json!("10"));
        "fractional shots" => with("/shots", json!(2.5));
        "levels as a string" => with("/levels", json!("x"));
        "levels of strings" => with("/levels", json!(["1"]));
        "negative seed" => with("/seed", json!(-1));
        "fractional seed" => with("/seed", json!(1.5));
        "relative not a boolean" => with("/noise/relative", json!("yes"));
        "description a number" => with("/description", json!(3));
        "$schema a number" => with("/$schema", json!(3));
        "a manifest that is an array" => json!([1, 2]);
        "a manifest that is a number" => json!(42);
        "noise as an array" => with("/noise", json!(["gaussian", {"kO": 1e-4}, false, null]));
        "sigma as an array" => with("/noise/sigma", json!([1e-4]));
        "a distribution of null" => with("/noise/distribution", Value::Null);
        "report as an array" => with("/report", json!([null]));
        "logspace as an array" => with("/levels", json!([[-1, 0, 2]]));
        "sequence as an array" => set(sequence(gem()), "/sequence", json!([10, 2, [{"name": "w", "law": "none"}]]));
        "a controller as an array" => sequence(json!([["w", "none", null, null, null, null, null]]));
        "execution noise as an array" => set(sequence(gem()), "/execution_noise", json!(["gaussian", {"kappa_o": 1e-5}, false, null]));
        "execution noise's sigma as an array" => set(sequence(gem()), "/execution_noise", json!({"sigma": [1e-5, null, null, null, null, null, null]}));
        // Missing fields.
        "no name" => drop_field(base(), "/name");
        "no seed" => drop_field(base(), "/seed");
        "no levels" => drop_field(base(), "/levels");
        "no noise.sigma" => drop_field(base(), "/noise/sigma");
        "neither shots nor sequence" => drop_field(base(), "/shots");
        "shots null, no sequence" => with("/shots", Value::Null);
        "a controller without a law" => sequence(json!([{"name": "x"}]));
        // Ranges and counts.
        "shots 0" => with("/shots", json!(0));
        "shots -5" => with("/shots", json!(-5));
        "shots over 10^12" => with("/shots", json!(1_000_000_000_001u64));
        "chunk 0" => with("/chunk", json!(0));
        "chunk over 10^6" => set(with("/chunk", json!(1_000_001)), "/shots", json!(2_000_000));
        "negative sigma" => with("/noise/sigma/kappa_o", json!(-1e-4));
        "negative sigma, short name" => with("/noise/sigma", json!({"yP0": -1.0}));
        "no sigma at all" => with("/noise/sigma", json!({}));
        "empty levels" => with("/levels", json!([]));
        "negative level" => with("/levels", json!([1.0, -0.5]));
        "repeated level" => with("/levels", json!([1.0, 2.0, 1.0]));
        "10,001 levels" => with("/levels", json!(vec![1.0; 10_001]));
        "logspace of two numbers" => with("/levels", json!({"logspace": [-3, -1]}));
        "logspace count 2.5" => with("/levels", json!({"logspace": [-3, -1, 2.5]}));
        "logspace count 0" => with("/levels", json!({"logspace": [-3, -1, 0]}));
        "logspace count 10,001" => with("/levels", json!({"logspace": [-2, 2, 10_001]}));
        "rtol 0" => with("/rtol", json!(0.0));
        "rtol 1" => with("/rtol", json!(1.0));
        "atol 0" => with("/atol", json!(0.0));
        "scale of 6" => with("/scale", json!([1, 1, 1, 1, 1, 1]));
        "scale with a 0" => with("/scale", json!([1, 1, 1, 0, 1, 1, 1]));
        "negative scale" => with("/scale", json!([-1, 1, 1, 1, 1, 1, 1]));
        "name ../x" => with("/name", json!("../x"));
        "empty name" => with("/name", json!(""));
        "name a/b" => with("/name", json!("a/b"));
        "hidden name" => with("/name", json!(".hidden"));
        "name of 101" => with("/name", json!(long(101)));
        "empty subset" => with("/subset", json!([]));
        "subset entry twice" => with("/subset", json!(["kO", "kO"]));
        "gem_view of 2" => set(correlated(Value::Null), "/report/gem_view", json!(["y_p0", "kappa_a"]));
        "trials 1" => set(sequence(gem()), "/sequence/trials", json!(1));
        "sequences 0" => set(sequence(gem()), "/sequence/sequences", json!(0));
        "no controllers" => sequence(json!([]));
        "controller name of 41" => sequence(json!([{"name": long(41), "law": "none"}]));
        "hidden controller name" => sequence(json!([{"name": ".x", "law": "none"}]));
        "gain 2" => sequence(json!([{"name": "g", "law": "gem", "normal_gain": 2.0, "tangent_gain": 0.0}]));
        "negative gain" => sequence(json!([{"name": "g", "law": "gem", "normal_gain": 0.5, "tangent_gain": -0.1}]));
        "negative weight" => sequence(json!([{"name": "o", "law": "lq", "alpha": -1.0, "beta": 1.0, "lambda": 1.0}]));
        // Rules between fields that the schema states.
        "both names of one component" => with("/noise/sigma/kO", json!(2e-4));
        "both names in q_star" => with("/q_star", json!({"y_p0": 0.4466, "yP0": 0.4466}));
        "shots and sequence" => set(sequence(gem()), "/shots", json!(10));
        "execution noise of shots" => with("/execution_noise", json!({"sigma": {"kappa_o": 1e-5}}));
        "sample_mean in a sequence experiment" => set(sequence(gem()), "/linearization", json!("sample_mean"));
        "lognormal and relative" => with("/noise", json!({"distribution": "lognormal", "relative": true, "sigma": {"kappa_o": 0.1}}));
        "a correlation with uniform01" => with("/noise", json!({"distribution": "uniform01", "sigma": {"kO": 1e-4, "kA": 1e-4}, "correlation": [[1.0, 0.0], [0.0, 1.0]]}));
        "a keyed correlation with lognormal" => with("/noise", json!({"distribution": "lognormal", "sigma": {"kO": 1e-4}, "correlation": {}}));
        "gem without tangent_gain" => sequence(json!([{"name": "g", "law": "gem", "normal_gain": 0.5}]));
        "gem with a null gain" => sequence(json!([{"name": "g", "law": "gem", "normal_gain": 0.5, "tangent_gain": null}]));
        "gem with alpha" => sequence(json!([{"name": "g", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0, "alpha": 1.0}]));
        "lq without lambda" => sequence(json!([{"name": "o", "law": "lq", "alpha": 1.0, "beta": 1.0}]));
        "lq with beta = lambda = 0" => sequence(json!([{"name": "o", "law": "lq", "alpha": 1.0, "beta": 0.0, "lambda": 0}]));
        "none with a gain" => sequence(json!([{"name": "w", "law": "none", "normal_gain": 0.5}]));
    }
}

/// Manifests the parser (or `prepare`) refuses and the schema accepts:
/// the rules it cannot state, over several values or computed. The parser
/// is the authority on these.
fn beyond_the_schema() -> Vec<(&'static str, Value)> {
    cases! {
        "one component by both names in subset" => with("/subset", json!(["kO", "kappa_o"]));
        "a subset component that is not perturbed" => with("/subset", json!(["kO", "cO"]));
        "only null sigmas" => with("/noise/sigma", json!({"kO": null}));
        "solve.target differing from target" => set(with("/solve", json!({"vary": "kappa_a", "target": 7.0})), "/target", json!(6.0));
        "logspace levels that repeat" => with("/levels", json!({"logspace": [-1, -1, 3]}));
        "logspace levels that underflow" => with("/levels", json!({"logspace": [-400, -300, 2]}));
        "a level whose variance underflows" => with("/levels", json!([1e-300]));
        "too many part files" => set(set(with("/shots", json!(1_000_000_000u64)), "/chunk", json!(1)), "/seed", json!(1));
        "chunk x trials over 10^6 rows" => set(sequence(gem()), "/chunk", json!(200_000));
        "a correlation that is not square" => correlated(json!([[1.0, 0.5], [0.5]]));
        "a correlation that is not positive definite" => with("/noise", json!({"sigma": {"kO": 1e-4, "kA": 1e-4}, "correlation": [[1.0, 1.0], [1.0, 1.0]]}));
        "a keyed correlation of a component with itself" => correlated(json!({"y_p0": {"y_p0": 0.5}}));
        "a keyed correlation of an unperturbed component" => correlated(json!({"y_p0": {"c_o": 0.5}}));
        "a keyed pair given twice, differing" => correlated(json!({"y_p0": {"kappa_a": 0.5}, "kappa_a": {"y_p0": 0.4}}));
        "a gem_view component outside the subset" => set(set(correlated(Value::Null), "/subset", json!(["y_p0", "kappa_a"])), "/report/gem_view", json!(["y_p0", "kappa_a", "c_a"]));
        "gem_view naming one component twice" => set(correlated(Value::Null), "/report/gem_view", json!(["y_p0", "yP0", "c_a"]));
        "two controllers of one name" => sequence(json!([{"name": "a", "law": "none"}, {"name": "a", "law": "none"}]));
        "a sequence perturbing a component outside the subset" => set(sequence(gem()), "/subset", json!(["kappa_o"]));
        "a solve without a solution" => with("/solve", json!({"vary": "y_p0", "target": 7.0}));
        "a q* that cannot be shot" => with("/q_star/y_p0", json!(2.5));
        "damping above 1e12" => with("/q_star/c_o", json!(1e13));
        "rtol above 1e-6" => with("/rtol", json!(0.5));
        "sigma scaling with a zero sigma" => set(with("/noise/sigma", json!({"kappa_o": 1e-4, "c_o": 0.0})), "/scale", json!("sigma"));
    }
}

// ----------------------------------------------------------------- tests

#[test]
fn the_committed_schema_is_what_airgem_schema_prints() {
    let o = airgem(&["schema"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let committed = fs::read(repo().join("docs/manifest.schema.json")).unwrap_or_default();
    assert!(
        o.stdout == committed,
        "docs/manifest.schema.json differs from `airgem schema`: regenerate it with \
         `cargo run -p airgem-runner -- schema --out docs/manifest.schema.json`"
    );
    assert_eq!(
        serde_json::from_slice::<Value>(&o.stdout).unwrap(),
        manifest_schema()
    );
}

#[test]
fn schema_out_writes_what_it_prints() {
    let tmp = tempfile::TempDir::new().unwrap();
    let file = tmp.path().join("s.json");
    let o = airgem(&["schema", "--out", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(fs::read(&file).unwrap(), airgem(&["schema"]).stdout);
    let o = airgem(&["schema", "--out", "/nonexistent/airgem/s.json"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
}

#[test]
fn the_schema_names_airgem_and_its_version() {
    let s = manifest_schema();
    let version = env!("CARGO_PKG_VERSION");
    assert_eq!(s["$schema"], "https://json-schema.org/draft/2020-12/schema");
    assert!(s["$id"].as_str().unwrap().contains(version), "{}", s["$id"]);
    let title = s["title"].as_str().unwrap();
    assert!(
        title.contains("airgem") && title.contains(version),
        "{title}"
    );
    assert_known_keywords(&s, "#");
}

#[test]
fn every_field_has_a_description_and_every_struct_refuses_unknown_fields() {
    let s = manifest_schema();
    let mut objects = vec![("(root)".to_string(), &s)];
    for (name, d) in s["$defs"].as_object().unwrap() {
        assert!(
            d.get("description").is_some(),
            "$defs/{name} has no description"
        );
        objects.push((name.clone(), d));
    }
    for (name, o) in objects {
        let Some(properties) = o.get("properties").and_then(Value::as_object) else {
            continue;
        };
        assert_eq!(o["additionalProperties"], json!(false), "{name}");
        for (field, p) in properties {
            assert!(
                p.get("description")
                    .and_then(Value::as_str)
                    .is_some_and(|d| !d.is_empty()),
                "{name}.{field} has no description"
            );
        }
    }
}

#[test]
fn shipped_manifests_name_the_schema_and_are_valid_under_it() {
    let schema = manifest_schema();
    let dir = repo().join("experiments");
    let mut n = 0;
    for e in fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("json") {
            continue;
        }
        let m: Value = serde_json::from_str(&fs::read_to_string(&p).unwrap()).unwrap();
        assert_eq!(m["$schema"], SHIPPED_SCHEMA_PATH, "{}", p.display());
        assert!(dir.join(SHIPPED_SCHEMA_PATH).is_file());
        assert_eq!(errors(&schema, &m), Vec::<String>::new(), "{}", p.display());
        n += 1;
    }
    assert!(n >= 7, "{n} shipped manifests");
}

#[test]
fn the_dollar_schema_key_is_no_part_of_the_manifest() {
    let plain = Manifest::parse(&base().to_string()).unwrap();
    for v in [json!(SHIPPED_SCHEMA_PATH), json!("x"), json!("")] {
        let m = Manifest::parse(&with("/$schema", v).to_string()).unwrap();
        assert_eq!(m, plain);
        assert_eq!(m.canonical_text(), plain.canonical_text());
        assert_eq!(m.hash(), plain.hash());
        assert_eq!(m.identity_hash(), plain.identity_hash());
        assert!(!m.canonical_text().contains("$schema"));
    }
    let e = Manifest::parse(&with("/$schema", json!(3)).to_string()).unwrap_err();
    assert_eq!(e.path, "$schema", "{e}");
}

#[test]
fn the_schema_accepts_every_manifest_the_parser_accepts() {
    let schema = manifest_schema();
    for (what, m) in accepted() {
        if what.contains("prepare refuses") {
            Manifest::parse(&m.to_string()).unwrap_or_else(|e| panic!("{what}: {e}"));
        } else {
            assert_eq!(parser(&m), Ok(()), "{what}: {m}");
        }
        assert_eq!(errors(&schema, &m), Vec::<String>::new(), "{what}: {m}");
    }
}

#[test]
fn the_schema_refuses_unknown_fields_wrong_types_unknown_names_and_its_rules() {
    let schema = manifest_schema();
    for (what, m) in refused() {
        assert!(parser(&m).is_err(), "{what}: the parser accepts {m}");
        assert!(
            !errors(&schema, &m).is_empty(),
            "{what}: the schema accepts {m}"
        );
    }
}

#[test]
fn the_rules_the_schema_cannot_state_are_the_parsers() {
    let schema = manifest_schema();
    for (what, m) in beyond_the_schema() {
        assert!(parser(&m).is_err(), "{what}: the parser accepts {m}");
        assert_eq!(
            errors(&schema, &m),
            Vec::<String>::new(),
            "{what}: the schema now refuses it: move it to refused()"
        );
    }
}

#[test]
fn the_schema_defaults_are_the_parsers() {
    let schema = manifest_schema();
    let plain = Manifest::parse(&base().to_string()).unwrap();
    let mut n = 0;
    let sections = [
        ("", &schema["properties"]),
        ("/noise", &schema["$defs"]["Noise"]["properties"]),
    ];
    for (prefix, properties) in sections {
        for (field, p) in properties.as_object().unwrap() {
            let Some(d) = p.get("default") else { continue };
            let m = with(&format!("{prefix}/{field}"), d.clone());
            assert_eq!(
                Manifest::parse(&m.to_string()).unwrap(),
                plain,
                "{prefix}/{field}: {d}"
            );
            n += 1;
        }
    }
    assert!(n >= 8, "{n} defaults");
}

#[test]
fn the_schema_names_are_the_parsers() {
    let schema = manifest_schema();
    let names = |v: &Value| -> Vec<String> {
        v["enum"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|x| x.as_str().map(str::to_string))
            .collect()
    };
    let accepts = |what: &str, m: Value| {
        Manifest::parse(&m.to_string()).unwrap_or_else(|e| panic!("{what}: {e}"));
    };
    let components = names(&schema["$defs"]["ComponentName"]);
    // The line task's 7, the plane task's x_p0 and the plan's 5 of the
    // predictive and hybrid schemes, each by both names.
    assert_eq!(components.len(), 26);
    let plan = airgem_core::task::driven::PLAN_COMPONENTS;
    for c in &components {
        let plane_only = c == "x_p0" || c == "xP0";
        let plan_only = plan.iter().any(|p| p.name == c || p.short == c);
        if plan_only {
            let base = set_field(
                with("/scheme", json!("predictive")),
                "/noise/sigma",
                json!({"thOf": 1e-4, "tf": 1e-4}),
            );
            accepts(
                c,
                set_field(base.clone(), &format!("/q_star/{c}"), json!(0.5)),
            );
            accepts(c, set_field(base, "/solve", json!({"vary": c})));
            let e = Manifest::parse(&with(&format!("/q_star/{c}"), json!(0.1)).to_string())
                .unwrap_err()
                .to_string();
            assert!(e.contains("not a component of the line task"), "{e}");
        } else if plane_only {
            let base = set_field(
                with("/goal", json!("plane")),
                "/noise/sigma",
                json!({"kO": 1e-4, "kA": 1e-4}),
            );
            accepts(
                c,
                set_field(base.clone(), &format!("/q_star/{c}"), json!(0.1)),
            );
            let solve = set_field(base, "/solve", json!({"vary": [c, "kappa_a"]}));
            accepts(c, solve);
            // The line task has no such component, and says so.
            let e = Manifest::parse(&with(&format!("/q_star/{c}"), json!(0.1)).to_string())
                .unwrap_err()
                .to_string();
            assert!(e.contains("not a component of the line task"), "{e}");
        } else {
            accepts(c, with("/solve", json!({"vary": c})));
            accepts(c, with(&format!("/q_star/{c}"), json!(0.5)));
        }
    }
    let properties: Vec<String> = schema["$defs"]["Components"]["properties"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    let mut sorted = components.clone();
    sorted.sort();
    assert_eq!(
        properties, sorted,
        "the components' keys are the component names"
    );
    let schemes = names(&schema["properties"]["scheme"]);
    assert_eq!(schemes, ["impedance", "predictive", "hybrid"]);
    for k in &schemes {
        let m = set_field(
            with("/scheme", json!(k)),
            "/noise/sigma",
            json!({"y_p0": 1e-4}),
        );
        accepts(k, m);
    }
    for m in names(&schema["properties"]["model"]) {
        accepts(&m, with("/model", json!(m)));
    }
    for d in names(&schema["$defs"]["Noise"]["properties"]["distribution"]) {
        accepts(&d, with("/noise/distribution", json!(d)));
    }
    for s in names(&schema["$defs"]["Scale"]["anyOf"][0]) {
        accepts(&s, with("/scale", json!(s)));
    }
    for l in names(&schema["properties"]["linearization"]) {
        accepts(&l, with("/linearization", json!(l)));
    }
    let laws = names(&schema["$defs"]["Controller"]["properties"]["law"]);
    assert_eq!(laws, ["gem", "lq", "none"]);
    for c in [
        json!({"name": "c", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.5}),
        json!({"name": "c", "law": "lq", "alpha": 1.0, "beta": 1.0, "lambda": 1.0}),
        json!({"name": "c", "law": "none"}),
    ] {
        let m = sequence(json!([c]));
        accepts(c["law"].as_str().unwrap(), m.clone());
        assert_eq!(errors(&schema, &m), Vec::<String>::new(), "{c}");
    }
}
