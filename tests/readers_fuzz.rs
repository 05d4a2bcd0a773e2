//! The readers never panic: random bytes and mutated valid files fed to the `.asc` reader, the
//! study-file loader and the field-CSV reader give either a result or a one-line error that
//! names the file.

use std::path::Path;

use proptest::prelude::*;
use rover_opt::study;
use rover_opt::terrain::io;

use crate::util::Dir;

const ASC: &str = "ncols 4\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 0.01\nNODATA_value -9999\n\
0.1 0.2 0.3 0.4\n0.5 -9999 0.7 0.8\n0.9 1.0 1.1 1.2\n";

const STUDY: &str = r#"name = "fuzz"
[[terrain]]
name = "brick"
hurst = 0.36
sigma = 0.008
samples = 64
[estimator]
seed = 1
trials = 2
[cases]
terrains = ["brick"]
presets = ["paper-d60"]
joints = ["free", "fixed"]
[[observed]]
terrain = "brick"
preset = "paper-d60"
joint = "free"
successes = 1
trials = 2
[calibrate]
grid = 3
[[calibrate.parameter]]
name = "sigma_scale"
range = [0.5, 1.5]
"#;

const CSV: &str = "terrain,preset,joint,successes,trials,paper_sim_pct\nbrick,paper-d60,free,0,30,13\nbrick,paper-d60,fixed,,,12\n";

/// `text` with a mutation: bytes cut out, bytes spliced in, or one byte replaced.
fn mutated(text: &'static str) -> impl Strategy<Value = Vec<u8>> {
    let n = text.len();
    (
        0..n,
        0..n,
        proptest::collection::vec(any::<u8>(), 0..8),
        0..3u8,
    )
        .prop_map(move |(a, b, bytes, kind)| {
            let (lo, hi) = (a.min(b), a.max(b));
            let mut v = text.as_bytes().to_vec();
            match kind {
                0 => {
                    v.drain(lo..hi.min(lo + 12));
                }
                1 => {
                    v.splice(lo..lo, bytes);
                }
                _ => v[lo] = bytes.first().copied().unwrap_or(b'#'),
            }
            v
        })
}

fn any_bytes() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(any::<u8>(), 0..200)
}

/// The error, if any, is one line naming the file.
fn one_line_naming(e: impl std::fmt::Display, path: &Path) -> Result<(), TestCaseError> {
    let s = e.to_string();
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    prop_assert!(!s.trim().contains('\n'), "more than one line: {s}");
    prop_assert!(s.contains(&name), "`{name}` not named in: {s}");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn the_asc_reader_never_panics(bytes in prop_oneof![any_bytes(), mutated(ASC)]) {
        let d = Dir::new();
        let path = d.path("scan.asc");
        std::fs::write(&path, &bytes).unwrap();
        if let Err(e) = io::read_asc(&path) {
            one_line_naming(e, &path)?;
        }
    }

    #[test]
    fn the_study_loader_never_panics(bytes in prop_oneof![any_bytes(), mutated(STUDY)]) {
        let d = Dir::new();
        let path = d.path("fuzz.toml");
        std::fs::write(&path, &bytes).unwrap();
        if let Err(e) = study::load(&path) {
            one_line_naming(e, &path)?;
        }
    }

    #[test]
    fn the_field_csv_reader_never_panics(bytes in prop_oneof![any_bytes(), mutated(CSV)]) {
        let d = Dir::new();
        let csv = d.path("field.csv");
        std::fs::write(&csv, &bytes).unwrap();
        let path = d.path("fuzz.toml");
        let text = STUDY.replacen("name = \"fuzz\"\n", "name = \"fuzz\"\nobserved_csv = \"field.csv\"\n", 1);
        std::fs::write(&path, text).unwrap();
        if let Err(e) = study::load(&path) {
            let s = e.to_string();
            prop_assert!(!s.trim().contains('\n'), "more than one line: {s}");
            prop_assert!(s.contains("field.csv") || s.contains("fuzz.toml"), "no file named: {s}");
        }
    }
}
