//! The command line: argument parsing (clap), dispatch to one module per
//! subcommand, exit codes, progress display.

pub(crate) mod commands;
pub(crate) mod error;
pub(crate) mod names;
pub(crate) mod parse;
pub(crate) mod progress;

pub use commands::report::write as write_report;
pub use commands::run::{run as run_command, RunArgs};

use clap::{Parser, Subcommand};
use error::CliError;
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
    #[command(allow_negative_numbers = true)]
    Report {
        /// The results folder.
        out: std::path::PathBuf,
        /// Level shown in Figures 4-6 (default: the median level).
        #[arg(long, value_parser = parse::index)]
        level: Option<usize>,
    },
    /// Rebuild OUT/summary.parquet and summary.md from the shot files on disk.
    Summarize {
        /// The results folder.
        out: std::path::PathBuf,
    },
    /// Check every part file of OUT against its digest and its place: exit 0
    /// if all are intact and present, 1 with one line per bad file.
    Verify {
        /// The results folder.
        out: std::path::PathBuf,
    },
    /// Where a run stands: parts per level and shard, summary, resubmit list
    /// (exit 0 complete, 3 incomplete, 1 error).
    Status(commands::status::StatusArgs),
    /// Write (and with --submit, submit) a Slurm job array of N shards and a
    /// dependent summarize/report job; --resubmit DIR submits what is missing.
    Slurm(commands::slurm::SlurmArgs),
    /// Evaluate one shot f(q).
    Shot(commands::shot::ShotArgs),
    /// Print the arm's motion on a uniform time grid.
    Trajectory(commands::trajectory::TrajectoryArgs),
    /// GEM geometry at q*: gradient, sensitivity, normal, tangent basis, Hessian.
    Gem(commands::gem::GemArgs),
    /// The goal function (and with --jacobian its exact Jacobian) at every
    /// row of a CSV table of task vectors.
    Eval(commands::eval::EvalArgs),
    /// Solve f(q*) = target for one free component.
    Solve(commands::solve::SolveArgs),
    /// Print the JSON Schema of experiment manifests (docs/manifest.schema.json).
    Schema(commands::schema::SchemaArgs),
    /// Finished shot experiments side by side (e.g. the control schemes of
    /// the dynamic-dominance experiment): compare.md, compare.parquet and a
    /// figure in --out.
    Compare(commands::compare::CompareArgs),
}

/// Run the parsed command, returning its standard output.
pub fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Run(a) => commands::run::run(&a),
        Command::Report { out, level } => commands::report::run(&out, level),
        Command::Summarize { out } => commands::summarize::run(&out),
        Command::Verify { out } => commands::verify::run(&out),
        Command::Status(a) => commands::status::run(&a),
        Command::Slurm(a) => commands::slurm::run(&a),
        Command::Shot(a) => commands::shot::run(&a.model, a.json),
        Command::Trajectory(a) => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            commands::trajectory::run(&a, &mut out)?;
            Ok(String::new())
        }
        Command::Gem(a) => commands::gem::run(&a),
        Command::Eval(a) => commands::eval::run(&a),
        Command::Solve(a) => commands::solve::run(&a),
        Command::Schema(a) => commands::schema::run(&a),
        Command::Compare(a) => commands::compare::run(&a),
    }
}

impl Command {
    /// Did the user ask for JSON output (`--json`, `--format json`)?
    pub fn wants_json(&self) -> bool {
        match self {
            Command::Shot(a) => a.json,
            Command::Gem(a) => a.json,
            Command::Solve(a) => a.json,
            Command::Status(a) => a.json,
            Command::Trajectory(a) => a.format == commands::trajectory::Format::Json,
            _ => false,
        }
    }
}

/// Do the raw arguments ask for JSON output (`--json`, `--format json`,
/// `--format=json`)? For errors found before the arguments parse.
fn asks_for_json(args: impl Iterator<Item = String>) -> bool {
    let args: Vec<String> = args.collect();
    args.iter().enumerate().any(|(i, a)| {
        a == "--json"
            || a == "--format=json"
            || (a == "--format" && args.get(i + 1).is_some_and(|v| v == "json"))
    })
}

/// A command-line parse error as one line on stderr and exit code 2 (a
/// JSON object on stdout if the arguments ask for JSON); help
/// and version requests print as clap renders them and exit 0.
fn parse_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            ExitCode::SUCCESS
        }
        _ => {
            // clap's first paragraph is the error; it can span lines (the
            // missing arguments are listed below the sentence).
            let rendered = e.render().to_string();
            let paragraph: Vec<&str> = rendered
                .lines()
                .map(str::trim)
                .skip_while(|l| l.is_empty())
                .take_while(|l| !l.is_empty())
                .collect();
            let first = paragraph.join(" ");
            let first = first.strip_prefix("error: ").unwrap_or(&first);
            let first = if first.is_empty() {
                "invalid arguments"
            } else {
                first
            };
            let message = format!("{first} (see `airgem --help`)");
            if asks_for_json(std::env::args()) {
                println!(
                    "{}",
                    serde_json::json!({"error": message, "exit_code": error::EXIT_INPUT})
                );
            } else {
                eprintln!("error: {message}");
            }
            ExitCode::from(error::EXIT_INPUT)
        }
    }
}

/// Entry point of the binary: parse, run, print, map errors to exit codes
/// (the table in docs/commands.md: 0 success, 1 runtime failure, 2 bad input).
/// With `--json` an error is a JSON object `{"error": .., "exit_code": ..}`
/// on standard output.
pub fn main() -> ExitCode {
    // First, so that no phase of any command dies by the signal.
    if let Err(e) = crate::interrupt::install() {
        eprintln!("error: cannot install signal handlers: {e}");
        return ExitCode::from(error::EXIT_RUNTIME);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return parse_error(e),
    };
    let json = cli.command.wants_json();
    let result = run(cli);
    // A signal that came as the work finished still ends the command as a
    // stop: its files are complete, but the user asked it to stop.
    let result = match (result, crate::interrupt::signalled()) {
        (Ok(_), Some(signal)) => Err(CliError {
            code: 128 + signal as u8,
            message: format!(
                "interrupted by {} as it finished; every file it wrote is complete",
                crate::interrupt::signal_name(signal)
            ),
            stdout: String::new(),
        }),
        (r, _) => r,
    };
    match result {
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
                    ExitCode::from(error::EXIT_RUNTIME)
                }
            }
        }
        // An unfinished folder's `status --json` is its status object.
        Err(e) if json && e.code == commands::status::EXIT_INCOMPLETE => {
            print!("{}", e.stdout);
            ExitCode::from(e.code)
        }
        Err(e) if json => {
            println!(
                "{}",
                serde_json::json!({"error": e.message, "exit_code": e.code})
            );
            ExitCode::from(e.code)
        }
        Err(e) => {
            print!("{}", e.stdout);
            // `status` of an unfinished folder is a verdict, not an error.
            if e.code == commands::status::EXIT_INCOMPLETE {
                eprintln!("{e}");
            } else {
                eprintln!("error: {e}");
            }
            ExitCode::from(e.code)
        }
    }
}
