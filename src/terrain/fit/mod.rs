//! Identification of (H, σ) from a height map: paper §3.3, eq 7, done as a metrologist would.
//!
//! 1. NODATA is filled harmonically ([`fill_nodata`]) and a least-squares plane removed.
//! 2. The periodogram of the tapered heights is taken per bin (one bin of each conjugate pair).
//! 3. Within a band — automatic, or given — `ln Ŝ + γ` is regressed on `ln |f|` over the raw
//!    periodogram points. Each point is exponentially distributed about its mean, so
//!    `E ln Ŝ = ln S − γ` (Euler's γ) and the regression is unbiased after adding γ; equal-weight
//!    log bins would instead let the few points of a flat roll-off steer the slope.
//! 4. The taper's leakage (exact for a periodic field: a 3 × 3 convolution of the spectrum), the
//!    smoothing of filled samples and any white floor are divided out of each point's expected
//!    power with the current fit, iterated to convergence.
//! 5. Intervals come from the covariance of the points: tapered neighbouring bins of squared
//!    coherence r have cov(ln Ŝ₁, ln Ŝ₂) = Li₂(r), computed from the fitted law near DC (where
//!    the spectrum changes across the taper) and from the taper alone elsewhere, scaled by the
//!    residual variance over its theoretical π²/6 so that misfit widens them.
//!
//! The automatic band starts three bins above DC (the plane removal and taper disturb the
//! lowest ones) and ends at the inscribed Nyquist circle, or, when the spectrum flattens into a
//! white noise or quantisation floor, where the fitted law falls to ten times that floor.
//!
//! Submodules: `model` (the prepared periodogram and the regression on it), `stats` (lines,
//! quantiles, the dilogarithm and the floor model).

mod model;
mod stats;

use std::fmt;

use self::model::{BandChoice, Spectrum};
use super::spectrum::{Periodogram, Window};
use super::{Band, Heightmap, TerrainError, fill_nodata};

/// Euler–Mascheroni constant: the mean of −ln of a unit exponential variable.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;
/// Fewest periodogram points a fit accepts.
const MIN_POINTS: usize = 20;
/// The automatic band starts this many bins above DC.
const LOW_BINS: f64 = 3.0;
/// Leakage is corrected below this many bins from DC; above it, it is under 10⁻⁴ of the power.
const LEAKAGE_BINS: f64 = 60.0;

/// How to fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Frequency band, cycles/m; `None` selects it automatically (default).
    pub band: Option<Band>,
    /// Taper (default [`Window::Hann`]).
    pub window: Window,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            band: None,
            window: Window::Hann,
        }
    }
}

/// Something the user should know about a fit.
#[derive(Debug, Clone, PartialEq)]
pub enum FitWarning {
    /// The fitted H is outside (0, 1): the scan is not fBm in this band.
    NotFbm {
        /// The fitted H.
        hurst: f64,
    },
    /// The log-log spectrum curves: one power law does not describe it.
    Curvature {
        /// Change of the local H from the low to the high end of the band.
        delta_hurst: f64,
        /// The curvature's t statistic.
        t: f64,
    },
    /// σ differs between x and y by more than sampling error.
    Anisotropic {
        /// σ from bins within 30° of the x axis.
        sigma_x: f64,
        /// σ from bins within 30° of the y axis.
        sigma_y: f64,
    },
    /// A white floor (sensor noise, quantisation) was found and the band ends below it.
    NoiseFloor {
        /// RMS height of the white floor, m.
        rms: f64,
        /// Where the band was cut, cycles/m.
        cut_per_m: f64,
    },
}

impl fmt::Display for FitWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FitWarning::NotFbm { hurst } => write!(
                f,
                "fitted H = {hurst:.3} is outside (0, 1): this scan is not fBm in the fitted band"
            ),
            FitWarning::Curvature { delta_hurst, t } => write!(
                f,
                "the spectrum curves (local H changes by {delta_hurst:+.2} across the band, t = {t:.1}): \
                 one power law does not describe it; consider --band"
            ),
            FitWarning::Anisotropic { sigma_x, sigma_y } => write!(
                f,
                "the scan is anisotropic: sigma along x = {sigma_x:.3e}, along y = {sigma_y:.3e}"
            ),
            FitWarning::NoiseFloor { rms, cut_per_m } => write!(
                f,
                "a white noise floor of {:.2} mm RMS was found; the band stops at {cut_per_m:.1} cycles/m",
                rms * 1e3
            ),
        }
    }
}

/// The result of a fit.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// Hurst exponent H (reported even when outside (0, 1); see `warnings`).
    pub hurst: f64,
    /// σ in the convention of `docs/design.md`.
    pub sigma: f64,
    /// 95% confidence interval of H.
    pub hurst_ci: [f64; 2],
    /// 95% confidence interval of σ.
    pub sigma_ci: [f64; 2],
    /// The band fitted, cycles/m.
    pub band: Band,
    /// Periodogram points in the band.
    pub points: usize,
    /// Coefficient of determination of the log-log regression.
    pub r2: f64,
    /// NODATA samples filled before the fit.
    pub nodata: usize,
    /// σ from bins near the x axis (with the global H).
    pub sigma_x: f64,
    /// σ from bins near the y axis (with the global H).
    pub sigma_y: f64,
    /// Warnings, empty when the scan looks like isotropic fBm.
    pub warnings: Vec<FitWarning>,
    /// The periodogram the fit used (for figures).
    pub periodogram: Periodogram,
}

impl FitReport {
    /// The fitted power law: expected power per bin at `f` cycles/m, m².
    pub fn model_power(&self, f: f64) -> f64 {
        let (lx, ly) = self.periodogram.size;
        self.sigma * self.sigma / (lx * ly * f.powf(2.0 * self.hurst + 2.0))
    }
}

/// Fits H and σ to `map`; NaN samples are NODATA.
pub fn fit(map: &Heightmap, options: &FitOptions) -> Result<FitReport, TerrainError> {
    let fill_floor = fill_floor(map);
    let mut map = map.clone();
    let nodata = fill_nodata(&mut map)?;
    if let Some(k) = map.samples().iter().position(|z| !z.is_finite()) {
        return Err(TerrainError::NonFinite {
            i: k % map.nx(),
            j: k / map.nx(),
            value: map.samples()[k],
        });
    }
    remove_plane(&mut map);
    let pg = Periodogram::new(&map, options.window);
    let nyquist = pg.nyquist();
    let spectrum = Spectrum::new(pg, nodata as f64 / map.samples().len() as f64, fill_floor);
    let BandChoice { band, floor, found } = match options.band {
        Some(b) => BandChoice::whole(
            Band::new(b.min_per_m, b.max_per_m.min(nyquist))?,
            fill_floor,
        ),
        None => spectrum.auto_band()?,
    };
    let line = spectrum.fit_line(band, floor)?;
    Ok(spectrum.into_report(line, band, floor, found, nodata))
}

/// The white floor that harmonic filling adds, m² per bin: with a fraction q of samples filled,
/// the error (1_M − q)·Lz of the fill is a white mask times Lz (see `fill_transfer`), whose
/// power per bin is q(1 − q)·E[(Lz)²]/(nx·ny); E[(Lz)²] is measured where a sample and its four
/// neighbours are all present.
fn fill_floor(map: &Heightmap) -> f64 {
    let (nx, ny) = (map.nx(), map.ny());
    let z = map.samples();
    let missing = z.iter().filter(|v| v.is_nan()).count();
    if missing == 0 {
        return 0.0;
    }
    let (mut sum, mut n) = (0.0, 0usize);
    for j in 1..ny.saturating_sub(1) {
        for i in 1..nx - 1 {
            let k = j * nx + i;
            let lz = z[k] - 0.25 * (z[k - 1] + z[k + 1] + z[k - nx] + z[k + nx]);
            if lz.is_finite() {
                sum += lz * lz;
                n += 1;
            }
        }
    }
    let q = missing as f64 / z.len() as f64;
    if n == 0 {
        0.0
    } else {
        q * (1.0 - q) * sum / n as f64 / z.len() as f64
    }
}

/// Subtracts the least-squares plane z = c₀ + c₁x + c₂y.
fn remove_plane(map: &mut Heightmap) {
    let (nx, ny) = (map.nx(), map.ny());
    // On a regular grid the centred coordinates are orthogonal, so the normal equations decouple.
    let (xc, yc) = ((nx as f64 - 1.0) / 2.0, (ny as f64 - 1.0) / 2.0);
    let (mut s0, mut sx, mut sy, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, &z) in map.samples().iter().enumerate() {
        let (x, y) = ((k % nx) as f64 - xc, (k / nx) as f64 - yc);
        s0 += z;
        sx += z * x;
        sy += z * y;
        sxx += x * x;
        syy += y * y;
    }
    let (c0, c1, c2) = (s0 / (nx * ny) as f64, sx / sxx, sy / syy);
    for (k, z) in map.samples_mut().iter_mut().enumerate() {
        let (x, y) = ((k % nx) as f64 - xc, (k / nx) as f64 - yc);
        *z -= c0 + c1 * x + c2 * y;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_removal_leaves_nothing_of_a_plane() {
        let z: Vec<f64> = (0..35)
            .map(|k| 1.0 + 0.2 * (k % 7) as f64 - 0.1 * (k / 7) as f64)
            .collect();
        let mut m = Heightmap::new(7, 5, (0.1, 0.1), (0.0, 0.0), z).unwrap();
        remove_plane(&mut m);
        assert!(m.samples().iter().all(|z| z.abs() < 1e-12));
    }
}
