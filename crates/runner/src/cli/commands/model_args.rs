//! Options shared by every command that evaluates the goal function.

use airgem_core::goal::ShotConfig;
use airgem_core::model::ModelKind;
use airgem_core::task::TaskVector;
use clap::Args;

/// Options shared by every command that evaluates the goal function.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Dynamics model: lagrange (first principles, default) or thesis (Appendix A, literal).
    #[arg(long, default_value = "lagrange")]
    pub model: ModelKind,
    /// Task vector kO,cO,kA,cA,thO0,thA0,yP0 (SI units); default Table 3's q*.
    #[arg(long, value_parser = TaskVector::parse_csv, allow_hyphen_values = true)]
    pub q: Option<TaskVector>,
    /// Target stopping position y_T, m.
    #[arg(long, default_value_t = 7.0, allow_hyphen_values = true)]
    pub target: f64,
    /// Relative tolerance of the integrator.
    #[arg(long, default_value_t = 1e-10)]
    pub rtol: f64,
    /// Absolute tolerance of the integrator.
    #[arg(long, default_value_t = 1e-10)]
    pub atol: f64,
}

impl ModelArgs {
    /// The task vector (Table 3 by default).
    pub fn q(&self) -> TaskVector {
        self.q.unwrap_or(TaskVector::TABLE3)
    }

    /// The shot configuration.
    pub fn config(&self) -> ShotConfig {
        let mut cfg = ShotConfig::for_model(self.model);
        cfg.target = self.target;
        cfg.solver.rtol = self.rtol;
        cfg.solver.atol = self.atol;
        cfg
    }
}
