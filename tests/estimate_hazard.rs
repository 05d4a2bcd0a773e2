//! The immobilisation rate per metre: its exact interval covers the true rate at its nominal
//! level on censored exponential distances, and Kaplan–Meier agrees with the exponential fit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rover_opt::estimate::{Hazard, Traverse, kaplan_meier};

/// `n` rovers, each immobilised after an exponential distance of rate `rate`, observed over a
/// course of `course` m or less (random censoring: each leaves the patch's side after a
/// uniform distance with probability `leave`).
fn traverses(rng: &mut ChaCha8Rng, n: usize, rate: f64, course: f64, leave: f64) -> Vec<Traverse> {
    (0..n)
        .map(|_| {
            let u: f64 = rng.random();
            let failure = -(1.0 - u).ln() / rate;
            let end = if rng.random::<f64>() < leave {
                course * rng.random::<f64>()
            } else {
                course
            };
            Traverse {
                distance: failure.min(end),
                immobilised: failure < end,
            }
        })
        .collect()
}

/// 4000 replicates of 30 trials on a 0.6 m course, for rates from 0.2 to 2 per metre (a
/// design that crosses 89% to 30% of the time). The exact interval is conservative: coverage
/// at least the nominal 95% less three binomial standard errors (0.0034 at 4000 replicates),
/// and not so wide that it covers all but 1 in 100.
#[test]
fn the_exact_interval_covers_the_true_rate_at_its_level() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let replicates = 4000;
    for rate in [0.2, 0.7, 2.0] {
        let mut covered = 0;
        for _ in 0..replicates {
            let t = traverses(&mut rng, 30, rate, 0.6, 0.1);
            let h = Hazard::from_traverses(&t, 0.95).unwrap();
            if h.rate_ci_per_m[0] <= rate && rate <= h.rate_ci_per_m[1] {
                covered += 1;
            }
        }
        let coverage = covered as f64 / replicates as f64;
        let se = (0.95 * 0.05 / replicates as f64).sqrt();
        assert!(
            coverage >= 0.95 - 3.0 * se && coverage <= 0.99,
            "rate {rate}: coverage {coverage}"
        );
    }
}

/// The one-sided bound the mean-free-path objective ranks by: the rate lies below
/// `rate_upper_bound_per_m` (so the mean free path above its lower bound) in at least 95% of
/// replicates, less three standard errors, and the bound is not slack: it misses at least
/// 1.5% of the time (the exact bound is conservative, here by about 2 points; a two-sided 95%
/// upper end would miss at most 2.5%, a bound at 99% at most 1%).
/// With no immobilisation on 10 m it is the rule of three, −ln(0.05)/10 per metre.
#[test]
fn the_one_sided_bound_on_the_mean_free_path_holds_at_its_level() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let replicates = 4000;
    for rate in [0.1, 0.5, 2.0] {
        let mut held = 0;
        for _ in 0..replicates {
            let t = traverses(&mut rng, 20, rate, 3.0, 0.1);
            let h = Hazard::from_traverses(&t, 0.95).unwrap();
            assert!(h.rate_upper_bound_per_m() < h.rate_ci_per_m[1]);
            if rate <= h.rate_upper_bound_per_m() {
                held += 1;
                assert!(1.0 / rate >= h.mean_free_path_lower_bound_m());
            }
        }
        let level = held as f64 / replicates as f64;
        let se = (0.95 * 0.05 / replicates as f64).sqrt();
        assert!(
            level >= 0.95 - 3.0 * se && level <= 0.985,
            "rate {rate}: bound held in {level}"
        );
    }
    let none = Hazard::from_counts(0, 10.0, 0.95).unwrap();
    let rule_of_three = -(0.05_f64).ln() / 10.0;
    assert!((none.rate_upper_bound_per_m() - rule_of_three).abs() < 1e-9 * rule_of_three);
    assert!((none.mean_free_path_lower_bound_m() - 1.0 / rule_of_three).abs() < 1e-6);
}

/// On one large sample the exponential fit and Kaplan–Meier agree on P(mobile after L) to
/// within three Greenwood standard errors of the latter (and within 2% here).
#[test]
fn kaplan_meier_agrees_with_the_exponential_fit() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let t = traverses(&mut rng, 20_000, 0.8, 0.6, 0.2);
    let h = Hazard::from_traverses(&t, 0.95).unwrap();
    for l in [0.2, 0.4, 0.59] {
        let km = kaplan_meier(&t, l);
        let fit = h.p_traverse(l).0;
        // Greenwood's variance, roughly S²·λL/(n·S) for little censoring.
        let se = km * (0.8 * l / (t.len() as f64 * km)).sqrt();
        assert!(
            (km - fit).abs() < 3.0 * se && (km - fit).abs() < 0.02,
            "L {l}: KM {km}, exponential {fit}"
        );
        assert!((fit - (-0.8 * l).exp()).abs() < 0.02, "L {l}: fit {fit}");
    }
}
