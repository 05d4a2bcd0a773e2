use rover_opt::terrain::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(256);
    let corrupt = args.get(2).is_some();
    for &h in &[0.2, 0.33, 0.5, 0.7, 0.85] {
        for &s in &[0.0035, 0.008] {
            let p = FbmParams::new(h, s, Band::ALL).unwrap();
            let g = GridSpec::new(n, n, 1.0, 1.0).unwrap();
            let (mut mh, mut ms, mut ch, mut cs) = (0.0, 0.0, 0, 0);
            let mut warn = 0; let mut hs=vec![]; let mut ses=vec![]; let mut band = (0.0,0.0);
            let seeds: u64 = std::env::var("SEEDS").map(|s| s.parse().unwrap()).unwrap_or(20);
            for seed in 0..seeds {
                let mut m = generate(&p, &g, seed + (h * 1000.0) as u64 * 7 + (s * 1e5) as u64 * 131);
                if corrupt {
                    use rand::{Rng, SeedableRng};
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1000 + seed);
                    let nx = m.nx();
                    let dx = m.dx();
                    for (k, z) in m.samples_mut().iter_mut().enumerate() {
                        let (x, y) = ((k % nx) as f64 * dx, (k / nx) as f64 * dx);
                        let noise: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
                        *z += 0.3 + 0.05 * x - 0.02 * y + 0.0005 * noise;
                        if rng.random::<f64>() < 0.05 { *z = f64::NAN; }
                    }
                }
                let opts = if std::env::var("NOWIN").is_ok() { FitOptions { window: Window::None, ..Default::default() } } else { FitOptions::default() }; let r = fit(&m, &opts).unwrap();
                mh += r.hurst; hs.push(r.hurst); ses.push((r.hurst_ci[1]-r.hurst_ci[0])/3.92); ms += r.sigma;
                if r.hurst_ci[0] <= h && h <= r.hurst_ci[1] { ch += 1; }
                if r.sigma_ci[0] <= s && s <= r.sigma_ci[1] { cs += 1; }
                warn += r.warnings.len();
                band = (r.band.min_per_m, r.band.max_per_m);
                if seed == 0 { eprintln!("  rms {:.2} mm ci H {:.3}..{:.3} warnings {:?}", m.rms()*1e3, r.hurst_ci[0], r.hurst_ci[1], r.warnings); }
            }
            let k = seeds as f64;
            let hm = hs.iter().sum::<f64>()/k; let sd = (hs.iter().map(|x|(x-hm).powi(2)).sum::<f64>()/(k-1.0)).sqrt();
            println!("   sd {:.4} mean se {:.4} ratio {:.3}", sd, ses.iter().sum::<f64>()/k, sd/(ses.iter().sum::<f64>()/k));
            println!("H {h} s {s}: mean H {:.3} (d {:+.3}) sigma ratio {:.3}  cover H {ch} s {cs} warn {warn} band {:.1}-{:.1}", mh/k, mh/k-h, ms/k/s, band.0, band.1);
        }
    }
}
