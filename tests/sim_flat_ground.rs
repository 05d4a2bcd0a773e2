//! The rover on flat ground: static equilibrium, straight driving, determinism.

use nalgebra::Vector3;
use rover_opt::rover::{Joint, Preset, RoverParams, set};
use rover_opt::sim::{GRAVITY, RoverModel, Scratch, State, StepReport, step};
use rover_opt::terrain::{Ground, Heightmap};

fn flat() -> Heightmap {
    let n = 121;
    Heightmap::new(n, n, (0.01, 0.01), (-0.1, -0.1), vec![0.0; n * n]).unwrap()
}

/// J's height when the wheels just touch flat ground.
fn touching(params: &RoverParams, gear_offset: f64, radius: f64) -> f64 {
    radius + gear_offset + params.body_height / 2.0
}

/// Runs `seconds` with the motors commanding `omega`, returning the last step's report.
fn run(
    model: &RoverModel,
    ground: &Heightmap,
    state: &mut State,
    omega: f64,
    seconds: f64,
) -> StepReport {
    let mut scratch = Scratch::default();
    let ground = Ground::new(ground);
    let steps = (seconds / 0.0005).round() as usize;
    let mut last = StepReport::default();
    for _ in 0..steps {
        last = step(model, &ground, state, omega, &mut scratch).unwrap();
    }
    last
}

#[test]
fn at_rest_the_wheels_carry_the_weight_and_sink_by_a_quarter_of_it_over_k() {
    let ground = flat();
    for preset in [Preset::PaperD90, Preset::PaperD60] {
        for (n, m) in [(1.0, 18.0), (5.0, 36.0), (10.0, 72.0)] {
            let (mut d, mut p) = preset.build(Joint::Free);
            set(&mut d, &mut p, "disks", n).unwrap();
            set(&mut d, &mut p, "sectors", m).unwrap();
            // Exactly n disks, not the default pitch's.
            p.disk_pitch = None;
            let model = RoverModel::new(&d, &p);
            let z0 = touching(&p, d.gear_offset, d.wheel_diameter / 2.0);
            let mut s = State::at_rest(Vector3::new(0.5, 0.5, z0), 0.0);
            let r = run(&model, &ground, &mut s, 0.0, 1.5);
            let weight = model.mass() * GRAVITY;
            let total: f64 = r.wheel_load.iter().sum();
            assert!(
                (total / weight - 1.0).abs() < 0.01,
                "{preset:?} ({n}, {m}): {total} vs {weight}"
            );
            let sinkage = z0 - s.position.z;
            let expected = weight / (4.0 * d.radial_stiffness);
            assert!(
                (sinkage / expected - 1.0).abs() < 0.10,
                "{preset:?} ({n}, {m}): sinkage {sinkage} vs {expected}"
            );
            assert!(r.body_load == 0.0, "the body must not touch flat ground");
        }
    }
}

#[test]
fn driving_on_flat_ground_holds_the_rolling_speed_and_runs_straight() {
    let ground = flat();
    for preset in [Preset::PaperD90, Preset::PaperD60] {
        let (d, p) = preset.build(Joint::Free);
        let model = RoverModel::new(&d, &p);
        let z0 = touching(&p, d.gear_offset, d.wheel_diameter / 2.0);
        let mut s = State::at_rest(Vector3::new(0.0, 0.5, z0), 0.0);
        run(&model, &ground, &mut s, 0.0, 0.5);
        run(&model, &ground, &mut s, 3.0, 1.0);
        let (x0, y0) = (s.position.x, s.position.y);
        run(&model, &ground, &mut s, 3.0, 3.0);
        let distance = s.position.x - x0;
        let speed = distance / 3.0;
        // Flat ground asks for no traction, so the tyre model's slip is zero: v = ω R, with ω
        // the spin the motors settle at.
        let omega = s.spin.iter().sum::<f64>() / 4.0;
        let rolling = omega * d.wheel_diameter / 2.0;
        assert!(
            (speed / rolling - 1.0).abs() < 0.05,
            "{preset:?}: {speed} vs {rolling}"
        );
        assert!((omega / 3.0 - 1.0).abs() < 0.05, "{preset:?}: spin {omega}");
        let drift = (s.position.y - y0).abs() / distance;
        assert!(drift < 0.01, "{preset:?}: drift {drift} m/m");
    }
}

#[test]
fn identical_inputs_give_bit_identical_states() {
    let ground = flat();
    let (d, p) = Preset::PaperD60.build(Joint::Free);
    let model = RoverModel::new(&d, &p);
    let z0 = touching(&p, d.gear_offset, d.wheel_diameter / 2.0);
    let go = || {
        let mut s = State::at_rest(Vector3::new(0.1, 0.5, z0), 0.05);
        run(&model, &ground, &mut s, 3.0, 1.0);
        s
    };
    let (a, b) = (go(), go());
    assert_eq!(a, b);
}
