//! Batch files: the pure unit of cluster work. A batch holds trial requests and the build and
//! study they belong to; `rover-opt worker BATCH.json -o RESULT.json` runs it with
//! [`run_local`] and writes the outcomes under the same marks, so a coordinator can refuse a
//! result that is torn, of another build, another study or another batch.

use std::path::Path;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::{BackendError, Request, run_local};
use crate::estimate::Progress;
use crate::fnv::Fnv;
use crate::sim::{Cause, Outcome, TrialOutcome, Window};

/// The version of the batch and result formats.
pub const FORMAT: u32 = 1;

/// A batch file.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Batch {
    /// [`FORMAT`].
    pub format: u32,
    /// The [`build_id`] of the binary that wrote it: only the same build runs it.
    pub build: String,
    /// The fingerprint of the study it is part of.
    pub study: String,
    /// The trials.
    pub requests: Vec<Request>,
}

/// A batch's result file.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchResult {
    /// [`FORMAT`].
    pub format: u32,
    /// The build that ran it.
    pub build: String,
    /// The batch's study fingerprint.
    pub study: String,
    /// The FNV-1a hash of the batch file's bytes: which batch this is the result of.
    pub batch: String,
    /// Per request, its outcomes in trial order.
    pub outcomes: Vec<Vec<TrialJson>>,
}

/// The hex FNV-1a hash of `bytes`.
pub(crate) fn hash_hex(bytes: &[u8]) -> String {
    let mut h = Fnv::default();
    h.write(bytes);
    format!("{:016x}", h.0)
}

/// The fingerprint a study's batches carry: the hash of its file's text, so a batch or result
/// of another study (or of an edited file) is told apart.
pub fn study_fingerprint(text: &str) -> String {
    hash_hex(text.as_bytes())
}

/// This build of rover-opt: the crate version and a hash of the running executable, so two
/// binaries that could simulate differently never exchange batches.
pub fn build_id() -> Result<&'static str, BackendError> {
    static ID: OnceLock<Result<String, String>> = OnceLock::new();
    let id = ID.get_or_init(|| {
        let exe = std::env::current_exe().map_err(|e| format!("the running executable: {e}"))?;
        let bytes = std::fs::read(&exe).map_err(|e| format!("{}: {e}", exe.display()))?;
        Ok(format!(
            "{}-{}",
            env!("CARGO_PKG_VERSION"),
            hash_hex(&bytes)
        ))
    });
    id.as_deref().map_err(|m| BackendError::Slurm {
        command: "build id".into(),
        message: m.clone(),
    })
}

fn bad(path: &Path, message: String) -> BackendError {
    BackendError::File {
        path: path.to_owned(),
        message,
    }
}

impl Batch {
    /// Reads a batch file, refusing one of another format or build (or, if `study` is given,
    /// of another study), with its bytes' hash.
    pub fn read(path: &Path, study: Option<&str>) -> Result<(Self, String), BackendError> {
        let bytes = std::fs::read(path).map_err(|source| BackendError::Io {
            path: path.to_owned(),
            source,
        })?;
        let batch: Batch = serde_json::from_slice(&bytes)
            .map_err(|e| bad(path, format!("not a rover-opt batch file: {e}")))?;
        if batch.format != FORMAT {
            return Err(bad(
                path,
                format!(
                    "batch format {}; this build reads format {FORMAT}",
                    batch.format
                ),
            ));
        }
        let build = build_id()?;
        if batch.build != build {
            return Err(bad(
                path,
                format!(
                    "written by rover-opt build {}, this is build {build}: run the coordinator's binary",
                    batch.build
                ),
            ));
        }
        if let Some(s) = study.filter(|s| *s != batch.study) {
            return Err(bad(
                path,
                format!(
                    "of study fingerprint {}, expected {s}: another study's batch",
                    batch.study
                ),
            ));
        }
        Ok((batch, hash_hex(&bytes)))
    }
}

impl BatchResult {
    /// Reads the result of the batch whose bytes hash to `batch` (of `study`, `requests`
    /// long, `lens[i]` outcomes for request i). A file that does not parse is torn: `Ok(None)`
    /// (it is run again); one of another build, study or batch is an error.
    pub fn read(
        path: &Path,
        study: &str,
        batch: &str,
        lens: &[u64],
    ) -> Result<Option<Vec<Vec<TrialOutcome>>>, BackendError> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => {
                return Err(BackendError::Io {
                    path: path.to_owned(),
                    source,
                });
            }
        };
        let Ok(r) = serde_json::from_slice::<BatchResult>(&bytes) else {
            return Ok(None);
        };
        let build = build_id()?;
        if r.format != FORMAT || r.build != build {
            return Err(bad(
                path,
                format!(
                    "written by rover-opt build {}, this is build {build}",
                    r.build
                ),
            ));
        }
        if r.study != study || r.batch != batch {
            return Err(bad(
                path,
                format!(
                    "the result of batch {} of study {}, expected batch {batch} of study {study}: remove it or run without --resume",
                    r.batch, r.study
                ),
            ));
        }
        let fits = r.outcomes.len() == lens.len()
            && r.outcomes
                .iter()
                .zip(lens)
                .all(|(o, &n)| o.len() as u64 == n);
        if !fits {
            return Ok(None);
        }
        let mut out = Vec::with_capacity(lens.len());
        for o in &r.outcomes {
            match o.iter().map(TrialJson::outcome).collect::<Option<Vec<_>>>() {
                Some(v) => out.push(v),
                None => return Ok(None),
            }
        }
        Ok(Some(out))
    }
}

/// Writes `bytes` to `path` through a temporary name, so a reader sees all or nothing.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), BackendError> {
    crate::fsutil::write_atomic(path, |w| w.write_all(bytes)).map_err(|source| BackendError::Io {
        path: path.to_owned(),
        source,
    })
}

/// `rover-opt worker`: runs the batch file `batch` and writes its result to `out`. Refuses a
/// batch of another build, or of another study than `study` when given. Returns the trials run.
pub fn run_worker(
    batch: &Path,
    out: &Path,
    study: Option<&str>,
    progress: &dyn Progress,
) -> Result<u64, BackendError> {
    let (b, hash) = Batch::read(batch, study)?;
    let outcomes = run_local(&b.requests, progress)?;
    let result = BatchResult {
        format: FORMAT,
        build: b.build,
        study: b.study,
        batch: hash,
        outcomes: (outcomes.iter())
            .map(|v| v.iter().map(TrialJson::from).collect())
            .collect(),
    };
    let text = serde_json::to_string(&result).expect("plain data");
    write_file(out, text.as_bytes())?;
    Ok(outcomes.iter().map(|v| v.len() as u64).sum())
}

/// A whole trial record as journals and batch results write it, so that a resumed study
/// reports every field an uninterrupted one does (floats round-trip exactly through serde_json's `float_roundtrip`).
#[derive(Debug, Serialize, Deserialize)]
pub struct TrialJson {
    outcome: String,
    cause: Option<String>,
    distance_m: f64,
    time_s: f64,
    energy_j: f64,
    peak_pitch_rad: f64,
    peak_roll_rad: f64,
    wheel_lift: f64,
    body_contact_s: f64,
    /// The last window: body load N, loaded wheels, slip.
    window: [f64; 3],
    /// Mean and largest sinkage (m) and mean slip: absent from journals written on rigid
    /// ground by earlier builds, where they were 0.
    #[serde(default)]
    soil: [f64; 3],
}

impl From<&TrialOutcome> for TrialJson {
    fn from(t: &TrialOutcome) -> Self {
        Self {
            outcome: t.outcome.name().to_owned(),
            cause: t.cause.map(|c| c.name().to_owned()),
            distance_m: t.distance,
            time_s: t.time,
            energy_j: t.energy,
            peak_pitch_rad: t.peak_pitch,
            peak_roll_rad: t.peak_roll,
            wheel_lift: t.wheel_lift,
            body_contact_s: t.body_contact_time,
            window: [
                t.last_window.body_load,
                t.last_window.loaded_wheels,
                t.last_window.slip,
            ],
            soil: [t.mean_sinkage, t.max_sinkage, t.mean_slip],
        }
    }
}

impl TrialJson {
    /// The record, or `None` if a name is not one this build writes.
    pub fn outcome(&self) -> Option<TrialOutcome> {
        let cause = match &self.cause {
            Some(c) => Some(c.parse::<Cause>().ok()?),
            None => None,
        };
        Some(TrialOutcome {
            outcome: self.outcome.parse::<Outcome>().ok()?,
            cause,
            last_window: Window {
                body_load: self.window[0],
                loaded_wheels: self.window[1],
                slip: self.window[2],
            },
            distance: self.distance_m,
            time: self.time_s,
            energy: self.energy_j,
            peak_pitch: self.peak_pitch_rad,
            peak_roll: self.peak_roll_rad,
            wheel_lift: self.wheel_lift,
            body_contact_time: self.body_contact_s,
            mean_sinkage: self.soil[0],
            max_sinkage: self.soil[1],
            mean_slip: self.soil[2],
        })
    }
}
