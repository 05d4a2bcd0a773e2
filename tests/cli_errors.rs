//! What a new user meets on the command line: argument errors in full (the argument named,
//! allowed values listed, a misspelt flag's suggestion), help for a bare `rover-opt`, smoke
//! runs that never land on a study's own results, and a word before results are replaced.

use crate::util::{Dir, stderr};

fn fails_with(d: &Dir, args: &[&str], needles: &[&str]) {
    let o = d.run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` missing from:\n{err}");
    }
}

#[test]
fn argument_errors_name_the_argument_and_what_is_allowed() {
    let d = Dir::new();
    // A missing argument is named.
    fails_with(&d, &["study"], &["required", "<FILE>"]);
    // Conflicting flags are both named.
    fails_with(
        &d,
        &[
            "simulate",
            "--preset",
            "paper-d60",
            "--terrain",
            "x.asc",
            "--hurst",
            "0.3",
            "--sigma",
            "0.003",
        ],
        &["--terrain", "cannot be used with", "--hurst"],
    );
    // A misspelt flag gets a suggestion.
    fails_with(
        &d,
        &["study", "s.toml", "--thread", "2"],
        &["--thread", "--threads"],
    );
    // A bad name lists the allowed ones.
    fails_with(
        &d,
        &["simulate", "--preset", "paper-d45"],
        &["paper-d45", "paper-d90", "paper-d60"],
    );
    fails_with(
        &d,
        &["simulate", "--preset", "paper-d60", "--joint", "loose"],
        &["loose", "free", "fixed"],
    );
    // The lattice check: its levels' range, and only for a design search; nothing written.
    std::fs::create_dir_all(d.path("studies")).unwrap();
    d.write("studies/tiny.toml", TINY);
    fails_with(
        &d,
        &["study", "studies/tiny.toml", "--lattice", "12"],
        &["--lattice", "12", "2 to 9"],
    );
    fails_with(
        &d,
        &["study", "studies/tiny.toml", "--lattice", "3"],
        &["--lattice", "design searches", "tiny.toml"],
    );
    assert!(!d.path("results").exists());
    // Bare `rover-opt`: the help, listing the commands.
    fails_with(
        &d,
        &[],
        &["Usage:", "study", "calibrate", "simulate", "terrain"],
    );
}

/// A study small enough to run in a second, its results in `../results/tiny` of the file.
const TINY: &str = r#"
name = "tiny"
[[terrain]]
name = "gravel"
hurst = 0.33
sigma = 0.0035
size_m = 1.0
samples = 64
[estimator]
seed = 1
trials = 2
[cases]
terrains = ["gravel"]
presets = ["paper-d90"]
joints = ["free"]
[output]
dir = "../results/tiny"
"#;

#[test]
fn a_run_says_when_it_replaces_results_and_writes_where_its_file_says() {
    let d = Dir::new();
    std::fs::create_dir_all(d.path("studies")).unwrap();
    d.write("studies/tiny.toml", TINY);
    let first = d.run(&["study", "studies/tiny.toml"]);
    assert!(first.status.success(), "{}", stderr(&first));
    // `dir` resolves against the study file, not the working directory.
    assert!(d.path("results/tiny/summary.json").exists());
    // The manifest says what made them.
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(d.path("results/tiny/manifest.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(m["seed"], 1);
    assert_eq!(m["rover_opt"], env!("CARGO_PKG_VERSION"));
    assert!(m["threads"].as_u64().unwrap() >= 1);
    assert!(m["wall_time_s"].as_f64().unwrap() > 0.0);
    assert_eq!(m["study_fnv64"].as_str().unwrap().len(), 16);
    assert!(!stderr(&first).contains("replacing"), "{}", stderr(&first));
    let again = d.run(&["study", "studies/tiny.toml"]);
    assert!(again.status.success());
    let err = stderr(&again);
    assert!(
        err.lines()
            .next()
            .unwrap_or("")
            .contains("replacing the results in"),
        "the first line should say so: {err}"
    );
}

#[test]
fn a_figure_path_under_a_file_names_the_file_in_the_way() {
    let d = Dir::new();
    d.write("notes", "a file, not a folder");
    let o = d.run(&[
        "terrain",
        "generate",
        "--hurst",
        "0.3",
        "--sigma",
        "0.003",
        "--n",
        "32",
        "-o",
        "t.asc",
        "--svg",
        "notes/t.svg",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("notes is a file"), "{err}");
    // Written figures are announced.
    let o = d.run(&["terrain", "fit", "t.asc", "--svg", "psd.svg"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("wrote psd.svg"), "{}", stderr(&o));
}
