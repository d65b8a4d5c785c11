//! A manifest's `sequence` section: closed-loop trial sequences instead of
//! independent shots. S sequences of N trials run under each controller at
//! each level; trial k + 1 starts from the trial k executed, corrected by
//! the controller's law (the model is stated in docs/statistics.md, §7
//! "Inter-trial error correction").

use crate::experiment::error::{err, finite, ManifestError};
use crate::experiment::noise::NoiseSpec;
use crate::experiment::schema::{self, LawName};
use schemars::JsonSchema;
use serde::Deserialize;
use serde_json::{json, Value};

/// Most trials per sequence.
pub const MAX_TRIALS: u64 = 1_000_000;
/// Most sequences per controller and level.
pub const MAX_SEQUENCES: u64 = 1_000_000_000;
/// Most controllers.
pub const MAX_CONTROLLERS: usize = 100;
/// Rows (trials) a default part file holds at most: the default chunk is
/// this many trials' worth of whole sequences (at least one).
pub const DEFAULT_PART_TRIALS: u64 = 16_000;

/// Most characters of a controller's name.
pub const MAX_CONTROLLER_NAME: usize = 40;
/// A gain must lie in [0, this): beyond it the linear loop is unstable.
pub const MAX_GAIN: f64 = 2.0;
/// Each law by its manifest name, with the parameters it takes (all of
/// them required; a parameter of another law is refused).
pub const LAWS: [(&str, &[&str]); 3] = [
    ("gem", &["normal_gain", "tangent_gain"]),
    ("lq", &["alpha", "beta", "lambda"]),
    ("none", &[]),
];

/// The raw JSON of the section.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    rename = "Sequence",
    description = "Closed-loop trial sequences: S sequences of N trials under each controller at \
                   each level."
)]
pub(crate) struct RawSequence {
    /// Trials per sequence, N: 2 to 10^6. Trial k + 1 starts from the trial
    /// k executed, corrected by the controller's law.
    #[schemars(range(min = 2, max = MAX_TRIALS))]
    trials: u64,
    /// Sequences per controller and level, S: 1 to 10^9. More sequences
    /// extend a dataset, as more shots do.
    #[schemars(range(min = 1, max = MAX_SEQUENCES))]
    sequences: u64,
    /// The controllers (1 to 100, distinct names); each runs every
    /// sequence at every level.
    #[schemars(length(min = 1, max = MAX_CONTROLLERS))]
    controllers: Vec<RawController>,
}

/// The raw JSON of one controller: every law's fields are optional here,
/// and [`Controller::validate`] insists on exactly those of its law.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    rename = "Controller",
    description = "A named correction law between trials (d: the scaled deviation of the \
                   executed trial from q*, e: its goal error, g_s: the scaled gradient, \
                   n = g_s/|g_s|, P_T = I − nnᵀ). Each law takes exactly its own parameters.",
    transform = schema::law_parameters
)]
struct RawController {
    /// The controller's name, 1-40 characters of [A-Za-z0-9._-], not
    /// starting with '.': it names the partition `controller=<name>`.
    #[schemars(length(min = 1, max = MAX_CONTROLLER_NAME), regex(pattern = schema::NAME_PATTERN))]
    name: String,
    /// The law: `gem` (u = −γ_P (e/|g_s|) n − γ_T P_T d, with
    /// `normal_gain` and `tangent_gain`), `lq` (the one-step optimal
    /// control of the linearised model, with weights `alpha`, `beta` and
    /// `lambda`) or `none` (no correction: a random walk).
    #[schemars(with = "LawName")]
    law: String,
    /// `gem`: γ_P, the gain on the goal error (normal to the GEM),
    /// dimensionless, in [0, 2).
    #[schemars(range(min = 0.0), extend("exclusiveMaximum" = MAX_GAIN))]
    normal_gain: Option<f64>,
    /// `gem`: γ_T, the gain on the deviation along the GEM, dimensionless,
    /// in [0, 2).
    #[schemars(range(min = 0.0), extend("exclusiveMaximum" = MAX_GAIN))]
    tangent_gain: Option<f64>,
    /// `lq`: α, the weight of the squared goal error e² (per m²), >= 0.
    #[schemars(range(min = 0.0))]
    alpha: Option<f64>,
    /// `lq`: β, the weight of the squared correction |u|², >= 0; `beta`
    /// and `lambda` are not both 0.
    #[schemars(range(min = 0.0))]
    beta: Option<f64>,
    /// `lq`: λ, the weight of the squared next deviation |d_next|², >= 0.
    #[schemars(range(min = 0.0))]
    lambda: Option<f64>,
}

/// A controller's correction law between trials (d the scaled deviation
/// of the executed trial from q*, e its goal error, g_s the scaled
/// gradient, n = g_s/|g_s|, P_T = I − nnᵀ). For a goal of m > 1
/// components, with the scaled Jacobian J_s = Σ_i σ_i u_i v_iᵀ, the normal
/// part acts per normal direction: u = −Σ_i γ_P,i v_i (u_iᵀe)/σ_i − γ_T P_T d
/// (for `gem` every γ_P,i = γ_P, so the normal part is −γ_P J_s⁺ e; for m = 1
/// it is the line law below, u_1 = 1 and v_1 = n).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// u = −γ_P (e/|g_s|) n − γ_T P_T d, gains dimensionless in [0, 2).
    Gem {
        /// γ_P, the gain on the goal error (normal to the GEM).
        normal_gain: f64,
        /// γ_T, the gain on the deviation along the GEM.
        tangent_gain: f64,
    },
    /// The one-step optimal control of the linearised model with weights
    /// α on e², β on |u|² and λ on |d_next|²: the `gem` law with the gains
    /// of [`Law::gains`].
    Lq {
        /// α, weight of the squared goal error (per m²).
        alpha: f64,
        /// β, weight of the squared correction (per unit of u squared).
        beta: f64,
        /// λ, weight of the squared next deviation (per unit of u squared).
        lambda: f64,
    },
    /// No correction: u = 0, a random walk.
    None,
}

impl Law {
    /// The manifest name of the law.
    pub fn name(self) -> &'static str {
        match self {
            Law::Gem { .. } => "gem",
            Law::Lq { .. } => "lq",
            Law::None => "none",
        }
    }

    /// The gains (γ_P, γ_T) the law applies, for sensitivity |g_s| (m per
    /// unit of u): given for `gem`, zero for `none`, and for `lq`
    /// γ_P = (α|g_s|² + λ)/(α|g_s|² + β + λ), γ_T = λ/(β + λ).
    ///
    /// For a goal of m > 1 components the sensitivity of normal direction
    /// v_i is the singular value σ_i of the scaled Jacobian, and the gain
    /// along v_i is `gains(σ_i).0` ([`Law::normal_gains`]).
    pub fn gains(self, sensitivity: f64) -> (f64, f64) {
        match self {
            Law::Gem {
                normal_gain,
                tangent_gain,
            } => (normal_gain, tangent_gain),
            Law::Lq {
                alpha,
                beta,
                lambda,
            } => lq_gains(alpha, beta, lambda, sensitivity),
            Law::None => (0.0, 0.0),
        }
    }

    /// The gain γ_P,i along each normal direction v_i, for the
    /// sensitivities σ_1..σ_m (the singular values of the scaled Jacobian,
    /// in the order of the normal basis): γ_P for every direction under
    /// `gem`, 0 under `none`, and under `lq` the one-step optimum of each
    /// direction, (ασ_i² + λ)/(ασ_i² + β + λ). For m = 1 it is
    /// `[gains(σ_1).0]`.
    pub fn normal_gains(self, sensitivities: &[f64]) -> Vec<f64> {
        sensitivities.iter().map(|s| self.gains(*s).0).collect()
    }
}

/// One named controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// Name, 1-40 characters of [A-Za-z0-9._-] (it names the partition
    /// `controller=<name>`).
    pub name: String,
    /// The correction law.
    pub law: Law,
}

/// A validated `sequence` section.
#[derive(Clone, Debug, PartialEq)]
pub struct SequenceSpec {
    /// Trials per sequence, N.
    pub trials: u64,
    /// Sequences per controller and level, S.
    pub sequences: u64,
    /// The controllers, in manifest order.
    pub controllers: Vec<Controller>,
}

/// A gain must lie in [0, [`MAX_GAIN`]): beyond it the linear loop is
/// unstable.
fn gain(path: &str, v: Option<f64>) -> Result<f64, ManifestError> {
    let v = v.ok_or_else(|| {
        err(
            path,
            "missing: the gem law needs normal_gain and tangent_gain",
        )
    })?;
    if !(0.0..MAX_GAIN).contains(&finite(path, v)?) {
        return Err(err(
            path,
            format!(
                "{v} is not in [0, 2): a gain outside it makes the trial-to-trial loop unstable"
            ),
        ));
    }
    Ok(v)
}

/// An lq weight must be finite and >= 0.
fn weight(path: &str, v: Option<f64>) -> Result<f64, ManifestError> {
    let v = v.ok_or_else(|| err(path, "missing: the lq law needs alpha, beta and lambda"))?;
    if finite(path, v)? < 0.0 {
        return Err(err(path, format!("{v} is negative: a weight must be >= 0")));
    }
    Ok(v)
}

impl Controller {
    fn validate(raw: &RawController, path: &str) -> Result<Controller, ManifestError> {
        let name = &raw.name;
        if name.is_empty()
            || name.len() > MAX_CONTROLLER_NAME
            || name.starts_with('.')
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
        {
            return Err(err(
                format!("{path}.name"),
                "must be 1-40 characters of [A-Za-z0-9._-], not starting with '.' (it names the folder controller=<name>)",
            ));
        }
        let given = [
            ("normal_gain", raw.normal_gain.is_some()),
            ("tangent_gain", raw.tangent_gain.is_some()),
            ("alpha", raw.alpha.is_some()),
            ("beta", raw.beta.is_some()),
            ("lambda", raw.lambda.is_some()),
        ];
        let allowed: &[&str] = LAWS
            .iter()
            .find(|(law, _)| *law == raw.law)
            .map(|(_, parameters)| *parameters)
            .ok_or_else(|| {
                err(
                    format!("{path}.law"),
                    format!(
                        "unknown law '{}' (expected \"gem\", \"lq\" or \"none\")",
                        raw.law.escape_debug()
                    ),
                )
            })?;
        if let Some((field, _)) = given.iter().find(|(f, g)| *g && !allowed.contains(f)) {
            return Err(err(
                format!("{path}.{field}"),
                format!("the {} law has no {field}", raw.law),
            ));
        }
        let law = match raw.law.as_str() {
            "gem" => Law::Gem {
                normal_gain: gain(&format!("{path}.normal_gain"), raw.normal_gain)?,
                tangent_gain: gain(&format!("{path}.tangent_gain"), raw.tangent_gain)?,
            },
            "lq" => {
                let alpha = weight(&format!("{path}.alpha"), raw.alpha)?;
                let beta = weight(&format!("{path}.beta"), raw.beta)?;
                let lambda = weight(&format!("{path}.lambda"), raw.lambda)?;
                if beta + lambda == 0.0 {
                    return Err(err(
                        format!("{path}.lambda"),
                        "beta and lambda are both 0: the tangent gain lambda/(beta + lambda) is undefined",
                    ));
                }
                Law::Lq {
                    alpha,
                    beta,
                    lambda,
                }
            }
            _ => Law::None,
        };
        Ok(Controller {
            name: name.clone(),
            law,
        })
    }

    /// The canonical JSON of the controller.
    fn canonical(&self) -> Value {
        match self.law {
            Law::Gem {
                normal_gain,
                tangent_gain,
            } => {
                json!({"name": self.name, "law": "gem", "normal_gain": normal_gain, "tangent_gain": tangent_gain})
            }
            Law::Lq {
                alpha,
                beta,
                lambda,
            } => {
                json!({"name": self.name, "law": "lq", "alpha": alpha, "beta": beta, "lambda": lambda})
            }
            Law::None => json!({"name": self.name, "law": "none"}),
        }
    }
}

impl SequenceSpec {
    /// Validate the raw section.
    pub(crate) fn validate(raw: &RawSequence) -> Result<SequenceSpec, ManifestError> {
        if !(2..=MAX_TRIALS).contains(&raw.trials) {
            return Err(err(
                "sequence.trials",
                format!(
                    "{} is not between 2 and {MAX_TRIALS} trials per sequence",
                    raw.trials
                ),
            ));
        }
        if !(1..=MAX_SEQUENCES).contains(&raw.sequences) {
            return Err(err(
                "sequence.sequences",
                format!("{} is not between 1 and {MAX_SEQUENCES}", raw.sequences),
            ));
        }
        if raw.controllers.is_empty() || raw.controllers.len() > MAX_CONTROLLERS {
            return Err(err(
                "sequence.controllers",
                format!(
                    "needs 1 to {MAX_CONTROLLERS} controllers, got {}",
                    raw.controllers.len()
                ),
            ));
        }
        let mut controllers: Vec<Controller> = Vec::with_capacity(raw.controllers.len());
        for (i, c) in raw.controllers.iter().enumerate() {
            let path = format!("sequence.controllers[{i}]");
            let c = Controller::validate(c, &path)?;
            if let Some(j) = controllers.iter().position(|o| o.name == c.name) {
                return Err(err(
                    format!("{path}.name"),
                    format!("'{}' repeats the name of controllers[{j}]", c.name),
                ));
            }
            controllers.push(c);
        }
        Ok(SequenceSpec {
            trials: raw.trials,
            sequences: raw.sequences,
            controllers,
        })
    }

    /// The canonical JSON of the section.
    pub fn canonical(&self) -> Value {
        json!({
            "trials": self.trials,
            "sequences": self.sequences,
            "controllers": self.controllers.iter().map(Controller::canonical).collect::<Vec<_>>(),
        })
    }

    /// The default sequences per part file: whole sequences worth at most
    /// [`DEFAULT_PART_TRIALS`] trials (at least one), no more than there are.
    pub fn default_chunk(&self) -> u64 {
        (DEFAULT_PART_TRIALS / self.trials)
            .max(1)
            .min(self.sequences)
    }
}

/// The gains (γ_P, γ_T) implied by the one-step optimal control of the
/// linearised model (for m > 1, of each normal direction v_i with its σ_i
/// as the sensitivity: the cost separates over the directions, since
/// |e_{k+1}|² = Σ_i (u_iᵀe_k + σ_i v_iᵀu)² for the linearised goal) for
/// weights α on the squared goal error e², β on the squared correction
/// |u|² and λ on the squared trial-to-trial change |d|² (each weight per
/// unit of its squared quantity), with the sensitivity
/// |g_s| (goal units per unit of the scaled coordinates):
/// γ_P = (α|g_s|² + λ)/(α|g_s|² + β + λ) for the coordinate along g_s, and
/// γ_T = λ/(β + λ) for a coordinate along the goal-equivalent manifold
/// (both dimensionless; γ_T is NaN when β = λ = 0, where any tangent gain is
/// optimal).
pub fn lq_gains(alpha: f64, beta: f64, lambda: f64, sensitivity: f64) -> (f64, f64) {
    let a = alpha * sensitivity * sensitivity;
    ((a + lambda) / (a + beta + lambda), lambda / (beta + lambda))
}

/// In a sequence experiment the controller acts on the subset's scaled
/// coordinates, so every component either noise perturbs must be in it:
/// noise outside it would accumulate from trial to trial, uncorrected.
pub(crate) fn check_sequence_subset(
    noise: &NoiseSpec,
    execution: Option<&NoiseSpec>,
    subset: &[usize],
    task: &'static airgem_core::task::TaskSpec,
) -> Result<(), ManifestError> {
    let sections =
        std::iter::once(("noise", noise)).chain(execution.map(|e| ("execution_noise", e)));
    for (section, spec) in sections {
        if let Some(i) = spec.perturbed().into_iter().find(|c| !subset.contains(c)) {
            let c = task.components[i].name;
            return Err(err(
                format!("{section}.sigma.{c}"),
                format!("{c} is not in the subset: in a sequence experiment the controller corrects the subset's coordinates only, so noise on {c} would accumulate uncorrected"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lq_gains_limits_and_a_hand_case() {
        assert_eq!(lq_gains(2.0, 0.0, 0.5, 3.0), (1.0, 1.0));
        assert_eq!(lq_gains(2.0, 1.0, 0.0, 3.0), (18.0 / 19.0, 0.0));
        let (p, t) = lq_gains(2.0, 1.0, 0.5, 3.0);
        assert!((p - 18.5 / 19.5).abs() < 1e-15 && (t - 1.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn normal_gains_are_per_direction_and_the_line_gain_for_one_direction() {
        let lq = Law::Lq {
            alpha: 2.0,
            beta: 1.0,
            lambda: 0.5,
        };
        // σ = 3 and σ = 0.5: (2·9 + 0.5)/(2·9 + 1.5) and (0.5 + 0.5)/(0.5 + 1.5).
        let g = lq.normal_gains(&[3.0, 0.5]);
        assert!((g[0] - 18.5 / 19.5).abs() < 1e-15 && (g[1] - 0.5).abs() < 1e-15);
        assert_eq!(lq.normal_gains(&[3.0]), vec![lq.gains(3.0).0]);
        let gem = Law::Gem {
            normal_gain: 0.7,
            tangent_gain: 0.1,
        };
        assert_eq!(gem.normal_gains(&[3.0, 0.5]), vec![0.7, 0.7]);
        assert_eq!(Law::None.normal_gains(&[3.0, 0.5]), vec![0.0, 0.0]);
    }
}
