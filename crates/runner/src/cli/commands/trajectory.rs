//! `airgem trajectory`: the motion on a uniform grid, as CSV or JSON.

use crate::cli::commands::model_args::ModelArgs;
use crate::cli::error::CliError;
use airgem_core::trajectory::trajectory;
use clap::{Args, ValueEnum};
use serde_json::json;
use std::fmt::Write;

/// Output format of the trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated values with a header line.
    Csv,
    /// One JSON object with an array per column.
    Json,
}

/// `airgem trajectory` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct TrajectoryArgs {
    /// Model, task vector, target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// End time, s.
    #[arg(long, default_value_t = 3.0)]
    pub t_end: f64,
    /// Sampling interval, s.
    #[arg(long, default_value_t = 0.001)]
    pub dt: f64,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: Format,
    /// Rotate the initial angles and theta_O0 by -beta first (the path through the puck).
    #[arg(long)]
    pub rotate: bool,
}

/// Sample and format the trajectory: columns t, th1, w1, th2, w2, xB, yB.
pub fn run(a: &TrajectoryArgs) -> Result<String, CliError> {
    if !(a.dt.is_finite() && a.dt > 0.0 && a.t_end.is_finite() && a.t_end > 0.0) {
        return Err(CliError::input(format!(
            "--t-end ({}) and --dt ({}) must be finite and > 0",
            a.t_end, a.dt
        )));
    }
    if a.t_end / a.dt > 1e7 {
        return Err(CliError::input(format!(
            "--t-end/--dt = {:.0} samples is more than 10^7",
            a.t_end / a.dt
        )));
    }
    let cfg = a.model.config();
    let samples = trajectory(&a.model.q(), &cfg, a.t_end, a.dt, a.rotate)
        .map_err(|e| CliError::input(format!("{} ({})", e, e.status())))?;
    match a.format {
        Format::Csv => {
            let mut out = String::from("t,th1,w1,th2,w2,xB,yB\n");
            for s in &samples {
                let [th1, w1, th2, w2] = s.state;
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{}",
                    s.t, th1, w1, th2, w2, s.mallet[0], s.mallet[1]
                );
            }
            Ok(out)
        }
        Format::Json => {
            let col = |f: &dyn Fn(&airgem_core::trajectory::Sample) -> f64| {
                samples.iter().map(f).collect::<Vec<f64>>()
            };
            let v = json!({
                "model": cfg.model.name(),
                "rotated": a.rotate,
                "t": col(&|s| s.t),
                "th1": col(&|s| s.state[0]),
                "w1": col(&|s| s.state[1]),
                "th2": col(&|s| s.state[2]),
                "w2": col(&|s| s.state[3]),
                "xB": col(&|s| s.mallet[0]),
                "yB": col(&|s| s.mallet[1]),
            });
            Ok(format!("{v}\n"))
        }
    }
}
