//! The semantic validation of a manifest, field group by field group, in
//! the order the errors are reported: name, model, operating point, noise,
//! levels, design, chunk, scale, subset, execution noise, linearization,
//! tolerances, report.

use crate::experiment::disturbance::DisturbanceSpec;
use crate::experiment::error::{err, finite, ManifestError};
use crate::experiment::manifest::{
    Design, Linearization, Manifest, ReportSpec, SolveSpec, DEFAULT_ATOL, DEFAULT_CHUNK,
    DEFAULT_RTOL, DEFAULT_TARGET, MAX_CHUNK, MAX_LEVELS, MAX_NAME, MAX_PARTS, MAX_SHOTS,
};
use crate::experiment::noise::NoiseSpec;
use crate::experiment::raw::{
    RawLevels, RawLogspace, RawManifest, RawPlane, RawScale, RawTarget, RawVary,
};
use crate::experiment::sequence::{check_sequence_subset, SequenceSpec};
use airgem_core::gem::Scaling;
use airgem_core::model::ModelKind;
use airgem_core::scheme::Scheme;
use airgem_core::slide::Rails;
use airgem_core::task::plane::Plane;
use airgem_core::task::{Task, TaskKind, TaskSpec, TaskVector};

impl Manifest {
    /// The manifest `raw` means, or the first thing wrong with it.
    pub(crate) fn validate(raw: RawManifest) -> Result<Manifest, ManifestError> {
        // `$schema` names the JSON Schema for editors: any string is
        // accepted and dropped here, so it is no part of the manifest.
        let _ = &raw.schema;
        let name = name(raw.name.clone())?;
        let task = task(raw.goal.as_deref())?;
        let scheme = scheme(raw.scheme.as_deref())?;
        let spec = task.spec_for(scheme);
        let plane = plane(task, raw.plane.as_ref())?;
        let model = model(raw.model.as_deref())?;
        if task == TaskKind::Plane && model != ModelKind::Lagrange {
            return Err(err(
                "model",
                "the plane task runs the lagrange model only (the thesis model is the line task's reproduction)",
            ));
        }
        if scheme != Scheme::Impedance && model != ModelKind::Lagrange {
            return Err(err(
                "model",
                format!(
                    "the {scheme} scheme runs the lagrange model only (the thesis model is the impedance arm's reproduction)"
                ),
            ));
        }
        let (q_star, target, solve) = operating_point(&raw, task, scheme)?;
        let noise = NoiseSpec::validate(&raw.noise, "noise", spec)?;
        let sigma = noise.sigma.clone();
        let levels = levels(raw.levels)?;
        let design = design(raw.shots, &raw.sequence)?;
        let chunk = chunk(raw.chunk, &design, levels.len())?;
        let (scale, explicit_scale) = scale(raw.scale, spec)?;
        let subset_given = raw.subset.is_some();
        let subset = subset(raw.subset, &sigma, spec)?;
        if subset.len() < spec.m() {
            return Err(err(
                if subset_given { "subset" } else { "noise.sigma" },
                format!(
                    "the GEM subset has {} component(s) but the {} task's goal has {}: perturb and split at least {} components",
                    subset.len(),
                    spec.name,
                    spec.m(),
                    spec.m()
                ),
            ));
        }
        let execution_noise = match &raw.execution_noise {
            None => None,
            Some(r) => Some(NoiseSpec::validate(r, "execution_noise", spec)?),
        };
        if let Design::Sequence(_) = design {
            check_sequence_subset(&noise, execution_noise.as_ref(), &subset, spec)?;
        } else if execution_noise.is_some() {
            return Err(err(
                "execution_noise",
                "only a sequence experiment has execution noise (an independent shot's noise is all in 'noise')",
            ));
        }
        let linearization = linearization(raw.linearization.as_deref(), &design)?;
        let (rtol, atol) = tolerances(raw.rtol, raw.atol)?;
        let disturbance = match &raw.disturbance {
            None => None,
            Some(d) => Some(DisturbanceSpec::validate(
                d,
                matches!(design, Design::Sequence(_)),
                model == ModelKind::Lagrange,
            )?),
        };
        let report = match raw.report {
            Some(r) => ReportSpec::validate(r, &subset, spec)?,
            None => ReportSpec::default(),
        };
        Ok(Manifest {
            name,
            description: raw.description,
            task,
            scheme,
            plane,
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
            explicit_scale,
            subset,
            linearization,
            rtol,
            atol,
            chunk,
            disturbance,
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
/// `goal`: the task.
fn task(goal: Option<&str>) -> Result<TaskKind, ManifestError> {
    match goal {
        None => Ok(TaskKind::Line),
        Some(g) => g.parse().map_err(|e: String| err("goal", e)),
    }
}

/// `scheme`: the control scheme.
fn scheme(scheme: Option<&str>) -> Result<Scheme, ManifestError> {
    match scheme {
        None => Ok(Scheme::default()),
        Some(k) => k
            .parse()
            .map_err(|e: airgem_core::scheme::UnknownScheme| err("scheme", e.to_string())),
    }
}

/// `plane`: the plane task's constants (only with `"goal": "plane"`).
fn plane(task: TaskKind, raw: Option<&RawPlane>) -> Result<Plane, ManifestError> {
    let mut p = Plane::default();
    let Some(raw) = raw else { return Ok(p) };
    if task != TaskKind::Plane {
        return Err(err(
            "plane",
            format!("the {task} task has no plane constants: give \"goal\": \"plane\" or leave 'plane' out"),
        ));
    }
    let positive = |path: &str, v: Option<f64>, default: f64| -> Result<f64, ManifestError> {
        let x = finite(path, v.unwrap_or(default))?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(err(path, format!("{x} must be > 0")))
        }
    };
    p.mallet_radius = positive("plane.mallet_radius", raw.mallet_radius, p.mallet_radius)?;
    p.puck_radius = positive("plane.puck_radius", raw.puck_radius, p.puck_radius)?;
    let mu = finite(
        "plane.contact_friction",
        raw.contact_friction.unwrap_or(0.0),
    )?;
    if mu < 0.0 {
        return Err(err("plane.contact_friction", format!("{mu} must be >= 0")));
    }
    p.contact_friction = mu;
    if let Some(r) = &raw.rails {
        let x0 = finite("plane.rails.x[0]", r.x.0)?;
        let x1 = finite("plane.rails.x[1]", r.x.1)?;
        if x0 >= x1 {
            return Err(err(
                "plane.rails.x",
                format!("[{x0}, {x1}]: x_min must be below x_max"),
            ));
        }
        let y_max = finite("plane.rails.y_max", r.y_max)?;
        let e = finite("plane.rails.restitution", r.restitution.unwrap_or(1.0))?;
        if !(0.0..=1.0).contains(&e) {
            return Err(err(
                "plane.rails.restitution",
                format!("{e} must be in [0, 1]"),
            ));
        }
        let f = finite("plane.rails.friction", r.friction.unwrap_or(0.0))?;
        if f < 0.0 {
            return Err(err("plane.rails.friction", format!("{f} must be >= 0")));
        }
        p.rails = Some(Rails {
            x: [x0, x1],
            y_max,
            restitution: e,
            friction: f,
        });
    }
    Ok(p)
}

/// A target of the task's m numbers, each finite.
fn target_of(path: &str, t: &RawTarget, task: TaskKind) -> Result<Vec<f64>, ManifestError> {
    let v = t.values();
    let m = task.spec().m();
    if v.len() != m || matches!((task, t), (TaskKind::Plane, RawTarget::Number(_))) {
        return Err(err(
            path,
            match task {
                TaskKind::Line => "the line task's target is one number, y_T (m)".to_string(),
                TaskKind::Plane => "the plane task's target is a point [x_T, y_T] (m)".to_string(),
            },
        ));
    }
    for (i, x) in v.iter().enumerate() {
        let p = if m == 1 {
            path.to_string()
        } else {
            format!("{path}[{i}]")
        };
        finite(&p, *x)?;
    }
    Ok(v)
}

/// An operating point, a target and an optional solve.
type OperatingPoint = (Vec<f64>, Vec<f64>, Option<SolveSpec>);

/// `q_star`, `target` and `solve`.
fn operating_point(
    raw: &RawManifest,
    task: TaskKind,
    scheme: Scheme,
) -> Result<OperatingPoint, ManifestError> {
    let spec = task.spec_for(scheme);
    let mut q_star = match (task, scheme) {
        (TaskKind::Line, Scheme::Impedance) => TaskVector::TABLE3.0.to_vec(),
        _ => task.default_q_for(scheme),
    };
    if let Some(q) = &raw.q_star {
        let given = q
            .for_task(spec)
            .map_err(|name| err(format!("q_star.{name}"), not_a_component(name, spec)))?;
        for ((slot, v), c) in q_star.iter_mut().zip(given).zip(spec.components) {
            if let Some(v) = v {
                *slot = finite(&format!("q_star.{}", c.name), v)?;
            }
        }
    }
    let target = match &raw.target {
        Some(t) => target_of("target", t, task)?,
        None => match task {
            TaskKind::Line => vec![DEFAULT_TARGET],
            TaskKind::Plane => Plane::default_target().to_vec(),
        },
    };
    let solve_target = match raw.solve.as_ref().and_then(|s| s.target.as_ref()) {
        Some(t) => Some(target_of("solve.target", t, task)?),
        None => None,
    };
    if let (Some(_), Some(st)) = (&raw.target, &solve_target) {
        if *st != target {
            return Err(err(
                "solve.target",
                format!("{st:?} differs from target {target:?}: q* is solved for the experiment's target, so give it once (as 'target')"),
            ));
        }
    }
    let solve = match &raw.solve {
        None => None,
        Some(s) => {
            let names = s.vary.names();
            if names.len() != spec.m() {
                return Err(err(
                    "solve.vary",
                    format!(
                        "the {} task's goal has {} component(s), so {} component(s) vary, got {}",
                        spec.name,
                        spec.m(),
                        spec.m(),
                        names.len()
                    ),
                ));
            }
            let mut vary = Vec::with_capacity(names.len());
            for (i, n) in names.iter().enumerate() {
                let path = if matches!(s.vary, RawVary::One(_)) {
                    "solve.vary".to_string()
                } else {
                    format!("solve.vary[{i}]")
                };
                let c = spec.index(n).map_err(|e| err(&path, e.to_string()))?;
                if vary.contains(&c) {
                    return Err(err(path, format!("{n} is listed twice")));
                }
                vary.push(c);
            }
            Some(SolveSpec {
                target: solve_target.unwrap_or_else(|| target.clone()),
                vary,
            })
        }
    };
    Ok((q_star, target, solve))
}

/// The message for a component name the task does not have.
pub(crate) fn not_a_component(name: &str, spec: &'static TaskSpec) -> String {
    format!(
        "{name} is not a component of the {} task (its components: {})",
        spec.name,
        spec.canonical_names()
    )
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
/// `scale`: a named scaling, or n explicit scales.
fn scale(
    scale: Option<RawScale>,
    spec: &'static TaskSpec,
) -> Result<(Scaling, Option<Vec<f64>>), ManifestError> {
    let n = spec.n();
    match scale {
        None => Ok((Scaling::default(), None)),
        Some(RawScale::Name(s)) => Scaling::parse_name(&s)
            .map(|s| (s, None))
            .map_err(|e| err("scale", format!("{e}, or a list of {n} numbers"))),
        Some(RawScale::Vector(v)) => {
            if v.len() != n {
                return Err(err(
                    "scale",
                    format!(
                        "an explicit scale of the {} task needs {n} numbers ({}), got {}",
                        spec.name,
                        spec.canonical_names(),
                        v.len()
                    ),
                ));
            }
            for (i, x) in v.iter().enumerate() {
                let path = format!("scale[{i}]");
                if finite(&path, *x)? <= 0.0 {
                    return Err(err(path, format!("{x}: scales must be > 0")));
                }
            }
            Ok((Scaling::Unit, Some(v)))
        }
    }
}
/// `subset`: perturbed components, each once (default: every perturbed
/// one), as positions in q in task order.
fn subset(
    subset: Option<Vec<String>>,
    sigma: &[Option<f64>],
    spec: &'static TaskSpec,
) -> Result<Vec<usize>, ManifestError> {
    let subset = match subset {
        None => (0..spec.n()).filter(|&i| sigma[i].is_some()).collect(),
        Some(names) => {
            let mut out = Vec::new();
            for (i, n) in names.iter().enumerate() {
                let c = spec
                    .index(n)
                    .map_err(|e| err(format!("subset[{i}]"), e.to_string()))?;
                if out.contains(&c) {
                    return Err(err(
                        format!("subset[{i}]"),
                        format!("{} is listed twice", spec.components[c].name),
                    ));
                }
                out.push(c);
            }
            if out.is_empty() {
                return Err(err("subset", "must name at least one component"));
            }
            if let Some((i, c)) = out.iter().enumerate().find(|(_, c)| sigma[**c].is_none()) {
                return Err(err(
                    format!("subset[{i}]"),
                    format!(
                        "{} is not perturbed (it has no noise.sigma), so it has no spread to split",
                        spec.components[*c].name
                    ),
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
