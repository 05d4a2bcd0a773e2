//! Where trials run: on this machine's cores, or as batch files on a Slurm cluster.
//!
//! A study hands its work to a [`Backend`] one *wave* at a time — a case table, a robustness
//! sweep, one calibration step, one racing stage of the search — as [`Request`]s: a design,
//! its parameters, a terrain kind, a σ scale, the protocol and a range of trial indices.
//! Terrain k and start k are functions of (study seed, k) alone, so where and in which order a
//! trial runs changes nothing: every backend returns the same bits. The worker that runs a
//! batch file on a cluster node calls [`run_local`], the function the local backend calls, so
//! the two cannot drift.

mod batch;
mod slurm;

use std::collections::HashMap;
use std::ops::Range;
use std::path::PathBuf;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use batch::{Batch, BatchResult, FORMAT, TrialJson, build_id, run_worker, study_fingerprint};
pub use slurm::{Slurm, SlurmSpec};

use crate::estimate::{EstimateError, Evaluator, Progress, TerrainBank};
use crate::rover::{Design, RoverParams};
use crate::sim::{Protocol, RoverModel, TrialOutcome};

/// Trials `ks` of one design on one terrain kind at σ × `scale`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Request {
    /// The design.
    pub design: Design,
    /// The rest of the rover.
    pub params: RoverParams,
    /// The terrains (their kind and seed; the heights are regenerated where the trial runs).
    pub bank: TerrainBank,
    /// Heights are the bank's × this.
    pub scale: f64,
    /// The trial protocol.
    pub protocol: Protocol,
    /// Trial indices.
    pub ks: Range<u64>,
}

impl Request {
    /// Trials asked for.
    pub fn len(&self) -> u64 {
        self.ks.end.saturating_sub(self.ks.start)
    }

    /// Whether no trial is asked for.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A failure to run a wave of trials.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    /// A trial diverged.
    #[error(transparent)]
    Estimate(#[from] EstimateError),
    /// A batch or result file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A batch or result file that cannot be used (torn, malformed, of another build or study).
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A Slurm command failed.
    #[error("{command}: {message}")]
    Slurm {
        /// The command, e.g. `sbatch`.
        command: String,
        /// Its error output, or why it could not run.
        message: String,
    },
    /// A batch kept failing on the cluster.
    #[error(
        "{batch}: no result after {attempts} attempts (last Slurm job {job}); its log is {log}"
    )]
    Gave {
        /// The batch file.
        batch: PathBuf,
        /// Attempts made.
        attempts: u32,
        /// The last job id.
        job: String,
        /// The last task's log file.
        log: PathBuf,
    },
}

/// Runs waves of trial requests; every backend returns the same outcomes for the same wave.
pub trait Backend: Sync {
    /// The outcomes of each request, in trial order. Reports finished trials to `progress`.
    fn run(
        &self,
        wave: &[Request],
        progress: &dyn Progress,
    ) -> Result<Vec<Vec<TrialOutcome>>, BackendError>;
}

/// This machine's cores (rayon's current pool; results do not depend on its size).
#[derive(Debug, Clone, Copy, Default)]
pub struct Local;

impl Backend for Local {
    fn run(
        &self,
        wave: &[Request],
        progress: &dyn Progress,
    ) -> Result<Vec<Vec<TrialOutcome>>, BackendError> {
        Ok(run_local(wave, progress)?)
    }
}

/// Runs every trial of `wave` in one parallel pass (requests differ in cost, so trials, not
/// requests, are the unit of parallelism). If several trials fail, the error is that of the
/// first in wave order, so it does not depend on the thread count.
pub fn run_local(
    wave: &[Request],
    progress: &dyn Progress,
) -> Result<Vec<Vec<TrialOutcome>>, EstimateError> {
    let models: Vec<RoverModel> = wave
        .iter()
        .map(|r| RoverModel::new(&r.design, &r.params))
        .collect();
    // Requests on the same terrains share one bank, so each terrain is generated once.
    let mut banks: HashMap<(String, u64), &TerrainBank> = HashMap::new();
    let shared: Vec<&TerrainBank> = wave
        .iter()
        .map(|r| {
            *banks
                .entry((
                    format!("{}|{:?}", r.bank.model_text(), r.bank.grid()),
                    r.bank.seed(),
                ))
                .or_insert(&r.bank)
        })
        .collect();
    let jobs: Vec<(usize, u64)> = (wave.iter().enumerate())
        .flat_map(|(i, r)| r.ks.clone().map(move |k| (i, k)))
        .collect();
    let ran: Vec<Result<TrialOutcome, EstimateError>> = jobs
        .par_iter()
        .map(|&(i, k)| {
            let r = &wave[i];
            let ev = Evaluator {
                bank: shared[i],
                scale: r.scale,
                protocol: r.protocol,
            };
            let out = ev.trial(&models[i], k).map(|t| t.outcome);
            progress.advance(1);
            out
        })
        .collect();
    let mut ran = ran.into_iter();
    wave.iter()
        .map(|r| {
            (0..r.len())
                .map(|_| ran.next().expect("one per job"))
                .collect()
        })
        .collect()
}
