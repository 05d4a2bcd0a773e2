//! Mobility cases with known answers: the traction limit on an incline, climbing a step, and
//! what the body joint does on twisted ground.

use nalgebra::{UnitQuaternion, Vector3};
use rover_opt::rover::{Design, Joint, Preset, RoverParams};
use rover_opt::sim::{GRAVITY, RoverModel, Scratch, State, StepReport, step};
use rover_opt::terrain::{Ground, Heightmap};

/// A height map over x ∈ [−0.2, 1.4], y ∈ [0, 1] with spacing `d`.
fn ground(d: f64, f: impl Fn(f64, f64) -> f64) -> Heightmap {
    let (nx, ny) = ((1.6 / d) as usize + 1, (1.0 / d) as usize + 1);
    let z = (0..nx * ny)
        .map(|k| f(-0.2 + (k % nx) as f64 * d, (k / nx) as f64 * d))
        .collect();
    Heightmap::new(nx, ny, (d, d), (-0.2, 0.0), z).unwrap()
}

/// J's height above the wheels' contact plane when they just touch it.
fn ride_height(d: &Design, p: &RoverParams) -> f64 {
    d.wheel_diameter / 2.0 + d.gear_offset + p.body_height / 2.0
}

fn run(model: &RoverModel, map: &Heightmap, s: &mut State, omega: f64, seconds: f64) -> StepReport {
    let g = Ground::new(map);
    let mut scratch = Scratch::default();
    let mut last = StepReport::default();
    for _ in 0..(seconds / 0.0005).round() as usize {
        last = step(model, &g, s, omega, &mut scratch).unwrap();
    }
    last
}

/// The rover on a plane rising at `deg` degrees along +x, facing uphill, after settling.
fn on_incline(preset: Preset, deg: f64) -> (RoverModel, Heightmap, State) {
    let (d, p) = preset.build(Joint::Free);
    let model = RoverModel::new(&d, &p);
    let t = deg.to_radians();
    let map = ground(0.01, |x, _| x * t.tan());
    let normal = Vector3::new(-t.sin(), 0.0, t.cos());
    let foot = Vector3::new(0.3, 0.5, 0.3 * t.tan());
    let mut s = State::at_rest(foot + normal * ride_height(&d, &p), 0.0);
    // Nose up: x tilts towards +z, a rotation of −θ about y.
    s.orientation = UnitQuaternion::from_euler_angles(0.0, -t, 0.0);
    (model, map, s)
}

/// Distance travelled along the slope in `seconds` of full drive after 0.3 s of settling with
/// the motors holding the wheels.
fn climb(preset: Preset, deg: f64, seconds: f64) -> f64 {
    let (model, map, s) = on_incline(preset, deg);
    climb_with(&model, &map, s, deg, seconds)
}

fn climb_with(model: &RoverModel, map: &Heightmap, mut s: State, deg: f64, seconds: f64) -> f64 {
    run(model, map, &mut s, 0.0, 0.3);
    let x0 = s.position.x;
    run(model, map, &mut s, 3.0, seconds);
    (s.position.x - x0) / deg.to_radians().cos()
}

#[test]
fn the_rover_climbs_below_the_traction_limit_and_slides_back_above_it() {
    // Four driven wheels with one friction coefficient: the rover holds on a slope while
    // tan θ < μ_x, whatever the load transfer; the motors' stall torque (0.5 N·m) exceeds
    // μ N R there, so traction, not torque, sets the limit: 42.0° (μ 0.9), 31.0° (μ 0.6).
    // Bracketing it at ±1° puts the measured limit within 2° of the analytic one. Near the
    // limit the wheels start by slipping back while the motors spin up (at 41° the D90 rover
    // is 15 mm below its start after 1 s and 33 mm above it after 2 s), so it drives 3 s.
    for (preset, mu) in [(Preset::PaperD90, 0.9f64), (Preset::PaperD60, 0.6f64)] {
        let limit = mu.atan().to_degrees();
        let below = climb(preset, limit - 1.0, 3.0);
        let above = climb(preset, limit + 1.0, 3.0);
        assert!(
            below > 0.01,
            "{preset:?} at {:.1}°: moved {below} m",
            limit - 1.0
        );
        assert!(
            above < -0.01,
            "{preset:?} at {:.1}°: moved {above} m",
            limit + 1.0
        );
    }
}

/// The disks are a discretisation, not physics: on a plane, where every disk reads the same
/// ground, the rover climbs the same whatever their number, near the traction limit (39°,
/// μ_x 0.9) where the slip is large and the tyre law's stiffness and friction both act.
/// (Before each section took its load's share of the wheel's C_t and C_α, the D90 rover
/// climbed 231 mm in 3 s on five disks and 156 mm on thirty.)
#[test]
fn on_a_slope_the_rover_climbs_the_same_on_five_disks_as_on_thirty() {
    let climbed = |disks: usize| {
        let (d, mut p) = Preset::PaperD90.build(Joint::Free);
        p.disks = disks;
        p.disk_pitch = None;
        let (_, map, s) = on_incline(Preset::PaperD90, 39.0);
        climb_with(&RoverModel::new(&d, &p), &map, s, 39.0, 3.0)
    };
    let (five, thirty) = (climbed(5), climbed(30));
    assert!(five > 0.1, "climbed {five} m");
    assert!(
        (five - thirty).abs() < 1e-3,
        "five disks {five} m, thirty {thirty} m"
    );
}

/// Whether the rover, driving at a step of `height` at x = 0.4, gets its rear axle past it.
fn climbs_step(preset: Preset, height: f64) -> bool {
    let (d, p) = preset.build(Joint::Free);
    let model = RoverModel::new(&d, &p);
    let map = ground(0.002, |x, _| if x > 0.4 { height } else { 0.0 });
    let mut s = State::at_rest(Vector3::new(0.1, 0.5, ride_height(&d, &p)), 0.0);
    run(&model, &map, &mut s, 0.0, 0.3);
    run(&model, &map, &mut s, 3.0, 8.0);
    s.position.x - p.wheelbase / 2.0 > 0.4 + d.wheel_diameter / 2.0
}

#[test]
fn both_presets_climb_a_10_mm_step_and_the_big_wheels_climb_a_higher_one() {
    assert!(climbs_step(Preset::PaperD90, 0.010));
    assert!(climbs_step(Preset::PaperD60, 0.010));
    let highest = |preset| {
        [0.010, 0.015, 0.020, 0.025, 0.030, 0.035, 0.040]
            .into_iter()
            .take_while(|&h| climbs_step(preset, h))
            .last()
            .unwrap_or(0.0)
    };
    // Measured: 40 mm and 20 mm.
    let (h90, h60) = (highest(Preset::PaperD90), highest(Preset::PaperD60));
    assert!(h90 > h60, "D90 climbs {h90} m, D60 {h60} m");
}

/// Wheel loads at rest with the front-left wheel on a 30 mm block.
fn twisted_loads(joint: Joint) -> [f64; 4] {
    let (d, p) = Preset::PaperD90.build(joint);
    let model = RoverModel::new(&d, &p);
    // Front-left wheel sits near (0.6, 0.625): raise a patch under it only.
    let map = ground(0.005, |x, y| {
        if x > 0.55 && x < 0.65 && y > 0.58 {
            0.03
        } else {
            0.0
        }
    });
    let mut s = State::at_rest(Vector3::new(0.5, 0.5, ride_height(&d, &p) + 0.02), 0.0);
    run(&model, &map, &mut s, 0.0, 2.0).wheel_load
}

#[test]
fn on_twisted_ground_the_free_joint_keeps_four_wheels_loaded_and_the_fixed_one_lifts_one() {
    let quarter = 4.13 * GRAVITY / 4.0;
    let free = twisted_loads(Joint::Free);
    assert!(
        free.iter().all(|&l| l > 0.3 * quarter),
        "FREE loads {free:?}"
    );
    let fixed = twisted_loads(Joint::Fixed);
    assert!(
        fixed.iter().any(|&l| l < 0.05 * quarter),
        "FIXED loads {fixed:?}"
    );
}
