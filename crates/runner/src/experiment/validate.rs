//! The semantic validation of a manifest, field group by field group, in
//! the order the errors are reported: name, model, operating point, noise,
//! levels, design, chunk, scale, subset, execution noise, linearization,
//! tolerances, report.

use crate::experiment::error::{err, finite, ManifestError};
use crate::experiment::manifest::{
    Design, Linearization, Manifest, ReportSpec, SolveSpec, DEFAULT_ATOL, DEFAULT_CHUNK,
    DEFAULT_RTOL, DEFAULT_TARGET, MAX_CHUNK, MAX_LEVELS, MAX_NAME, MAX_PARTS, MAX_SHOTS,
};
use crate::experiment::noise::NoiseSpec;
use crate::experiment::raw::{RawLevels, RawLogspace, RawManifest, RawScale};
use crate::experiment::sequence::{check_sequence_subset, SequenceSpec};
use airgem_core::gem::Scaling;
use airgem_core::model::ModelKind;
use airgem_core::task::{Component, TaskVector, N_TASK};

impl Manifest {
    /// The manifest `raw` means, or the first thing wrong with it.
    pub(crate) fn validate(raw: RawManifest) -> Result<Manifest, ManifestError> {
        // `$schema` names the JSON Schema for editors: any string is
        // accepted and dropped here, so it is no part of the manifest.
        let _ = &raw.schema;
        let name = name(raw.name.clone())?;
        let model = model(raw.model.as_deref())?;
        let (q_star, target, solve) = operating_point(&raw)?;
        let noise = NoiseSpec::validate(&raw.noise, "noise")?;
        let sigma = noise.sigma;
        let levels = levels(raw.levels)?;
        let design = design(raw.shots, &raw.sequence)?;
        let chunk = chunk(raw.chunk, &design, levels.len())?;
        let scale = scale(raw.scale)?;
        let subset = subset(raw.subset, &sigma)?;
        let execution_noise = match &raw.execution_noise {
            None => None,
            Some(r) => Some(NoiseSpec::validate(r, "execution_noise")?),
        };
        if let Design::Sequence(_) = design {
            check_sequence_subset(&noise, execution_noise.as_ref(), &subset)?;
        } else if execution_noise.is_some() {
            return Err(err(
                "execution_noise",
                "only a sequence experiment has execution noise (an independent shot's noise is all in 'noise')",
            ));
        }
        let linearization = linearization(raw.linearization.as_deref(), &design)?;
        let (rtol, atol) = tolerances(raw.rtol, raw.atol)?;
        let report = match raw.report {
            Some(r) => ReportSpec::validate(r, &subset)?,
            None => ReportSpec::default(),
        };
        Ok(Manifest {
            name,
            description: raw.description,
            model,
            q_star,
            solve,
            target,
            noise,
            execution_noise,
            levels,
            design,
            seed: raw.seed,
            scale,
            subset,
            linearization,
            rtol,
            atol,
            chunk,
            report,
        })
    }
}

/// `name`: it names the output folder.
fn name(name: String) -> Result<String, ManifestError> {
    if name.is_empty()
        || name.len() > MAX_NAME
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
        || name.starts_with('.')
    {
        return Err(err("name", "must be 1-100 characters of [A-Za-z0-9._-], not starting with '.' (it names the output folder)"));
    }
    Ok(name)
}
/// `model`.
fn model(model: Option<&str>) -> Result<ModelKind, ManifestError> {
    let model = match model {
        None => ModelKind::default(),
        Some(m) => m
            .parse()
            .map_err(|e: airgem_core::model::UnknownModel| err("model", e.to_string()))?,
    };
    Ok(model)
}
/// `q_star`, `target` and `solve`.
fn operating_point(
    raw: &RawManifest,
) -> Result<(TaskVector, f64, Option<SolveSpec>), ManifestError> {
    let mut q_star = TaskVector::TABLE3;
    if let Some(q) = &raw.q_star {
        for (c, v) in Component::ALL.iter().zip(q.to_array()) {
            if let Some(v) = v {
                q_star.set(*c, finite(&format!("q_star.{}", c.name()), v)?);
            }
        }
    }
    let target = finite("target", raw.target.unwrap_or(DEFAULT_TARGET))?;
    if let (Some(t), Some(st)) = (raw.target, raw.solve.as_ref().and_then(|s| s.target)) {
        if t != st {
            return Err(err(
                "solve.target",
                format!("{st} differs from target {t}: q* is solved for the experiment's target, so give it once (as 'target')"),
            ));
        }
    }
    let solve = match &raw.solve {
        None => None,
        Some(s) => Some(SolveSpec {
            target: finite("solve.target", s.target.unwrap_or(target))?,
            vary: s
                .vary
                .parse()
                .map_err(|e: airgem_core::task::UnknownComponent| {
                    err("solve.vary", e.to_string())
                })?,
        }),
    };
    Ok((q_star, target, solve))
}
/// `levels`: a list, or a logspace.
fn levels(levels: RawLevels) -> Result<Vec<f64>, ManifestError> {
    let levels = match levels {
        RawLevels::List(v) => {
            if v.is_empty() {
                return Err(err("levels", "needs at least one noise level"));
            }
            if v.len() > MAX_LEVELS {
                return Err(err(
                    "levels",
                    format!("{} levels is more than {MAX_LEVELS}", v.len()),
                ));
            }
            for (i, x) in v.iter().enumerate() {
                let path = format!("levels[{i}]");
                if finite(&path, *x)? < 0.0 {
                    return Err(err(
                        path,
                        format!("{x} is negative: a noise multiplier must be >= 0"),
                    ));
                }
                if let Some(j) = v[..i].iter().position(|y| y == x) {
                    return Err(err(path, format!("{x} repeats levels[{j}]")));
                }
            }
            v
        }
        RawLevels::Logspace(RawLogspace {
            logspace: (a, b, n),
        }) => {
            finite("levels.logspace[0]", a)?;
            finite("levels.logspace[1]", b)?;
            if !(n.is_finite() && n >= 1.0 && n.fract() == 0.0 && n <= MAX_LEVELS as f64) {
                return Err(err(
                    "levels.logspace[2]",
                    format!("{n} is not a whole number of levels between 1 and {MAX_LEVELS}"),
                ));
            }
            let n = n as usize;
            let out: Vec<f64> = (0..n)
                .map(|i| {
                    let e = if n == 1 {
                        a
                    } else {
                        a + (b - a) * i as f64 / (n - 1) as f64
                    };
                    10f64.powf(e)
                })
                .collect();
            if out.windows(2).any(|w| w[0] == w[1]) {
                return Err(err(
                    "levels.logspace",
                    "the exponents give repeated levels (from = to with more than one level?)",
                ));
            }
            if let Some(i) = out.iter().position(|x| !x.is_finite() || *x == 0.0) {
                return Err(err(
                    "levels.logspace",
                    format!("level {i} = {} is not a usable multiplier", out[i]),
                ));
            }
            out
        }
    };
    Ok(levels)
}
/// `shots` or `sequence`.
fn design(
    shots: Option<u64>,
    sequence: &Option<crate::experiment::sequence::RawSequence>,
) -> Result<Design, ManifestError> {
    let design = match (shots, sequence) {
        (Some(_), Some(_)) => {
            return Err(err(
                "sequence",
                "give either shots (independent shots) or a sequence section (trial sequences), not both",
            ))
        }
        (None, None) => {
            return Err(err(
                "shots",
                "missing: give shots (independent shots per level) or a sequence section",
            ))
        }
        (Some(0), None) => return Err(err("shots", "must be > 0")),
        (Some(n), None) if n > MAX_SHOTS => {
            return Err(err("shots", "more than 10^12 shots per level"))
        }
        (Some(n), None) => Design::Shots(n),
        (None, Some(seq)) => Design::Sequence(SequenceSpec::validate(seq)?),
    };
    Ok(design)
}
/// `chunk`, within the caps on rows per file and on part files.
fn chunk(raw_chunk: Option<u64>, design: &Design, levels: usize) -> Result<u64, ManifestError> {
    let (units, rows_per_unit, unit, units_field) = match &design {
        Design::Shots(n) => (*n, 1, "shots", "shots"),
        Design::Sequence(q) => (q.sequences, q.trials, "sequences", "sequence.sequences"),
    };
    let groups = levels as u64
        * match &design {
            Design::Shots(_) => 1,
            Design::Sequence(q) => q.controllers.len() as u64,
        };
    let chunk = raw_chunk.unwrap_or_else(|| match design {
        Design::Shots(n) => (*n).min(DEFAULT_CHUNK),
        Design::Sequence(q) => q.default_chunk(),
    });
    if chunk == 0 {
        return Err(err("chunk", "must be > 0"));
    }
    if chunk.saturating_mul(rows_per_unit) > MAX_CHUNK {
        return Err(err(
            "chunk",
            format!("{chunk} {unit} per file make more than {MAX_CHUNK} rows (a part is held in memory while it is written)"),
        ));
    }
    let parts = groups.saturating_mul(units.div_ceil(chunk));
    if parts > MAX_PARTS {
        return Err(err(
            if raw_chunk.is_some() { "chunk" } else { units_field },
            format!(
                "{groups} partitions of {units} {unit} in files of {chunk} make {parts} part files, more than {MAX_PARTS}: give a larger chunk",
            ),
        ));
    }
    Ok(chunk)
}
/// `scale`.
fn scale(scale: Option<RawScale>) -> Result<Scaling, ManifestError> {
    let scale = match scale {
        None => Scaling::default(),
        Some(RawScale::Name(s)) => Scaling::parse_name(&s)
            .map_err(|e| err("scale", format!("{e}, or a list of 7 numbers")))?,
        Some(RawScale::Vector(v)) => {
            if v.len() != N_TASK {
                return Err(err(
                    "scale",
                    format!("an explicit scale needs 7 numbers, got {}", v.len()),
                ));
            }
            let mut s = [0.0; N_TASK];
            for (i, x) in v.iter().enumerate() {
                let path = format!("scale[{i}]");
                if finite(&path, *x)? <= 0.0 {
                    return Err(err(path, format!("{x}: scales must be > 0")));
                }
                s[i] = *x;
            }
            Scaling::Explicit(s)
        }
    };
    Ok(scale)
}
/// `subset`: perturbed components, each once (default: every perturbed one).
fn subset(
    subset: Option<Vec<String>>,
    sigma: &[Option<f64>; N_TASK],
) -> Result<Vec<Component>, ManifestError> {
    let subset = match subset {
        None => Component::ALL
            .into_iter()
            .filter(|c| sigma[c.index()].is_some())
            .collect(),
        Some(names) => {
            let mut out = Vec::new();
            for (i, n) in names.iter().enumerate() {
                let c: Component =
                    n.parse()
                        .map_err(|e: airgem_core::task::UnknownComponent| {
                            err(format!("subset[{i}]"), e.to_string())
                        })?;
                if out.contains(&c) {
                    return Err(err(format!("subset[{i}]"), format!("{c} is listed twice")));
                }
                out.push(c);
            }
            if out.is_empty() {
                return Err(err("subset", "must name at least one component"));
            }
            if let Some((i, c)) = out
                .iter()
                .enumerate()
                .find(|(_, c)| sigma[c.index()].is_none())
            {
                return Err(err(
                    format!("subset[{i}]"),
                    format!("{c} is not perturbed (it has no noise.sigma), so it has no spread to split"),
                ));
            }
            out.sort();
            out
        }
    };
    Ok(subset)
}
/// `linearization`.
fn linearization(lin: Option<&str>, design: &Design) -> Result<Linearization, ManifestError> {
    let linearization = match lin {
        None => Linearization::QStar,
        Some(l) => Linearization::ALL
            .into_iter()
            .find(|k| k.name() == l)
            .ok_or_else(|| {
                err(
                    "linearization",
                    format!(
                        "unknown value '{}' (expected \"q_star\" or \"sample_mean\")",
                        l.escape_debug()
                    ),
                )
            })?,
    };
    if matches!(design, Design::Sequence(_)) && linearization == Linearization::SampleMean {
        return Err(err(
            "linearization",
            "a sequence experiment splits every trial at q* (its controllers use the GEM normal at q*): leave 'linearization' out",
        ));
    }
    Ok(linearization)
}
/// `rtol` and `atol`.
fn tolerances(rtol: Option<f64>, atol: Option<f64>) -> Result<(f64, f64), ManifestError> {
    let rtol = finite("rtol", rtol.unwrap_or(DEFAULT_RTOL))?;
    if !(rtol > 0.0 && rtol < 1.0) {
        return Err(err("rtol", format!("{rtol} must be in (0, 1)")));
    }
    let atol = finite("atol", atol.unwrap_or(DEFAULT_ATOL))?;
    if atol <= 0.0 {
        return Err(err("atol", format!("{atol} must be > 0")));
    }
    Ok((rtol, atol))
}
