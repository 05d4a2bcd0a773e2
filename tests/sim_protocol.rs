//! The trial protocol: success on easy ground, stuck on a ridge the body cannot clear, OUT when
//! heading off the patch, and start poses shared by every design.

use rover_opt::rover::{Joint, Preset, set};
use rover_opt::sim::{Outcome, Protocol, RoverModel, StartPose, run_trial};
use rover_opt::terrain::Ground;

use crate::util::patch;

fn straight() -> StartPose {
    StartPose {
        x: 0.2,
        y: 0.5,
        yaw: 0.0,
    }
}

#[test]
fn on_flat_ground_the_rover_reaches_the_goal_in_the_rolling_time() {
    let map = patch(|_, _| 0.0);
    let ground = Ground::new(&map);
    let (d, p) = Preset::PaperD90.build(Joint::Free);
    let model = RoverModel::new(&d, &p);
    let r = run_trial(&model, &ground, straight(), &Protocol::default(), 3.0, None).unwrap();
    assert_eq!(r.outcome, Outcome::Success);
    // 0.6 m from start to goal at about ω_d R = 0.135 m/s, plus the spin-up.
    assert!(r.distance > 0.59 && r.distance < 0.62, "{r:?}");
    assert!(r.time > 0.6 / 0.135 && r.time < 0.6 / 0.135 + 0.5, "{r:?}");
    assert_eq!(r.wheel_lift, 0.0);
    assert_eq!(r.body_contact_time, 0.0);
    assert!(r.energy > 0.0);
}

/// A log across the course: a 60 mm high, 80 mm wide ridge with vertical sides at x = 0.5.
fn log(x: f64, _: f64) -> f64 {
    if (x - 0.5).abs() < 0.04 { 0.06 } else { 0.0 }
}

#[test]
fn a_body_too_low_for_a_ridge_rests_on_it_and_the_trial_ends_stuck() {
    let map = patch(log);
    let ground = Ground::new(&map);
    // Astride the log, the axles stand 0.1 m either side of its middle, and no wheel rim
    // reaches it (0.1 − R = 55 mm > 40 mm).
    let astride = StartPose {
        x: 0.5,
        y: 0.5,
        yaw: 0.0,
    };
    // D90 with its gear units at the axle: 45 mm of clearance under a 60 mm log. The body rests
    // on the log, whose top is wide enough that the rover cannot tip off it: high-centred. (The
    // paper's soft body stiffness, 1200 N/m, lets the body sink far enough into the log for the
    // wheels to keep some load, but body friction holds them.)
    let with_offset = |offset: f64| {
        let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
        set(&mut d, &mut p, "gear_offset", offset).unwrap();
        run_trial(
            &RoverModel::new(&d, &p),
            &ground,
            astride,
            &Protocol::default(),
            3.0,
            None,
        )
        .unwrap()
    };
    let low = with_offset(0.0);
    assert_eq!(low.outcome, Outcome::Stuck, "{low:?}");
    assert!(low.body_contact_time > 0.9, "{low:?}");
    // With 75 mm of clearance the body never touches it (the wheels, facing a 60 mm wall, are
    // another matter).
    let high = with_offset(0.03);
    assert_eq!(high.body_contact_time, 0.0, "{high:?}");
}

#[test]
fn heading_off_the_side_of_the_patch_is_out() {
    let map = patch(|_, _| 0.0);
    let ground = Ground::new(&map);
    let (d, p) = Preset::PaperD90.build(Joint::Free);
    let model = RoverModel::new(&d, &p);
    let sideways = StartPose {
        x: 0.2,
        y: 0.5,
        yaw: 70f64.to_radians(),
    };
    let r = run_trial(&model, &ground, sideways, &Protocol::default(), 3.0, None).unwrap();
    assert_eq!(r.outcome, Outcome::Out, "{r:?}");
}

#[test]
fn start_poses_depend_on_seed_and_trial_only_and_stay_in_the_start_area() {
    let map = patch(|_, _| 0.0);
    let ground = Ground::new(&map);
    let proto = Protocol::default();
    let a: Vec<_> = (0..50).map(|k| proto.start_pose(&ground, 7, k)).collect();
    let b: Vec<_> = (0..50).map(|k| proto.start_pose(&ground, 7, k)).collect();
    assert_eq!(a, b);
    assert_ne!(a[0], proto.start_pose(&ground, 8, 0));
    assert_ne!(a[0], a[1]);
    for s in &a {
        // 20% along the patch, whose edges are the outer cells' edges (−2.5 mm … 1.0025 m).
        assert!((s.x - (-0.0025 + 0.2 * 1.005)).abs() < 1e-12, "{s:?}");
        assert!((s.y - 0.5).abs() <= 0.15 * 1.005 + 1e-12, "{s:?}");
        assert!(s.yaw.abs() <= 10f64.to_radians() + 1e-12, "{s:?}");
    }
}

#[test]
fn identical_trials_give_identical_outcomes() {
    let map = patch(|x, y| 0.01 * (9.0 * x).sin() * (7.0 * y).cos());
    let ground = Ground::new(&map);
    let (d, p) = Preset::PaperD90.build(Joint::Fixed);
    let model = RoverModel::new(&d, &p);
    let start = StartPose {
        x: 0.2,
        y: 0.45,
        yaw: 0.05,
    };
    let a = run_trial(&model, &ground, start, &Protocol::default(), 3.0, None).unwrap();
    let b = run_trial(&model, &ground, start, &Protocol::default(), 3.0, None).unwrap();
    assert_eq!(a, b);
}
