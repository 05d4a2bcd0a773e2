//! Writing result files so that nothing is ever left half-written.

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Writes a file through `write` to a temporary sibling, then renames it into place, so a
/// reader (or a crash) sees either the old file or the complete new one. Missing parent
/// folders are created.
pub(crate) fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file path"))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|e| {
            // "File exists" alone does not say which file is in the way.
            match dir.ancestors().find(|a| a.is_file()) {
                Some(file) => io::Error::new(
                    e.kind(),
                    format!(
                        "{} is a file, so no folder can be made there",
                        file.display()
                    ),
                ),
                None => e,
            }
        })?;
    }
    let result = (|| {
        let mut out = BufWriter::new(fs::File::create(&tmp)?);
        write(&mut out)?;
        out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Serde for an `f64` that may be infinite: JSON has no infinity (serde_json writes `null`
/// and cannot read it back), so non-finite values travel as the strings `"inf"`, `"-inf"`.
pub mod any_f64 {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Writes `x`: a number if finite, else `"inf"` or `"-inf"` (NaN is refused).
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else if x.is_nan() {
            Err(serde::ser::Error::custom("NaN cannot be written"))
        } else if *x > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
    }

    /// Reads what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Repr::deserialize(d)? {
            Repr::Number(x) => Ok(x),
            Repr::Text(t) if t == "inf" => Ok(f64::INFINITY),
            Repr::Text(t) if t == "-inf" => Ok(f64::NEG_INFINITY),
            Repr::Text(t) => Err(serde::de::Error::custom(format!(
                "`{t}`: allowed a number, \"inf\" or \"-inf\""
            ))),
        }
    }
}
