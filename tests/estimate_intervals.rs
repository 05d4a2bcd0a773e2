//! Interval coverage, exact and simulated (issue 4's first must-show).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rover_opt::estimate::{Method, interval};

const METHODS: [Method; 3] = [Method::Wilson, Method::ClopperPearson, Method::Jeffreys];

/// Binomial probabilities P(K = k), k = 0..=n, by the ratio recursion in logs.
fn pmf(n: u64, p: f64) -> Vec<f64> {
    let mut ln = vec![0.0; n as usize + 1];
    ln[0] = n as f64 * (1.0 - p).ln();
    for k in 1..=n as usize {
        ln[k] = ln[k - 1] + ((n as usize - k + 1) as f64 / k as f64).ln() + (p / (1.0 - p)).ln();
    }
    ln.iter().map(|l| l.exp()).collect()
}

fn covers(k: u64, n: u64, p: f64, m: Method) -> bool {
    let [lo, hi] = interval(k, n, 0.95, m);
    lo <= p && p <= hi
}

/// Coverage summed over the binomial distribution.
fn exact_coverage(n: u64, p: f64, m: Method) -> f64 {
    pmf(n, p)
        .iter()
        .enumerate()
        .filter(|&(k, _)| covers(k as u64, n, p, m))
        .map(|(_, w)| w)
        .sum()
}

#[test]
fn clopper_pearson_never_undercovers_and_wilson_dips_no_lower_than_091() {
    for p in [0.05, 0.5, 0.95] {
        for n in [10, 30, 100] {
            let cp = exact_coverage(n, p, Method::ClopperPearson);
            let w = exact_coverage(n, p, Method::Wilson);
            assert!(cp >= 0.95, "Clopper–Pearson n {n} p {p}: {cp}");
            assert!(w >= 0.91, "Wilson n {n} p {p}: {w}");
        }
    }
}

#[test]
fn simulated_coverage_agrees_with_the_exact_coverage_within_three_standard_errors() {
    let reps = 10_000;
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    for p in [0.05, 0.5, 0.95] {
        for n in [10u64, 30, 100] {
            let ks: Vec<u64> = (0..reps)
                .map(|_| (0..n).filter(|_| rng.random::<f64>() < p).count() as u64)
                .collect();
            for m in METHODS {
                let exact = exact_coverage(n, p, m);
                let hit = ks.iter().filter(|&&k| covers(k, n, p, m)).count() as f64 / reps as f64;
                let se = (exact * (1.0 - exact) / reps as f64).sqrt().max(1e-4);
                assert!(
                    (hit - exact).abs() < 3.0 * se,
                    "{m:?} n {n} p {p}: {hit} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn intervals_nest_in_level_and_contain_the_estimate() {
    for n in [1u64, 7, 30] {
        for k in 0..=n {
            for m in METHODS {
                let [lo, hi] = interval(k, n, 0.95, m);
                let [lo90, hi90] = interval(k, n, 0.90, m);
                let p = k as f64 / n as f64;
                assert!(
                    0.0 <= lo && lo <= p && p <= hi && hi <= 1.0,
                    "{m:?} {k}/{n}: {lo}..{hi}"
                );
                assert!(lo <= lo90 + 1e-12 && hi90 <= hi + 1e-12, "{m:?} {k}/{n}");
            }
        }
    }
}
