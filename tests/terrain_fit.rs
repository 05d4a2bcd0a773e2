//! (H, σ) identification: round trips through synthesis, robustness to real-scan defects, and
//! the warnings a metrologist relies on.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rover_opt::terrain::{FitOptions, FitReport, FitWarning, Heightmap, fit};

use crate::util::fbm;

const HURSTS: [f64; 5] = [0.2, 0.33, 0.5, 0.7, 0.85];
const SIGMAS: [f64; 2] = [0.0035, 0.008];
/// The issue asks for 20 seeds with coverage ≥ 85%. Even an exact 95% interval covers 16 or
/// fewer of 20 seeds with probability 1.6%, so over the 20 checks below a 20-seed test would
/// fail by chance alone in about one run in four; 60 seeds test the same property with a
/// binomial spread small enough to mean something.
const SEEDS: u64 = 60;

/// Adds what a real scan has: a tilt of 5% along x and −2% along y, a 0.3 m offset, white noise
/// of 0.5 mm RMS and 5% of samples NODATA.
fn corrupt(mut m: Heightmap, seed: u64) -> Heightmap {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let nx = m.nx();
    let (dx, dy) = (m.dx(), m.dy());
    for (k, z) in m.samples_mut().iter_mut().enumerate() {
        let (x, y) = ((k % nx) as f64 * dx, (k / nx) as f64 * dy);
        let noise: f64 = StandardNormal.sample(&mut rng);
        *z += 0.3 + 0.05 * x - 0.02 * y + 0.0005 * noise;
        if rng.random::<f64>() < 0.05 {
            *z = f64::NAN;
        }
    }
    m
}

struct Tally {
    mean_hurst: f64,
    mean_sigma: f64,
    hurst_covered: u64,
    sigma_covered: u64,
}

fn tally(hurst: f64, sigma: f64, fits: &[FitReport]) -> Tally {
    let n = fits.len() as f64;
    Tally {
        mean_hurst: fits.iter().map(|r| r.hurst).sum::<f64>() / n,
        mean_sigma: fits.iter().map(|r| r.sigma).sum::<f64>() / n,
        hurst_covered: fits
            .iter()
            .filter(|r| r.hurst_ci[0] <= hurst && hurst <= r.hurst_ci[1])
            .count() as u64,
        sigma_covered: fits
            .iter()
            .filter(|r| r.sigma_ci[0] <= sigma && sigma <= r.sigma_ci[1])
            .count() as u64,
    }
}

/// Fits [`SEEDS`] seeds of every (H, σ) of the issue at N = 256 over 1 m and checks the bias of the
/// means and the coverage of the intervals.
fn round_trip(dirty: bool, max_dh: f64, max_dsigma: f64, min_coverage: f64) {
    let min_covered = (min_coverage * SEEDS as f64).ceil() as u64;
    for (ci, &h) in HURSTS.iter().enumerate() {
        for (cj, &s) in SIGMAS.iter().enumerate() {
            let fits: Vec<FitReport> = (0..SEEDS)
                .map(|k| {
                    // Distinct seeds per case, so the cases' errors are independent.
                    let seed = 1000 * (ci * 2 + cj) as u64 + k;
                    let m = fbm(h, s, 256, 1.0, seed);
                    let m = if dirty { corrupt(m, seed) } else { m };
                    fit(&m, &FitOptions::default()).unwrap()
                })
                .collect();
            let t = tally(h, s, &fits);
            let case = format!("H {h}, sigma {s}, dirty {dirty}");
            assert!(
                (t.mean_hurst - h).abs() < max_dh,
                "{case}: mean H {}",
                t.mean_hurst
            );
            assert!(
                (t.mean_sigma / s - 1.0).abs() < max_dsigma,
                "{case}: mean sigma {}",
                t.mean_sigma
            );
            assert!(
                t.hurst_covered >= min_covered,
                "{case}: H covered {}/{SEEDS}",
                t.hurst_covered
            );
            assert!(
                t.sigma_covered >= min_covered,
                "{case}: sigma covered {}/{SEEDS}",
                t.sigma_covered
            );
        }
    }
}

#[test]
fn fit_recovers_hurst_and_sigma_of_synthetic_terrain_with_honest_intervals() {
    // The bounds: mean H within 0.03, mean σ within 10%, coverage ≥ 85%.
    round_trip(false, 0.03, 0.10, 0.85);
}

#[test]
fn fit_survives_tilt_offset_noise_and_nodata() {
    // The plane removal takes the tilt and offset; the fit models what the harmonic fill does
    // to the spectrum (a (1 − qL)² loss and a white floor, see `fit.rs`) and finds the 0.5 mm
    // noise floor, correcting the bins below the cut. Bias and σ keep the clean bounds. The
    // coverage bound is looser, 75%, because whether the floor is found and where the band is
    // cut vary from seed to seed, and intervals computed for the chosen band cannot know that
    // spread: measured over 100 seeds per case, coverage is 86–94%.
    round_trip(true, 0.03, 0.10, 0.75);
}

#[test]
fn a_white_noise_floor_is_found_and_the_band_stops_below_it() {
    // H 0.85: the 0.5 mm floor crosses the fBm spectrum near 57 cycles/m (σ²/f^3.7 = σ_n²/N²).
    let m = corrupt(fbm(0.85, 0.0035, 256, 1.0, 5), 5);
    let r = fit(&m, &FitOptions::default()).unwrap();
    let floor = r.warnings.iter().find_map(|w| match w {
        FitWarning::NoiseFloor { rms, cut_per_m } => Some((*rms, *cut_per_m)),
        _ => None,
    });
    let (rms, cut) = floor.expect("noise floor warning");
    assert!((rms / 0.0005 - 1.0).abs() < 0.2, "floor RMS {rms}");
    assert!(cut < 57.0 && cut > 15.0, "cut {cut}");
    assert!((r.band.max_per_m - cut).abs() < 1e-9);
    let se = (r.hurst_ci[1] - r.hurst_ci[0]) / 3.92;
    assert!((r.hurst - 0.85).abs() < 3.0 * se, "H {} ± {se}", r.hurst);
}

#[test]
fn clean_fbm_raises_no_floor_and_few_false_warnings() {
    let warned = (0..20)
        .filter(|&k| {
            !fit(&fbm(0.5, 0.0035, 256, 1.0, 77 + k), &FitOptions::default())
                .unwrap()
                .warnings
                .is_empty()
        })
        .count();
    // The tests behind the warnings are at p ≈ 0.001 (floor), |t| > 4 (curvature) and 3σ
    // (anisotropy): more than 2 of 20 clean scans warning would mean they are miscalibrated.
    assert!(warned <= 2, "{warned} of 20 clean scans warned");
}

#[test]
fn white_noise_is_reported_as_not_fbm_rather_than_clamped() {
    // A flat spectrum has slope 0, i.e. H = −1.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let z = (0..128 * 128)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let m = Heightmap::new(128, 128, (0.01, 0.01), (0.0, 0.0), z).unwrap();
    let r = fit(&m, &FitOptions::default()).unwrap();
    assert!((r.hurst + 1.0).abs() < 0.1, "H {}", r.hurst);
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, FitWarning::NotFbm { .. }))
    );
}

#[test]
fn a_smoothed_scan_raises_a_curvature_warning() {
    // A 3 × 3 box blur, like a laser spot wider than the pixel, bends the spectrum down towards
    // Nyquist: one power law no longer describes it.
    let m = fbm(0.5, 0.0035, 256, 1.0, 1);
    let n = m.nx();
    let z = (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            let mut s = 0.0;
            for dj in [n - 1, 0, 1] {
                for di in [n - 1, 0, 1] {
                    s += m.at((i + di) % n, (j + dj) % n);
                }
            }
            s / 9.0
        })
        .collect();
    let blurred = Heightmap::new(n, n, (m.dx(), m.dy()), m.origin(), z).unwrap();
    let r = fit(&blurred, &FitOptions::default()).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, FitWarning::Curvature { .. })),
        "{:?}",
        r.warnings
    );
}

#[test]
fn a_stretched_scan_is_flagged_anisotropic() {
    // The same samples declared twice as far apart in y: profiles along y are smoother.
    let m = fbm(0.5, 0.0035, 256, 1.0, 9);
    let stretched = Heightmap::new(
        256,
        256,
        (m.dx(), 2.0 * m.dy()),
        m.origin(),
        m.samples().to_vec(),
    )
    .unwrap();
    let r = fit(&stretched, &FitOptions::default()).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, FitWarning::Anisotropic { .. })),
        "{:?}",
        r.warnings
    );
    // Bins keep their DFT coefficients while v halves: with β = 2H + 2 = 3 the per-bin law
    // gives σ_x = √2 σ and σ_y = σ/2 on the doubled area, a ratio of 2√2 ≈ 2.8 (the sectors
    // span ±30°, which pulls it in a little).
    let ratio = r.sigma_x / r.sigma_y;
    assert!(ratio > 2.2 && ratio < 3.4, "sigma_x / sigma_y = {ratio}");
}

#[test]
fn non_square_patches_pixels_and_odd_sizes_fit_the_same_ground() {
    use rover_opt::terrain::{Band, FbmParams, GridSpec, generate};
    let p = FbmParams::new(0.4, 0.005, Band::ALL).unwrap();
    // Rectangular patch with square pixels; non-square pixels; sizes not powers of two.
    for (nx, ny, lx, ly) in [
        (256, 128, 1.0, 0.5),
        (200, 300, 1.0, 0.75),
        (300, 180, 1.5, 0.9),
    ] {
        let fits: Vec<FitReport> = (0..8)
            .map(|k| {
                let m = generate(&p, &GridSpec::new(nx, ny, lx, ly).unwrap(), 40 + k);
                fit(&m, &FitOptions::default()).unwrap()
            })
            .collect();
        let t = tally(0.4, 0.005, &fits);
        assert!(
            (t.mean_hurst - 0.4).abs() < 0.03,
            "{nx}x{ny} over {lx}x{ly}: H {}",
            t.mean_hurst
        );
        assert!(
            (t.mean_sigma / 0.005 - 1.0).abs() < 0.1,
            "{nx}x{ny}: sigma {}",
            t.mean_sigma
        );
    }
}

#[test]
fn a_given_band_is_used_as_given() {
    use rover_opt::terrain::Band;
    let band = Band::new(5.0, 40.0).unwrap();
    let mut hurst = 0.0;
    for seed in 0..8 {
        let m = fbm(0.33, 0.0035, 256, 1.0, 4 + seed);
        let r = fit(
            &m,
            &FitOptions {
                band: Some(band),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.band, band);
        let in_band = r
            .periodogram
            .points
            .iter()
            .filter(|p| band.contains(p.f))
            .count();
        assert_eq!(r.points, in_band);
        hurst += r.hurst / 8.0;
    }
    // A narrower band gives a noisier H (se ≈ 0.05 a seed here), but no bias.
    assert!((hurst - 0.33).abs() < 0.05, "mean H {hurst}");
}

#[test]
fn too_much_nodata_is_refused() {
    let mut m = fbm(0.5, 0.0035, 64, 1.0, 1);
    for (k, z) in m.samples_mut().iter_mut().enumerate() {
        if k % 4 == 0 {
            *z = f64::NAN; // 25% > the 20% limit
        }
    }
    assert!(matches!(
        fit(&m, &FitOptions::default()),
        Err(rover_opt::terrain::TerrainError::TooMuchNodata { .. })
    ));
}
