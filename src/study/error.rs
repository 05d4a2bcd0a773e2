//! What can go wrong reading, validating, running or writing a study.

use std::path::PathBuf;

/// A study, calibration or soil file that cannot be read or validated: nothing has run and
/// nothing is written.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The study file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid TOML for the schema: a syntax error, an unknown key, a wrong type.
    #[error("{path}:{line}: {key}{message}")]
    Syntax {
        /// The study file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// "`key`: " when the key is known, else empty.
        key: String,
        /// The parser's message.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{path}:{line}: `{key}` = {value}: {allowed}")]
    Value {
        /// The study file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The key, dotted (`terrain[1].sigma`).
        key: String,
        /// The value as given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

/// A study that cannot be read, validated, run or written.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The input is bad (reading and validation).
    #[error(transparent)]
    Load(#[from] LoadError),
    /// A trial failed.
    #[error(transparent)]
    Estimate(#[from] crate::estimate::EstimateError),
    /// Trials could not be run on the backend (a batch or result file, or the cluster).
    #[error(transparent)]
    Backend(#[from] crate::cluster::BackendError),
    /// A climb figure could not be computed.
    #[error(transparent)]
    Climb(#[from] crate::optimize::ClimbError),
    /// The optimiser failed.
    #[error("design search: {0}")]
    Search(String),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A journal cannot be resumed: it was written for other settings or another simulator.
    #[error(
        "{path}: written for a different study or simulator build (journal fingerprint {found}, this run {expected}); run without --resume to start again"
    )]
    JournalMismatch {
        /// The journal.
        path: PathBuf,
        /// Its fingerprint, or "none" for a file without a header.
        found: String,
        /// This run's.
        expected: String,
    },
    /// A result file could not be written.
    #[error("{path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
