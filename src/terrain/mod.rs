//! Terrain: height maps, fractional-Brownian-motion synthesis and (H, σ) identification.
//!
//! Implements section 3 of Yokokohji, Chaen & Yoshikawa, "Evaluation of uneven terrain
//! traversability for wheeled mobile robots by fractal terrain model" (eqs 4–8), in the σ
//! convention of `docs/design.md`: with `Z_lm` the unnormalised DFT of the `nx × ny` heights of a
//! patch of area `A`, the expected power per DFT bin is
//!
//! ```text
//! E|Z_lm|² / (nx·ny)² = σ² / (A · |f_lm|^(2H+2)),   f in cycles per metre,
//! ```
//!
//! so σ is a property of the ground, not of the patch size or grid. For a 1 m × 1 m patch it is
//! the paper's σ of eq 4.

mod bounds;
mod fbm;
mod fill;
mod fit;
mod heightmap;
pub mod io;
mod ruts;
mod soil;
mod spectrum;

pub use bounds::{Ground, KeptMax, ROUNDING_MARGIN};
pub use fbm::{FbmParams, GridSpec, add_scan_defects, generate};
pub use fill::{MAX_NODATA_FRACTION, fill_nodata};
pub use fit::{FitOptions, FitReport, FitWarning, fit};
pub use heightmap::{CellPoint, Heightmap};
pub use ruts::{Disk, Ruts};
pub use soil::{PRESETS as SOIL_PRESETS, Preset as SoilPreset, Soil, SoilError};
pub use spectrum::{Periodogram, PsdPoint, Window};

/// A band of spatial frequencies `[min, max]` in cycles per metre (radial, |f|).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Band {
    /// Lowest frequency kept, cycles/m (≥ 0).
    pub min_per_m: f64,
    /// Highest frequency kept, cycles/m (> `min_per_m`; may be infinite).
    #[serde(with = "crate::fsutil::any_f64")]
    pub max_per_m: f64,
}

impl Band {
    /// The band that keeps every frequency the grid can represent.
    pub const ALL: Band = Band {
        min_per_m: 0.0,
        max_per_m: f64::INFINITY,
    };

    /// A validated band: `0 ≤ min < max`, neither NaN.
    pub fn new(min_per_m: f64, max_per_m: f64) -> Result<Self, TerrainError> {
        if min_per_m.is_nan() || max_per_m.is_nan() || min_per_m < 0.0 || max_per_m <= min_per_m {
            return Err(TerrainError::Band {
                min: min_per_m,
                max: max_per_m,
            });
        }
        Ok(Self {
            min_per_m,
            max_per_m,
        })
    }

    /// True if `f` (cycles/m) lies in the band, ends included.
    pub fn contains(&self, f: f64) -> bool {
        f >= self.min_per_m && f <= self.max_per_m
    }
}

/// Invalid terrain parameters, grids or data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TerrainError {
    /// The Hurst exponent is outside (0, 1).
    #[error("hurst must be in (0, 1), got {value}")]
    Hurst {
        /// The value given.
        value: f64,
    },
    /// σ is not a finite positive number.
    #[error("sigma must be a finite number > 0, got {value}")]
    Sigma {
        /// The value given.
        value: f64,
    },
    /// The band is empty, negative or NaN.
    #[error("band must satisfy 0 <= min < max (cycles/m), got {min}:{max}")]
    Band {
        /// Lower end given, cycles/m.
        min: f64,
        /// Upper end given, cycles/m.
        max: f64,
    },
    /// The grid has fewer than 2 samples along one axis.
    #[error("grid must be at least 2 x 2 samples, got {nx} x {ny}")]
    GridTooSmall {
        /// Columns.
        nx: usize,
        /// Rows.
        ny: usize,
    },
    /// The number of samples does not match the grid.
    #[error("grid needs {expected} samples, got {got}")]
    SampleCount {
        /// nx·ny.
        expected: usize,
        /// Samples supplied.
        got: usize,
    },
    /// A spacing or patch length is not finite and positive.
    #[error("{name} must be a finite length > 0 m, got {value}")]
    Spacing {
        /// Which length.
        name: &'static str,
        /// The value given, m.
        value: f64,
    },
    /// A noise level that is negative or not finite.
    #[error("noise must be a finite RMS height >= 0 m, got {value}")]
    Noise {
        /// The value given, m.
        value: f64,
    },
    /// A NODATA fraction outside [0, 1).
    #[error("NODATA fraction must be in [0, 1), got {value}")]
    NodataFraction {
        /// The value given.
        value: f64,
    },
    /// Every sample is NODATA.
    #[error("every sample is NODATA: nothing to fit")]
    AllNodata,
    /// Too many samples are NODATA to fill them honestly.
    #[error(
        "{missing} of {total} samples are NODATA ({:.1}%), more than the {:.0}% that can be filled",
        100.0 * *missing as f64 / *total as f64,
        100.0 * MAX_NODATA_FRACTION
    )]
    TooMuchNodata {
        /// NODATA samples.
        missing: usize,
        /// All samples.
        total: usize,
    },
    /// The scan contains a non-finite height that is not marked NODATA.
    #[error("sample ({i}, {j}) is {value}, not a finite height")]
    NonFinite {
        /// Column.
        i: usize,
        /// Row (0 southernmost).
        j: usize,
        /// The value.
        value: f64,
    },
    /// The fit band holds too few periodogram points for a regression.
    #[error(
        "the band {min:.3}..{max:.3} cycles/m holds {points} periodogram points; at least {needed} are needed"
    )]
    TooFewPoints {
        /// Points in the band.
        points: usize,
        /// Minimum for a fit.
        needed: usize,
        /// Band used, cycles/m.
        min: f64,
        /// Band used, cycles/m.
        max: f64,
    },
    /// The scan is flat (zero power in the band): σ would be 0.
    #[error("the scan has no height variation in the fit band")]
    Flat,
}
