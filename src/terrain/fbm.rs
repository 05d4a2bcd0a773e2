//! Spectral synthesis of fBm height fields (paper §3.2, eqs 4–6, σ per `DESIGN.md`).
//!
//! A white Gaussian field is transformed, shaped by the amplitude `√S(f)` and transformed back.
//! The white field's DFT is Hermitian with complex-Gaussian coefficients of uniformly random
//! phase, and its self-conjugate bins (DC and the Nyquist rows/columns) are real with the right
//! variance, so the result is real without any explicit mirroring and every bin, Nyquist
//! included, has the expected power of the model.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rustfft::num_complex::Complex64;

use super::spectrum::{Fft2, signed_frequency};
use super::{Band, Heightmap, TerrainError};

/// The two fBm parameters and the band the terrain is generated in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FbmParams {
    /// Hurst exponent H, in (0, 1): 0.5 is Brownian, lower is rougher at small scales.
    pub hurst: f64,
    /// Amplitude σ in the per-bin convention of `DESIGN.md`, m·m^(H) (> 0); gravel ≈ 0.0035.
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
    /// Expected mean-square height of a terrain generated on `grid`, m²: the sum of the
    /// spectrum over every DFT bin (Parseval).
    pub fn expected_variance(&self, grid: &GridSpec) -> f64 {
        let area = grid.lx * grid.ly;
        let mut total = 0.0;
        for m in 0..grid.ny {
            let v = signed_frequency(m, grid.ny, grid.ly);
            for l in 0..grid.nx {
                let u = signed_frequency(l, grid.nx, grid.lx);
                total += self.bin_power(u.hypot(v), area);
            }
        }
        total
    }
}

/// The grid a terrain is generated on: `nx × ny` samples over `lx × ly` metres.
#[derive(Debug, Clone, Copy, PartialEq)]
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
}

/// Generates one fBm terrain, deterministically from `seed`.
///
/// The patch spans `[0, lx] × [0, ly]` with samples at cell centres; its mean is zero. The field
/// is periodic over the patch (a property of spectral synthesis).
pub fn generate(params: &FbmParams, grid: &GridSpec, seed: u64) -> Heightmap {
    let GridSpec { nx, ny, lx, ly } = *grid;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut buf: Vec<Complex64> = (0..nx * ny)
        .map(|_| Complex64::new(StandardNormal.sample(&mut rng), 0.0))
        .collect();
    let fft = Fft2::new(nx, ny);
    fft.forward(&mut buf);
    // E|W|² = nx·ny for unit white noise; scale each bin to E|Z|² = (nx·ny)² S(f).
    let area = lx * ly;
    let n = (nx * ny) as f64;
    for m in 0..ny {
        let v = signed_frequency(m, ny, ly);
        for l in 0..nx {
            let u = signed_frequency(l, nx, lx);
            let gain = (n * params.bin_power(u.hypot(v), area)).sqrt();
            buf[m * nx + l] *= gain;
        }
    }
    fft.inverse(&mut buf);
    let z = buf.iter().map(|c| c.re / n).collect();
    let (dx, dy) = (lx / nx as f64, ly / ny as f64);
    Heightmap::new(nx, ny, (dx, dy), (dx / 2.0, dy / 2.0), z)
        .expect("a validated GridSpec makes a valid height map")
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
