//! Why a trial stops (§5.4: the small-wheel rover stopped by its body on brick): constructed
//! cases whose cause is known — a body on a ridge is high-centred, wheels on ice spin, a
//! wheel over a pit is lifted — and the body law that lets a body rest on a rock at all.

use rover_opt::rover::{Joint, Preset, TABLE2_D90, TyreLaw, TyreParams, set};
use rover_opt::sim::{
    Cause, GRAVITY, HIGH_CENTRED_SHARE, Outcome, Protocol, RoverModel, Scratch, StartPose, State,
    TrialOutcome, Window, run_trial, step,
};
use rover_opt::terrain::{Ground, Heightmap};

use crate::util::patch;

/// A log across the course: a 60 mm high, 100 mm wide ridge with vertical sides at x = 0.5.
fn log(x: f64, _: f64) -> f64 {
    if (x - 0.5).abs() < 0.05 { 0.06 } else { 0.0 }
}

fn at(x: f64, y: f64) -> StartPose {
    StartPose { x, y, yaw: 0.0 }
}

/// A trial of `model` under the default protocol from (x, 0.5), heading along x, at `omega`.
fn drive(model: &RoverModel, map: &Heightmap, x: f64, omega: f64) -> TrialOutcome {
    let ground = Ground::new(map);
    run_trial(
        model,
        &ground,
        at(x, 0.5),
        &Protocol::default(),
        omega,
        None,
    )
    .unwrap()
}

#[test]
fn the_stop_cause_follows_the_stated_order_of_tests() {
    let weight = 40.0;
    let w = |body_load, loaded_wheels, slip| Window {
        body_load,
        loaded_wheels,
        slip,
    };
    // The body's share decides first, then the loaded wheels, then their slip.
    assert_eq!(w(10.1, 2.0, 0.9).cause(weight), Cause::HighCentred);
    assert_eq!(w(9.9, 2.9, 0.9).cause(weight), Cause::WheelLift);
    assert_eq!(w(9.9, 3.0, 0.51).cause(weight), Cause::TractionLoss);
    assert_eq!(w(0.0, 4.0, 0.49).cause(weight), Cause::Blocked);
    for c in Cause::ALL {
        assert_eq!(c.name().parse::<Cause>(), Ok(c));
    }
}

#[test]
fn a_body_astride_a_ridge_is_high_centred() {
    let map = patch(log);
    // D90 with its gear units at the axles: 45 mm of clearance under a 60 mm log.
    let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
    set(&mut d, &mut p, "gear_offset", 0.0).unwrap();
    let model = RoverModel::new(&d, &p);
    let r = drive(&model, &map, 0.5, 3.0);
    assert_eq!(r.outcome, Outcome::Stuck, "{r:?}");
    assert_eq!(r.cause, Some(Cause::HighCentred), "{r:?}");
    // Its wheels hang clear of the ground (the rim is 13 mm above it), so the body carries
    // the whole weight.
    let weight = model.mass() * GRAVITY;
    assert!(r.last_window.body_load > 0.9 * weight, "{r:?}");
}

/// The rover astride the log after `seconds` at rest: J's height, the body load and the
/// wheel loads.
fn resting_on_the_log(body_stiffness: f64) -> (f64, f64, f64) {
    let map = patch(log);
    let ground = Ground::new(&map);
    let (mut d, mut p) = Preset::PaperD90.build(Joint::Fixed);
    set(&mut d, &mut p, "gear_offset", 0.0).unwrap();
    set(&mut d, &mut p, "body_vertical_stiffness", body_stiffness).unwrap();
    let model = RoverModel::new(&d, &p);
    // Underside just touching the log's top.
    let mut s = State::at_rest(
        nalgebra::Vector3::new(0.5, 0.5, 0.06 + p.body_height / 2.0),
        0.0,
    );
    let mut scratch = Scratch::default();
    let mut last = Default::default();
    for _ in 0..4000 {
        last = step(&model, &ground, &mut s, 0.0, &mut scratch).unwrap();
    }
    let wheels: f64 = last.wheel_load.iter().sum();
    (s.position.z - p.body_height / 2.0, last.body_load, wheels)
}

#[test]
fn a_body_resting_on_a_rock_top_is_held_up_by_it() {
    // Eq 20 as printed: every touching column is a K_bv = 1200 N/m spring. The log's top
    // meets 4 rows × 5 columns (rows 25 mm apart at x = ±12.5, ±37.5 mm), so the whole weight (40 N) sinks the body by about
    // 40 / (20 × 1200) = 1.7 mm, and the wheels (13 mm clear) carry nothing.
    let (underside, body, wheels) = resting_on_the_log(1200.0);
    let sink = 0.06 - underside;
    assert!(sink > 0.0010 && sink < 0.0025, "sank {sink} m");
    assert!(
        wheels == 0.0 && body > 38.0,
        "body {body} N, wheels {wheels} N"
    );
    // Table 2's K_bv divided over the 50 columns (24 N/m each): the body sinks through the
    // rock until the wheels take the weight — what the model did before.
    let (underside, body, wheels) = resting_on_the_log(1200.0 / 50.0);
    assert!(0.06 - underside > 0.012, "sank {} m", 0.06 - underside);
    assert!(wheels > body, "body {body} N, wheels {wheels} N");
}

#[test]
fn wheels_on_ice_spin_and_the_stop_is_traction_loss() {
    // μ 0.01 on a 2° rise: the rover cannot hold (tan 2° = 0.035) and slides back while its
    // wheels turn forward.
    let t = 2f64.to_radians().tan();
    let map = patch(|x, _| x * t);
    let (d, mut p) = Preset::PaperD90.build(Joint::Free);
    p.wheel.tyre = TyreLaw::Fixed(TyreParams {
        mu_x: 0.01,
        mu_y: 0.01,
        ..TABLE2_D90
    });
    let model = RoverModel::new(&d, &p);
    let r = drive(&model, &map, 0.6, 3.0);
    assert_eq!(r.outcome, Outcome::Stuck, "{r:?}");
    assert_eq!(r.cause, Some(Cause::TractionLoss), "{r:?}");
    assert!(r.last_window.loaded_wheels > 3.9, "{r:?}");
}

#[test]
fn a_fixed_rover_with_a_wheel_over_a_pit_is_stopped_by_wheel_lift() {
    // The front-left wheel (at x 0.6, y 0.625) stands over a deep pit. A rigid four-wheeler
    // then rests on the other three, and its centre of mass lies on the line between the
    // front-right and rear-left wheels, so the rear-right one (the pit wheel's diagonal
    // partner) unloads as well: two loaded wheels. That balance is unstable; the rover
    // leans toward the pit until a body corner rests on its rim, but the corner carries
    // less than the high-centred share. Held still (ω_d = 0) it is stuck, by wheel lift.
    let map = patch(|x, y| {
        if (0.52..0.9).contains(&x) && y > 0.57 {
            -0.2
        } else {
            0.0
        }
    });
    let (d, p) = Preset::PaperD60.build(Joint::Fixed);
    let model = RoverModel::new(&d, &p);
    let r = drive(&model, &map, 0.5, 0.0);
    assert_eq!(r.outcome, Outcome::Stuck, "{r:?}");
    assert_eq!(r.cause, Some(Cause::WheelLift), "{r:?}");
    assert!(r.last_window.loaded_wheels < 2.5, "{r:?}");
    assert!(r.last_window.body_load < HIGH_CENTRED_SHARE * model.mass() * GRAVITY);
    // The same rover on whole ground stands on all four and, held still, is merely blocked.
    let flat = patch(|_, _| 0.0);
    let r = drive(&model, &flat, 0.5, 0.0);
    assert_eq!(r.cause, Some(Cause::Blocked), "{r:?}");
    assert!(r.last_window.loaded_wheels > 3.9, "{r:?}");
}
