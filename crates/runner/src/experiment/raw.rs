//! The manifest as it is read: the serde input types, with every field
//! optional that has a default. [`validate`](crate::experiment::validate)
//! turns them into a [`Manifest`](crate::experiment::manifest::Manifest).
//!
//! The same types generate the manifest's JSON Schema
//! ([`schema`](crate::experiment::schema)): a field's doc comment is its
//! description there (what it means, its unit and its default), and the
//! `schemars` attributes state what serde cannot (names, ranges).

use crate::experiment::disturbance::RawDisturbance;
use crate::experiment::manifest::{
    Linearization, DEFAULT_ATOL, DEFAULT_RTOL, DEFAULT_TARGET, MAX_CHUNK, MAX_LEVELS, MAX_NAME,
    MAX_SHOTS,
};
use crate::experiment::noise::RawNoise;
use crate::experiment::schema::{
    self, ComponentName, LinearizationName, LogspaceCount, ModelName, PositiveNumber, ScaleName,
    SchemeName, TaskName,
};
use crate::experiment::sequence::RawSequence;
use airgem_core::gem::Scaling;
use airgem_core::model::ModelKind;
use airgem_core::task::plane::N as PLANE_N;
use airgem_core::task::{TaskSpec, N_TASK};
use schemars::JsonSchema;
use serde::Deserialize;

/// Optional numbers keyed by component name (canonical or short), over the
/// components of every task; [`RawComponents::for_task`] refuses one the
/// experiment's task does not have.
#[derive(Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    rename = "Components",
    description = "Numbers keyed by task component, each under its canonical name or its short \
                   name (never both); a component left out or null is not given. \
                   Units: the component's SI unit unless the field says otherwise.",
    transform = schema::short_component_names
)]
pub(crate) struct RawComponents {
    /// Shoulder stiffness κ_O, N m/rad.
    #[serde(alias = "kO")]
    pub(crate) kappa_o: Option<f64>,
    /// Shoulder damping c_O, N m s/rad.
    #[serde(alias = "cO")]
    pub(crate) c_o: Option<f64>,
    /// Elbow stiffness κ_A, N m/rad.
    #[serde(alias = "kA")]
    pub(crate) kappa_a: Option<f64>,
    /// Elbow damping c_A, N m s/rad.
    #[serde(alias = "cA")]
    pub(crate) c_a: Option<f64>,
    /// Shoulder rest angle θ_O0 (absolute, clockwise from +y), rad.
    #[serde(alias = "thO0")]
    pub(crate) theta_o0: Option<f64>,
    /// Elbow rest angle θ_A0 (relative, θ2 − θ1), rad.
    #[serde(alias = "thA0")]
    pub(crate) theta_a0: Option<f64>,
    /// The puck's initial x coordinate x_P0, m (the plane task only).
    #[serde(alias = "xP0")]
    pub(crate) x_p0: Option<f64>,
    /// The puck's initial position y_P0, m: on the y-axis for the line
    /// task, its y coordinate for the plane task.
    #[serde(alias = "yP0")]
    pub(crate) y_p0: Option<f64>,
    /// The plan's final shoulder angle θ_O,f (absolute), rad (the
    /// predictive and hybrid schemes).
    #[serde(alias = "thOf")]
    pub(crate) theta_o_f: Option<f64>,
    /// The plan's final elbow angle θ_A,f (relative, θ2 − θ1), rad.
    #[serde(alias = "thAf")]
    pub(crate) theta_a_f: Option<f64>,
    /// The plan's final shoulder rate ω_O,f, rad/s.
    #[serde(alias = "wOf")]
    pub(crate) omega_o_f: Option<f64>,
    /// The plan's final elbow rate ω_A,f (relative), rad/s.
    #[serde(alias = "wAf")]
    pub(crate) omega_a_f: Option<f64>,
    /// The plan's duration t_f, s.
    #[serde(alias = "tf")]
    pub(crate) t_f: Option<f64>,
}

impl RawComponents {
    /// Every field by canonical name, in declaration order.
    fn by_name(&self) -> [(&'static str, Option<f64>); 13] {
        [
            ("theta_o_f", self.theta_o_f),
            ("theta_a_f", self.theta_a_f),
            ("omega_o_f", self.omega_o_f),
            ("omega_a_f", self.omega_a_f),
            ("t_f", self.t_f),
            ("kappa_o", self.kappa_o),
            ("c_o", self.c_o),
            ("kappa_a", self.kappa_a),
            ("c_a", self.c_a),
            ("theta_o0", self.theta_o0),
            ("theta_a0", self.theta_a0),
            ("x_p0", self.x_p0),
            ("y_p0", self.y_p0),
        ]
    }

    /// The values in `spec`'s task order (n, `None` where not given), or
    /// the name of a component given that the task does not have.
    pub(crate) fn for_task(
        &self,
        spec: &'static TaskSpec,
    ) -> Result<Vec<Option<f64>>, &'static str> {
        let all = self.by_name();
        if let Some((name, _)) = all
            .iter()
            .find(|(name, v)| v.is_some() && spec.index(name).is_err())
        {
            return Err(name);
        }
        Ok(spec
            .components
            .iter()
            .map(|c| all.iter().find(|(n, _)| *n == c.name).and_then(|(_, v)| *v))
            .collect())
    }
}

/// A target: y_T (the line task) or [x_T, y_T] (the plane task), m.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(untagged)]
#[schemars(rename = "Target")]
pub(crate) enum RawTarget {
    /// The line task's y_T, m.
    Number(f64),
    /// The plane task's (x_T, y_T), m.
    Point(#[schemars(length(equal = 2))] Vec<f64>),
}

impl RawTarget {
    /// The target's numbers in goal order.
    pub(crate) fn values(&self) -> Vec<f64> {
        match self {
            RawTarget::Number(v) => vec![*v],
            RawTarget::Point(v) => v.clone(),
        }
    }
}

/// `solve.vary`: one component (the line task) or a list of m (the plane
/// task's two).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(untagged)]
#[schemars(rename = "Vary")]
pub(crate) enum RawVary {
    /// One component.
    One(#[schemars(with = "ComponentName")] String),
    /// One component per goal component, each once.
    List(#[schemars(with = "Vec<ComponentName>", extend("uniqueItems" = true))] Vec<String>),
}

impl RawVary {
    /// The names in the order given.
    pub(crate) fn names(&self) -> Vec<String> {
        match self {
            RawVary::One(s) => vec![s.clone()],
            RawVary::List(v) => v.clone(),
        }
    }
}

/// `plane`: the plane task's constants.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "PlaneConstants")]
pub(crate) struct RawPlane {
    /// The mallet's radius r_m, m, > 0. Default: 0.04815.
    pub(crate) mallet_radius: Option<f64>,
    /// The puck's radius r_p, m, > 0. Default: 0.03165.
    pub(crate) puck_radius: Option<f64>,
    /// Coulomb friction between mallet and puck, >= 0. Default: 0.
    pub(crate) contact_friction: Option<f64>,
    /// The table's rails, or null for none (the puck slides freely).
    /// Default: none.
    pub(crate) rails: Option<RawRails>,
}

/// `plane.rails`: the side rails x = x_min, x = x_max and the far rail
/// y = y_max, off which the puck bounces.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Rails")]
pub(crate) struct RawRails {
    /// The side rails [x_min, x_max], m (x_min < x_max).
    pub(crate) x: (f64, f64),
    /// The far rail y_max, m.
    pub(crate) y_max: f64,
    /// The restitution of a bounce, in [0, 1]. Default: 1.
    pub(crate) restitution: Option<f64>,
    /// Coulomb friction between puck and rail, >= 0. Default: 0.
    pub(crate) friction: Option<f64>,
}

/// `solve`: replace m components of q* so that the goal at q* is the
/// target (one for the line task, two for the plane task).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Solve")]
pub(crate) struct RawSolve {
    /// The target: y_T (line) or [x_T, y_T] (plane), m. Default: the
    /// manifest's `target`; if both are given they must be equal.
    pub(crate) target: Option<RawTarget>,
    /// The components that are varied, one per goal component (their
    /// values in `q_star` are the starting point of the search): a name
    /// for the line task, a list of two for the plane task.
    pub(crate) vary: RawVary,
}

/// `levels` as `{"logspace": [from_exp, to_exp, count]}`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Logspace")]
pub(crate) struct RawLogspace {
    /// `[from_exp, to_exp, count]`: `count` multipliers 10^e with e evenly
    /// spaced from `from_exp` to `to_exp` (one level: 10^from_exp). They
    /// must be distinct, finite and non-zero.
    #[schemars(with = "(f64, f64, LogspaceCount)")]
    pub(crate) logspace: (f64, f64, f64),
}

/// `levels`: a list of multipliers or a logspace.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(untagged)]
#[schemars(rename = "Levels")]
pub(crate) enum RawLevels {
    /// Noise multipliers, dimensionless, >= 0 and distinct.
    List(
        #[schemars(
            length(min = 1, max = MAX_LEVELS),
            inner(range(min = 0.0)),
            extend("uniqueItems" = true)
        )]
        Vec<f64>,
    ),
    /// Evenly spaced exponents of ten.
    Logspace(RawLogspace),
}

/// `scale`: a named scaling or n explicit scales.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(untagged)]
#[schemars(rename = "Scale")]
pub(crate) enum RawScale {
    /// A named scaling.
    Name(#[schemars(with = "ScaleName")] String),
    /// One scale s_i > 0 per task component in task order (7 for the line
    /// task: κ_O, c_O, κ_A, c_A, θ_O0, θ_A0, y_P0; 8 for the plane task,
    /// x_P0 before y_P0), each in its component's SI unit.
    Vector(#[schemars(with = "Vec<PositiveNumber>", length(min = N_TASK, max = PLANE_N))] Vec<f64>),
}

/// The raw JSON of a manifest.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    description = "An airgem experiment: the model, the operating point, the noise, the levels, \
                   the shots (or trial sequences) and the seed. `airgem run MANIFEST` checks and \
                   runs it; its checks are the authority where this schema says less.",
    transform = schema::manifest_rules
)]
pub(crate) struct RawManifest {
    /// The JSON Schema this file follows, for editors (e.g.
    /// `"../docs/manifest.schema.json"`). Ignored: it is no part of the
    /// experiment, its hash or its identity.
    #[serde(rename = "$schema")]
    pub(crate) schema: Option<String>,
    /// The experiment's name, 1-100 characters of [A-Za-z0-9._-], not
    /// starting with '.': it names the output folder (`results/<name>`).
    #[schemars(length(min = 1, max = MAX_NAME), regex(pattern = schema::NAME_PATTERN))]
    pub(crate) name: String,
    /// Free text. Not part of the experiment's hash or identity. Default:
    /// none.
    pub(crate) description: Option<String>,
    /// The task: `line` (the puck on the y-axis, struck along it; goal
    /// y_final) or `plane` (a puck anywhere in the plane, struck
    /// obliquely; goal the rest point (x_final, y_final)). Default: `line`.
    #[schemars(with = "Option<TaskName>", extend("default" = "line"))]
    pub(crate) goal: Option<String>,
    /// The control scheme: `impedance` (springs and dampers about rest
    /// angles, the thesis's), `predictive` (the inverse dynamics of a
    /// planned joint trajectory, feed-forward) or `hybrid` (predictive plus
    /// impedance about the plan). It sets the task's components. Default:
    /// `impedance`.
    #[schemars(with = "Option<SchemeName>", extend("default" = "impedance"))]
    pub(crate) scheme: Option<String>,
    /// The plane task's constants (only with `"goal": "plane"`). Default:
    /// every constant's default.
    pub(crate) plane: Option<RawPlane>,
    /// The dynamics model: `lagrange` (first principles) or `thesis` (the
    /// thesis's Appendix A equations as printed). Default: `lagrange`.
    #[schemars(with = "Option<ModelName>", extend("default" = ModelKind::default().name()))]
    pub(crate) model: Option<String>,
    /// The operating point q*, SI units, before any `solve`, keyed by the
    /// task's component names. A component left out takes its default: the
    /// thesis's Table 3 for the line task (κ_O 10, c_O 5, κ_A 10, c_A 5,
    /// θ_O0 0.7227, θ_A0 −1.4454, y_P0 0.4466); the same six impedance
    /// values and x_P0 0.08, y_P0 0.53 for the plane task. `airgem run` also
    /// checks each against the accepted ranges (damping at most 1e12, rest
    /// angles within ±2π, the puck reachable).
    pub(crate) q_star: Option<RawComponents>,
    /// Replace one component of q* so that f(q*) = target (Newton's method
    /// on the exact derivative). Default: none, q* as given.
    pub(crate) solve: Option<RawSolve>,
    /// The target: the stopping position y_T (line task), m, default 7.0;
    /// or the rest point [x_T, y_T] (plane task), m, default [1.5, 5.0].
    #[schemars(extend("default" = DEFAULT_TARGET))]
    pub(crate) target: Option<RawTarget>,
    /// The noise of every shot, or the process noise w of every trial of a
    /// sequence experiment (carried to the next trial).
    pub(crate) noise: RawNoise,
    /// A sequence experiment's execution noise η: executed and observed,
    /// not carried to the next trial. Same form as `noise`. Only with
    /// `sequence`. Default: none.
    pub(crate) execution_noise: Option<RawNoise>,
    /// The noise multipliers, one per level (of both noises): a list, or
    /// `{"logspace": [from_exp, to_exp, count]}`. At most 10,000 levels.
    pub(crate) levels: RawLevels,
    /// Independent shots per level, 1 to 10^12. Give either `shots` or
    /// `sequence`.
    #[schemars(range(min = 1, max = MAX_SHOTS))]
    pub(crate) shots: Option<u64>,
    /// Closed-loop trial sequences instead of independent shots. Give
    /// either `shots` or `sequence`.
    pub(crate) sequence: Option<RawSequence>,
    /// The master seed, 0 to 2^64 − 1: every shot's noise is drawn from it
    /// and the shot's place, whatever the threads or shards.
    pub(crate) seed: u64,
    /// How the task axes are scaled for the GEM split: `nominal` (s_i =
    /// |q*_i|), `nominal_angles_rad` (|q*_i|, but 1 rad for the two rest
    /// angles), `sigma` (the noise std of each component), `unit` (1 SI
    /// unit), or seven explicit scales. Default: `nominal`.
    #[schemars(extend("default" = Scaling::default().to_string()))]
    pub(crate) scale: Option<RawScale>,
    /// The components of the GEM split, each perturbed and listed once.
    /// Default: every perturbed component (those with a `noise.sigma`).
    #[schemars(
        with = "Option<Vec<ComponentName>>",
        length(min = 1),
        extend("uniqueItems" = true)
    )]
    pub(crate) subset: Option<Vec<String>>,
    /// Where the GEM normal of the UCM split is taken: `q_star` or
    /// `sample_mean` (each level's sample mean, as standard UCM does; not
    /// for a sequence experiment). Default: `q_star`.
    #[schemars(
        with = "Option<LinearizationName>",
        extend("default" = Linearization::QStar.name())
    )]
    pub(crate) linearization: Option<String>,
    /// The integrator's relative tolerance, in (0, 1); `airgem run` accepts
    /// at most 1e-6. Default: 1e-10.
    #[schemars(extend(
        "exclusiveMinimum" = 0.0,
        "exclusiveMaximum" = 1.0,
        "default" = DEFAULT_RTOL
    ))]
    pub(crate) rtol: Option<f64>,
    /// The integrator's absolute tolerance (rad, rad/s), > 0; `airgem run`
    /// accepts at most 1e-6. Default: 1e-10.
    #[schemars(extend("exclusiveMinimum" = 0.0, "default" = DEFAULT_ATOL))]
    pub(crate) atol: Option<f64>,
    /// Units per part file: shots, or whole sequences. At most 10^6 rows
    /// (shots or trials) per file and 10^6 part files in all. Default:
    /// min(shots, 2000), or as many sequences as fit in 16,000 trials.
    #[schemars(range(min = 1, max = MAX_CHUNK))]
    pub(crate) chunk: Option<u64>,
    /// Unexpected disturbances on a seeded fraction of the shots (a shot
    /// experiment of the lagrange model only): `{"load": {"mass": kg,
    /// "fraction": F}}`. A shot's selection comes from its own stream, so
    /// the task vectors are the same with and without the section. Default:
    /// none.
    pub(crate) disturbance: Option<RawDisturbance>,
    /// How the report draws the experiment. Presentation only: not part of
    /// the hash or the identity. Default: the report chooses.
    pub(crate) report: Option<RawReport>,
}

/// The manifest's optional `report` section: how the report draws the
/// experiment. Not part of the experiment's hash or identity.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Report")]
pub(crate) struct RawReport {
    /// The three subset components of the GEM view (Figures 4-5), each
    /// once. Default: the report chooses.
    #[schemars(
        with = "Option<Vec<ComponentName>>",
        length(equal = 3),
        extend("uniqueItems" = true)
    )]
    pub(crate) gem_view: Option<Vec<String>>,
}
