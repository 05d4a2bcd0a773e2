//! The command line: argument parsing, dispatch, error reporting and exit codes.
//!
//! Exit codes: 0 success, 1 a problem with the user's input, 2 an internal failure. Data go to
//! stdout, warnings to stderr; a closed stdout (a pipe into `head`) is not an error.

use std::io::{self, Write};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod calibrate;
mod rig;
mod simulate;
mod study;
mod terrain;

/// rover-opt: choose rover wheels and bodies by their chance of crossing fractal terrain.
#[derive(Debug, Parser)]
#[command(name = "rover-opt", version, about, long_about = None, arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Generate fBm terrains and fit (H, σ) to measured scans.
    #[command(subcommand)]
    Terrain(terrain::TerrainCommand),
    /// Simulate one trial of a rover on a terrain, with its path and time histories.
    Simulate(simulate::SimulateArgs),
    /// The single-wheel test rig on soil: sinkage, drawbar pull and torque against slip.
    WheelRig(rig::RigArgs),
    /// Run a study file: its case table or, with a [search] table, its design search (Pareto
    /// front, robustness), with results in the study's results folder.
    Study(study::StudyArgs),
    /// Calibrate the simulator against field trials: fit a calibration file's parameters to
    /// its observed cells and predict every cell.
    Calibrate(calibrate::CalibrateArgs),
    /// Sweep designs of a study over rougher ground (σ × factor) and report their σ margin.
    Robustness(study::RobustnessArgs),
    /// Run one batch file of trials and write its result (what a cluster task runs).
    Worker(WorkerArgs),
}

#[derive(Debug, clap::Args)]
struct WorkerArgs {
    /// The batch file, written by a `--backend slurm` run.
    batch: std::path::PathBuf,
    /// The result file to write.
    #[arg(short, long, value_name = "RESULT")]
    out: std::path::PathBuf,
    /// Refuse a batch of any other study fingerprint.
    #[arg(long, value_name = "HEX")]
    study: Option<String>,
}

/// A failure of one command, with the context the user needs to fix it.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A command-line value is out of range.
    #[error("{flag}: {message}")]
    Flag {
        /// The flag, e.g. `--hurst`.
        flag: &'static str,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A height-map file could not be read or written.
    #[error(transparent)]
    Format(#[from] crate::terrain::io::FormatError),
    /// A scan could not be fitted.
    #[error("{path}: {source}")]
    Fit {
        /// The scan.
        path: String,
        /// The cause.
        source: crate::terrain::TerrainError,
    },
    /// A study file is invalid, or its run or results failed.
    #[error(transparent)]
    Study(#[from] crate::study::StudyError),
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// The simulation produced a non-finite state: a bug or a parameter far outside the model.
    #[error("{0}")]
    Diverged(crate::sim::Diverged),
    /// Standard output failed (other than a closed pipe).
    #[error("writing output: {0}")]
    Output(#[from] io::Error),
}

impl CliError {
    fn exit_code(&self) -> u8 {
        match self {
            CliError::Plot(crate::plot::PlotError::Draw { .. })
            | CliError::Diverged(_)
            | CliError::Study(crate::study::StudyError::Estimate(_))
            | CliError::Study(crate::study::StudyError::Backend(
                crate::cluster::BackendError::Estimate(_),
            ))
            | CliError::Study(crate::study::StudyError::Plot(crate::plot::PlotError::Draw {
                ..
            })) => 2,
            _ => 1,
        }
    }
}

/// Parses the process arguments, runs the command and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: print and succeed.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // clap's whole message: the argument, the problem, what is allowed, a suggestion
            // for a misspelt flag, and the usage line (or, for a bare `rover-opt`, the help).
            let _ = e.print();
            return ExitCode::from(1);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Output(e)) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn run(cli: Cli) -> Result<(), CliError> {
    let mut out = io::stdout().lock();
    match cli.command {
        Command::Terrain(cmd) => terrain::run(cmd, &mut out)?,
        Command::Simulate(args) => simulate::run(args, &mut out)?,
        Command::WheelRig(args) => rig::run(args, &mut out)?,
        Command::Study(args) => study::run_study(args, &mut out)?,
        Command::Robustness(args) => study::run_robustness(args, &mut out)?,
        Command::Calibrate(args) => calibrate::run(args, &mut out)?,
        Command::Worker(a) => {
            crate::cluster::run_worker(
                &a.batch,
                &a.out,
                a.study.as_deref(),
                &crate::estimate::Silent,
            )
            .map_err(crate::study::StudyError::from)?;
        }
    }
    out.flush()?;
    Ok(())
}

/// Prints `value` as pretty JSON on one stream: the `--json` output of every command.
fn print_json(out: &mut dyn Write, value: &impl serde::Serialize) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).expect("plain data serialises");
    writeln!(out, "{text}")?;
    Ok(())
}

/// Parses `AxB` (or a single `A`, meaning `AxA`).
fn parse_pair<T: std::str::FromStr>(s: &str) -> Result<(T, T), String> {
    let one = |t: &str| {
        t.trim()
            .parse::<T>()
            .map_err(|_| format!("`{t}` is not a valid number"))
    };
    match s.split_once(['x', 'X']) {
        Some((a, b)) => Ok((one(a)?, one(b)?)),
        None => {
            let v = one(s)?;
            Ok((one(s)?, v))
        }
    }
}

/// Parses `FMIN:FMAX` in cycles per metre.
fn parse_band(s: &str) -> Result<crate::terrain::Band, String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("`{s}` is not FMIN:FMAX (cycles/m)"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .map_err(|_| format!("`{t}` is not a number"))
    };
    crate::terrain::Band::new(num(a)?, num(b)?).map_err(|e| e.to_string())
}
