//! Golden hashes: the bits of a short reference run's final state, for each preset and joint.
//! A change to the simulator's arithmetic — intended or not — changes them; a refactoring must
//! not. When physics changes on purpose, run this test, check the new values are the only
//! change, and update `GOLDEN` in the same commit that explains the change.

use nalgebra::Vector3;
use rover_opt::rover::{Joint, Preset};
use rover_opt::sim::{RoverModel, Scratch, State, step};
use rover_opt::terrain::Ground;

use crate::util::fbm;

/// FNV-1a over the state's floats, in a fixed order.
fn state_hash(s: &State) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let q = s.orientation.coords;
    let floats = [s.time, s.joint_angle, s.joint_rate]
        .into_iter()
        .chain(s.position.iter().copied())
        .chain(q.iter().copied())
        .chain(s.velocity.iter().copied())
        .chain(s.angular_velocity.iter().copied())
        .chain(s.spin)
        .chain(s.motor_torque);
    for v in floats {
        for b in v.to_bits().to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// The preset dropped from 5 mm above brick-like ground and driven at its ω_d for 1 s
/// (2000 steps): wheel and body contact, the tyre, the motors and both joint modes all act.
fn reference(preset: Preset, joint: Joint) -> State {
    let map = fbm(0.36, 0.008, 128, 1.0, 3);
    let ground = Ground::new(&map);
    let (d, p) = preset.build(joint);
    let model = RoverModel::new(&d, &p);
    let z = map.height(0.3, 0.5) + d.wheel_diameter / 2.0 + d.gear_offset + 0.005;
    let mut s = State::at_rest(Vector3::new(0.3, 0.5, z), 0.1);
    let mut scratch = Scratch::default();
    for _ in 0..2000 {
        step(&model, &ground, &mut s, p.omega_desired, &mut scratch).unwrap();
    }
    s
}

const GOLDEN: [(Preset, Joint, u64); 4] = [
    (Preset::PaperD90, Joint::Free, 5_737_095_502_440_321_227),
    (Preset::PaperD90, Joint::Fixed, 17_763_545_031_195_696_420),
    (Preset::PaperD60, Joint::Free, 16_808_365_795_081_984_770),
    (Preset::PaperD60, Joint::Fixed, 15_553_725_668_607_959_178),
];

#[test]
fn reference_runs_end_in_the_recorded_state_bit_for_bit() {
    let got: Vec<_> = GOLDEN
        .iter()
        .map(|&(p, j, _)| (p, j, state_hash(&reference(p, j))))
        .collect();
    // The runs moved: a hash of a rover that never left its start would pin nothing.
    for &(p, j, _) in &GOLDEN {
        let s = reference(p, j);
        assert!(
            s.position.x > 0.31,
            "{p:?} {j:?} stayed at x = {}",
            s.position.x
        );
    }
    assert_eq!(
        got, GOLDEN,
        "the simulator's arithmetic changed (see this file's header)"
    );
}
