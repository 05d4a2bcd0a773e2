//! `terrain generate` and `terrain fit` end to end.

use crate::util::{Dir, assert_one_line_error, stdout};

fn generate(d: &Dir, out: &str, extra: &[&str], threads: &str) -> std::process::Output {
    let mut args = vec![
        "terrain", "generate", "--hurst", "0.33", "--sigma", "0.0035", "--size", "1", "--n", "256",
        "--seed", "11", "-o", out,
    ];
    args.extend_from_slice(extra);
    d.run_env(&args, &[("RAYON_NUM_THREADS", threads)])
}

#[test]
fn generate_then_fit_recovers_the_parameters_through_files() {
    let d = Dir::new();
    let g = generate(&d, "g.asc", &["--svg", "map.svg", "--json"], "2");
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    let summary: serde_json::Value = serde_json::from_str(&stdout(&g)).unwrap();
    let rms = summary["rms_m"].as_f64().unwrap();
    assert!((rms - 0.012).abs() < 0.003, "rms {rms}");
    let f = d.run(&["terrain", "fit", "g.asc", "--svg", "psd.svg", "--json"]);
    assert!(f.status.success(), "{}", String::from_utf8_lossy(&f.stderr));
    let v: serde_json::Value = serde_json::from_str(&stdout(&f)).unwrap();
    for key in [
        "hurst",
        "sigma",
        "hurst_ci",
        "sigma_ci",
        "band_per_m",
        "points",
        "r2",
        "nodata",
        "warnings",
    ] {
        assert!(!v[key].is_null(), "{key} missing from {v}");
    }
    let h = v["hurst"].as_f64().unwrap();
    let ci = [
        v["hurst_ci"][0].as_f64().unwrap(),
        v["hurst_ci"][1].as_f64().unwrap(),
    ];
    assert!(ci[0] < h && h < ci[1]);
    assert!((h - 0.33).abs() < 0.06, "H {h}");
    for svg in ["map.svg", "psd.svg"] {
        let text = std::fs::read_to_string(d.path(svg)).unwrap();
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{svg} is not a whole SVG"
        );
        assert!(text.contains("</text>"), "{svg} has no labels");
    }
}

#[test]
fn the_same_seed_gives_a_bit_identical_file_on_one_and_two_threads() {
    let d = Dir::new();
    assert!(generate(&d, "one.asc", &[], "1").status.success());
    assert!(generate(&d, "two.asc", &[], "2").status.success());
    let (a, b) = (
        std::fs::read(d.path("one.asc")).unwrap(),
        std::fs::read(d.path("two.asc")).unwrap(),
    );
    assert!(a == b, "files differ");
    let other = d.run(&[
        "terrain",
        "generate",
        "--hurst",
        "0.33",
        "--sigma",
        "0.0035",
        "--seed",
        "12",
        "-o",
        "three.asc",
    ]);
    assert!(other.status.success());
    assert!(
        std::fs::read(d.path("three.asc")).unwrap() != a,
        "another seed must differ"
    );
}

fn generate_fails(args: &[&str], needles: &[&str]) {
    let d = Dir::new();
    let mut all = vec!["terrain", "generate", "-o", "t.asc", "--svg", "t.svg"];
    all.extend_from_slice(args);
    let out = d.run(&all);
    assert_one_line_error(&out, needles);
    assert!(d.files().is_empty(), "left behind: {:?}", d.files());
}

#[test]
fn out_of_range_flags_are_one_line_errors_and_write_nothing() {
    generate_fails(
        &["--hurst", "1.2", "--sigma", "0.01"],
        &["--hurst", "1.2", "(0, 1)"],
    );
    generate_fails(
        &["--hurst", "0.5", "--sigma", "0"],
        &["--sigma", "0", "> 0"],
    );
    generate_fails(
        &["--hurst", "0.5", "--sigma", "-0.01"],
        &["--sigma", "-0.01"],
    );
    generate_fails(&["--hurst", "0.5", "--sigma", "NaN"], &["--sigma", "NaN"]);
    generate_fails(
        &["--hurst", "0.5", "--sigma", "0.01", "--n", "1"],
        &["--n", "1 x 1"],
    );
    generate_fails(
        &["--hurst", "0.5", "--sigma", "0.01", "--size", "0x1"],
        &["--size", "0"],
    );
    generate_fails(
        &["--hurst", "0.5", "--sigma", "0.01", "--band", "9:3"],
        &["--band", "9:3"],
    );
    generate_fails(&["--hurst", "abc", "--sigma", "0.01"], &["--hurst", "abc"]);
}
