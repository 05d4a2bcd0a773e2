//! Two-dimensional DFTs, taper windows and the periodogram of a height map (paper eq 8, per bin).
//!
//! The periodogram keeps one bin of each Hermitian pair (the half plane u ≥ 0), drops DC and the
//! self-conjugate Nyquist bins (their power is χ²₁, not χ²₂, distributed), and reports the power
//! per bin `|Z_lm|² / (nx·ny)²` of the windowed heights, so that it estimates σ²/(A |f|^(2H+2)).

use std::sync::Arc;

use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner, FftPlannerScalar};

use super::Heightmap;

/// Signed frequency of DFT index `l` of `n` over a length `length` m, cycles/m.
/// Index `n/2` (even `n`) is the Nyquist bin and is given as positive.
pub(crate) fn signed_frequency(l: usize, n: usize, length: f64) -> f64 {
    let k = if l <= n / 2 {
        l as f64
    } else {
        l as f64 - n as f64
    };
    k / length
}

/// How a transform may trade bit-reproducibility across CPUs for speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kernels {
    /// rustfft's scalar kernels: the same bits on every machine. Synthesis uses these, since
    /// terrains, and so every simulated outcome downstream, must not depend on the CPU.
    Portable,
    /// The SIMD kernels rustfft picks for this CPU (2–4× faster): the same bits on one machine
    /// whatever the thread count, last-bit differences between CPUs. Analysis uses these.
    Fastest,
}

/// Planned forward and inverse 2-D transforms for one grid shape.
pub(crate) struct Fft2 {
    nx: usize,
    ny: usize,
    row: [Arc<dyn Fft<f64>>; 2],
    col: [Arc<dyn Fft<f64>>; 2],
}

impl Fft2 {
    pub(crate) fn new(nx: usize, ny: usize, kernels: Kernels) -> Self {
        let plans = |n: usize| -> [Arc<dyn Fft<f64>>; 2] {
            match kernels {
                Kernels::Portable => {
                    let mut p = FftPlannerScalar::new();
                    [p.plan_fft_forward(n), p.plan_fft_inverse(n)]
                }
                Kernels::Fastest => {
                    let mut p = FftPlanner::new();
                    [p.plan_fft_forward(n), p.plan_fft_inverse(n)]
                }
            }
        };
        Self {
            nx,
            ny,
            row: plans(nx),
            col: plans(ny),
        }
    }

    /// In-place unnormalised forward transform of row-major `nx × ny` data.
    #[cfg(test)]
    pub(crate) fn forward(&self, data: &mut [Complex64]) {
        self.run(data, 0);
    }

    /// In-place unnormalised inverse transform (divide by nx·ny to invert `forward`).
    pub(crate) fn inverse(&self, data: &mut [Complex64]) {
        self.run(data, 1);
    }

    /// Forward transform of real row-major data, returned for columns `l = 0 ..= nx/2` only
    /// (the others are their conjugates), column-major: `out[l * ny + m]`.
    ///
    /// Two real rows ride in one complex transform (`a + ib`; their spectra separate by
    /// conjugate symmetry) and only the half of the columns that is needed is transformed:
    /// about half the work of a complex 2-D transform.
    pub(crate) fn forward_real_half(&self, data: &[f64]) -> Vec<Complex64> {
        let (nx, ny) = (self.nx, self.ny);
        assert_eq!(data.len(), nx * ny);
        let cols = nx / 2 + 1;
        let mut out = vec![Complex64::new(0.0, 0.0); cols * ny];
        let mut pair = vec![Complex64::new(0.0, 0.0); nx];
        for j in (0..ny).step_by(2) {
            let second = j + 1 < ny;
            for (i, c) in pair.iter_mut().enumerate() {
                let b = if second { data[(j + 1) * nx + i] } else { 0.0 };
                *c = Complex64::new(data[j * nx + i], b);
            }
            self.row[0].process(&mut pair);
            for l in 0..cols {
                let (p, q) = (pair[l], pair[(nx - l) % nx].conj());
                out[l * ny + j] = (p + q) * 0.5;
                if second {
                    out[l * ny + j + 1] = (p - q) * Complex64::new(0.0, -0.5);
                }
            }
        }
        self.col[0].process(&mut out);
        out
    }

    fn run(&self, data: &mut [Complex64], dir: usize) {
        assert_eq!(data.len(), self.nx * self.ny);
        self.row[dir].process(data);
        let mut t = transpose(data, self.nx, self.ny);
        self.col[dir].process(&mut t);
        let back = transpose(&t, self.ny, self.nx);
        data.copy_from_slice(&back);
    }
}

/// Transpose of row-major `nx × ny` data (rows of length `nx`) into rows of length `ny`.
fn transpose(data: &[Complex64], nx: usize, ny: usize) -> Vec<Complex64> {
    const B: usize = 32; // cache blocking: a 1024² transpose is otherwise memory-bound
    let mut out = vec![Complex64::new(0.0, 0.0); data.len()];
    for jb in (0..ny).step_by(B) {
        for ib in (0..nx).step_by(B) {
            for j in jb..(jb + B).min(ny) {
                for i in ib..(ib + B).min(nx) {
                    out[i * ny + j] = data[j * nx + i];
                }
            }
        }
    }
    out
}

/// Taper applied before the transform of a scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// No taper: right only for data that are periodic over the patch (synthetic terrain).
    None,
    /// Separable periodic Hann taper, the default: a measured scan is not periodic, and without a
    /// taper its edge discontinuity leaks power ∝ f⁻² into every bin, flattening the spectrum.
    Hann,
}

impl Window {
    /// Taper values for `n` samples, power-normalised so that the mean of w² is 1.
    pub(crate) fn taper(self, n: usize) -> Vec<f64> {
        match self {
            Window::None => vec![1.0; n],
            Window::Hann => {
                // Periodic (DFT-even) Hann: its transform has exactly three taps.
                let raw: Vec<f64> = (0..n)
                    .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
                    .collect();
                let ms = raw.iter().map(|w| w * w).sum::<f64>() / n as f64;
                raw.iter().map(|w| w / ms.sqrt()).collect()
            }
        }
    }

    /// The window's transform as (lag, tap) pairs with Σ tap² = 1: a windowed periodic field's
    /// bin `k` is `Σ tap_a Z_(k−a)`, which sets both the leakage bias and the correlation of
    /// neighbouring periodogram bins.
    pub(crate) fn taps(self) -> &'static [(i32, f64)] {
        // Hann taps (−¼, ½, −¼) scaled by 1/√(3/8) so that their squares sum to one.
        const H0: f64 = 0.816_496_580_927_726; // ½ / √(3/8)
        const H1: f64 = -0.408_248_290_463_863; // −¼ / √(3/8)
        match self {
            Window::None => &[(0, 1.0)],
            Window::Hann => &[(-1, H1), (0, H0), (1, H1)],
        }
    }
}

/// One periodogram bin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PsdPoint {
    /// Frequency along x, cycles/m.
    pub u: f64,
    /// Frequency along y, cycles/m.
    pub v: f64,
    /// Radial frequency |f|, cycles/m.
    pub f: f64,
    /// Power per bin |Z|²/(nx·ny)², m².
    pub power: f64,
}

/// The periodogram of a height map: one point per independent DFT bin.
#[derive(Debug, Clone)]
pub struct Periodogram {
    /// The points, in no particular order.
    pub points: Vec<PsdPoint>,
    /// Patch size (lx, ly), m.
    pub size: (f64, f64),
    /// Grid (nx, ny).
    pub shape: (usize, usize),
    /// The taper used.
    pub window: Window,
}

impl Periodogram {
    /// Computes the periodogram of `map` (whose mean or plane should already be removed).
    pub fn new(map: &Heightmap, window: Window) -> Self {
        let (nx, ny) = (map.nx(), map.ny());
        let (lx, ly) = map.size();
        let (wx, wy) = (window.taper(nx), window.taper(ny));
        let tapered: Vec<f64> = map
            .samples()
            .iter()
            .enumerate()
            .map(|(k, &z)| z * wx[k % nx] * wy[k / nx])
            .collect();
        let half = Fft2::new(nx, ny, Kernels::Fastest).forward_real_half(&tapered);
        let norm = 1.0 / ((nx * ny) as f64).powi(2);
        let mut points = Vec::with_capacity(nx * ny / 2);
        for l in 0..=nx / 2 {
            let u = signed_frequency(l, nx, lx);
            for m in 0..ny {
                // Keep one bin of each conjugate pair; drop DC and self-conjugate bins.
                let (lc, mc) = ((nx - l) % nx, (ny - m) % ny);
                if (l, m) >= (lc, mc) {
                    continue;
                }
                let v = signed_frequency(m, ny, ly);
                points.push(PsdPoint {
                    u,
                    v,
                    f: (u * u + v * v).sqrt(), // not hypot: no overflow here, and 5× faster
                    power: half[l * ny + m].norm_sqr() * norm,
                });
            }
        }
        Self {
            points,
            size: (lx, ly),
            shape: (nx, ny),
            window,
        }
    }

    /// Frequency spacing (1/lx, 1/ly), cycles/m.
    pub fn spacing(&self) -> (f64, f64) {
        (1.0 / self.size.0, 1.0 / self.size.1)
    }

    /// Highest radial frequency sampled in every direction (the inscribed Nyquist circle),
    /// cycles/m.
    pub fn nyquist(&self) -> f64 {
        let (lx, ly) = self.size;
        let (nx, ny) = self.shape;
        (nx as f64 / (2.0 * lx)).min(ny as f64 / (2.0 * ly))
    }

    /// Mean power in logarithmic bins of |f| (`per_decade` bins a decade): (geometric centre
    /// cycles/m, mean power m², count), for figures and for comparing spectra.
    pub fn binned(&self, per_decade: usize) -> Vec<(f64, f64, usize)> {
        let fmin = self.spacing().0.min(self.spacing().1);
        let width = 1.0 / per_decade as f64;
        let mut bins: std::collections::BTreeMap<i64, (f64, usize)> = Default::default();
        for p in &self.points {
            let key = ((p.f / fmin).log10() / width).floor() as i64;
            let e = bins.entry(key).or_insert((0.0, 0));
            e.0 += p.power;
            e.1 += 1;
        }
        bins.into_iter()
            .map(|(k, (sum, n))| {
                (
                    fmin * 10f64.powf((k as f64 + 0.5) * width),
                    sum / n as f64,
                    n,
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn real_half_transform_matches_the_complex_one() {
        for (nx, ny) in [(8, 6), (7, 5), (6, 9)] {
            let data: Vec<f64> = (0..nx * ny)
                .map(|k| (k as f64 * 0.61).cos() + 0.1 * k as f64)
                .collect();
            let f = Fft2::new(nx, ny, Kernels::Portable);
            let mut full: Vec<Complex64> = data.iter().map(|&v| Complex64::new(v, 0.0)).collect();
            f.forward(&mut full);
            let half = f.forward_real_half(&data);
            for l in 0..=nx / 2 {
                for m in 0..ny {
                    let (a, b) = (full[m * nx + l], half[l * ny + m]);
                    assert_relative_eq!(a.re, b.re, epsilon = 1e-10);
                    assert_relative_eq!(a.im, b.im, epsilon = 1e-10);
                }
            }
        }
    }

    #[test]
    fn forward_then_inverse_is_identity_for_odd_and_even_sizes() {
        for (nx, ny) in [(8, 6), (7, 5), (12, 9)] {
            let data: Vec<Complex64> = (0..nx * ny)
                .map(|k| Complex64::new((k as f64 * 0.37).sin(), 0.0))
                .collect();
            let mut buf = data.clone();
            let f = Fft2::new(nx, ny, Kernels::Portable);
            f.forward(&mut buf);
            f.inverse(&mut buf);
            for (a, b) in data.iter().zip(&buf) {
                assert_relative_eq!(a.re, b.re / (nx * ny) as f64, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn parseval_holds_for_the_half_plane_periodogram() {
        // Σ over all bins of |Z|²/N² equals the mean square; the half plane holds half of the
        // non-self-conjugate power, so twice its sum plus the dropped bins must give it back.
        let (nx, ny) = (9, 7); // odd: no Nyquist bins, only DC is self-conjugate
        let z: Vec<f64> = (0..nx * ny)
            .map(|k| ((k * 7919) % 13) as f64 - 6.0)
            .collect();
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        let z: Vec<f64> = z.iter().map(|v| v - mean).collect();
        let ms = z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64;
        let map = Heightmap::new(nx, ny, (0.1, 0.1), (0.0, 0.0), z).unwrap();
        let p = Periodogram::new(&map, Window::None);
        assert_eq!(p.points.len(), (nx * ny - 1) / 2);
        let total: f64 = 2.0 * p.points.iter().map(|q| q.power).sum::<f64>();
        assert_relative_eq!(total, ms, max_relative = 1e-12);
    }

    #[test]
    fn hann_taper_is_power_normalised_and_its_taps_match_its_transform() {
        let n = 64;
        let w = Window::Hann.taper(n);
        assert_relative_eq!(
            w.iter().map(|v| v * v).sum::<f64>() / n as f64,
            1.0,
            epsilon = 1e-12
        );
        let taps = Window::Hann.taps();
        assert_relative_eq!(
            taps.iter().map(|t| t.1 * t.1).sum::<f64>(),
            1.0,
            epsilon = 1e-12
        );
        // DFT of the taper / n at lags 0 and 1, rescaled as the taps are.
        let dft = |k: f64| {
            w.iter()
                .enumerate()
                .map(|(i, v)| v * (2.0 * std::f64::consts::PI * k * i as f64 / n as f64).cos())
                .sum::<f64>()
                / n as f64
        };
        assert_relative_eq!(dft(1.0) / dft(0.0), taps[0].1 / taps[1].1, epsilon = 1e-12);
    }
}
