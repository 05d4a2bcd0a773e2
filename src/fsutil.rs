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
