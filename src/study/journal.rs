//! The journal of finished trials: one JSON line per batch, flushed, under a header carrying
//! the fingerprint of everything else the outcomes depend on. A resumed run replays it; a torn
//! last line is cut; a journal with another fingerprint is refused, never mixed in.

use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::StudyError;
use crate::cluster::TrialJson;
use crate::estimate::{TerrainBank, TrialRunner};
use crate::rover::{Design, RoverParams};
use crate::sim::TrialOutcome;

/// The first line of a journal.
#[derive(Debug, Serialize, Deserialize)]
struct Header {
    fingerprint: String,
}

/// One journal line: a batch of trials of one design on one bank.
#[derive(Debug, Serialize, Deserialize)]
struct Entry {
    key: String,
    from: u64,
    trials: Vec<TrialJson>,
}

/// Trials already run, by key, with an append-only journal file.
pub(crate) struct Journal {
    pub(crate) done: HashMap<String, Vec<TrialOutcome>>,
    /// Trials read back from the file when it was opened.
    pub(crate) replayed: u64,
    /// The open journal and its path (none: keep results in memory only).
    file: Option<(std::fs::File, std::path::PathBuf)>,
}

impl Journal {
    /// Opens `path` (creating it), loading what it holds when `resume`, else starting empty.
    /// A torn last line (a kill mid-write) is ignored; a journal whose header does not carry
    /// `fingerprint` is refused.
    pub(crate) fn open(
        path: Option<&Path>,
        resume: bool,
        fingerprint: impl FnOnce() -> String,
    ) -> Result<Self, StudyError> {
        let mut done: HashMap<String, Vec<TrialOutcome>> = HashMap::new();
        let Some(path) = path else {
            return Ok(Self {
                done,
                file: None,
                replayed: 0,
            });
        };
        let io = |source| StudyError::Write {
            path: path.to_owned(),
            source,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let mut valid = 0u64;
        // Only a journal needs the fingerprint (its reference trial costs a few milliseconds).
        let fingerprint = fingerprint();
        let fingerprint = fingerprint.as_str();
        let header = serde_json::to_string(&Header {
            fingerprint: fingerprint.to_owned(),
        })
        .expect("plain data")
            + "\n";
        let resuming = resume && path.metadata().is_ok_and(|m| m.len() > 0);
        if resuming {
            let f = std::fs::File::open(path).map_err(io)?;
            let mut lines = std::io::BufReader::new(f).lines();
            let first = lines.next().transpose().map_err(io)?.unwrap_or_default();
            let found = serde_json::from_str::<Header>(&first)
                .ok()
                .map(|h| h.fingerprint);
            if found.as_deref() != Some(fingerprint) {
                return Err(StudyError::JournalMismatch {
                    path: path.to_owned(),
                    found: found.unwrap_or_else(|| "none".into()),
                    expected: fingerprint.to_owned(),
                });
            }
            valid = first.len() as u64 + 1;
            for line in lines {
                let line = line.map_err(io)?;
                let Ok(e) = serde_json::from_str::<Entry>(&line) else {
                    break; // torn tail: everything after it is redone
                };
                valid += line.len() as u64 + 1;
                let v = done.entry(e.key).or_default();
                if v.len() as u64 != e.from {
                    continue; // out of order: ignore
                }
                v.extend(e.trials.iter().filter_map(TrialJson::outcome));
            }
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(false)
            .open(path)
            .map_err(io)?;
        // Cut a torn tail (or everything, when not resuming) before appending.
        file.set_len(valid).map_err(io)?;
        let mut file = file;
        use std::io::Seek;
        file.seek(std::io::SeekFrom::End(0)).map_err(io)?;
        if !resuming {
            file.write_all(header.as_bytes())
                .and_then(|_| file.sync_data())
                .map_err(io)?;
        }
        let replayed = done.values().map(|v| v.len() as u64).sum();
        Ok(Self {
            done,
            file: Some((file, path.to_owned())),
            replayed,
        })
    }

    pub(crate) fn record(
        &mut self,
        key: &str,
        from: u64,
        trials: &[TrialOutcome],
    ) -> Result<(), StudyError> {
        let v = self.done.entry(key.to_owned()).or_default();
        v.extend_from_slice(trials);
        if let Some((f, path)) = &mut self.file {
            let e = Entry {
                key: key.to_owned(),
                from,
                trials: trials.iter().map(TrialJson::from).collect(),
            };
            let line = serde_json::to_string(&e).expect("plain data") + "\n";
            f.write_all(line.as_bytes())
                .and_then(|_| f.sync_data())
                .map_err(|source| StudyError::Write {
                    path: path.clone(),
                    source,
                })?;
        }
        Ok(())
    }
}

/// The journal key of `d`'s trials on `bank` at σ × `scale`: every bit that tells them apart.
pub(super) fn key(d: &Design, bank: &TerrainBank, scale: f64) -> String {
    let bits = [
        d.wheel_diameter,
        d.wheel_width,
        d.gear_offset,
        d.radial_stiffness,
    ]
    .map(f64::to_bits);
    format!(
        "{}:{:016x}:{:016x}:{:016x}:{:016x}:{:016x}:{:016x}",
        d.joint.name(),
        bits[0],
        bits[1],
        bits[2],
        bits[3],
        bank.seed(),
        scale.to_bits()
    )
}

/// Where trials come from: the runner, through the journal.
pub struct Trials<'a> {
    /// The journal.
    pub journal: Journal,
    /// The runner of what the journal lacks.
    pub runner: &'a dyn TrialRunner,
    /// The rover parameters of every design.
    pub params: &'a RoverParams,
}

impl Trials<'_> {
    /// The first `n` outcomes of `d` on `bank` at σ × `scale`, from the journal or run and
    /// journalled.
    pub fn first(
        &mut self,
        d: &Design,
        bank: &TerrainBank,
        scale: f64,
        n: u64,
    ) -> Result<Vec<TrialOutcome>, StudyError> {
        let k = key(d, bank, scale);
        let have = self.journal.done.get(&k).map_or(0, |v| v.len() as u64);
        if have < n {
            let new = self.runner.run(d, self.params, bank, scale, have..n)?;
            self.journal.record(&k, have, &new)?;
        }
        Ok(self.journal.done[&k][..n as usize].to_vec())
    }

    /// Runs, as one wave, every trial that calls of [`Trials::first`] with `asks` in this
    /// order would run, and journals them as those calls would: the calls then find them all.
    pub fn prefetch(
        &mut self,
        asks: &[(Design, &TerrainBank, f64, u64)],
    ) -> Result<(), StudyError> {
        let mut planned: HashMap<String, u64> = HashMap::new();
        let mut keys = Vec::new();
        let mut wave = Vec::new();
        for &(d, bank, scale, n) in asks {
            let k = key(&d, bank, scale);
            let have = *planned
                .entry(k.clone())
                .or_insert_with(|| self.journal.done.get(&k).map_or(0, |v| v.len() as u64));
            if have < n {
                planned.insert(k.clone(), n);
                keys.push((k, have));
                wave.push((d, self.params, bank, scale, have..n));
            }
        }
        if wave.is_empty() {
            return Ok(());
        }
        let ran = self.runner.run_wave(&wave)?;
        for ((k, from), new) in keys.iter().zip(ran) {
            self.journal.record(k, *from, &new)?;
        }
        Ok(())
    }
}
