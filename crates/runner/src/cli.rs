//! Argument parsing (clap) and dispatch.

use crate::commands;
use crate::error::CliError;
use airgem_core::goal::ShotConfig;
use airgem_core::model::ModelKind;
use airgem_core::task::TaskVector;
use clap::{Args, Parser, Subcommand};
use std::io::Write;
use std::process::ExitCode;

/// airgem: Monte-Carlo and goal-equivalent-manifold analysis of an
/// impedance-controlled two-link arm taking an air-hockey shot.
#[derive(Parser, Debug)]
#[command(name = "airgem", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run an experiment manifest (default: the embedded experiments/sweep.json).
    Run(commands::run::RunArgs),
    /// Figures (PNG + SVG) and report.md/report.html from a results folder.
    Report {
        /// The results folder.
        out: std::path::PathBuf,
        /// Level shown in Figures 4-6 (default: the median level).
        #[arg(long)]
        level: Option<usize>,
    },
    /// Rebuild OUT/summary.parquet and summary.md from the shot files on disk.
    Summarize {
        /// The results folder.
        out: std::path::PathBuf,
    },
    /// Evaluate one shot f(q).
    Shot(ShotArgs),
    /// Print the arm's motion on a uniform time grid.
    Trajectory(commands::trajectory::TrajectoryArgs),
    /// GEM geometry at q*: gradient, sensitivity, normal, tangent basis, Hessian.
    Gem(commands::gem::GemArgs),
    /// Solve f(q*) = target for one free component.
    Solve(commands::solve::SolveArgs),
}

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

/// `airgem shot` arguments.
#[derive(Args, Debug)]
pub struct ShotArgs {
    /// Model, task vector, target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Run the parsed command, returning its standard output.
pub fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Run(a) => commands::run::run(&a),
        Command::Report { out, level } => commands::report::run(&out, level),
        Command::Summarize { out } => commands::summarize::run(&out),
        Command::Shot(a) => commands::shot::run(&a.model, a.json),
        Command::Trajectory(a) => commands::trajectory::run(&a),
        Command::Gem(a) => commands::gem::run(&a),
        Command::Solve(a) => commands::solve::run(&a),
    }
}

/// Entry point of the binary: parse, run, print, map errors to exit codes.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(out) => {
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(out.as_bytes())
                .and_then(|_| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: cannot write output: {e}");
                    ExitCode::from(crate::error::EXIT_RUNTIME)
                }
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.code)
        }
    }
}
