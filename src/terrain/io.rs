//! Height-map files: the ESRI ASCII grid (`.asc`) and plain whitespace/CSV grids.
//!
//! ESRI ASCII grid: a header of `key value` lines — `ncols`, `nrows`, `xllcorner` or
//! `xllcenter`, `yllcorner` or `yllcenter`, `cellsize` (or the `dx`/`dy` pair GDAL writes for
//! non-square cells) and optionally `NODATA_value` — then `nrows` rows of `ncols` heights, the
//! first row northernmost. Keys are case-insensitive. Heights are metres.
//!
//! Plain grid: rows of numbers separated by whitespace and/or commas, first row northernmost,
//! `#` starts a comment; the spacings come from the caller. `nan` marks NODATA.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::{Heightmap, TerrainError};
use crate::fsutil::write_atomic;

/// A height-map file that cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// The file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// The file holds no grid.
    #[error("{}: the file is empty", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A header line is malformed, unknown or out of range.
    #[error("{}:{line}: header `{key}` {problem}", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The key as written.
        key: String,
        /// What is wrong and what is allowed.
        problem: String,
    },
    /// A required header key is absent.
    #[error("{}: header has no `{key}` line (required: {required})", path.display())]
    MissingKey {
        /// The file.
        path: PathBuf,
        /// The missing key.
        key: &'static str,
        /// What the header must contain.
        required: &'static str,
    },
    /// A data token is not a number.
    #[error("{}:{line}: column {column}: `{token}` is not a number", path.display())]
    NotANumber {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The token.
        token: String,
    },
    /// A data value is infinite or NaN without being the NODATA value.
    #[error(
        "{}:{line}: column {column}: `{token}` is not a finite height (NODATA must be written as the NODATA_value)",
        path.display()
    )]
    NotFinite {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The token.
        token: String,
    },
    /// A data row has the wrong number of values.
    #[error("{}:{line}: row has {got} values, expected {expected}", path.display())]
    RaggedRow {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Values found.
        got: usize,
        /// Values expected.
        expected: usize,
    },
    /// The number of data rows disagrees with the header.
    #[error("{}: header says nrows {expected}, the file has {got} data rows", path.display())]
    RowCount {
        /// The file.
        path: PathBuf,
        /// Rows the header announced.
        expected: usize,
        /// Rows found.
        got: usize,
    },
    /// The grid itself is invalid (too small, every value NODATA, …).
    #[error("{}: {source}", path.display())]
    Grid {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: TerrainError,
    },
}

/// Reads a height map in the format its extension names: `.asc` is an ESRI ASCII grid, anything
/// else a plain grid, which needs `spacing` (dx, dy) in m.
pub fn read(path: &Path, spacing: Option<(f64, f64)>) -> Result<Heightmap, FormatError> {
    let is_asc = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("asc"));
    match (is_asc, spacing) {
        (true, _) => read_asc(path),
        (false, Some(s)) => read_plain(path, s),
        (false, None) => Err(FormatError::MissingKey {
            path: path.to_owned(),
            key: "dx/dy",
            required: "a plain grid needs --dx and --dy; an ESRI grid must end in .asc",
        }),
    }
}

fn read_text(path: &Path) -> Result<String, FormatError> {
    fs::read_to_string(path).map_err(|source| FormatError::Io {
        path: path.to_owned(),
        source,
    })
}

/// The ESRI header, as parsed.
#[derive(Default)]
struct AscHeader {
    ncols: Option<usize>,
    nrows: Option<usize>,
    /// (value, is-centre) for x and y.
    xll: Option<(f64, bool)>,
    yll: Option<(f64, bool)>,
    cellsize: Option<f64>,
    dx: Option<f64>,
    dy: Option<f64>,
    nodata: Option<f64>,
}

impl AscHeader {
    fn set(
        &mut self,
        key: &str,
        value: &str,
        err: impl Fn(String) -> FormatError,
    ) -> Result<(), FormatError> {
        let num = || -> Result<f64, FormatError> {
            value
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(format!("has value `{value}`, expected a finite number")))
        };
        let count = || -> Result<usize, FormatError> {
            value
                .parse::<usize>()
                .ok()
                .filter(|&n| n >= 2)
                .ok_or_else(|| err(format!("has value `{value}`, expected a whole number >= 2")))
        };
        let length = || -> Result<f64, FormatError> {
            num().and_then(|v| {
                (v > 0.0)
                    .then_some(v)
                    .ok_or_else(|| err(format!("has value `{value}`, expected a length > 0")))
            })
        };
        match key.to_ascii_lowercase().as_str() {
            "ncols" => self.ncols = Some(count()?),
            "nrows" => self.nrows = Some(count()?),
            "xllcorner" => self.xll = Some((num()?, false)),
            "xllcenter" => self.xll = Some((num()?, true)),
            "yllcorner" => self.yll = Some((num()?, false)),
            "yllcenter" => self.yll = Some((num()?, true)),
            "cellsize" => self.cellsize = Some(length()?),
            "dx" | "xdim" => self.dx = Some(length()?),
            "dy" | "ydim" => self.dy = Some(length()?),
            "nodata_value" => {
                // NaN is a common NODATA marker: accept it as written.
                self.nodata = Some(
                    value
                        .parse::<f64>()
                        .map_err(|_| err(format!("has value `{value}`, expected a number")))?,
                )
            }
            _ => {
                return Err(err(
                    "is not an ESRI ASCII grid key (allowed: ncols, nrows, xllcorner|xllcenter, \
                     yllcorner|yllcenter, cellsize or dx and dy, NODATA_value)"
                        .into(),
                ));
            }
        }
        Ok(())
    }
}

/// Reads an ESRI ASCII grid; NODATA samples become NaN.
pub fn read_asc(path: &Path) -> Result<Heightmap, FormatError> {
    let text = read_text(path)?;
    let p = || path.to_owned();
    let mut header = AscHeader::default();
    let mut lines = text.lines().enumerate().peekable();
    // Header lines start with a letter; the data start at the first line that does not.
    while let Some(&(n, line)) = lines.peek() {
        let trimmed = line.trim();
        if trimmed.is_empty() {
            lines.next();
            continue;
        }
        if !trimmed.starts_with(|c: char| c.is_ascii_alphabetic()) {
            break;
        }
        let mut parts = trimmed.split_whitespace();
        let key = parts.next().unwrap_or_default();
        let value = parts.next().unwrap_or_default();
        let err = |problem: String| FormatError::Header {
            path: p(),
            line: n + 1,
            key: key.to_owned(),
            problem,
        };
        if parts.next().is_some() || value.is_empty() {
            return Err(err("must be `key value` on one line".into()));
        }
        header.set(key, value, err)?;
        lines.next();
    }
    if header.ncols.is_none() && lines.peek().is_none() {
        return Err(FormatError::Empty { path: p() });
    }
    let required =
        "ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter and cellsize (or dx and dy)";
    let missing = |key| FormatError::MissingKey {
        path: p(),
        key,
        required,
    };
    let nx = header.ncols.ok_or_else(|| missing("ncols"))?;
    let ny = header.nrows.ok_or_else(|| missing("nrows"))?;
    let (dx, dy) = match (header.cellsize, header.dx, header.dy) {
        (Some(c), None, None) => (c, c),
        (None, Some(dx), Some(dy)) => (dx, dy),
        (None, None, None) => return Err(missing("cellsize")),
        _ => return Err(missing("cellsize (alone) or dx and dy (together)")),
    };
    let (xll, xc) = header.xll.ok_or_else(|| missing("xllcorner"))?;
    let (yll, yc) = header.yll.ok_or_else(|| missing("yllcorner"))?;
    let x0 = if xc { xll } else { xll + dx / 2.0 };
    let y0 = if yc { yll } else { yll + dy / 2.0 };
    let rows = parse_rows(path, lines, Some(nx), header.nodata)?;
    if rows.len() != ny {
        return Err(FormatError::RowCount {
            path: p(),
            expected: ny,
            got: rows.len(),
        });
    }
    assemble(path, rows, (dx, dy), (x0, y0))
}

/// Reads a plain whitespace/CSV grid with spacings `(dx, dy)` in m; the south-west sample is at
/// the origin.
pub fn read_plain(path: &Path, spacing: (f64, f64)) -> Result<Heightmap, FormatError> {
    let text = read_text(path)?;
    let rows = parse_rows(path, text.lines().enumerate().peekable(), None, None)?;
    if rows.is_empty() {
        return Err(FormatError::Empty {
            path: path.to_owned(),
        });
    }
    assemble(path, rows, spacing, (0.0, 0.0))
}

/// Parses data rows; a `nodata` value, or NaN, becomes NaN. Blank lines and `#` comments are
/// skipped. `width` fixes the row length (else the first row sets it).
fn parse_rows<'a>(
    path: &Path,
    lines: impl Iterator<Item = (usize, &'a str)>,
    mut width: Option<usize>,
    nodata: Option<f64>,
) -> Result<Vec<Vec<f64>>, FormatError> {
    let mut rows = Vec::new();
    for (n, line) in lines {
        let data = line.split('#').next().unwrap_or_default();
        let tokens: Vec<&str> = data
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .collect();
        if tokens.is_empty() {
            continue;
        }
        let expected = *width.get_or_insert(tokens.len());
        if tokens.len() != expected {
            return Err(FormatError::RaggedRow {
                path: path.to_owned(),
                line: n + 1,
                got: tokens.len(),
                expected,
            });
        }
        let row = tokens
            .iter()
            .enumerate()
            .map(|(c, t)| parse_height(path, n + 1, c + 1, t, nodata))
            .collect::<Result<Vec<f64>, _>>()?;
        rows.push(row);
    }
    Ok(rows)
}

fn parse_height(
    path: &Path,
    line: usize,
    column: usize,
    token: &str,
    nodata: Option<f64>,
) -> Result<f64, FormatError> {
    let v: f64 = token.parse().map_err(|_| FormatError::NotANumber {
        path: path.to_owned(),
        line,
        column,
        token: token.to_owned(),
    })?;
    // The marker is matched bit for bit: it is a sentinel, not a measurement.
    let is_nodata = v.is_nan() || nodata.is_some_and(|nd| nd.to_bits() == v.to_bits());
    if is_nodata {
        return Ok(f64::NAN);
    }
    if !v.is_finite() {
        return Err(FormatError::NotFinite {
            path: path.to_owned(),
            line,
            column,
            token: token.to_owned(),
        });
    }
    Ok(v)
}

/// Builds the map from rows given north to south; refuses an all-NODATA grid.
fn assemble(
    path: &Path,
    rows: Vec<Vec<f64>>,
    spacing: (f64, f64),
    origin: (f64, f64),
) -> Result<Heightmap, FormatError> {
    let grid = |source| FormatError::Grid {
        path: path.to_owned(),
        source,
    };
    let (nx, ny) = (rows[0].len(), rows.len());
    let z: Vec<f64> = rows.into_iter().rev().flatten().collect();
    if z.iter().all(|v| v.is_nan()) {
        return Err(grid(TerrainError::AllNodata));
    }
    Heightmap::new(nx, ny, spacing, origin, z).map_err(grid)
}

/// Writes `map` as an ESRI ASCII grid, atomically. NaN samples are written as NODATA (−9999).
/// Values are written in Rust's shortest round-trip form, so reading the file back gives the
/// identical samples.
pub fn write_asc(path: &Path, map: &Heightmap) -> Result<(), FormatError> {
    write_atomic(path, |out| write_asc_to(out, map)).map_err(|source| FormatError::Io {
        path: path.to_owned(),
        source,
    })
}

const NODATA_OUT: f64 = -9999.0;

fn write_asc_to(out: &mut dyn Write, map: &Heightmap) -> io::Result<()> {
    let (x0, y0) = map.origin();
    let (dx, dy) = (map.dx(), map.dy());
    writeln!(out, "ncols {}", map.nx())?;
    writeln!(out, "nrows {}", map.ny())?;
    writeln!(out, "xllcorner {}", x0 - dx / 2.0)?;
    writeln!(out, "yllcorner {}", y0 - dy / 2.0)?;
    if dx.to_bits() == dy.to_bits() {
        writeln!(out, "cellsize {dx}")?;
    } else {
        writeln!(out, "dx {dx}")?;
        writeln!(out, "dy {dy}")?;
    }
    if map.samples().iter().any(|v| v.is_nan()) {
        writeln!(out, "NODATA_value {NODATA_OUT}")?;
    }
    let mut line = String::new();
    for j in (0..map.ny()).rev() {
        line.clear();
        for i in 0..map.nx() {
            let v = map.at(i, j);
            let v = if v.is_nan() { NODATA_OUT } else { v };
            if i > 0 {
                line.push(' ');
            }
            line.push_str(&v.to_string());
        }
        writeln!(out, "{line}")?;
    }
    Ok(())
}
