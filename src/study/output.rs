//! Result files: every one written atomically (a temporary name, then a rename) with the error
//! naming the file, and the run's manifest.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Study, StudyError};
use crate::fnv::Fnv;
use crate::fsutil::write_atomic;

/// Writes `text` to `dir/name` atomically; returns the path.
pub(super) fn write_text(dir: &Path, name: &str, text: &str) -> Result<PathBuf, StudyError> {
    let path = dir.join(name);
    write_atomic(&path, |w| w.write_all(text.as_bytes())).map_err(|source| StudyError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

#[derive(Serialize)]
struct Manifest<'a> {
    rover_opt: &'static str,
    study: String,
    study_fnv64: String,
    seed: u64,
    threads: usize,
    wall_time_s: f64,
    command: &'a str,
}

/// Writes `manifest.json` into `dir`: what made the results beside it — the rover-opt version,
/// the study file and the FNV-1a hash of its text, the seed, the thread count and the wall
/// time. (The results themselves do not depend on the threads; the wall time does, so the
/// manifest is the one file a rerun changes.)
pub fn write_manifest(
    study: &Study,
    dir: &Path,
    command: &str,
    threads: usize,
    wall_time_s: f64,
) -> Result<PathBuf, StudyError> {
    let mut h = Fnv::default();
    h.write(study.text.as_bytes());
    let m = Manifest {
        rover_opt: env!("CARGO_PKG_VERSION"),
        study: study.path.display().to_string(),
        study_fnv64: format!("{:016x}", h.0),
        seed: study.estimator.seed,
        threads,
        wall_time_s,
        command,
    };
    let text = serde_json::to_string_pretty(&m).expect("plain data") + "\n";
    write_text(dir, "manifest.json", &text)
}
