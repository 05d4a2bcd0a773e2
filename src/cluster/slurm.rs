//! The Slurm backend: each wave is written as batch files in a folder on a shared filesystem
//! and submitted as one job array (`sbatch --parsable --array=…%M`); the coordinator polls
//! `squeue` with backoff, counts results as they arrive, resubmits the tasks that ended
//! without one (failed, timed out, cancelled) a bounded number of times, and reads the results
//! back in wave order.
//!
//! A wave's folder is named by the hash of its batch files, which are functions of the study
//! alone, so a coordinator restarted with `--resume` finds the same folder: it re-attaches to
//! the job still running there, keeps every result already written and submits only what is
//! missing. Results are written by the worker under a temporary name and renamed, so a
//! result file is whole or absent; one of another build, study or batch is refused.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use super::batch::{Batch, BatchResult, build_id, hash_hex, write_file};
use super::{Backend, BackendError, Request};
use crate::estimate::Progress;
use crate::sim::TrialOutcome;

/// The `[backend]` table of a study: how its work is put on the cluster.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlurmSpec {
    /// `sbatch --partition` (default: the cluster's default partition).
    pub partition: Option<String>,
    /// `sbatch --account`.
    pub account: Option<String>,
    /// `sbatch --time`, e.g. `"01:00:00"` (default: the partition's limit).
    pub time_limit: Option<String>,
    /// At most this many tasks of a wave run at once (`--array=…%M`; default: no limit).
    pub tasks_per_array: Option<u32>,
    /// Trials per array task: sized so that a task runs at least a minute, since Slurm's
    /// scheduling costs seconds per task.
    pub trials_per_task: u64,
    /// `sbatch --cpus-per-task`: the worker's threads.
    pub cpus_per_task: u32,
    /// Submissions of a wave before a batch that keeps failing is an error.
    pub max_attempts: u32,
    /// Further `sbatch` arguments, passed as given.
    pub extra_args: Vec<String>,
}

impl Default for SlurmSpec {
    fn default() -> Self {
        Self {
            partition: None,
            account: None,
            time_limit: None,
            tasks_per_array: None,
            // A rigid-ground trial takes about 0.1 core-seconds, one on soil 0.3 to 1: 500 is
            // a minute or more on one core.
            trials_per_task: 500,
            cpus_per_task: 1,
            max_attempts: 3,
            extra_args: Vec::new(),
        }
    }
}

/// The Slurm backend of one run.
#[derive(Debug)]
pub struct Slurm {
    spec: SlurmSpec,
    /// The work folder (on a filesystem the nodes share).
    dir: PathBuf,
    /// The binary the array tasks run.
    exe: PathBuf,
    /// The study fingerprint every batch carries.
    study: String,
    /// The longest wait between two polls.
    max_poll: Duration,
    /// Waves run so far (for the user's log lines).
    waves: std::sync::atomic::AtomicUsize,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BackendError + '_ {
    move |source| BackendError::Io {
        path: path.to_owned(),
        source,
    }
}

impl Slurm {
    /// A backend working in `dir` for the study of fingerprint `study`. Without `resume`, what
    /// an earlier run left in `dir` is removed first.
    pub fn new(
        spec: SlurmSpec,
        dir: &Path,
        study: &str,
        resume: bool,
    ) -> Result<Self, BackendError> {
        // Slurm's client commands must be there before anything is announced or written.
        for command in ["sbatch", "squeue"] {
            run(Command::new(command).arg("--version"), command)?;
        }
        if !resume && dir.exists() {
            std::fs::remove_dir_all(dir).map_err(io(dir))?;
        }
        // Tasks run elsewhere: every path they see is absolute. The folder is made by the
        // first wave.
        let dir = std::path::absolute(dir).map_err(io(dir))?;
        let exe = std::env::current_exe().map_err(|e| BackendError::Slurm {
            command: "worker binary".into(),
            message: e.to_string(),
        })?;
        build_id()?;
        Ok(Self {
            spec,
            dir,
            exe,
            study: study.to_owned(),
            max_poll: Duration::from_secs(2),
            waves: Default::default(),
        })
    }

    /// The work folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Removes the work folder, once the run's results are written.
    pub fn finish(self) -> Result<(), BackendError> {
        if !self.dir.exists() {
            return Ok(()); // no wave ran (everything came from the journal)
        }
        std::fs::remove_dir_all(&self.dir).map_err(io(&self.dir))
    }

    /// Cuts `wave` into ⌈trials / `trials_per_task`⌉ batches, each holding a near-equal slice
    /// of every request, so that every task gets the same mix of cheap and costly trials (a
    /// rover stuck early costs less than one that crosses) and the tasks end together. A
    /// request's remainder trials are dealt on from where the last one's stopped, so batch
    /// sizes differ by one at most. Each piece comes with the wave index of its request.
    fn split(&self, wave: &[Request]) -> Vec<(Vec<Request>, Vec<usize>)> {
        let total: u64 = wave.iter().map(Request::len).sum();
        let n = total.div_ceil(self.spec.trials_per_task.max(1)).max(1);
        let mut out: Vec<(Vec<Request>, Vec<usize>)> =
            (0..n).map(|_| (Vec::new(), Vec::new())).collect();
        let mut deal = 0; // the batch the next remainder trial goes to
        for (i, r) in wave.iter().enumerate() {
            let (q, rem) = (r.len() / n, r.len() % n);
            let mut k = r.ks.start;
            for (b, batch) in (0..n).zip(out.iter_mut()) {
                // Pieces in batch order, so that the batches in order give the trials in order.
                let size = q + u64::from((b + n - deal) % n < rem);
                if size > 0 {
                    batch.0.push(Request {
                        ks: k..k + size,
                        ..r.clone()
                    });
                    batch.1.push(i);
                }
                k += size;
            }
            deal = (deal + rem) % n;
        }
        out.retain(|b| !b.0.is_empty());
        out
    }

    /// Submits batches `indices` of the wave in `wdir` as one job array; returns the job id.
    fn submit(&self, wdir: &Path, indices: &[usize]) -> Result<String, BackendError> {
        let script = wdir.join("task.sh");
        let quote = |p: &Path| format!("'{}'", p.display().to_string().replace('\'', "'\\''"));
        let text = format!(
            "#!/bin/sh\n\
             # One array task of a rover-opt wave: batch N in, result N out.\n\
             export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\"\n\
             i=$(printf %04d \"$SLURM_ARRAY_TASK_ID\")\n\
             exec {} worker \"batch-$i.json\" -o \"result-$i.json\" --study {}\n",
            quote(&self.exe),
            self.study
        );
        write_file(&script, text.as_bytes())?;
        let mut array = ranges(indices);
        if let Some(m) = self.spec.tasks_per_array {
            array = format!("{array}%{m}");
        }
        let mut cmd = Command::new("sbatch");
        cmd.arg("--parsable")
            .arg(format!("--array={array}"))
            .arg("--job-name=rover-opt")
            .arg(format!("--chdir={}", wdir.display()))
            .arg(format!("--output={}", wdir.join("log-%A_%a.txt").display()))
            .arg(format!(
                "--cpus-per-task={}",
                self.spec.cpus_per_task.max(1)
            ));
        if let Some(p) = &self.spec.partition {
            cmd.arg(format!("--partition={p}"));
        }
        if let Some(a) = &self.spec.account {
            cmd.arg(format!("--account={a}"));
        }
        if let Some(t) = &self.spec.time_limit {
            cmd.arg(format!("--time={t}"));
        }
        cmd.args(&self.spec.extra_args).arg(&script);
        let out = run(&mut cmd, "sbatch")?;
        let id = out.split(';').next().unwrap_or("").trim().to_owned();
        if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
            return Err(BackendError::Slurm {
                command: "sbatch".into(),
                message: format!("printed `{}`, not a job id", out.trim()),
            });
        }
        Ok(id)
    }

    /// Whether any task of job `id` is still pending or running.
    fn active(&self, id: &str) -> Result<bool, BackendError> {
        let out = Command::new("squeue")
            .args(["-h", "-j", id, "-o", "%i"])
            .output()
            .map_err(|e| BackendError::Slurm {
                command: "squeue".into(),
                message: e.to_string(),
            })?;
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            // A job purged from the controller's memory is finished.
            if err.contains("Invalid job id") {
                return Ok(false);
            }
            return Err(BackendError::Slurm {
                command: format!("squeue -j {id}"),
                message: err.trim().to_owned(),
            });
        }
        Ok(!String::from_utf8_lossy(&out.stdout).trim().is_empty())
    }

    /// Waits for job `id` to leave the queue, reporting the trials of each result that
    /// appears among `pending` (batch index, trials) and removing it from the list.
    fn wait(
        &self,
        id: &str,
        wdir: &Path,
        pending: &mut Vec<(usize, u64)>,
        progress: &dyn Progress,
    ) -> Result<(), BackendError> {
        let mut pause = Duration::from_millis(200);
        loop {
            // Asked before the results are looked at, so that a task which ends between the
            // two is seen with its result.
            let active = self.active(id)?;
            pending.retain(|&(i, n)| {
                let arrived = result_path(wdir, i).exists();
                if arrived {
                    progress.advance(n);
                }
                !arrived
            });
            // Every result in: done, whether or not Slurm has yet noted the tasks' end.
            if !active || pending.is_empty() {
                return Ok(());
            }
            std::thread::sleep(pause);
            pause = (pause.mul_f64(1.5)).min(self.max_poll);
        }
    }
}

fn batch_path(wdir: &Path, i: usize) -> PathBuf {
    wdir.join(format!("batch-{i:04}.json"))
}

fn result_path(wdir: &Path, i: usize) -> PathBuf {
    wdir.join(format!("result-{i:04}.json"))
}

/// Runs `cmd`, returning its standard output or its standard error as the failure.
fn run(cmd: &mut Command, name: &str) -> Result<String, BackendError> {
    let out = cmd.output().map_err(|e| BackendError::Slurm {
        command: name.into(),
        message: format!("cannot run it ({e}): is Slurm installed and on PATH?"),
    })?;
    if !out.status.success() {
        return Err(BackendError::Slurm {
            command: name.into(),
            message: String::from_utf8_lossy(&out.stderr).trim().to_owned(),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Sorted indices as a Slurm array list: `0-3,5,7-9`.
pub(crate) fn ranges(indices: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// The submissions of a wave so far: job id and the batches it ran, one line each.
fn read_jobs(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .map(|t| {
            (t.lines())
                .filter_map(|l| l.split('\t').next())
                .filter(|id| !id.is_empty())
                .map(str::to_owned)
                .collect()
        })
        .unwrap_or_default()
}

impl Backend for Slurm {
    fn run(
        &self,
        wave: &[Request],
        progress: &dyn Progress,
    ) -> Result<Vec<Vec<TrialOutcome>>, BackendError> {
        let batches = self.split(wave);
        let build = build_id()?;
        let texts: Vec<String> = batches
            .iter()
            .map(|(requests, _)| {
                let b = Batch {
                    format: super::batch::FORMAT,
                    build: build.to_owned(),
                    study: self.study.clone(),
                    requests: requests.clone(),
                };
                serde_json::to_string(&b).expect("plain data")
            })
            .collect();
        let wdir = self
            .dir
            .join(format!("wave-{}", hash_hex(texts.join("\n").as_bytes())));
        std::fs::create_dir_all(&wdir).map_err(io(&wdir))?;
        for (i, t) in texts.iter().enumerate() {
            let p = batch_path(&wdir, i);
            if std::fs::read(&p).ok().as_deref() != Some(t.as_bytes()) {
                write_file(&p, t.as_bytes())?;
            }
        }
        let hashes: Vec<String> = texts.iter().map(|t| hash_hex(t.as_bytes())).collect();
        let lens: Vec<Vec<u64>> = (batches.iter())
            .map(|(rs, _)| rs.iter().map(Request::len).collect())
            .collect();
        let read =
            |i: usize| BatchResult::read(&result_path(&wdir, i), &self.study, &hashes[i], &lens[i]);
        let number = 1 + self
            .waves
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let total: u64 = wave.iter().map(Request::len).sum();
        let what = format!(
            "slurm: wave {number} ({} batches, {total} trials, {})",
            batches.len(),
            wdir.display()
        );
        let jobs_file = wdir.join("jobs.tsv");
        let mut jobs = read_jobs(&jobs_file);
        let mut results: Vec<Option<Vec<Vec<TrialOutcome>>>> =
            (0..batches.len()).map(read).collect::<Result<_, _>>()?;
        let trials = |i: usize| lens[i].iter().sum::<u64>();
        let missing = |results: &[Option<_>]| -> Vec<usize> {
            (0..results.len())
                .filter(|&i| results[i].is_none())
                .collect()
        };
        progress.advance(
            (0..batches.len())
                .filter(|&i| results[i].is_some())
                .map(trials)
                .sum(),
        );
        if !jobs.is_empty() {
            let done = batches.len() - missing(&results).len();
            progress.note(&format!("{what}: resumed, {done} batches already done"));
        }
        // Re-attach to the job a killed coordinator left running.
        if let Some(id) = jobs.last() {
            let mut pending: Vec<_> = missing(&results)
                .into_iter()
                .map(|i| (i, trials(i)))
                .collect();
            if !pending.is_empty() && self.active(id)? {
                progress.note(&format!("{what}: re-attached to job {id}"));
                self.wait(id, &wdir, &mut pending, progress)?;
                for i in missing(&results) {
                    results[i] = read(i)?;
                }
            }
        }
        // Attempts are this coordinator's: a resumed run tries a failed batch afresh.
        let mut attempts = 0u32;
        loop {
            let todo = missing(&results);
            let Some(&first) = todo.first() else { break };
            if attempts >= self.spec.max_attempts.max(1) {
                let job = jobs.last().cloned().unwrap_or_default();
                return Err(BackendError::Gave {
                    batch: batch_path(&wdir, first),
                    attempts,
                    log: wdir.join(format!("log-{job}_{first}.txt")),
                    job,
                });
            }
            let id = self.submit(&wdir, &todo)?;
            attempts += 1;
            let again = if attempts == 1 {
                String::new()
            } else {
                format!(
                    " (attempt {attempts} of {}: the others ended without a result)",
                    self.spec.max_attempts
                )
            };
            progress.note(&format!(
                "{what}: submitted batches {} as job {id}{again}",
                ranges(&todo)
            ));
            let line = format!("{id}\t{}\n", ranges(&todo));
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&jobs_file)
                .and_then(|mut f| std::io::Write::write_all(&mut f, line.as_bytes()))
                .map_err(io(&jobs_file))?;
            jobs.push(id.clone());
            let mut pending: Vec<_> = todo.iter().map(|&i| (i, trials(i))).collect();
            self.wait(&id, &wdir, &mut pending, progress)?;
            for i in todo {
                results[i] = read(i)?;
            }
        }
        // Back into wave order: each request's pieces, in trial order.
        let mut out: Vec<Vec<TrialOutcome>> = wave
            .iter()
            .map(|r| Vec::with_capacity(r.len() as usize))
            .collect();
        for ((_, owners), r) in batches.iter().zip(results) {
            for (&w, outcomes) in owners.iter().zip(r.expect("every batch has its result")) {
                out[w].extend(outcomes);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::TerrainBank;
    use crate::rover::{Joint, Preset};
    use crate::terrain::{Band, FbmParams, GridSpec};

    #[test]
    fn a_wave_is_cut_into_even_batches_that_cover_every_trial_once() {
        let slurm = |per| Slurm {
            spec: SlurmSpec {
                trials_per_task: per,
                ..SlurmSpec::default()
            },
            dir: PathBuf::new(),
            exe: PathBuf::new(),
            study: String::new(),
            max_poll: Duration::ZERO,
            waves: Default::default(),
        };
        let (design, params) = Preset::PaperD60.build(Joint::Free);
        let bank = TerrainBank::new(
            FbmParams::new(0.3, 0.005, Band::ALL).unwrap(),
            GridSpec::new(16, 16, 1.0, 1.0).unwrap(),
            1,
            0,
        );
        let req = |ks| Request {
            design,
            params: params.clone(),
            bank: bank.clone(),
            scale: 1.0,
            protocol: Default::default(),
            ks,
        };
        let wave = vec![req(0..30), req(5..6), req(10..40)];
        for per in [1, 7, 20, 61, 1000] {
            let batches = slurm(per).split(&wave);
            assert_eq!(batches.len() as u64, 61u64.div_ceil(per), "per {per}");
            // Each request's trials, gathered in batch order, are its range once, in order.
            for (i, r) in wave.iter().enumerate() {
                let got: Vec<u64> = (batches.iter())
                    .flat_map(|(rs, owners)| rs.iter().zip(owners))
                    .filter(|(_, o)| **o == i)
                    .flat_map(|(p, _)| p.ks.clone())
                    .collect();
                assert_eq!(
                    got,
                    r.ks.clone().collect::<Vec<_>>(),
                    "per {per}, request {i}"
                );
            }
            // Even, and never above the size asked for.
            let sizes: Vec<u64> = (batches.iter())
                .map(|(rs, _)| rs.iter().map(Request::len).sum())
                .collect();
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1 && *hi <= per, "per {per}: {sizes:?}");
        }
    }

    #[test]
    fn array_lists_compress_runs() {
        assert_eq!(ranges(&[0, 1, 2, 3, 5, 7, 8, 9]), "0-3,5,7-9");
        assert_eq!(ranges(&[4]), "4");
        assert_eq!(ranges(&[]), "");
    }
}
