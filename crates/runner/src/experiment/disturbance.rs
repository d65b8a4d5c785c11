//! The manifest's unexpected disturbances (`disturbance`): a point mass at
//! the mallet that the controller does not know, and a force pulse at the
//! mallet, each on its own seeded fraction of the shots; as read,
//! validated, written in canonical form, and drawn per shot.
//!
//! Which shots are disturbed is a function of (seed, level, shot) alone,
//! drawn from the shot's own disturbance stream
//! ([`airgem_sampler::disturbance_draw`]), never from the stream of its
//! task vector: a manifest with a disturbance draws exactly the task
//! vectors of the same manifest without one, so the disturbed and
//! undisturbed shots of a level are matched in their per-movement noise.
//!
//! Invariant: a manifest without `disturbance` has no such field in its
//! canonical form (so its hash, rows and every output are what they were
//! before disturbances), and every shot's selection is the same whatever
//! the threads, shards or resumes.

use crate::experiment::error::{err, ManifestError};
use airgem_core::pulse::Pulse;
use schemars::JsonSchema;
use serde::Deserialize;
use serde_json::{json, Value};

/// The raw `disturbance` section.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Disturbance")]
pub(crate) struct RawDisturbance {
    /// A point mass at the mallet that the controller's internal model
    /// does not know (Bagesteiro & Sainburg's unexpected load), on a seeded
    /// fraction of the shots.
    pub(crate) load: Option<RawLoad>,
    /// A constant force at the mallet during [onset, onset + duration), on
    /// a seeded fraction of the shots.
    pub(crate) pulse: Option<RawPulse>,
}

/// The raw `disturbance.pulse`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Pulse")]
pub(crate) struct RawPulse {
    /// The force [F_x, F_y], N, in the table's axes (x to the right, y
    /// along the shot); each at most 1000 N in size.
    pub(crate) force: [f64; 2],
    /// When it starts, s after the movement starts, in [0, 10].
    #[schemars(range(min = 0.0, max = 10.0))]
    pub(crate) onset: f64,
    /// How long it lasts, s, in (0, 10].
    #[schemars(range(max = 10.0), extend("exclusiveMinimum" = 0.0))]
    pub(crate) duration: f64,
    /// The fraction of shots that get it, in (0, 1], each selected on its
    /// own (independently of the load's selection).
    #[schemars(range(max = 1.0), extend("exclusiveMinimum" = 0.0))]
    pub(crate) fraction: f64,
}

/// A force pulse on a fraction of the shots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulseSpec {
    /// The pulse.
    pub pulse: Pulse,
    /// The fraction of shots that get it.
    pub fraction: f64,
}

/// The raw `disturbance.load`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Load")]
pub(crate) struct RawLoad {
    /// The point mass at the mallet, kg, in (0, 100].
    #[schemars(range(max = MAX_LOAD), extend("exclusiveMinimum" = 0.0))]
    pub(crate) mass: f64,
    /// The fraction of shots that carry it, in (0, 1]: each shot is
    /// selected on its own, from its own seeded stream.
    #[schemars(range(max = 1.0), extend("exclusiveMinimum" = 0.0))]
    pub(crate) fraction: f64,
}

/// The heaviest load a manifest accepts, kg (ten times the arm's links).
pub const MAX_LOAD: f64 = 100.0;
/// The largest force component of a pulse a manifest accepts, N.
pub const MAX_FORCE: f64 = 1000.0;

/// An unexpected load on a fraction of the shots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadSpec {
    /// The point mass at the mallet, kg.
    pub mass: f64,
    /// The fraction of shots that carry it.
    pub fraction: f64,
}

/// The validated `disturbance` section.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DisturbanceSpec {
    /// The unexpected load, if any.
    pub load: Option<LoadSpec>,
    /// The force pulse, if any.
    pub pulse: Option<PulseSpec>,
}

/// What disturbs one shot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShotDisturbance {
    /// The point mass at the mallet, kg (0: none).
    pub load: f64,
    /// The force pulse at the mallet, if any.
    pub pulse: Option<Pulse>,
}

impl ShotDisturbance {
    /// Is the shot disturbed at all?
    pub fn any(&self) -> bool {
        self.load > 0.0 || self.pulse.is_some()
    }
}

fn fraction(v: f64, path: &str) -> Result<f64, ManifestError> {
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(err(path, format!("must be in (0, 1], got {v}")))
    }
}

impl DisturbanceSpec {
    /// The section `raw` means, for a shot experiment (`sequence`: false)
    /// of the lagrange model (`lagrange`), or the first thing wrong.
    pub(crate) fn validate(
        raw: &RawDisturbance,
        sequence: bool,
        lagrange: bool,
    ) -> Result<DisturbanceSpec, ManifestError> {
        if sequence {
            return Err(err(
                "disturbance",
                "only a shot experiment has disturbances (a sequence's trials are corrected from their errors, which a seeded disturbance would confound)",
            ));
        }
        let load = match &raw.load {
            None => None,
            Some(l) => {
                if !(l.mass.is_finite() && l.mass > 0.0 && l.mass <= MAX_LOAD) {
                    return Err(err(
                        "disturbance.load.mass",
                        format!("must be in (0, {MAX_LOAD}] kg, got {}", l.mass),
                    ));
                }
                if !lagrange {
                    return Err(err(
                        "disturbance.load",
                        "a load at the mallet runs the lagrange model only",
                    ));
                }
                Some(LoadSpec {
                    mass: l.mass,
                    fraction: fraction(l.fraction, "disturbance.load.fraction")?,
                })
            }
        };
        let pulse = match &raw.pulse {
            None => None,
            Some(p) => {
                let path = "disturbance.pulse";
                for (i, f) in p.force.iter().enumerate() {
                    if !(f.is_finite() && f.abs() <= MAX_FORCE) {
                        return Err(err(
                            format!("{path}.force[{i}]"),
                            format!("must be a force of at most {MAX_FORCE} N in size, got {f}"),
                        ));
                    }
                }
                if !(p.onset.is_finite() && (0.0..=10.0).contains(&p.onset)) {
                    return Err(err(
                        format!("{path}.onset"),
                        format!("must be in [0, 10] s, got {}", p.onset),
                    ));
                }
                if !(p.duration.is_finite() && p.duration > 0.0 && p.duration <= 10.0) {
                    return Err(err(
                        format!("{path}.duration"),
                        format!("must be in (0, 10] s, got {}", p.duration),
                    ));
                }
                if !lagrange {
                    return Err(err(path, "a force pulse runs the lagrange model only"));
                }
                Some(PulseSpec {
                    pulse: Pulse {
                        force: p.force,
                        onset: p.onset,
                        duration: p.duration,
                    },
                    fraction: fraction(p.fraction, "disturbance.pulse.fraction")?,
                })
            }
        };
        if load.is_none() && pulse.is_none() {
            return Err(err(
                "disturbance",
                "names no disturbance: give 'load' or 'pulse', or leave the section out",
            ));
        }
        Ok(DisturbanceSpec { load, pulse })
    }

    /// The canonical JSON of the section.
    pub(crate) fn canonical(&self) -> Value {
        let mut v = json!({});
        if let (Some(l), Some(m)) = (self.load, v.as_object_mut()) {
            m.insert(
                "load".into(),
                json!({"mass": l.mass, "fraction": l.fraction}),
            );
        }
        if let (Some(p), Some(m)) = (self.pulse, v.as_object_mut()) {
            m.insert(
                "pulse".into(),
                json!({
                    "force": p.pulse.force,
                    "onset": p.pulse.onset,
                    "duration": p.pulse.duration,
                    "fraction": p.fraction,
                }),
            );
        }
        v
    }

    /// What disturbs shot `shot` of level `level` under master seed `seed`.
    pub fn of_shot(&self, seed: u64, level: u64, shot: u64) -> ShotDisturbance {
        let d = airgem_sampler::disturbance_draw(seed, level, shot);
        ShotDisturbance {
            load: match self.load {
                Some(l) if d.load < l.fraction => l.mass,
                _ => 0.0,
            },
            pulse: match self.pulse {
                Some(p) if d.pulse < p.fraction => Some(p.pulse),
                _ => None,
            },
        }
    }
}
