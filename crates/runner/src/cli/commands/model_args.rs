//! Options shared by every command that evaluates the goal function.

use crate::cli::error::CliError;
use crate::experiment::record::Record;
use crate::store::Dataset;
use airgem_core::goal::ShotConfig;
use airgem_core::model::ModelKind;
use airgem_core::task::TaskVector;
use clap::Args;
use std::path::PathBuf;

/// Options shared by every command that evaluates the goal function.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Use this results folder's settings: its q* (after its solve), model,
    /// target and tolerances; any option below given as well overrides them.
    #[arg(long, value_name = "OUT")]
    pub from: Option<PathBuf>,
    /// Dynamics model: lagrange (first principles) or thesis (Appendix A,
    /// literal). Default lagrange.
    #[arg(long)]
    pub model: Option<ModelKind>,
    /// Task vector kO,cO,kA,cA,thO0,thA0,yP0 (SI units); default Table 3's q*.
    #[arg(long, value_parser = TaskVector::parse_csv, allow_hyphen_values = true)]
    pub q: Option<TaskVector>,
    /// Target stopping position y_T, m. Default 7.
    #[arg(long, allow_hyphen_values = true)]
    pub target: Option<f64>,
    /// Relative tolerance of the integrator. Default 1e-10.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the integrator. Default 1e-10.
    #[arg(long)]
    pub atol: Option<f64>,
}

/// What the options resolve to.
#[derive(Clone, Debug)]
pub struct Resolved {
    /// The task vector, SI.
    pub q: TaskVector,
    /// The shot configuration.
    pub cfg: ShotConfig,
    /// The record of the `--from` folder, if one was given.
    pub run: Option<Record>,
}

impl ModelArgs {
    /// Resolve the options: the `--from` folder's settings (if any), with
    /// the options given on top; otherwise Table 3's q*, the lagrange model,
    /// target 7 m and tolerances 1e-10.
    pub fn resolve(&self) -> Result<Resolved, CliError> {
        let run = match &self.from {
            Some(out) => Some(Dataset::open(out)?.record().clone()),
            None => None,
        };
        let (q, mut cfg) = match &run {
            Some(rec) => (rec.geometry.q_star, rec.manifest.shot_config()),
            None => (TaskVector::TABLE3, ShotConfig::default()),
        };
        if let Some(m) = self.model {
            cfg.problem.model = m;
        }
        if let Some(t) = self.target {
            cfg.problem.target = t;
        }
        if let Some(r) = self.rtol {
            cfg.solver.ode.rtol = r;
        }
        if let Some(a) = self.atol {
            cfg.solver.ode.atol = a;
        }
        Ok(Resolved {
            q: self.q.unwrap_or(q),
            cfg,
            run,
        })
    }
}
