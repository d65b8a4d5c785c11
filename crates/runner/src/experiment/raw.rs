//! The manifest as it is read: the serde input types, with every field
//! optional that has a default. [`validate`](crate::experiment::validate)
//! turns them into a [`Manifest`](crate::experiment::manifest::Manifest).

use crate::experiment::noise::RawNoise;
use crate::experiment::sequence::RawSequence;
use airgem_core::task::N_TASK;
use serde::Deserialize;

/// Seven optional numbers keyed by component name (canonical or short).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawComponents {
    #[serde(alias = "kO")]
    pub(crate) kappa_o: Option<f64>,
    #[serde(alias = "cO")]
    pub(crate) c_o: Option<f64>,
    #[serde(alias = "kA")]
    pub(crate) kappa_a: Option<f64>,
    #[serde(alias = "cA")]
    pub(crate) c_a: Option<f64>,
    #[serde(alias = "thO0")]
    pub(crate) theta_o0: Option<f64>,
    #[serde(alias = "thA0")]
    pub(crate) theta_a0: Option<f64>,
    #[serde(alias = "yP0")]
    pub(crate) y_p0: Option<f64>,
}

impl RawComponents {
    pub(crate) fn to_array(&self) -> [Option<f64>; N_TASK] {
        [
            self.kappa_o,
            self.c_o,
            self.kappa_a,
            self.c_a,
            self.theta_o0,
            self.theta_a0,
            self.y_p0,
        ]
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSolve {
    pub(crate) target: Option<f64>,
    pub(crate) vary: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLogspace {
    pub(crate) logspace: (f64, f64, f64),
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawLevels {
    List(Vec<f64>),
    Logspace(RawLogspace),
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawScale {
    Name(String),
    Vector(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawManifest {
    pub(crate) name: String,
    pub(crate) description: Option<String>,
    pub(crate) model: Option<String>,
    pub(crate) q_star: Option<RawComponents>,
    pub(crate) solve: Option<RawSolve>,
    pub(crate) target: Option<f64>,
    pub(crate) noise: RawNoise,
    pub(crate) execution_noise: Option<RawNoise>,
    pub(crate) levels: RawLevels,
    pub(crate) shots: Option<u64>,
    pub(crate) sequence: Option<RawSequence>,
    pub(crate) seed: u64,
    pub(crate) scale: Option<RawScale>,
    pub(crate) subset: Option<Vec<String>>,
    pub(crate) linearization: Option<String>,
    pub(crate) rtol: Option<f64>,
    pub(crate) atol: Option<f64>,
    pub(crate) chunk: Option<u64>,
    pub(crate) report: Option<RawReport>,
}

/// The manifest's optional `report` section: how the report draws the
/// experiment. Not part of the experiment's hash or identity.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawReport {
    pub(crate) gem_view: Option<Vec<String>>,
}
