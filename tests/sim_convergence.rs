//! Numerical convergence and robustness: results must not depend on the step or the element
//! counts, and no terrain of the paper's kinds may make the state non-finite.

use rayon::prelude::*;
use rover_opt::rover::{Joint, Preset, set};
use rover_opt::sim::{Outcome, Protocol, RoverModel, run_trial};
use rover_opt::terrain::{Band, FbmParams, GridSpec, Ground, Heightmap, generate};

const GRAVEL: (f64, f64) = (0.33, 0.0035);
const BRICK: (f64, f64) = (0.36, 0.0080);

fn terrain((h, s): (f64, f64), n: usize, seed: u64) -> Heightmap {
    let p = FbmParams::new(h, s, Band::ALL).unwrap();
    generate(&p, &GridSpec::new(n, n, 1.0, 1.0).unwrap(), seed)
}

/// A model of the D90 rover with `overrides` applied.
fn model(preset: Preset, overrides: &[(&str, f64)]) -> RoverModel {
    let (mut d, mut p) = preset.build(Joint::Free);
    for &(k, v) in overrides {
        set(&mut d, &mut p, k, v).unwrap();
    }
    RoverModel::new(&d, &p)
}

#[test]
fn time_to_goal_on_gravel_changes_by_under_2_percent_with_half_the_step_or_twice_the_elements() {
    let map = terrain(GRAVEL, 256, 11);
    let ground = Ground::new(&map);
    let proto = Protocol::default();
    let start = proto.start_pose(&ground, 11, 0);
    let time = |m: &RoverModel| {
        let r = run_trial(m, &ground, start, &proto, 3.0, None).unwrap();
        assert_eq!(r.outcome, Outcome::Success, "{r:?}");
        r.time
    };
    let base = time(&model(Preset::PaperD90, &[]));
    let fine_step = time(&model(Preset::PaperD90, &[("dt", 0.00025)]));
    let fine_elements = time(&model(
        Preset::PaperD90,
        &[("disks", 10.0), ("sectors", 72.0)],
    ));
    assert!(
        (fine_step / base - 1.0).abs() < 0.02,
        "dt/2: {fine_step} vs {base}"
    );
    assert!(
        (fine_elements / base - 1.0).abs() < 0.02,
        "2N, 2M: {fine_elements} vs {base}"
    );
}

/// Successes of the D60 rover over `n` brick terrains (128², trial k on terrain k): on brick it
/// gets across about half the time, so a change in the physics can show (the D90 rover gets
/// across every time whatever changes).
fn successes(overrides: &[(&str, f64)], n: u64) -> usize {
    let m = model(Preset::PaperD60, overrides);
    let proto = Protocol::default();
    (0..n)
        .into_par_iter()
        .map(|k| {
            let map = terrain(BRICK, 128, 100 + k);
            let ground = Ground::new(&map);
            let start = proto.start_pose(&ground, 5, k);
            run_trial(&m, &ground, start, &proto, 3.0, None)
                .unwrap()
                .outcome
                == Outcome::Success
        })
        .filter(|&s| s)
        .count()
}

#[test]
fn success_counts_on_brick_agree_within_their_noise_across_step_and_element_counts() {
    let n = 40;
    let base = successes(&[], n) as f64;
    assert!(
        (8.0..=32.0).contains(&base),
        "{base} of {n}: no power to see a change"
    );
    // Paired on the same terrains and starts, the counts may differ only through trials that
    // sit on a knife edge; allow the 95% half-width of the base estimate's binomial interval.
    let p = base / n as f64;
    let noise = 1.96 * (n as f64 * p * (1.0 - p)).sqrt().max(1.0);
    for overrides in [
        &[("dt", 0.00025)][..],
        &[("disks", 10.0), ("sectors", 72.0)][..],
    ] {
        let other = successes(overrides, n) as f64;
        assert!(
            (other - base).abs() <= noise,
            "{overrides:?}: {other} vs {base} of {n} (noise {noise})"
        );
    }
}

#[test]
fn no_brick_or_gravel_terrain_makes_the_state_non_finite() {
    // 1000 terrains (500 of each kind), both presets, the first half second of driving each:
    // the drop onto the ground, the spin-up and the first obstacles are where a stiff model
    // blows up.
    let proto = Protocol {
        time_limit: 0.5,
        ..Protocol::default()
    };
    let models = [model(Preset::PaperD90, &[]), model(Preset::PaperD60, &[])];
    let failures: Vec<String> = (0..1000u64)
        .into_par_iter()
        .flat_map_iter(|k| {
            let kind = if k % 2 == 0 { GRAVEL } else { BRICK };
            let map = terrain(kind, 128, 10_000 + k);
            let ground = Ground::new(&map);
            let start = proto.start_pose(&ground, 9, k);
            models
                .iter()
                .filter_map(|m| {
                    run_trial(m, &ground, start, &proto, 3.0, None)
                        .err()
                        .map(|e| format!("terrain {k}: {e}"))
                })
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(failures.is_empty(), "{failures:?}");
}
