//! Spectral synthesis of fBm height fields (paper §3.2, eqs 4–6, σ per `docs/design.md`).
//!
//! Each bin of one half plane gets a complex Gaussian coefficient of uniformly random phase and
//! mean power `(nx·ny)² S(f)`; its conjugate partner gets the conjugate, so the field is real.
//! The self-conjugate bins (the Nyquist rows and columns of even sizes) get a real Gaussian of
//! the same mean power, so every bin, Nyquist included, has the power of the model; DC is zero.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rustfft::num_complex::Complex64;

use super::spectrum::{Fft2, Kernels, signed_frequency};
use super::{Band, Heightmap, TerrainError};

/// The two fBm parameters and the band the terrain is generated in.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FbmParams {
    /// Hurst exponent H, in (0, 1): 0.5 is Brownian, lower is rougher at small scales.
    pub hurst: f64,
    /// Amplitude σ in the per-bin convention of `docs/design.md`, m·m^(H) (> 0); gravel ≈ 0.0035.
    pub sigma: f64,
    /// Frequencies outside this band get no power (default: [`Band::ALL`]).
    pub band: Band,
}

impl FbmParams {
    /// Validated parameters: `0 < hurst < 1`, `sigma` finite and > 0.
    pub fn new(hurst: f64, sigma: f64, band: Band) -> Result<Self, TerrainError> {
        if !(hurst > 0.0 && hurst < 1.0) {
            return Err(TerrainError::Hurst { value: hurst });
        }
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(TerrainError::Sigma { value: sigma });
        }
        Ok(Self { hurst, sigma, band })
    }

    /// Expected power in one DFT bin at radial frequency `f` (cycles/m) of a patch of `area`
    /// m²: σ² / (A |f|^(2H+2)). Zero at DC and outside the band.
    pub fn bin_power(&self, f: f64, area: f64) -> f64 {
        if f <= 0.0 || !self.band.contains(f) {
            return 0.0;
        }
        self.sigma * self.sigma / (area * f.powf(2.0 * self.hurst + 2.0))
    }
}

impl FbmParams {
    /// Σ over the DFT bins of `grid` of `term(u, S)`, with u the bin's x frequency (cycles/m)
    /// and S its expected power.
    fn sum_bins(&self, grid: &GridSpec, term: impl Fn(f64, f64) -> f64) -> f64 {
        let area = grid.lx * grid.ly;
        let mut total = 0.0;
        for m in 0..grid.ny {
            let v = signed_frequency(m, grid.ny, grid.ly);
            for l in 0..grid.nx {
                let u = signed_frequency(l, grid.nx, grid.lx);
                total += term(u, self.bin_power((u * u + v * v).sqrt(), area));
            }
        }
        total
    }

    /// Expected mean-square height of a terrain generated on `grid`, m²: the sum of the
    /// spectrum over every DFT bin (Parseval).
    pub fn expected_variance(&self, grid: &GridSpec) -> f64 {
        self.sum_bins(grid, |_, p| p)
    }

    /// Expected RMS height difference between two points `lag` m apart along x on `grid`, m:
    /// √(Σ 2 S(f) (1 − cos 2π u·lag)) over the DFT bins (the structure function of the
    /// generated field). The relief a wheel of radius ~`lag` meets.
    pub fn increment_rms(&self, grid: &GridSpec, lag: f64) -> f64 {
        self.sum_bins(grid, |u, p| {
            2.0 * p * (1.0 - (std::f64::consts::TAU * u * lag).cos())
        })
        .sqrt()
    }
}

/// The grid a terrain is generated on: `nx × ny` samples over `lx × ly` metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridSpec {
    /// Samples along x (≥ 2).
    pub nx: usize,
    /// Samples along y (≥ 2).
    pub ny: usize,
    /// Patch length along x, m (> 0).
    pub lx: f64,
    /// Patch length along y, m (> 0).
    pub ly: f64,
}

impl GridSpec {
    /// A validated grid.
    pub fn new(nx: usize, ny: usize, lx: f64, ly: f64) -> Result<Self, TerrainError> {
        if nx < 2 || ny < 2 {
            return Err(TerrainError::GridTooSmall { nx, ny });
        }
        for (name, v) in [("patch length x", lx), ("patch length y", ly)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(TerrainError::Spacing { name, value: v });
            }
        }
        Ok(Self { nx, ny, lx, ly })
    }

    /// The finer of the two sample spacings, m.
    pub fn step(&self) -> f64 {
        (self.lx / self.nx as f64).min(self.ly / self.ny as f64)
    }
}

/// Generates one fBm terrain, deterministically from `seed`.
///
/// The patch spans `[0, lx] × [0, ly]` with samples at cell centres; its mean is zero. The field
/// is periodic over the patch (a property of spectral synthesis).
pub fn generate(params: &FbmParams, grid: &GridSpec, seed: u64) -> Heightmap {
    let GridSpec { nx, ny, lx, ly } = *grid;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut gauss = || -> f64 { StandardNormal.sample(&mut rng) };
    let area = lx * ly;
    let n = (nx * ny) as f64;
    let mut buf = vec![Complex64::new(0.0, 0.0); nx * ny];
    for m in 0..ny {
        let v = signed_frequency(m, ny, ly);
        for l in 0..nx {
            let (k, conj) = (m * nx + l, ((ny - m) % ny) * nx + (nx - l) % nx);
            if k > conj {
                continue; // set with its conjugate partner
            }
            // E|Z|² = (nx·ny)² S(f): a complex Gaussian of random phase, or a real one for the
            // self-conjugate (DC and Nyquist) bins. Draws happen whatever the band, so a
            // band-limited terrain is the same ground filtered.
            let u = signed_frequency(l, nx, lx);
            let amp = n * params.bin_power((u * u + v * v).sqrt(), area).sqrt();
            if k == conj {
                buf[k] = Complex64::new(amp * gauss(), 0.0);
            } else {
                let z = Complex64::new(gauss(), gauss()) * (amp * std::f64::consts::FRAC_1_SQRT_2);
                buf[k] = z;
                buf[conj] = z.conj();
            }
        }
    }
    Fft2::new(nx, ny, Kernels::Portable).inverse(&mut buf);
    let z = buf.iter().map(|c| c.re / n).collect();
    let (dx, dy) = (lx / nx as f64, ly / ny as f64);
    Heightmap::new(nx, ny, (dx, dy), (dx / 2.0, dy / 2.0), z)
        .expect("a validated GridSpec makes a valid height map")
}

/// Degrades a terrain the way a range scanner would: white noise of `noise_rms` m and a fraction
/// `nodata` of samples lost (set to NaN, i.e. NODATA), deterministically from `seed`. For testing
/// a fit against the defects of real scans.
pub fn add_scan_defects(
    map: &mut Heightmap,
    noise_rms: f64,
    nodata: f64,
    seed: u64,
) -> Result<(), TerrainError> {
    if !(noise_rms.is_finite() && noise_rms >= 0.0) {
        return Err(TerrainError::Noise { value: noise_rms });
    }
    if !(0.0..1.0).contains(&nodata) {
        return Err(TerrainError::NodataFraction { value: nodata });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // A stream of its own, so defects never reuse the terrain's random numbers.
    rng.set_stream(1);
    for z in map.samples_mut() {
        let e: f64 = StandardNormal.sample(&mut rng);
        *z += noise_rms * e;
        if rng.random::<f64>() < nodata {
            *z = f64::NAN;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_parameters_outside_the_model() {
        assert!(FbmParams::new(1.2, 0.01, Band::ALL).is_err());
        assert!(FbmParams::new(0.0, 0.01, Band::ALL).is_err());
        assert!(FbmParams::new(f64::NAN, 0.01, Band::ALL).is_err());
        assert!(FbmParams::new(0.5, 0.0, Band::ALL).is_err());
        assert!(FbmParams::new(0.5, -1.0, Band::ALL).is_err());
        assert!(FbmParams::new(0.5, f64::INFINITY, Band::ALL).is_err());
    }

    #[test]
    fn field_is_real_zero_mean_and_seed_deterministic() {
        let p = FbmParams::new(0.4, 0.005, Band::ALL).unwrap();
        let g = GridSpec::new(48, 30, 1.0, 0.7).unwrap();
        let a = generate(&p, &g, 7);
        let b = generate(&p, &g, 7);
        let c = generate(&p, &g, 8);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mean = a.samples().iter().sum::<f64>() / a.samples().len() as f64;
        assert!(mean.abs() < 1e-15, "mean {mean}");
    }
}
