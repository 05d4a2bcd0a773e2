//! The cluster backend without a cluster: batch files through the worker, and `--backend slurm`
//! against stand-in `sbatch`/`squeue` scripts that run each array task at once (the real Slurm
//! is `tests/slurm/backend-test.sh`, which `.ci/run` runs). Results must be the local
//! backend's, bit for bit; faults must be retried, then named.

use std::os::unix::fs::PermissionsExt;
use std::path::Path;

use rover_opt::cluster::{
    Backend, BackendError, Batch, BatchResult, Request, build_id, run_local, run_worker,
    study_fingerprint,
};
use rover_opt::estimate::{Progress, Silent};
use rover_opt::sim::TrialOutcome;
use rover_opt::study;

use crate::util::{Dir, assert_one_line_error, stderr};

/// A small case table (two readings, both joints): cheap, with failures among its trials.
/// Rigid ground keeps it fast; the soil's round trip is checked on the shipped studies.
const SMALL: &str = r#"
name = "small"
[[terrain]]
name = "gravel"
hurst = 0.33
sigma = 0.008
size_m = 1.0
samples = 128

[estimator]
seed = 4
trials = 4

[cases]
terrains = ["gravel"]
presets = ["paper-d60"]
joints = ["free", "fixed"]
[cases.reading]
label = "as fitted"
sigma_scale = 1.0
why = "for the test"
[cases.other_reading]
label = "rougher"
sigma_scale = 1.5
why = "the other"

[robustness]
factors = [1.0, 1.5]
trials = 4

[backend]
trials_per_task = 4
"#;

/// A backend that writes each wave as one batch file, runs it through the worker and reads the
/// result file back: the cluster's whole file path, in this process.
struct Files<'a> {
    dir: &'a Dir,
    study: String,
}

impl Backend for Files<'_> {
    fn run(
        &self,
        wave: &[Request],
        _: &dyn Progress,
    ) -> Result<Vec<Vec<TrialOutcome>>, BackendError> {
        let batch = Batch {
            format: 1,
            build: build_id()?.to_owned(),
            study: self.study.clone(),
            requests: wave.to_vec(),
        };
        let text = serde_json::to_string(&batch).unwrap();
        let (b, r) = (self.dir.path("batch.json"), self.dir.path("result.json"));
        std::fs::write(&b, &text).unwrap();
        run_worker(&b, &r, Some(&self.study), &Silent)?;
        let lens: Vec<u64> = wave.iter().map(Request::len).collect();
        let hash = Batch::read(&b, None)?.1;
        Ok(BatchResult::read(&r, &self.study, &hash, &lens)?.expect("a whole result"))
    }
}

#[test]
fn a_case_table_through_batch_files_is_bit_identical_to_the_local_run() {
    let d = Dir::new();
    let s = study::parse(Path::new("small.toml"), SMALL).unwrap();
    let files = Files {
        dir: &d,
        study: study_fingerprint(&s.text),
    };
    let local = study::run_cases(&s, &Silent).unwrap().unwrap();
    let through = study::run_cases_on(&s, &files, &Silent).unwrap().unwrap();
    assert_eq!(local, through);
    // The comparison has power: some trials fail.
    let cells = local
        .reading
        .cases
        .iter()
        .chain(&local.other_reading.as_ref().unwrap().cases);
    let successes: u64 = cells.clone().map(|c| c.estimate.successes).sum();
    assert!(successes > 0 && successes < 16, "{successes} of 16");
    // And the robustness sweep, the other wave kind of a case study.
    let designs = vec![{
        let (dz, p) = s.rover.build();
        ("baseline".to_owned(), dz, p)
    }];
    assert_eq!(
        study::run_robustness(&s, &designs, &Silent).unwrap(),
        study::run_robustness_on(&s, &designs, &files, &Silent).unwrap()
    );
}

#[test]
fn a_request_read_back_from_its_batch_runs_the_same_trials() {
    // Every shipped study's terrains and rover, rigid and soil: the batch format loses no bit.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut checked = 0;
    for e in std::fs::read_dir(&root).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let s = study::load(&p).unwrap();
        let (design, params) = s.rover.build();
        let wave: Vec<Request> = (0..s.terrains.len())
            .map(|i| Request {
                design,
                params: params.clone(),
                bank: s.bank(i, 1.0, 0.0),
                scale: 1.25,
                protocol: s.protocol,
                ks: 3..4,
            })
            .collect();
        let text = serde_json::to_string(&wave).unwrap();
        let back: Vec<Request> = serde_json::from_str(&text).unwrap();
        assert_eq!(
            serde_json::to_string(&back).unwrap(),
            text,
            "{}",
            p.display()
        );
        for (a, b) in wave.iter().zip(&back) {
            assert_eq!(a.params, b.params);
            assert_eq!(a.bank.model_text(), b.bank.model_text());
            assert_eq!(a.bank.heights(3), b.bank.heights(3));
        }
        // One trial per terrain kind, from the original and from the copy.
        assert_eq!(
            run_local(&wave, &Silent).unwrap(),
            run_local(&back, &Silent).unwrap()
        );
        checked += 1;
    }
    assert!(checked >= 5, "{checked} studies");
}

#[test]
fn a_torn_result_is_run_again_and_a_foreign_one_is_refused() {
    let d = Dir::new();
    let s = study::parse(Path::new("small.toml"), SMALL).unwrap();
    let (design, params) = s.rover.build();
    let wave = vec![Request {
        design,
        params,
        bank: s.bank(0, 1.0, 0.0),
        scale: 1.0,
        protocol: s.protocol,
        ks: 0..2,
    }];
    let fp = study_fingerprint(&s.text);
    let files = Files {
        dir: &d,
        study: fp.clone(),
    };
    files.run(&wave, &Silent).unwrap();
    let (b, r) = (d.path("batch.json"), d.path("result.json"));
    let hash = Batch::read(&b, None).unwrap().1;
    let whole = std::fs::read(&r).unwrap();
    assert!(BatchResult::read(&r, &fp, &hash, &[2]).unwrap().is_some());
    // Torn: cut anywhere, it is no result (the batch is run again).
    std::fs::write(&r, &whole[..whole.len() / 2]).unwrap();
    assert!(BatchResult::read(&r, &fp, &hash, &[2]).unwrap().is_none());
    // Another study's or another batch's result is refused, naming the file.
    std::fs::write(&r, &whole).unwrap();
    for (study, batch) in [
        ("0123456789abcdef", hash.as_str()),
        (fp.as_str(), "0123456789abcdef"),
    ] {
        let e = BatchResult::read(&r, study, batch, &[2])
            .unwrap_err()
            .to_string();
        assert!(e.contains("result.json") && e.contains("expected"), "{e}");
    }
}

/// Stand-in `sbatch` and `squeue` in `d/bin`: sbatch runs each task of the array at once, in
/// order, except those listed in `$FAKE_FAIL` as `job:index` or `*:index`; squeue shows no job
/// (everything has ended). Returns the PATH to run with.
fn fake_slurm(d: &Dir) -> String {
    let bin = d.path("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = r#"#!/bin/sh
if [ "$1" = --version ]; then echo "slurm 22.05.8 (stand-in)"; exit 0; fi
array=""; chdir=""; script=""
for a in "$@"; do
  case "$a" in
    --array=*) array=${a#--array=} ;;
    --chdir=*) chdir=${a#--chdir=} ;;
    --*) ;;
    *) script=$a ;;
  esac
done
jobs="$(dirname "$0")/jobs"
n=$(cat "$jobs" 2>/dev/null || echo 0); n=$((n + 1)); echo $n > "$jobs"
echo "--array=$array" >> "$(dirname "$0")/calls"
array=${array%%\%*}
for part in $(echo "$array" | tr ',' ' '); do
  lo=${part%-*}; hi=${part#*-}
  for i in $(seq "$lo" "$hi"); do
    skip=no
    for f in $FAKE_FAIL; do
      if [ "$f" = "$n:$i" ] || [ "$f" = "*:$i" ]; then skip=yes; fi
    done
    [ $skip = yes ] && continue
    (cd "$chdir" && SLURM_ARRAY_TASK_ID=$i sh "$script" > "log-${n}_$i.txt" 2>&1)
  done
done
echo "$n;roveropt"
"#;
    for (name, text) in [("sbatch", sbatch), ("squeue", "#!/bin/sh\nexit 0\n")] {
        let p = bin.join(name);
        std::fs::write(&p, text).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    format!("{}:{}", bin.display(), std::env::var("PATH").unwrap())
}

fn same_results(a: &Path, b: &Path) {
    let mut n = 0;
    for e in std::fs::read_dir(a).unwrap() {
        let name = e.unwrap().file_name();
        if name == "manifest.json" {
            continue;
        }
        let x = std::fs::read(a.join(&name)).unwrap();
        let y = std::fs::read(b.join(&name)).unwrap_or_default();
        assert!(x == y, "{} differs", name.to_string_lossy());
        n += 1;
    }
    assert!(n >= 5, "{n} result files");
    assert!(!b.join(".slurm").exists(), "the work folder is left behind");
}

/// A scratch folder with the small study, the stand-in Slurm (its PATH returned) and the
/// study's local results in `local/`.
fn with_local_run() -> (Dir, String) {
    let d = Dir::new();
    d.write("small.toml", SMALL);
    let path = fake_slurm(&d);
    let local = d.run(&["study", "small.toml", "--out", "local"]);
    assert!(local.status.success(), "{}", stderr(&local));
    (d, path)
}

#[test]
fn slurm_backend_gives_the_local_results_and_resubmits_a_lost_task() {
    let (d, path) = with_local_run();
    // 16 trials in batches of 4: four tasks; task 2 of the first array ends without a result.
    let o = d.run_env(
        &[
            "study",
            "small.toml",
            "--out",
            "slurm",
            "--backend",
            "slurm",
        ],
        &[("PATH", &path), ("FAKE_FAIL", "1:2")],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("submitted batches 0-3 as job 1"), "{err}");
    assert!(
        err.contains("submitted batches 2 as job 2 (attempt 2 of 3"),
        "{err}"
    );
    same_results(&d.path("local"), &d.path("slurm"));
    let calls = std::fs::read_to_string(d.path("bin/calls")).unwrap();
    assert_eq!(calls, "--array=0-3\n--array=2\n");
}

#[test]
fn a_batch_that_keeps_failing_is_named_with_its_job_and_log() {
    let d = Dir::new();
    d.write("small.toml", SMALL);
    let path = fake_slurm(&d);
    let o = d.run_env(
        &["study", "small.toml", "--out", "res", "--backend", "slurm"],
        &[("PATH", &path), ("FAKE_FAIL", "*:1")],
    );
    let err = stderr(&o);
    let last = err.lines().last().unwrap_or("");
    assert_eq!(o.status.code(), Some(1), "{err}");
    for needle in [
        "batch-0001.json",
        "3 attempts",
        "Slurm job 3",
        "log-3_1.txt",
    ] {
        assert!(last.contains(needle), "`{needle}` missing from: {last}");
    }
    // Nothing half-written: no results, and the batches kept for a --resume.
    assert!(!d.path("res/summary.json").exists());
    assert!(d.path("res/.slurm").exists());
}

#[test]
fn a_killed_coordinator_resumes_with_the_batches_it_finished() {
    let (d, path) = with_local_run();
    // Batch 3 never comes back: the run stops after its attempts with 0-2 done...
    let o = d.run_env(
        &["study", "small.toml", "--out", "res", "--backend", "slurm"],
        &[("PATH", &path), ("FAKE_FAIL", "*:3")],
    );
    assert!(!o.status.success());
    // ...and --resume (the fault gone) runs batch 3 alone.
    let o = d.run_env(
        &[
            "study",
            "small.toml",
            "--out",
            "res",
            "--backend",
            "slurm",
            "--resume",
        ],
        &[("PATH", &path)],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("resumed, 3 batches already done"), "{err}");
    let calls = std::fs::read_to_string(d.path("bin/calls")).unwrap();
    assert_eq!(calls.lines().last(), Some("--array=3"), "{calls}");
    same_results(&d.path("local"), &d.path("res"));
    // Without --resume, a run starts afresh.
    let o = d.run_env(
        &["study", "small.toml", "--out", "res", "--backend", "slurm"],
        &[("PATH", &path)],
    );
    assert!(o.status.success());
    let calls = std::fs::read_to_string(d.path("bin/calls")).unwrap();
    assert_eq!(calls.lines().last(), Some("--array=0-3"), "{calls}");
}

#[test]
fn the_worker_refuses_a_batch_of_another_build_or_study() {
    let d = Dir::new();
    let s = study::parse(Path::new("small.toml"), SMALL).unwrap();
    let (design, params) = s.rover.build();
    let batch = |build: &str| {
        let b = Batch {
            format: 1,
            build: build.to_owned(),
            study: "00000000000000aa".into(),
            requests: vec![Request {
                design,
                params: params.clone(),
                bank: s.bank(0, 1.0, 0.0),
                scale: 1.0,
                protocol: s.protocol,
                ks: 0..1,
            }],
        };
        d.write("batch.json", &serde_json::to_string(&b).unwrap())
    };
    batch("0.0.1-0000000000000000");
    let o = d.run(&["worker", "batch.json", "-o", "result.json"]);
    assert_one_line_error(
        &o,
        &[
            "batch.json",
            "build 0.0.1-0000000000000000",
            "this is build",
        ],
    );
    // The binary's own build, from its refusal, is accepted, but not for another study.
    let err = stderr(&o);
    let own = err
        .split("this is build ")
        .nth(1)
        .unwrap()
        .split(':')
        .next()
        .unwrap();
    batch(own);
    let o = d.run(&[
        "worker",
        "batch.json",
        "-o",
        "result.json",
        "--study",
        "00000000000000bb",
    ]);
    assert_one_line_error(
        &o,
        &[
            "batch.json",
            "study fingerprint 00000000000000aa",
            "00000000000000bb",
        ],
    );
    assert!(!d.path("result.json").exists());
    let o = d.run(&[
        "worker",
        "batch.json",
        "-o",
        "result.json",
        "--study",
        "00000000000000aa",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("result.json")).unwrap()).unwrap();
    assert_eq!(r["outcomes"][0].as_array().unwrap().len(), 1);
    // Not a batch at all.
    d.write("batch.json", "{\"format\": 1}");
    assert_one_line_error(
        &d.run(&["worker", "batch.json", "-o", "result.json"]),
        &["batch.json", "not a rover-opt batch file"],
    );
}

#[test]
fn slurm_misconfigured_is_a_one_line_error() {
    let d = Dir::new();
    d.write("small.toml", SMALL);
    // No Slurm on PATH.
    let empty = d.path("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = d.run_env(
        &["study", "small.toml", "--out", "res", "--backend", "slurm"],
        &[("PATH", empty.to_str().unwrap())],
    );
    assert_one_line_error(&o, &["sbatch", "is Slurm installed and on PATH"]);
    // A bad [backend] value names its key and line.
    d.write(
        "bad.toml",
        &SMALL.replace("trials_per_task = 4", "trials_per_task = 0"),
    );
    assert_one_line_error(
        &d.run(&["study", "bad.toml", "--backend", "slurm"]),
        &[
            "bad.toml:",
            "backend.trials_per_task",
            "0",
            "an integer in [1,",
        ],
    );
    d.write(
        "bad.toml",
        &SMALL.replace("trials_per_task = 4", "partition = \"a b\""),
    );
    assert_one_line_error(
        &d.run(&["study", "bad.toml"]),
        &["bad.toml:", "backend.partition", "without spaces"],
    );
    d.write(
        "bad.toml",
        &SMALL.replace("trials_per_task = 4", "tasks = 6"),
    );
    assert_one_line_error(&d.run(&["study", "bad.toml"]), &["bad.toml:", "tasks"]);
    // --resume on a local case table keeps no journal to resume.
    assert_one_line_error(
        &d.run(&["study", "small.toml", "--resume"]),
        &["--resume", "--backend slurm"],
    );
}
