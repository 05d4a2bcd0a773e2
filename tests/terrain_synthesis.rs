//! fBm synthesis: power where the spectrum puts it, σ independent of patch and grid.

use rover_opt::terrain::{
    Band, FbmParams, FitOptions, GridSpec, Periodogram, Window, fit, generate,
};

use crate::util::fbm;

#[test]
fn rms_height_matches_the_spectrum_sum_within_sampling_error() {
    let p = FbmParams::new(0.33, 0.0035, Band::ALL).unwrap();
    let g = GridSpec::new(256, 256, 1.0, 1.0).unwrap();
    let expected = p.expected_variance(&g);
    // The mean square is Σ S_k E_k with E_k unit exponentials shared by conjugate pairs, so its
    // variance is 2 Σ S_k² over all bins; 40 seeds shrink it by 40.
    let mut sum_sq = 0.0;
    for m in 0..256usize {
        for l in 0..256usize {
            let (u, v) = (l.min(256 - l) as f64, m.min(256 - m) as f64);
            sum_sq += p.bin_power(u.hypot(v), 1.0).powi(2);
        }
    }
    let se = (2.0 * sum_sq / 40.0).sqrt();
    let mean_ms = (0..40)
        .map(|k| generate(&p, &g, k).rms().powi(2))
        .sum::<f64>()
        / 40.0;
    assert!(
        (mean_ms - expected).abs() < 3.0 * se,
        "{mean_ms} vs {expected} ± {se}"
    );
}

#[test]
fn paper_gravel_and_brick_have_the_rms_heights_of_the_design_notes() {
    // docs/design.md: σ 0.0035, H 0.33 → about 12 mm; σ 0.0080, H 0.36 → about 27 mm (1 m, N 256).
    let g = GridSpec::new(256, 256, 1.0, 1.0).unwrap();
    let rms = |h, s| {
        FbmParams::new(h, s, Band::ALL)
            .unwrap()
            .expected_variance(&g)
            .sqrt()
    };
    assert!(
        (rms(0.33, 0.0035) - 0.012).abs() < 0.0005,
        "gravel {}",
        rms(0.33, 0.0035)
    );
    assert!(
        (rms(0.36, 0.0080) - 0.027).abs() < 0.001,
        "brick {}",
        rms(0.36, 0.008)
    );
    let gravel = generate(&FbmParams::new(0.33, 0.0035, Band::ALL).unwrap(), &g, 1);
    assert!(
        (gravel.rms() - 0.012).abs() < 0.003,
        "one gravel terrain {}",
        gravel.rms()
    );
}

/// Mean windowless periodogram power in log bins over `seeds` terrains, each point divided by
/// the per-bin power that one fixed ground (H 0.4, σ 0.004) has at its exact frequency on a
/// 1 m² patch: (f, mean ratio, points). Dividing by a single reference law — not by each
/// grid's own — compares the grids' spectra point by point, so the patch-area scaling of the
/// convention is tested too, and the spread of frequencies within a bin does not matter.
fn mean_spectrum(n: usize, l: f64, seeds: u64) -> Vec<(f64, f64, usize)> {
    let reference = FbmParams::new(0.4, 0.004, Band::ALL).unwrap();
    let mut acc: std::collections::BTreeMap<i64, (f64, usize)> = Default::default();
    for k in 0..seeds {
        let pg = Periodogram::new(&fbm(0.4, 0.004, n, l, 500 + k), Window::None);
        for p in &pg.points {
            // 8 bins a decade, keyed on the frequency itself so every grid shares them.
            let e = acc
                .entry((p.f.log10() * 8.0).floor() as i64)
                .or_insert((0.0, 0));
            e.0 += p.power * l * l / reference.bin_power(p.f, 1.0);
            e.1 += 1;
        }
    }
    acc.into_iter()
        .map(|(k, (s, c))| (10f64.powf((k as f64 + 0.5) / 8.0), s / c as f64, c))
        .collect()
}

fn assert_spectra_agree(a: &[(f64, f64, usize)], b: &[(f64, f64, usize)], fmin: f64, fmax: f64) {
    let mut compared = 0;
    for &(f, pa, na) in a {
        let Some(&(_, pb, nb)) = b.iter().find(|q| (q.0 - f).abs() < 1e-9 * f) else {
            continue;
        };
        if f < fmin || f > fmax {
            continue;
        }
        // Each ratio is a unit exponential: a mean of n has relative error 1/√n.
        let se = (1.0 / na as f64 + 1.0 / nb as f64).sqrt();
        assert!(
            (pa / pb - 1.0).abs() < 4.0 * se,
            "f {f}: {pa} vs {pb} (se {se})"
        );
        assert!(
            (pa - 1.0).abs() < 4.0 / (na as f64).sqrt(),
            "f {f}: {pa} off the law"
        );
        compared += 1;
    }
    assert!(compared >= 5, "only {compared} shared bins");
}

#[test]
fn spectra_agree_across_grid_resolution_and_patch_size() {
    // 256 vs 512 samples over 1 m; 1 m vs 2 m at the same spacing. Log bins are built per
    // frequency, not per index, so shared frequencies land in the same bins.
    let s256 = mean_spectrum(256, 1.0, 6);
    let s512 = mean_spectrum(512, 1.0, 3);
    let s2m = mean_spectrum(512, 2.0, 3);
    // Bins wholly inside both grids' ranges (above 3 bins of the coarser patch, below the
    // inscribed Nyquist circle of the coarser grid).
    assert_spectra_agree(&s256, &s512, 3.0, 100.0);
    assert_spectra_agree(&s256, &s2m, 3.0, 100.0);
}

#[test]
fn fits_agree_across_grid_resolution_and_patch_size() {
    let mean_fit = |n, l| {
        let fits: Vec<_> = (0..10)
            .map(|k| fit(&fbm(0.4, 0.004, n, l, 900 + k), &FitOptions::default()).unwrap())
            .collect();
        let h = fits.iter().map(|r| r.hurst).sum::<f64>() / 10.0;
        let s = fits.iter().map(|r| r.sigma).sum::<f64>() / 10.0;
        (h, s)
    };
    for (n, l) in [(256, 1.0), (512, 1.0), (512, 2.0)] {
        let (h, s) = mean_fit(n, l);
        assert!((h - 0.4).abs() < 0.03, "N {n} L {l}: H {h}");
        assert!((s / 0.004 - 1.0).abs() < 0.1, "N {n} L {l}: sigma {s}");
    }
}

#[test]
fn band_limits_remove_all_power_outside_the_band() {
    let band = Band::new(10.0, 40.0).unwrap();
    let p = FbmParams::new(0.5, 0.004, band).unwrap();
    let m = generate(&p, &GridSpec::new(128, 128, 1.0, 1.0).unwrap(), 3);
    let pg = Periodogram::new(&m, Window::None);
    let total: f64 = pg.points.iter().map(|q| q.power).sum();
    let outside: f64 = pg
        .points
        .iter()
        .filter(|q| !band.contains(q.f))
        .map(|q| q.power)
        .sum();
    assert!(
        outside < 1e-20 * total,
        "{outside} of {total} outside the band"
    );
}

#[test]
fn height_increments_match_the_structure_function_of_the_spectrum() {
    // E[(z(x + l) − z(x))²] = Σ 2 S(f)(1 − cos 2πu l): the relief a wheel of radius l meets.
    let p = FbmParams::new(0.33, 0.007, Band::ALL).unwrap();
    let g = GridSpec::new(128, 128, 1.0, 1.0).unwrap();
    for cells in [2usize, 8, 32] {
        let lag = cells as f64 / 128.0;
        let expect = p.increment_rms(&g, lag);
        let mut sum = 0.0;
        let mut count = 0.0;
        for seed in 0..20 {
            let m = generate(&p, &g, seed);
            for j in 0..128 {
                for i in 0..128 {
                    // The field is periodic: wrap the lag.
                    let d = m.at((i + cells) % 128, j) - m.at(i, j);
                    sum += d * d;
                    count += 1.0;
                }
            }
        }
        let rms = (sum / count).sqrt();
        assert!(
            (rms / expect - 1.0).abs() < 0.05,
            "lag {lag} m: {rms} vs {expect}"
        );
    }
    // Increments grow as lag^H at small lags.
    let (a, b) = (
        p.increment_rms(&g, 2.0 / 128.0),
        p.increment_rms(&g, 4.0 / 128.0),
    );
    assert!((b / a).ln() / 2f64.ln() > 0.2 && (b / a).ln() / 2f64.ln() < 0.5);
}
