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
    // Twice the disks (half the default pitch: 29 instead of 15) and twice the sectors.
    let fine_elements = time(&model(
        Preset::PaperD90,
        &[("disk_pitch", 1.0 / 512.0), ("sectors", 72.0)],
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
        // Twice the disks (half the default pitch: the D60 wheel's 7 become 13) and sectors.
        &[("disk_pitch", 1.0 / 512.0), ("sectors", 72.0)][..],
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

/// The step the flagship study takes on soil (`[rover.set] dt` in `studies/mars_gravel.toml`,
/// three of the presets' 0.5 ms) is converged on its own ground (the study as loaded: its
/// terrain, soil, protocol and rover overrides), at its fitted σ, where the D60 rover fails
/// a quarter to two fifths of its trials (`paper_gravel_soil`: 23/30 FREE, 18/30 FIXED), so
/// that a change in outcomes can show. (Until the tyre's plates, 2026-12-24, third evening,
/// the ground was roughened by the sweep's × 1.25, where it then failed one in five; there it
/// now crosses too seldom to compare times.) Against a third of that step, over the same 16 terrains and
/// starts for each joint, the success counts agree within their noise, the median crossing
/// time within 1%, the median energy a metre within 2% and the mean sinkage within 3.5%. The
/// integrator is first order: the 0.25 ms step moved time and energy by 0.1–0.3% from 0.5
/// ms's (sinkage by up to 0.8%), so three times 0.5 ms should move them by about four times
/// that (on the plates, REVISION 5, the FREE joint's sinkage moved 2.2%; measured
/// 2026-12-24 at 1.5 ms on the study's ground, 24 seeds of each of four designs: time
/// −0.1…−0.3%, energy −0.3…−1.2%, sinkage +0.2…−0.7%; docs/soil.md, "Speed"). At a 3 ms step
/// this test failed on the turn's model (the fixed joint's crossings).
#[test]
fn on_soil_the_flagship_studys_step_gives_the_crossings_time_and_energy_of_a_third_of_it() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/mars_gravel.toml");
    let study = rover_opt::study::load(&path).unwrap();
    let ground = &study.terrains[study.robustness.terrain];
    let fbm = FbmParams::new(ground.params.hurst, ground.params.sigma, ground.params.band).unwrap();
    let dt = study.rover.build_with(Preset::PaperD60, Joint::Free).1.dt;
    assert!(
        dt > 0.0005,
        "the study takes the presets' step: nothing to check"
    );
    let runs = |joint: Joint, step: f64| -> Vec<rover_opt::sim::TrialOutcome> {
        let (mut d, mut p) = study.rover.build_with(Preset::PaperD60, joint);
        set(&mut d, &mut p, "dt", step).unwrap();
        let m = RoverModel::new(&d, &p);
        let proto = study.protocol;
        (0..16u64)
            .into_par_iter()
            .map(|k| {
                let map = generate(&fbm, &ground.grid, 300 + k);
                let soil_ground = Ground::new(&map).with_soil(ground.soil);
                let start = proto.start_pose(&soil_ground, 13, k);
                run_trial(&m, &soil_ground, start, &proto, p.omega_desired, None).unwrap()
            })
            .collect()
    };
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for joint in [Joint::Free, Joint::Fixed] {
        let (coarse, fine) = (runs(joint, dt), runs(joint, dt / 3.0));
        let crossed = |v: &[rover_opt::sim::TrialOutcome]| {
            v.iter().filter(|r| r.outcome == Outcome::Success).count() as f64
        };
        let n = fine.len() as f64;
        let p = crossed(&fine) / n;
        let noise = 1.96 * (n * p * (1.0 - p)).sqrt().max(1.0);
        assert!(
            (crossed(&coarse) - crossed(&fine)).abs() <= noise,
            "{joint:?}: {} against {} of {n} crossings",
            crossed(&coarse),
            crossed(&fine)
        );
        let both: Vec<_> = coarse
            .iter()
            .zip(&fine)
            .filter(|(a, b)| a.outcome == Outcome::Success && b.outcome == Outcome::Success)
            .collect();
        assert!(
            both.len() >= 8,
            "{joint:?}: {} crossed both ways",
            both.len()
        );
        let time = median(both.iter().map(|(a, b)| a.time / b.time).collect());
        let energy = median(
            both.iter()
                .map(|(a, b)| (a.energy / a.distance) / (b.energy / b.distance))
                .collect(),
        );
        let mean_sinkage = |v: &[rover_opt::sim::TrialOutcome]| {
            v.iter().map(|r| r.mean_sinkage).sum::<f64>() / v.len() as f64
        };
        let sinkage = mean_sinkage(&coarse) / mean_sinkage(&fine);
        assert!((time - 1.0).abs() < 0.01, "{joint:?}: time × {time}");
        assert!((energy - 1.0).abs() < 0.02, "{joint:?}: energy × {energy}");
        // First order: four times the 0.8% the 0.25 ms step moved it by (above).
        assert!(
            (sinkage - 1.0).abs() < 0.035,
            "{joint:?}: sinkage × {sinkage}"
        );
        assert!(
            sinkage.is_finite() && mean_sinkage(&fine) > 1e-3,
            "no sinkage to compare"
        );
    }
}

/// A wheel's disks no wider than the terrain's grid step (`disk_pitch`) are converged on soil.
/// A disk sees the ground along its mid-plane only, so a disk wider than the grid's step
/// misses relief between its neighbours: Table 2's 55 mm wheel on five disks (11 mm each, on
/// a 3.9 mm grid) spent 7% more energy a metre and slipped a fifth more on `mars_gravel`'s
/// ground than on 14–28 (12 seeds, `docs/soil.md`, "The wheel's disks"). At the pitch the
/// D90 rover on that ground (the study's step, soil and protocol) has 15 disks; against
/// twice as many, over the same 8 terrains and starts, the median energy a metre agrees
/// within 2% and the mean slip within 4% (measured 2026-12-24 on 12 seeds: 14, 20 and 28
/// disks within 0.5% in energy, 2.1% in slip).
#[test]
fn on_soil_disks_no_wider_than_the_grid_step_give_the_energy_and_slip_of_twice_as_many() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/mars_gravel.toml");
    let study = rover_opt::study::load(&path).unwrap();
    let ground = &study.terrains[study.robustness.terrain];
    let step = ground.grid.lx / ground.grid.nx as f64;
    let runs = |pitch: f64| -> (usize, Vec<rover_opt::sim::TrialOutcome>) {
        let (mut d, mut p) = study.rover.build_with(Preset::PaperD90, Joint::Free);
        set(&mut d, &mut p, "disk_pitch", pitch).unwrap();
        let m = RoverModel::new(&d, &p);
        let proto = study.protocol;
        let runs = (0..8u64)
            .into_par_iter()
            .map(|k| {
                let map = generate(&ground.params, &ground.grid, 500 + k);
                let soil_ground = Ground::new(&map).with_soil(ground.soil);
                let start = proto.start_pose(&soil_ground, 17, k);
                run_trial(&m, &soil_ground, start, &proto, p.omega_desired, None).unwrap()
            })
            .collect();
        (p.disks_for(d.wheel_width), runs)
    };
    let ((n, coarse), (n2, fine)) = (runs(step), runs(step / 2.0));
    assert_eq!(
        (n, n2),
        (15, 29),
        "Table 2's 55 mm wheel on a {step} m grid"
    );
    let both: Vec<_> = coarse
        .iter()
        .zip(&fine)
        .filter(|(a, b)| a.outcome == Outcome::Success && b.outcome == Outcome::Success)
        .collect();
    assert!(both.len() >= 6, "{} of 8 crossed both ways", both.len());
    // The model takes the pitch's disks: the two runs are not the same runs.
    assert!(
        both.iter().any(|(a, b)| a.energy != b.energy),
        "the pitch changed nothing"
    );
    let mut energy: Vec<f64> = both
        .iter()
        .map(|(a, b)| (a.energy / a.distance) / (b.energy / b.distance))
        .collect();
    energy.sort_by(f64::total_cmp);
    let energy = energy[energy.len() / 2];
    let mean_slip = |v: &[rover_opt::sim::TrialOutcome]| {
        v.iter().map(|r| r.mean_slip).sum::<f64>() / v.len() as f64
    };
    let slip = mean_slip(&coarse) / mean_slip(&fine);
    assert!((energy - 1.0).abs() < 0.02, "energy × {energy}");
    assert!((slip - 1.0).abs() < 0.04, "slip × {slip}");
    assert!(mean_slip(&fine) > 0.01, "no slip to compare");
}
