//! `rover-opt simulate` end to end.

use crate::util::{Dir, assert_one_line_error, stdout};

#[test]
fn simulate_prints_the_outcome_and_writes_trace_and_figure() {
    let d = Dir::new();
    let out = d.run(&[
        "simulate",
        "--preset",
        "paper-d90",
        "--joint",
        "free",
        "--hurst",
        "0.33",
        "--sigma",
        "0.0035",
        "--seed",
        "2",
        "--n",
        "128",
        "--trace",
        "t.csv",
        "--svg",
        "run.svg",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    for key in [
        "outcome",
        "distance_m",
        "time_s",
        "energy_j",
        "peak_pitch_deg",
        "peak_roll_deg",
        "wheel_lift",
        "body_contact_s",
    ] {
        assert!(!v[key].is_null(), "{key} missing from {v}");
    }
    assert!(
        ["success", "out", "stuck", "timeout", "tipped"].contains(&v["outcome"].as_str().unwrap())
    );
    // Table 2's 55 mm wheel on disks no wider than 1/256 m: 15; on a 512-sample metre, whose
    // step is half that, 29.
    assert_eq!(v["disks"], 15, "{v}");
    let fine = d.run(&[
        "simulate",
        "--preset",
        "paper-d90",
        "--hurst",
        "0.33",
        "--sigma",
        "0.0035",
        "--seed",
        "2",
        "--n",
        "512",
        "--json",
    ]);
    assert!(fine.status.success());
    let fine: serde_json::Value = serde_json::from_str(&stdout(&fine)).unwrap();
    assert_eq!(fine["disks"], 29, "{fine}");
    let csv = std::fs::read_to_string(d.path("t.csv")).unwrap();
    let rows = csv.lines().count();
    // A trace sample every 20 ms over the drive.
    let t = v["time_s"].as_f64().unwrap();
    assert!(
        (rows as f64 - 1.0 - t / 0.02).abs() < 3.0,
        "{rows} rows for {t} s"
    );
    let svg = std::fs::read_to_string(d.path("run.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
}

#[test]
fn simulate_reads_a_terrain_file() {
    let d = Dir::new();
    let g = d.run(&[
        "terrain", "generate", "--hurst", "0.5", "--sigma", "0.002", "--n", "100", "-o", "t.asc",
    ]);
    assert!(g.status.success());
    let out = d.run(&["simulate", "--preset", "paper-d60", "--terrain", "t.asc"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout(&out).starts_with("success"), "{}", stdout(&out));
}

#[test]
fn bad_rover_parameters_are_one_line_errors() {
    let d = Dir::new();
    let base = [
        "simulate",
        "--preset",
        "paper-d90",
        "--hurst",
        "0.3",
        "--sigma",
        "0.003",
    ];
    let with = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        d.run(&a)
    };
    assert_one_line_error(
        &with(&["--set", "wheel_diameter=-0.09"]),
        &["--set", "wheel_diameter", "-0.09"],
    );
    assert_one_line_error(
        &with(&["--set", "half_mass=0"]),
        &["--set", "half_mass", "> 0"],
    );
    assert_one_line_error(
        &with(&["--set", "gear_offset=-0.02"]),
        &["gear_offset", "below"],
    );
    assert_one_line_error(
        &with(&["--set", "wheel_colour=2"]),
        &["unknown rover parameter", "wheel_colour"],
    );
    assert_one_line_error(&with(&["--set", "disks"]), &["--set", "key=value"]);
    assert!(d.files().is_empty());
}

#[test]
fn every_settable_key_is_documented_in_the_readme() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    for key in rover_opt::rover::keys() {
        assert!(readme.contains(key), "README does not list `{key}`");
    }
}
