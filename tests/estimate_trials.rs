//! The Monte Carlo estimator: common random numbers, paired comparisons, sequential stopping,
//! robustness, thread-count invariance.

use rover_opt::estimate::{
    Estimate, Evaluator, IntervalSpec, Method, Silent, StopReason, Stopping, TerrainBank, interval,
    mcnemar_exact, paired, sigma_margin, sweep,
};
use rover_opt::rover::{self, Joint, Preset};
use rover_opt::sim::{Cause, Outcome, Protocol, RoverModel, TrialOutcome};
use rover_opt::terrain::{Band, FbmParams, GridSpec};

fn bank(hurst: f64, sigma: f64, seed: u64) -> TerrainBank {
    TerrainBank::new(
        FbmParams::new(hurst, sigma, Band::ALL).unwrap(),
        GridSpec::new(256, 256, 1.0, 1.0).unwrap(),
        seed,
        64 << 20,
    )
}

fn model(preset: Preset, joint: Joint, set: &[(&str, f64)]) -> RoverModel {
    let (mut d, mut p) = preset.build(joint);
    for (k, v) in set {
        rover::set(&mut d, &mut p, k, *v).unwrap();
    }
    RoverModel::new(&d, &p)
}

fn outcome(o: Outcome, distance: f64, energy: f64) -> TrialOutcome {
    TrialOutcome {
        // Stops name a cause; a stuck trial here was high-centred, a timed-out one blocked.
        cause: match o {
            Outcome::Stuck => Some(Cause::HighCentred),
            Outcome::Timeout => Some(Cause::Blocked),
            _ => None,
        },
        ..TrialOutcome::ended(o, distance, 1.0, energy)
    }
}

#[test]
fn an_estimate_counts_successes_and_failures_by_kind() {
    let v = [
        outcome(Outcome::Success, 0.6, 1.2),
        outcome(Outcome::Success, 0.6, 1.2),
        outcome(Outcome::Stuck, 0.2, 0.9),
        outcome(Outcome::Out, 0.4, 0.3),
        outcome(Outcome::Tipped, 0.1, 0.1),
        outcome(Outcome::Timeout, 0.1, 0.3),
    ];
    let e = Estimate::from_outcomes(&v, IntervalSpec::default());
    assert_eq!((e.successes, e.trials), (2, 6));
    let f = e.failures;
    assert_eq!((f.out, f.stuck, f.timeout, f.tipped), (1, 1, 1, 1));
    assert_eq!(
        f.causes.counts(),
        [1, 0, 0, 1],
        "high-centred, lift, traction, blocked"
    );
    assert!((e.mean_progress - 2.0 / 6.0).abs() < 1e-12);
    assert!(
        (e.energy_per_metre - 4.0 / 2.0).abs() < 1e-12,
        "ratio of sums"
    );
    assert_eq!(e.ci, interval(2, 6, 0.95, Method::Wilson));
    // One-sided 95% bound = lower end of the two-sided 90% interval, inside the 95% interval.
    assert_eq!(e.lower_bound, interval(2, 6, 0.90, Method::Wilson)[0]);
    assert!(e.lower_bound > e.ci[0]);
}

#[test]
fn terrains_are_the_same_whatever_the_cache_or_the_order_of_requests() {
    let cached = bank(0.36, 0.008, 7);
    let uncached = TerrainBank::new(*cached.params(), *cached.grid(), 7, 0);
    assert_eq!(uncached.cache_slots(), 0);
    assert_eq!(cached.bytes_per_terrain(), 256 * 256 * 4);
    let later = cached.heights(5);
    let _ = cached.heights(2);
    assert_eq!(*later, *uncached.heights(5));
    assert_eq!(*cached.heights(5), *later);
    // Different k, different ground; a different study seed, different ground.
    assert_ne!(*cached.heights(4), *later);
    assert_ne!(*bank(0.36, 0.008, 8).heights(5), *later);
    // σ × 2 is the same ground, twice as high.
    let (a, b) = (cached.heightmap(5, 1.0), cached.heightmap(5, 2.0));
    for (x, y) in a.samples().iter().zip(b.samples()) {
        assert_eq!(2.0 * x, *y);
    }
}

#[test]
fn two_designs_meet_the_same_terrain_and_start_on_each_trial() {
    let b = bank(0.33, 0.0035, 11);
    let ev = Evaluator {
        bank: &b,
        scale: 1.0,
        // The terrain and start of a trial are fixed before it runs: a 10 ms drive without
        // settling shows them at a fraction of a full trial's cost.
        protocol: Protocol {
            settle: 0.0,
            time_limit: 0.01,
            ..Protocol::default()
        },
    };
    let big = ev
        .trials(&model(Preset::PaperD90, Joint::Free, &[]), 0..6, &Silent)
        .unwrap();
    let small = ev
        .trials(&model(Preset::PaperD60, Joint::Fixed, &[]), 0..6, &Silent)
        .unwrap();
    for (k, (a, c)) in big.iter().zip(&small).enumerate() {
        assert_eq!(a.k, k as u64);
        assert_eq!(a.k, c.k);
        assert_eq!(a.terrain_seed, c.terrain_seed);
        assert_eq!(a.start, c.start);
    }
    // Seeds and starts differ between trials: not one terrain six times.
    assert!(
        big.windows(2)
            .all(|w| w[0].terrain_seed != w[1].terrain_seed)
    );
    assert!(big.windows(2).all(|w| w[0].start != w[1].start));
}

#[test]
fn mcnemar_matches_the_binomial_by_hand() {
    assert_eq!(mcnemar_exact(3, 3), 1.0);
    assert_eq!(mcnemar_exact(0, 0), 1.0);
    // b = 0, c = 5: 2 · (1/2)^5.
    assert!((mcnemar_exact(0, 5) - 2.0 / 32.0).abs() < 1e-15);
    // b = 1, c = 9: 2 · (1 + 10)/1024.
    assert!((mcnemar_exact(9, 1) - 22.0 / 1024.0).abs() < 1e-15);
    // Large counts stay finite and symmetric.
    let p = mcnemar_exact(480, 520);
    assert!(p > 0.2 && p < 0.25, "{p}"); // normal approx: z = 40/√1000 = 1.26 → 0.207
    assert_eq!(p, mcnemar_exact(520, 480));
}

/// Draws correlated success pairs: a latent uniform per trial (the terrain's difficulty) makes
/// design A succeed below p_a and B below p_b.
fn correlated(n: usize, p_a: f64, p_b: f64, rng: &mut impl rand::Rng) -> (Vec<bool>, Vec<bool>) {
    (0..n)
        .map(|_| {
            let u: f64 = rng.random();
            (u < p_a, u < p_b)
        })
        .unzip()
}

#[test]
fn the_paired_interval_covers_and_is_narrower_than_the_unpaired_one() {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let (reps, n) = (4000, 60);
    let (p_a, p_b) = (0.7, 0.6);
    let (mut covered, mut narrower) = (0, 0);
    for _ in 0..reps {
        let (a, b) = correlated(n, p_a, p_b, &mut rng);
        let r = paired(&a, &b, 0.95);
        assert_eq!(r.both + r.only_a + r.only_b + r.neither, n as u64);
        if r.ci[0] <= p_a - p_b && p_a - p_b <= r.ci[1] {
            covered += 1;
        }
        if r.ci[1] - r.ci[0] < r.unpaired_ci[1] - r.unpaired_ci[0] {
            narrower += 1;
        }
    }
    // Newcombe's method 10 holds near-nominal coverage (his Table II: ≥ 0.93 at these n).
    let coverage = covered as f64 / reps as f64;
    assert!(coverage > 0.93, "coverage {coverage}");
    assert!(narrower as f64 > 0.99 * reps as f64, "narrower {narrower}");
}

#[test]
fn common_terrains_make_the_paired_interval_narrower_for_similar_designs() {
    // The paper's small rover on the brick terrain succeeds about half the time; a stiffer tyre
    // is a similar design. Same terrains ⇒ correlated outcomes ⇒ a narrower paired interval.
    let b = bank(0.36, 0.008, 2024);
    let ev = Evaluator {
        bank: &b,
        scale: 1.0,
        protocol: Protocol::default(),
    };
    let n = 40;
    let a = ev
        .trials(&model(Preset::PaperD60, Joint::Free, &[]), 0..n, &Silent)
        .unwrap();
    let c = ev
        .trials(
            &model(
                Preset::PaperD60,
                Joint::Free,
                &[("radial_stiffness", 5500.0)],
            ),
            0..n,
            &Silent,
        )
        .unwrap();
    let ok = |r: &[rover_opt::estimate::TrialRecord]| -> Vec<bool> {
        r.iter()
            .map(|t| t.outcome.outcome == Outcome::Success)
            .collect()
    };
    let (sa, sc) = (ok(&a), ok(&c));
    let ka = sa.iter().filter(|&&s| s).count();
    assert!(ka > 5 && ka < 35, "not an informative case: {ka}/{n}");
    let r = paired(&sa, &sc, 0.95);
    let (w, wu) = (r.ci[1] - r.ci[0], r.unpaired_ci[1] - r.unpaired_ci[0]);
    assert!(
        w < 0.8 * wu,
        "paired width {w:.3} vs unpaired {wu:.3}: {r:?}"
    );
    assert!(
        r.mcnemar_p > 0.05,
        "similar designs should not differ: {r:?}"
    );
}

#[test]
fn sequential_stopping_stops_for_the_stated_reason() {
    // Gravel at the eq-8 reading: the big rover always gets across. Wilson 10/10 = [0.72, 1]
    // straddles 0.8; 20/20 = [0.84, 1] lies above it, so the rule stops at 20.
    let b = bank(0.33, 0.00175, 5);
    let ev = Evaluator {
        bank: &b,
        scale: 1.0,
        protocol: Protocol::default(),
    };
    let m = model(Preset::PaperD90, Joint::Free, &[]);
    let rule = Stopping {
        batch: 10,
        half_width: 0.01,
        required: Some(0.8),
        max_trials: 100,
    };
    let s = ev
        .sequential(&m, &rule, IntervalSpec::default(), &Silent)
        .unwrap();
    assert_eq!(s.reason, StopReason::MeetsRequired);
    assert_eq!((s.estimate.successes, s.estimate.trials), (20, 20));
    assert_eq!(s.records.len(), 20);
    // Without a required rate the budget ends it; with a loose half-width that does.
    let e = |k, n| {
        Estimate::from_outcomes(
            &(0..n)
                .map(|i| {
                    outcome(
                        if i < k {
                            Outcome::Success
                        } else {
                            Outcome::Stuck
                        },
                        0.3,
                        1.0,
                    )
                })
                .collect::<Vec<_>>(),
            IntervalSpec::default(),
        )
    };
    let budget = Stopping {
        required: None,
        max_trials: 20,
        ..rule
    };
    assert_eq!(budget.verdict(&e(10, 20)), Some(StopReason::MaxTrials));
    assert_eq!(budget.verdict(&e(5, 10)), None);
    let loose = Stopping {
        half_width: 0.2,
        ..budget
    };
    // Wilson half-width at 10/20 is 0.21, at 20/40 0.15.
    assert_eq!(loose.verdict(&e(10, 20)), Some(StopReason::MaxTrials));
    let loose = Stopping {
        max_trials: 100,
        ..loose
    };
    assert_eq!(loose.verdict(&e(10, 20)), None);
    assert_eq!(loose.verdict(&e(20, 40)), Some(StopReason::HalfWidth));
    let judged = Stopping {
        required: Some(0.8),
        ..loose
    };
    assert_eq!(judged.verdict(&e(2, 20)), Some(StopReason::FailsRequired));
}

#[test]
fn success_falls_as_the_ground_gets_rougher_and_the_margin_is_reported() {
    let b = bank(0.36, 0.004, 99);
    let m = model(Preset::PaperD60, Joint::Free, &[]);
    let factors = [1.0, 1.5, 2.0, 3.0];
    let points = sweep(
        &m,
        &b,
        &Protocol::default(),
        &factors,
        20,
        IntervalSpec::default(),
        &Silent,
    )
    .unwrap();
    let p: Vec<f64> = points.iter().map(|q| q.estimate.p_hat).collect();
    // No significant rise between neighbours: a rise beyond interval noise is a model bug.
    for w in points.windows(2) {
        let (lo, hi) = (&w[0].estimate, &w[1].estimate);
        assert!(
            hi.ci[0] <= lo.ci[1],
            "success rose with σ: {p:?} (×{} → ×{})",
            w[0].factor,
            w[1].factor
        );
    }
    // And roughness matters: the roughest ground is clearly worse than the mildest.
    assert!(
        points[3].estimate.ci[1] < points[0].estimate.ci[0],
        "no effect of σ: {p:?}"
    );
    // The margin: largest factor whose lower bound meets the rate, all smaller ones meeting it.
    let lbs: Vec<f64> = points.iter().map(|q| q.estimate.lower_bound).collect();
    let expect = factors
        .iter()
        .zip(&lbs)
        .take_while(|(_, lb)| **lb >= 0.6)
        .last()
        .map(|(f, _)| *f);
    assert_eq!(sigma_margin(&points, 0.6), expect, "{lbs:?}");
    assert_eq!(sigma_margin(&points, 1.0), None);
}
