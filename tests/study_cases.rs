//! Study files and `rover-opt study` / `rover-opt robustness`: schema errors, results, threads.

use std::path::Path;

use rover_opt::estimate::Silent;
use rover_opt::study;

use crate::util::{Dir, stderr, stdout};

const SMALL: &str = r#"
name = "small"
[[terrain]]
name = "gravel"
hurst = 0.33
sigma = 0.0035
size_m = 1.0
samples = 128

[estimator]
seed = 4
trials = 3

[cases]
terrains = ["gravel"]
presets = ["paper-d90"]
joints = ["free", "fixed"]
[cases.reading]
label = "half"
sigma_scale = 0.5
why = "for the test"
[cases.other_reading]
label = "full"
sigma_scale = 1.0
why = "the other"

[robustness]
factors = [1.0, 2.0]
trials = 3
"#;

/// The paper study with fewer trials per cell (the same terrains, cases and code path).
fn paper_lab(trials: u64) -> study::Study {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_lab.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("\ntrials = 30\n"),
        "paper_lab runs 30 trials per cell"
    );
    study::parse(
        &path,
        &text.replace("\ntrials = 30\n", &format!("\ntrials = {trials}\n")),
    )
    .unwrap()
}

#[test]
fn the_paper_study_is_bit_identical_on_one_and_two_threads() {
    let s = paper_lab(3);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let r = pool
            .install(|| study::run_cases(&s, &Silent))
            .unwrap()
            .unwrap();
        (study::summary_json(&s, &r), r)
    };
    let (one, r1) = run(1);
    let (two, r2) = run(2);
    assert_eq!(one, two);
    assert_eq!(r1, r2);
    assert_eq!(r1.reading.cases.len(), 8);
    assert_eq!(r1.other_reading.as_ref().unwrap().cases.len(), 8);
}

#[test]
fn the_shipped_paper_study_validates_with_its_two_readings() {
    let s = paper_lab(30);
    let c = s.cases.as_ref().unwrap();
    assert_eq!(
        (c.terrains.len(), c.presets.len(), c.joints.len()),
        (2, 2, 2)
    );
    assert_eq!(s.estimator.trials, 30);
    // The argued reading is the calibrated σ scale, read from the calibration's output.
    let calibrated = s.calibration.as_ref().unwrap();
    assert!(
        calibrated
            .path
            .ends_with("results/paper_calibration/calibrated.toml")
    );
    assert_eq!(Some(c.reading.sigma_scale), calibrated.get("sigma_scale"));
    assert_eq!(c.other_reading.as_ref().unwrap().sigma_scale, 0.5);
    // The field cells: six observed, the small wheels on gravel held back.
    assert_eq!(s.observed.len(), 8);
    assert_eq!(s.observed.iter().filter(|o| o.counts.is_some()).count(), 6);
    assert!(s.out_dir.ends_with("results/paper_lab"), "{:?}", s.out_dir);
    assert!(!s.out_dir.to_string_lossy().contains(".."));
}

#[test]
fn study_writes_its_results_and_out_overrides_the_folder() {
    let d = Dir::new();
    d.write("small.toml", SMALL);
    let o = d.run(&["study", "small.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("gravel") && text.contains("paper-d90"),
        "{text}"
    );
    for f in [
        "cases.csv",
        "summary.json",
        "cases.svg",
        "report.md",
        "study.toml",
    ] {
        assert!(d.path("res").join(f).exists(), "{f} missing");
    }
    assert!(
        !d.path("results").exists(),
        "--out must override the default folder"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("res/summary.json")).unwrap())
            .unwrap();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        for key in [
            "terrain",
            "preset",
            "joint",
            "successes",
            "trials",
            "ci",
            "failures",
        ] {
            assert!(!c[key].is_null(), "{key} missing in {c}");
        }
        assert_eq!(c["trials"], 3);
        let ci = c["ci"].as_array().unwrap();
        assert!(ci[0].as_f64().unwrap() <= ci[1].as_f64().unwrap());
        assert!((c["sigma"].as_f64().unwrap() - 0.00175).abs() < 1e-12);
    }
    assert_eq!(json["other_reading"]["cases"].as_array().unwrap().len(), 2);
    let csv = std::fs::read_to_string(d.path("res/cases.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4);
    let report = std::fs::read_to_string(d.path("res/report.md")).unwrap();
    assert!(report.contains("for the test") && report.contains("the other"));
    assert_eq!(
        std::fs::read_to_string(d.path("res/study.toml")).unwrap(),
        SMALL
    );
    // No temporary files left behind.
    let left: Vec<_> = std::fs::read_dir(d.path("res"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn robustness_at_factor_one_repeats_the_case_table_trial_for_trial() {
    // Rough enough that the small wheels sometimes fail: the comparison has power.
    let text = SMALL
        .replace("sigma = 0.0035", "sigma = 0.008")
        .replace("presets = [\"paper-d90\"]", "presets = [\"paper-d60\"]")
        .replace("sigma_scale = 0.5", "sigma_scale = 1.3")
        .replace("trials = 3\n\n[cases]", "trials = 8\n\n[cases]")
        .replace(
            "factors = [1.0, 2.0]\ntrials = 3",
            "factors = [1.0]\ntrials = 8",
        );
    let s = study::parse(Path::new("small.toml"), &text).unwrap();
    let cases = study::run_cases(&s, &Silent).unwrap().unwrap();
    let designs: Vec<_> = (cases.reading.cases.iter())
        .map(|c| {
            let (d, p) = s.rover.build_with(c.preset, c.joint);
            (c.joint.name().to_string(), d, p)
        })
        .collect();
    let r = study::run_robustness(&s, &designs, &Silent).unwrap();
    let mut failed = 0;
    for (c, row) in cases.reading.cases.iter().zip(&r.rows) {
        assert_eq!(row.points[0].estimate, c.estimate, "{}", row.label);
        failed += c.estimate.trials - c.estimate.successes;
    }
    assert!(failed > 0, "every trial succeeded: no power");
}

#[test]
fn robustness_reports_each_design_with_its_margin() {
    let d = Dir::new();
    d.write("small.toml", SMALL);
    let o = d.run(&[
        "robustness",
        "--study",
        "small.toml",
        "--design",
        "paper-d90:fixed,gear_offset=0.02",
        "--out",
        "rob",
        "--threads",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("σ margin"), "{}", stdout(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("rob/robustness.json")).unwrap())
            .unwrap();
    let row = &json["designs"][0];
    assert_eq!(row["joint"], "fixed");
    assert!((row["clearance_m"].as_f64().unwrap() - 0.065).abs() < 1e-12);
    assert_eq!(row["points"].as_array().unwrap().len(), 2);
    assert!(d.path("rob/robustness.svg").exists());
    let bad = d.run(&[
        "robustness",
        "--study",
        "small.toml",
        "--design",
        "paper-d75",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(stderr(&bad).contains("paper-d75"), "{}", stderr(&bad));
}

#[test]
fn a_scan_path_resolves_against_the_study_file() {
    let d = Dir::new();
    std::fs::create_dir(d.path("studies")).unwrap();
    let scan = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/scans/gravel_scan.asc");
    std::fs::copy(&scan, d.path("studies/scan.asc")).unwrap();
    let text = SMALL.replace(
        "hurst = 0.33\nsigma = 0.0035\nsize_m = 1.0\nsamples = 128",
        "scan = \"scan.asc\"\nsamples = 128",
    );
    let p = d.write("studies/fit.toml", &text);
    let s = study::load(&p).unwrap();
    match &s.terrains[0].source {
        study::TerrainSource::Fitted { hurst_ci, .. } => {
            let h = s.terrains[0].params.hurst;
            assert!(hurst_ci[0] <= h && h <= hurst_ci[1]);
        }
        other => panic!("not fitted: {other:?}"),
    }
    // "Rougher than fitted", from the fit: the sweep runs at the fit's upper bound on σ, and
    // its rougher-H series at the fit's lower bound on H.
    let (t, r) = (&s.terrains[0], &s.robustness);
    let study::TerrainSource::Fitted {
        hurst_ci, sigma_ci, ..
    } = &t.source
    else {
        unreachable!()
    };
    let upper = r.fit_upper.expect("anchored on the fit");
    assert!((upper - sigma_ci[1] / t.params.sigma).abs() < 1e-12 && upper > 1.0);
    assert!(r.factors.contains(&upper), "{:?}", r.factors);
    assert!(r.factors.windows(2).all(|w| w[0] < w[1]), "{:?}", r.factors);
    assert!((t.params.hurst - r.hurst_delta - hurst_ci[0]).abs() < 1e-12);
}

/// Runs `study` on `text` and checks for a one-line error naming the line and key, exit 1, and
/// no results folder.
fn rejects(text: &str, line: usize, key: &str, also: &str) {
    let d = Dir::new();
    d.write("bad.toml", text);
    let o = d.run(&["study", "bad.toml", "--out", "out"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(
        err.contains(&format!("bad.toml:{line}:")),
        "no line {line}: {err}"
    );
    assert!(err.contains(key), "no key {key}: {err}");
    assert!(err.contains(also), "no `{also}`: {err}");
    assert!(!d.path("out").exists(), "wrote results for a bad study");
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn bad_study_files_are_one_line_errors_with_file_line_and_key() {
    // Unknown key.
    let t = SMALL.replace("trials = 3\n\n[cases]", "trials = 3\ntrails = 5\n\n[cases]");
    rejects(&t, line_of(&t, "trails"), "trails", "unknown field");
    // Wrong type.
    let t = SMALL.replace("seed = 4", "seed = \"four\"");
    rejects(&t, line_of(&t, "seed ="), "estimator.seed", "integer");
    // Out of range, with what is allowed.
    let t = SMALL.replace("hurst = 0.33", "hurst = 1.3");
    rejects(&t, line_of(&t, "hurst ="), "terrain[0].hurst", "(0, 1)");
    let t = SMALL.replace("sigma = 0.0035", "sigma = nan");
    rejects(&t, line_of(&t, "sigma = nan"), "terrain[0].sigma", "NaN");
    let t = SMALL.replace("sigma_scale = 0.5", "sigma_scale = -0.5");
    rejects(&t, line_of(&t, "-0.5"), "cases.reading.sigma_scale", "-0.5");
    // A rover override out of range names the key and the rule.
    let t = SMALL.replace(
        "[estimator]",
        "[rover]\npreset = \"paper-d90\"\n[rover.set]\nwheel_diameter = -0.1\n\n[estimator]",
    );
    rejects(
        &t,
        line_of(&t, "wheel_diameter"),
        "rover.set.wheel_diameter",
        "-0.1",
    );
    // An unknown preset lists the allowed ones.
    let t = SMALL.replace("presets = [\"paper-d90\"]", "presets = [\"paper-d75\"]");
    rejects(&t, line_of(&t, "paper-d75"), "cases.presets", "paper-d60");
    // A case naming a terrain that is not defined.
    let t = SMALL.replace("terrains = [\"gravel\"]", "terrains = [\"sand\"]");
    rejects(&t, line_of(&t, "\"sand\""), "cases.terrains", "gravel");
    // A missing scan file.
    let t = SMALL.replace(
        "hurst = 0.33\nsigma = 0.0035",
        "scan = \"scans/missing.asc\"",
    );
    rejects(
        &t,
        line_of(&t, "missing.asc"),
        "terrain[0].scan",
        "missing.asc",
    );
    // Broken TOML.
    let t = SMALL.replace("trials = 3\n\n[cases]", "trials = 3\n[cases\n");
    rejects(&t, line_of(&t, "[cases"), "", "");
}

#[test]
fn bad_soils_are_one_line_errors_with_file_line_and_key() {
    let with = |soil: &str| SMALL.replace("samples = 128\n", &format!("samples = 128\n{soil}\n"));
    // An unknown preset names the presets.
    let t = with("soil = \"quicksand\"");
    rejects(
        &t,
        line_of(&t, "name = \"gravel\""),
        "terrain[0].soil",
        "dry-sand",
    );
    // Out of range, each naming its key and rule.
    for (key, value, rule) in [
        ("n", "0.0", "0 < n"),
        ("friction_deg", "90.0", "90"),
        ("k_phi", "-1.0", "≥ 0"),
        ("cohesion_pa", "nan", "≥ 0"),
    ] {
        let t = with(&format!(
            "[terrain.soil]\npreset = \"dry-sand\"\n{key} = {value}"
        ));
        rejects(
            &t,
            line_of(&t, &format!("{key} =")),
            &format!("terrain[0].soil.{key}"),
            rule,
        );
    }
    // An unknown key, and a table missing what a soil without a preset needs.
    let t = with("[terrain.soil]\npreset = \"dry-sand\"\nk_phy = 1.0");
    rejects(&t, line_of(&t, "k_phy"), "k_phy", "unknown field");
    let t = with("[terrain.soil]\nn = 1.0");
    rejects(
        &t,
        line_of(&t, "name = \"gravel\""),
        "terrain[0].soil.k_c",
        "missing",
    );
    // A good table: the preset with one change.
    let t = with("[terrain.soil]\npreset = \"gravel\"\nfriction_deg = 35.0");
    let s = study::parse(Path::new("soil.toml"), &t).unwrap();
    let soil = s.terrains[0].soil.expect("a soil");
    assert!((soil.friction.to_degrees() - 35.0).abs() < 1e-12);
    assert_eq!(
        soil.k_phi,
        rover_opt::terrain::Soil::preset("gravel").unwrap().k_phi
    );
}

/// A long course, `size_m = [3, 1]`: a 3 m × 1 m patch at the 1 m patch's spacing, on which
/// the start and goal keep their fractions of the length, so a crossing covers three times
/// the distance and the hazard's exposure grows with it.
#[test]
fn a_long_course_is_a_rectangular_patch_and_crossings_cover_its_length() {
    let text = SMALL
        .replace(
            "size_m = 1.0\nsamples = 128",
            "size_m = [3.0, 1.0]\nsamples = 384",
        )
        .replace("joints = [\"free\", \"fixed\"]", "joints = [\"free\"]");
    let s = study::parse(Path::new("long.toml"), &text).unwrap();
    let g = s.terrains[0].grid;
    assert_eq!((g.nx, g.ny), (384, 128));
    assert_eq!((g.lx, g.ly), (3.0, 1.0));
    let r = study::run_cases(&s, &Silent).unwrap().unwrap();
    let cell = &r.reading.cases[0];
    let course = (s.protocol.goal_x - s.protocol.start_x) * 3.0;
    let h = cell.estimate.hazard.as_ref().unwrap();
    // Every crossing travelled at least the course's length along it.
    assert!(cell.estimate.successes > 0, "{:?}", cell.estimate);
    assert!(
        h.exposure_m >= cell.estimate.successes as f64 * course * 0.99,
        "{} m over {} crossings of {course} m",
        h.exposure_m,
        cell.estimate.successes
    );
    // Without a mission distance the results say nothing of one (paper_lab's files).
    assert!(!study::summary_json(&s, &r).contains("\"mission\""));
    // With one, each cell's traverses are read in mission distances: the same hazard, the
    // mean free path its inverse, P(traverse L) = e^(−λL), and a table in the report.
    let with = study::parse(
        Path::new("long.toml"),
        &text.replace("[estimator]\n", "[estimator]\nmission_distance_m = 50.0\n"),
    )
    .unwrap();
    let json: serde_json::Value = serde_json::from_str(&study::summary_json(&with, &r)).unwrap();
    let m = &json["cases"][0]["mission"];
    assert_eq!(m["exposure_m"].as_f64().unwrap(), h.exposure_m);
    assert_eq!(m["immobilisations"].as_u64().unwrap(), h.events);
    let p = m["p_traverse"].as_f64().unwrap();
    assert!((p - (-h.rate_per_m * 50.0).exp()).abs() < 1e-12, "{p}");
    if h.events > 0 {
        let mfp = m["mean_free_path_m"].as_f64().unwrap();
        assert!((mfp * h.rate_per_m - 1.0).abs() < 1e-12, "{mfp}");
    }
    let dir = Dir::new();
    study::write_cases(&with, &r, &dir.path("")).unwrap();
    let report = std::fs::read_to_string(dir.path("report.md")).unwrap();
    assert!(
        report.contains("## Mission-scale reliability") && report.contains("P(traverse 50 m)"),
        "{report}"
    );
    // A bad size is a one-line error naming the key.
    let bad = SMALL.replace("size_m = 1.0", "size_m = [3.0, -1.0]");
    let e = study::parse(Path::new("bad.toml"), &bad)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("terrain[0].size_m") && e.contains("[3.0, -1.0]"),
        "{e}"
    );
}

/// A disk reads the ground along its mid-plane only: on a terrain finer than the default pitch
/// (1/256 m) a study narrows the disks to the finest grid's step, leaves a coarser grid's
/// wheels on the default, and leaves a pitch the study sets alone.
#[test]
fn a_finer_grid_narrows_the_disks_to_its_step_unless_the_study_sets_them() {
    let pitch = |text: &str| {
        let s = study::parse(Path::new("pitch.toml"), text).unwrap();
        let (d, p) = s.rover.build();
        (p.disk_pitch, p.disks_for(d.wheel_width))
    };
    // 128 samples a metre: the default pitch, Table 2's 55 mm wheel on 15 disks.
    assert_eq!(pitch(SMALL), (Some(1.0 / 256.0), 15));
    let fine = SMALL.replace("samples = 128", "samples = 512");
    assert_eq!(pitch(&fine), (Some(1.0 / 512.0), 29));
    let set = format!(
        "{fine}\n[rover]\npreset = \"paper-d90\"\njoint = \"free\"\n[rover.set]\ndisk_pitch = 0.01\n"
    );
    assert_eq!(pitch(&set), (Some(0.01), 6));
}
