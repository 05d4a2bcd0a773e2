//! Helpers: a scratch directory and a runner for the real `rover-opt` binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rover_opt::terrain::{Band, FbmParams, GridSpec, Heightmap, generate};

/// A 1 m × 1 m patch at 5 mm, heights from `f(x, y)`: constructed ground for the protocol
/// and stop-cause tests.
pub fn patch(f: impl Fn(f64, f64) -> f64) -> Heightmap {
    let n = 201;
    let z = (0..n * n)
        .map(|k| f((k % n) as f64 * 0.005, (k / n) as f64 * 0.005))
        .collect();
    Heightmap::new(n, n, (0.005, 0.005), (0.0, 0.0), z).unwrap()
}

/// A scratch directory removed when dropped.
pub struct Dir {
    dir: tempfile::TempDir,
}

impl Dir {
    pub fn new() -> Self {
        Self {
            dir: tempfile::tempdir().expect("temp dir"),
        }
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).expect("write fixture");
        p
    }

    /// Names of the files in the directory, sorted.
    pub fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(self.dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// Runs `rover-opt` with `args` in this directory.
    pub fn run(&self, args: &[&str]) -> Output {
        self.run_env(args, &[])
    }

    pub fn run_env(&self, args: &[&str], env: &[(&str, &str)]) -> Output {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_rover-opt"));
        cmd.args(args).current_dir(self.dir.path());
        for (k, v) in env {
            cmd.env(k, v);
        }
        cmd.output().expect("run rover-opt")
    }
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a failed run with a single-line message on stderr containing every `needle` (an
/// argument error may add clap's pointer to `--help`, nothing else).
pub fn assert_one_line_error(o: &Output, needles: &[&str]) {
    let full = stderr(o);
    assert_eq!(o.status.code(), Some(1), "exit code; stderr: {full}");
    let err = full
        .trim_end()
        .strip_suffix("For more information, try '--help'.")
        .unwrap_or(&full)
        .trim_end()
        .to_owned();
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected, got: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
}

/// An fBm terrain on an `n × n` grid over `l × l` metres.
pub fn fbm(hurst: f64, sigma: f64, n: usize, l: f64, seed: u64) -> Heightmap {
    let p = FbmParams::new(hurst, sigma, Band::ALL).unwrap();
    generate(&p, &GridSpec::new(n, n, l, l).unwrap(), seed)
}

pub fn exists(p: &Path) -> bool {
    p.exists()
}
