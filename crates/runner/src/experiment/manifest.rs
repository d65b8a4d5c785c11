//! Experiment manifests: parsing with field paths in every error, semantic
//! validation, defaults, the canonical form and its hash.

use crate::experiment::disturbance::DisturbanceSpec;
pub use crate::experiment::error::ManifestError;
use crate::experiment::error::{decode_text, err, require_object};
use crate::experiment::noise::NoiseSpec;
use crate::experiment::raw::{RawLevels, RawManifest, RawReport};
use crate::experiment::sequence::{Controller, SequenceSpec};
use airgem_core::gem::Scaling;
use airgem_core::model::ModelKind;
use airgem_core::scheme::Scheme;
use airgem_core::task::plane::Plane;
use airgem_core::task::{TaskKind, TaskSpec};
use serde_json::{json, Value};

/// How the report draws the experiment (the manifest's `report` section).
/// Presentation only: it is left out of [`Manifest::hash`] and
/// [`Manifest::identity`], so changing it never changes the rows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReportSpec {
    /// The three subset components of the GEM view (Figures 4-5), in task
    /// order; `None`: the report chooses.
    pub gem_view: Option<[usize; 3]>,
}

impl ReportSpec {
    /// Validate the raw section against the GEM subset: `gem_view` names
    /// exactly three distinct known components, each in `subset`.
    pub(crate) fn validate(
        raw: RawReport,
        subset: &[usize],
        spec: &'static TaskSpec,
    ) -> Result<ReportSpec, ManifestError> {
        let Some(names) = raw.gem_view else {
            return Ok(ReportSpec::default());
        };
        if names.len() != 3 {
            return Err(err(
                "report.gem_view",
                format!(
                    "needs exactly 3 components of the subset, got {}",
                    names.len()
                ),
            ));
        }
        let mut view = Vec::with_capacity(3);
        for (i, n) in names.iter().enumerate() {
            let path = format!("report.gem_view[{i}]");
            let c = spec.index(n).map_err(|e| err(&path, e.to_string()))?;
            let name = spec.components[c].name;
            if view.contains(&c) {
                return Err(err(path, format!("{name} is listed twice")));
            }
            if !subset.contains(&c) {
                return Err(err(
                    path,
                    format!("{name} is not in the subset, so the GEM view cannot show it"),
                ));
            }
            view.push(c);
        }
        view.sort();
        Ok(ReportSpec {
            gem_view: Some([view[0], view[1], view[2]]),
        })
    }

    /// The canonical JSON of the section; `None` when nothing is set.
    fn canonical(&self, spec: &'static TaskSpec) -> Option<Value> {
        self.gem_view.map(
            |v| json!({"gem_view": v.iter().map(|&c| spec.components[c].name).collect::<Vec<_>>()}),
        )
    }
}

/// Replace m components so that the goal at q* is the target.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveSpec {
    /// Target (m numbers, the goal's units).
    pub target: Vec<f64>,
    /// The free components (positions in q), one per goal component, in
    /// the order given.
    pub vary: Vec<usize>,
}

/// Where the GEM normal of the UCM split is taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Linearization {
    /// At the operating point q* (the default; the per-shot columns always use it).
    QStar,
    /// At each level's sample mean of q, as standard UCM does (one extra
    /// exact gradient per level, in the summary).
    SampleMean,
}

impl Linearization {
    /// Both, the default first (the names the manifest accepts, and the
    /// schema's list).
    pub const ALL: [Linearization; 2] = [Linearization::QStar, Linearization::SampleMean];

    /// The manifest name: `q_star` or `sample_mean`.
    pub fn name(self) -> &'static str {
        match self {
            Linearization::QStar => "q_star",
            Linearization::SampleMean => "sample_mean",
        }
    }
}

/// A validated manifest with every default filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    /// Experiment name (also the default output folder name).
    pub name: String,
    /// Free-text description.
    pub description: Option<String>,
    /// The task's goal (`goal`).
    pub task: TaskKind,
    /// The control scheme (`scheme`): with the goal it makes the task
    /// ([`Manifest::spec`]).
    pub scheme: Scheme,
    /// The plane task's constants (the defaults for the line task, which
    /// has none; only the plane task's are part of the manifest).
    pub plane: Plane,
    /// Dynamics model.
    pub model: ModelKind,
    /// Operating point before any solve, SI, in task order (n).
    pub q_star: Vec<f64>,
    /// Optional solve for m components.
    pub solve: Option<SolveSpec>,
    /// The target, the goal's units (m numbers: y_T, or (x_T, y_T)).
    pub target: Vec<f64>,
    /// The noise of every shot, or the process noise w of every trial.
    pub noise: NoiseSpec,
    /// A sequence experiment's execution noise η (executed and observed,
    /// not carried to the next trial); `None`: none.
    pub execution_noise: Option<NoiseSpec>,
    /// Noise multipliers, one per level (of both noises).
    pub levels: Vec<f64>,
    /// Independent shots, or trial sequences.
    pub design: Design,
    /// Master seed.
    pub seed: u64,
    /// Axis scaling for the GEM split (a named one).
    pub scale: Scaling,
    /// Explicit scales (n, SI) instead of `scale`, when given.
    pub explicit_scale: Option<Vec<f64>>,
    /// Components of the GEM split (positions in q, in task order;
    /// default: the perturbed ones).
    pub subset: Vec<usize>,
    /// Where the UCM split's normal is taken.
    pub linearization: Linearization,
    /// Integrator relative tolerance.
    pub rtol: f64,
    /// Integrator absolute tolerance.
    pub atol: f64,
    /// Units per output file: shots, or whole sequences.
    pub chunk: u64,
    /// Unexpected disturbances on a fraction of the shots.
    pub disturbance: Option<DisturbanceSpec>,
    /// How the report draws the experiment (not part of its identity).
    pub report: ReportSpec,
}

/// What an experiment runs.
#[derive(Clone, Debug, PartialEq)]
pub enum Design {
    /// This many independent shots per level.
    Shots(u64),
    /// Closed-loop trial sequences under each controller at each level.
    Sequence(SequenceSpec),
}

/// Default shots per output file.
pub const DEFAULT_CHUNK: u64 = 2000;
/// Default target y_T, m.
pub const DEFAULT_TARGET: f64 = 7.0;
/// Default integrator relative tolerance.
pub const DEFAULT_RTOL: f64 = 1e-10;
/// Default integrator absolute tolerance.
pub const DEFAULT_ATOL: f64 = 1e-10;
/// Most characters of an experiment's name.
pub const MAX_NAME: usize = 100;
/// Most shots per level.
pub const MAX_SHOTS: u64 = 1_000_000_000_000;
/// Most shots per output file.
pub const MAX_CHUNK: u64 = 1_000_000;
/// Most noise levels.
pub const MAX_LEVELS: usize = 10_000;
/// Most part files in one experiment (levels × files per level).
pub const MAX_PARTS: u64 = 1_000_000;

/// The top-level fields whose value, when not null, is a JSON object.
const OBJECT_FIELDS: [&str; 7] = [
    "noise",
    "disturbance",
    "q_star",
    "solve",
    "execution_noise",
    "sequence",
    "report",
];

/// What `levels` must be.
const LEVELS_EXPECTED: &str =
    "expected a list of multipliers or {\"logspace\": [from_exp, to_exp, count]}";

impl Manifest {
    /// Parse and validate a manifest from JSON text.
    pub fn parse(text: &str) -> Result<Manifest, ManifestError> {
        // Syntax first, so a syntax error is reported as one, with its
        // line and column, and the field it interrupted when that is known
        // (a `NaN` token for a number, say).
        if let Err(e) = serde_json::from_str::<serde::de::IgnoredAny>(text) {
            if e.is_syntax() || e.is_eof() {
                let de = &mut serde_json::Deserializer::from_str(text);
                let at = serde_path_to_error::deserialize::<_, Value>(&mut *de)
                    .err()
                    .map(|pe| pe.path().to_string())
                    .unwrap_or_default();
                let field = at
                    .split('.')
                    .take_while(|seg| *seg != "?" && !seg.is_empty())
                    .collect::<Vec<_>>()
                    .join(".");
                return Err(err(field, format!("not valid JSON: {e}")));
            }
        }
        let de = &mut serde_json::Deserializer::from_str(text);
        let raw: RawManifest = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner().to_string();
            let msg = if inner.contains("did not match any variant of untagged enum RawLevels") {
                LEVELS_EXPECTED.to_string()
            } else if inner.contains("did not match any variant of untagged enum RawScale") {
                "expected \"nominal\", \"sigma\", \"unit\" or a list of 7 positive numbers"
                    .to_string()
            } else {
                inner
            };
            err(
                if path == "." {
                    "(root)".to_string()
                } else {
                    path
                },
                msg,
            )
        })?;
        de.end()
            .map_err(|e| err("(root)", format!("unexpected text after the manifest: {e}")))?;
        // serde's derive also reads structs from JSON arrays: insist on
        // objects wherever the manifest has one (as its schema says).
        let value: Value = serde_json::from_str(text).map_err(|e| err("(root)", e.to_string()))?;
        require_object(&value, "(root)")?;
        for key in OBJECT_FIELDS {
            if let Some(v) = value.get(key).filter(|v| !v.is_null()) {
                require_object(v, key)?;
            }
        }
        for section in ["noise", "execution_noise"] {
            if let Some(v) = value.get(section).and_then(|s| s.get("sigma")) {
                require_object(v, &format!("{section}.sigma"))?;
            }
        }
        if let Some(Value::Array(controllers)) = value.pointer("/sequence/controllers") {
            for (i, c) in controllers.iter().enumerate() {
                require_object(c, &format!("sequence.controllers[{i}]"))?;
            }
        }
        if value.get("levels").is_some_and(Value::is_array)
            && matches!(raw.levels, RawLevels::Logspace(_))
        {
            return Err(err("levels", LEVELS_EXPECTED));
        }
        Manifest::validate(raw)
    }

    /// [`Manifest::parse`] of a file's bytes: UTF-8, with or without a
    /// byte-order mark (which is skipped); UTF-16 and UTF-32 files and bytes
    /// that are not UTF-8 are refused with what was found and where.
    pub fn parse_bytes(bytes: &[u8]) -> Result<Manifest, ManifestError> {
        Manifest::parse(decode_text(bytes)?)
    }

    /// The canonical JSON form: every default filled in, levels expanded,
    /// keys sorted. Two manifests that mean the same experiment have the same
    /// canonical form (and hash).
    pub fn canonical(&self) -> Value {
        let spec = self.spec();
        let comps = |v: &[f64]| -> Value {
            Value::Object(
                spec.components
                    .iter()
                    .zip(v)
                    .map(|(c, x)| (c.name.to_string(), Value::from(*x)))
                    .collect(),
            )
        };
        let scale = match &self.explicit_scale {
            Some(s) => json!(s),
            None => json!(self.scale.to_string()),
        };
        // The line task's target and solve are numbers and its goal is not
        // written, so its canonical form (and hash) is what it was before
        // tasks were values.
        let target = |t: &[f64]| match self.task {
            TaskKind::Line => json!(t[0]),
            TaskKind::Plane => json!(t),
        };
        let mut v = json!({
            "name": self.name,
            "description": self.description,
            "model": self.model.name(),
            "q_star": comps(&self.q_star),
            "solve": self.solve.as_ref().map(|s| json!({
                "target": target(&s.target),
                "vary": match self.task {
                    TaskKind::Line => json!(spec.components[s.vary[0]].name),
                    TaskKind::Plane => json!(s.vary.iter().map(|&i| spec.components[i].name).collect::<Vec<_>>()),
                },
            })),
            "target": target(&self.target),
            "noise": self.noise.canonical(spec),
            "levels": self.levels,
            "seed": self.seed,
            "scale": scale,
            "subset": self.subset.iter().map(|&i| spec.components[i].name).collect::<Vec<_>>(),
            "linearization": self.linearization.name(),
            "rtol": self.rtol,
            "atol": self.atol,
            "chunk": self.chunk,
        });
        // The impedance scheme is not written, so the canonical form (and
        // hash) of every manifest without a scheme is what it was before
        // schemes.
        if let (Scheme::Predictive | Scheme::Hybrid, Some(m)) = (self.scheme, v.as_object_mut()) {
            m.insert("scheme".to_string(), json!(self.scheme.name()));
        }
        if let (TaskKind::Plane, Some(m)) = (self.task, v.as_object_mut()) {
            m.insert("goal".to_string(), json!(self.task.name()));
            let p = &self.plane;
            m.insert(
                "plane".to_string(),
                json!({
                    "mallet_radius": p.mallet_radius,
                    "puck_radius": p.puck_radius,
                    "contact_friction": p.contact_friction,
                    "rails": p.rails.map(|r| json!({
                        "x": r.x,
                        "y_max": r.y_max,
                        "restitution": r.restitution,
                        "friction": r.friction,
                    })),
                }),
            );
        }
        if let Some(m) = v.as_object_mut() {
            if let Some(r) = self.report.canonical(spec) {
                m.insert("report".to_string(), r);
            }
            match &self.design {
                Design::Shots(n) => {
                    m.insert("shots".to_string(), json!(n));
                }
                Design::Sequence(q) => {
                    m.insert("sequence".to_string(), q.canonical());
                }
            }
            if let Some(e) = &self.execution_noise {
                m.insert("execution_noise".to_string(), e.canonical(spec));
            }
            if let Some(d) = &self.disturbance {
                m.insert("disturbance".to_string(), d.canonical());
            }
        }
        v
    }

    /// The perturbed components (those with a sigma), in task order: the
    /// order of `correlation`'s rows and columns.
    pub fn perturbed(&self) -> Vec<usize> {
        self.noise.perturbed()
    }

    /// The scaling's name as recorded (`nominal`, …, or `explicit[…]`).
    pub fn scale_name(&self) -> String {
        match &self.explicit_scale {
            Some(s) => format!("explicit{s:?}"),
            None => self.scale.to_string(),
        }
    }

    /// The units per partition that the plan tiles into part files: shots
    /// per level, or sequences per controller and level.
    pub fn units(&self) -> u64 {
        match &self.design {
            Design::Shots(n) => *n,
            Design::Sequence(q) => q.sequences,
        }
    }

    /// Rows per unit of the plan: 1 for a shot, the trials of a sequence.
    pub fn rows_per_unit(&self) -> u64 {
        self.sequence().map_or(1, |q| q.trials)
    }

    /// The sequence section of a sequence experiment.
    pub fn sequence(&self) -> Option<&SequenceSpec> {
        match &self.design {
            Design::Shots(_) => None,
            Design::Sequence(q) => Some(q),
        }
    }

    /// The controllers of a sequence experiment (none for shots).
    pub fn controllers(&self) -> &[Controller] {
        self.sequence().map_or(&[], |q| &q.controllers)
    }

    /// The plan of the experiment's part files.
    pub fn plan(&self) -> crate::experiment::plan::Plan {
        crate::experiment::plan::Plan::new(
            self.controllers().len().max(1),
            self.levels.len(),
            self.units(),
            self.chunk,
        )
    }

    /// Compact canonical JSON text.
    pub fn canonical_text(&self) -> String {
        self.canonical().to_string()
    }

    /// `fnv1a64:<16 hex digits>` of the canonical text without
    /// `description` and `report` (free text and presentation never change
    /// an experiment).
    pub fn hash(&self) -> String {
        let mut v = self.canonical();
        if let Some(m) = v.as_object_mut() {
            m.remove("description");
            m.remove("report");
        }
        format!("fnv1a64:{:016x}", fnv1a64(v.to_string().as_bytes()))
    }

    /// The fields that determine the rows of every shot or trial: the
    /// canonical form without `name`, `description`, `report`, `levels`,
    /// `shots`, `sequence.sequences` and `linearization`. Two manifests
    /// with the same identity produce the same rows for every (level
    /// multiplier, shot index) they share, so a dataset can grow by more
    /// shots per level or by levels appended to the list.
    pub fn identity(&self) -> Value {
        let mut v = self.canonical();
        if let Some(m) = v.as_object_mut() {
            for k in [
                "name",
                "description",
                "report",
                "levels",
                "shots",
                "linearization",
            ] {
                m.remove(k);
            }
            if let Some(Value::Object(q)) = m.get_mut("sequence") {
                q.remove("sequences");
            }
        }
        v
    }

    /// `fnv1a64:<16 hex digits>` of the compact [`Manifest::identity`].
    pub fn identity_hash(&self) -> String {
        format!(
            "fnv1a64:{:016x}",
            fnv1a64(self.identity().to_string().as_bytes())
        )
    }

    /// How `self` (stored) differs from `other`, as far as extending a
    /// dataset goes: `Ok(())` if `other` holds every row of `self` (same
    /// identity, `self.levels` a prefix of `other.levels`, no fewer shots),
    /// otherwise the differing fields.
    pub fn extension_to(&self, other: &Manifest) -> Result<(), Vec<String>> {
        let mut why = Vec::new();
        let (a, b) = (self.identity(), other.identity());
        let mut keys: Vec<&String> = a
            .as_object()
            .map(|m| m.keys().collect())
            .unwrap_or_default();
        keys.sort();
        for k in keys {
            if a.get(k) != b.get(k) {
                why.push(k.clone());
            }
        }
        // The hints on growing a dataset apply only when nothing else
        // differs: another experiment cannot be grown into this one.
        let same_identity = why.is_empty();
        let hint = |h: &str| {
            if same_identity {
                format!(" ({h})")
            } else {
                String::new()
            }
        };
        if !other.levels.starts_with(&self.levels) {
            why.push(format!(
                "levels{}",
                hint("only appending levels extends a dataset")
            ));
        }
        if other.units() < self.units() {
            why.push(match self.design {
                Design::Shots(_) => {
                    format!(
                        "shots{}",
                        hint("only more shots per level extend a dataset")
                    )
                }
                Design::Sequence(_) => format!(
                    "sequence.sequences{}",
                    hint("only more sequences extend a dataset")
                ),
            });
        }
        if why.is_empty() {
            Ok(())
        } else {
            Err(why)
        }
    }

    /// Number of output files per partition (level, or controller and level).
    pub fn chunks_per_level(&self) -> u64 {
        self.units().div_ceil(self.chunk)
    }
}

/// The 64-bit FNV-1a hash.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
#[path = "manifest_tests.rs"]
mod tests;
