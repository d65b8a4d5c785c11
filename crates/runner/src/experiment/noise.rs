//! A manifest's noise section (`noise`, and `execution_noise` of a sequence
//! experiment): parsing with field paths, validation, the canonical form,
//! and its resolution into a [`NoiseModel`] at the operating point.

use crate::experiment::error::{err, finite, ManifestError};
use crate::experiment::raw::RawComponents;
use crate::experiment::schema::{self, DistributionName, Sigma};
use crate::experiment::task::TaskNoise;
use crate::experiment::validate::not_a_component;
use crate::experiment::PrepareError;
use airgem_core::task::TaskSpec;
use airgem_sampler::Distribution;
use schemars::JsonSchema;
use serde::Deserialize;
use serde_json::{json, Value};
use std::collections::BTreeMap;

/// The raw JSON of a noise section.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    rename = "Noise",
    description = "A noise section: the distribution, the noise scale of each perturbed component \
                   at multiplier 1, and their correlation.",
    transform = schema::noise_rules
)]
pub(crate) struct RawNoise {
    /// The shape of the noise: `gaussian` (q = q* + m·σ·z, correlated if
    /// `correlation` is given); `uniform01` (the thesis's Appendix C,
    /// q* + m·σ·U with U uniform on [0, 1): σ is the interval's width and
    /// the noise has mean σ/2); `lognormal` (q = q*·exp(m·σ·z), keeps the
    /// sign of q*; σ is the dimensionless std of ln|q|, so not `relative`);
    /// `truncated_gaussian` (the Gaussian redrawn to keep the sign of q*; σ
    /// is the std before truncation). m is the level's multiplier. Only
    /// `gaussian` takes a correlation. Default: `gaussian`.
    #[serde(default = "default_distribution")]
    #[schemars(with = "DistributionName", extend("default" = default_distribution().name()))]
    distribution: Distribution,
    /// The noise scale σ_i per component at multiplier 1: a standard
    /// deviation in the component's SI unit (the interval's width for
    /// `uniform01`, dimensionless for `lognormal`), or a fraction of
    /// |q*_i| when `relative`. Each >= 0; a component left out is not
    /// perturbed, and at least one must be.
    #[schemars(with = "Sigma")]
    sigma: RawComponents,
    /// Whether `sigma` is a fraction of |q*_i| (dimensionless). Not with
    /// `lognormal`. Default: false.
    #[serde(default)]
    relative: bool,
    /// The correlation of the perturbed components (`gaussian` only): a
    /// symmetric positive-definite matrix whose rows and columns are the
    /// perturbed components in task order (κ_O, c_O, κ_A, c_A, θ_O0, θ_A0,
    /// y_P0), or pairs keyed by name, `{"kappa_o": {"kappa_a": 0.8}}`
    /// (pairs not named are 0). Default: none (independent components).
    correlation: Option<RawCorrelation>,
}

/// `noise.correlation`: a matrix over the perturbed components in task
/// order, or pairs keyed by name (`{"kappa_o": {"kappa_a": 0.8}}`).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(untagged)]
#[schemars(rename = "Correlation")]
enum RawCorrelation {
    /// Rows of correlations, dimensionless, over the perturbed components
    /// in task order.
    Matrix(Vec<Vec<f64>>),
    /// Correlations of pairs of distinct perturbed components, each pair
    /// once (or twice with the same value).
    Keyed(
        #[schemars(schema_with = "schema::keyed_correlation")]
        BTreeMap<String, BTreeMap<String, f64>>,
    ),
}

fn default_distribution() -> Distribution {
    Distribution::Gaussian
}

/// A validated noise section.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseSpec {
    /// Noise distribution.
    pub distribution: Distribution,
    /// Noise std (or uniform width) per component as given (SI, or a
    /// fraction of |q*_i| when `relative`), in task order (n); `None` = not
    /// perturbed.
    pub sigma: Vec<Option<f64>>,
    /// Whether `sigma` is a fraction of |q*_i|.
    pub relative: bool,
    /// Correlation over the perturbed components, in task order.
    pub correlation: Option<Vec<Vec<f64>>>,
}

impl NoiseSpec {
    /// Validate the section found at field path `path` (`noise` or
    /// `execution_noise`); every error names the field at fault.
    pub(crate) fn validate(
        raw: &RawNoise,
        path: &str,
        spec: &'static TaskSpec,
    ) -> Result<NoiseSpec, ManifestError> {
        if raw.relative && raw.distribution == Distribution::Lognormal {
            return Err(err(
                format!("{path}.relative"),
                "lognormal sigma is already relative (the std of ln|q|): leave 'relative' out",
            ));
        }
        let sigma = raw
            .sigma
            .for_task(spec)
            .map_err(|name| err(format!("{path}.sigma.{name}"), not_a_component(name, spec)))?;
        for (c, s) in spec.components.iter().zip(&sigma) {
            if let Some(s) = *s {
                let p = format!("{path}.sigma.{}", c.name);
                if finite(&p, s)? < 0.0 {
                    return Err(err(
                        p,
                        format!("{s} is negative: a standard deviation must be >= 0"),
                    ));
                }
            }
        }
        if sigma.iter().all(Option::is_none) {
            return Err(err(
                format!("{path}.sigma"),
                "no component is perturbed: give at least one sigma",
            ));
        }
        let perturbed: Vec<usize> = (0..spec.n()).filter(|&i| sigma[i].is_some()).collect();
        let correlation = match &raw.correlation {
            None => None,
            Some(RawCorrelation::Matrix(m)) => {
                for (i, row) in m.iter().enumerate() {
                    for (j, v) in row.iter().enumerate() {
                        finite(&format!("{path}.correlation[{i}][{j}]"), *v)?;
                    }
                }
                Some(m.clone())
            }
            Some(RawCorrelation::Keyed(k)) => Some(keyed_correlation(
                k,
                &perturbed,
                spec,
                &format!("{path}.correlation"),
            )?),
        };
        Ok(NoiseSpec {
            distribution: raw.distribution,
            sigma,
            relative: raw.relative,
            correlation,
        })
    }

    /// The perturbed components (those with a sigma), in task order: the
    /// order of `correlation`'s rows and columns.
    pub fn perturbed(&self) -> Vec<usize> {
        (0..self.sigma.len())
            .filter(|&i| self.sigma[i].is_some())
            .collect()
    }

    /// The canonical JSON of the section, keyed by `spec`'s names.
    pub fn canonical(&self, spec: &'static TaskSpec) -> Value {
        let sigma: serde_json::Map<String, Value> = spec
            .components
            .iter()
            .zip(&self.sigma)
            .filter_map(|(c, s)| s.map(|x| (c.name.to_string(), Value::from(x))))
            .collect();
        json!({
            "distribution": self.distribution.name(),
            "sigma": sigma,
            "relative": self.relative,
            "correlation": self.correlation,
        })
    }

    /// The noise model at the operating point `q_star` and the absolute
    /// noise scale per component at multiplier 1 (SI; 0 where not
    /// perturbed). Errors name fields under `path`.
    pub fn resolve(
        &self,
        spec: &'static TaskSpec,
        q_star: &[f64],
        path: &'static str,
    ) -> Result<(TaskNoise, Vec<f64>), PrepareError> {
        let (sigma_path, corr_path) = match path {
            "execution_noise" => ("execution_noise.sigma", "execution_noise.correlation"),
            _ => ("noise.sigma", "noise.correlation"),
        };
        let sigma_opt: Vec<Option<f64>> = self
            .sigma
            .iter()
            .zip(q_star)
            .map(|(s, q)| s.map(|s| if self.relative { s * q.abs() } else { s }))
            .collect();
        if let Some(rows) = &self.correlation {
            if rows.iter().any(|r| r.len() != rows.len()) {
                return Err(PrepareError {
                    path: corr_path,
                    message: "must be a square matrix (every row as long as the number of rows)"
                        .into(),
                });
            }
        }
        let correlation = self.correlation.as_ref().map(|rows| {
            let n = rows.len();
            nalgebra::DMatrix::from_fn(n, n, |i, j| rows[i][j])
        });
        let noise = TaskNoise::for_task(spec, self.distribution, &sigma_opt, correlation).map_err(
            |(in_sigma, message)| PrepareError {
                path: if in_sigma { sigma_path } else { corr_path },
                message,
            },
        )?;
        Ok((noise, sigma_opt.iter().map(|s| s.unwrap_or(0.0)).collect()))
    }
}

/// The keyed correlation as the matrix over the `perturbed` components in
/// task order: 1 on the diagonal, 0 for pairs not named, each named pair
/// in both triangles (a pair named twice must agree).
fn keyed_correlation(
    keyed: &BTreeMap<String, BTreeMap<String, f64>>,
    perturbed: &[usize],
    spec: &'static TaskSpec,
    path: &str,
) -> Result<Vec<Vec<f64>>, ManifestError> {
    let n = perturbed.len();
    let mut m = vec![vec![0.0; n]; n];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let mut set = vec![vec![false; n]; n];
    let section = path.split('.').next().unwrap_or("noise");
    let slot = |p: &str, name: &str| -> Result<usize, ManifestError> {
        let c = spec.index(name).map_err(|e| err(p, e.to_string()))?;
        perturbed.iter().position(|q| *q == c).ok_or_else(|| {
            err(
                p,
                format!(
                    "{} is not perturbed (no {section}.sigma for it), so it has no correlation",
                    spec.components[c].name
                ),
            )
        })
    };
    for (a, row) in keyed {
        let i = slot(&format!("{path}.{a}"), a)?;
        for (b, v) in row {
            let p = format!("{path}.{a}.{b}");
            let j = slot(&p, b)?;
            finite(&p, *v)?;
            if i == j {
                return Err(err(
                    p,
                    "a component's correlation with itself is 1: give pairs of distinct components",
                ));
            }
            if set[i][j] && m[i][j] != *v {
                return Err(err(
                    p,
                    format!("{v} contradicts {} given for the same pair", m[i][j]),
                ));
            }
            m[i][j] = *v;
            m[j][i] = *v;
            set[i][j] = true;
            set[j][i] = true;
        }
    }
    Ok(m)
}
