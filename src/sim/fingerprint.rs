//! A fingerprint of the simulator's arithmetic, for journals: a result journalled under another
//! fingerprint came from different physics and is not resumed.

use super::{Protocol, RoverModel, StartPose, run_trial};
use crate::fnv::Fnv;
use crate::rover::{Joint, Preset};
use crate::terrain::{Band, FbmParams, GridSpec, Ground, Soil, generate};

/// The soil of the reference trial on soil: a firm gravel (the `gravel` preset as it was
/// argued, K = 5 mm) written out here, so that recalibrating a preset, which journal keys
/// already tell apart (they hold the soil's values), does not orphan every journal.
const REFERENCE_SOIL: Soil = Soil {
    n: 1.0,
    k_c: 0.0,
    k_phi: 3.0e7,
    cohesion: 0.0,
    friction: 40.0 * std::f64::consts::PI / 180.0,
    shear_modulus: 0.005,
    shear_modulus_lateral: 0.005,
    density: 1700.0,
    a0: 0.4,
    a1: 0.15,
    unload_modulus: 2e8,
};

/// Raised with each change to the simulator's arithmetic that the reference trials below may
/// not show (one that acts only on rarer ground than theirs): 1, the tyre in series' sample
/// kept near the ring's rest on jagged ground; 2, one surface for the ruts (the bearing test's
/// and the tyre's, the soil law's); 3, each section's share of the wheel's C_t and C_α; 4, the
/// soil's shear displacement from the slip velocity braking as driving, and the sidewall's
/// bulldozing over the whole arc; 5, the tyre's elements bearing on the soil alone as Bekker
/// plates on the deformed tread's normal, the ring resting on its own elements' load, the
/// arcs' shear from the contact patch's front (no turn).
const REVISION: u64 = 5;

/// The revision above and the bits of two short reference trials (paper-d90 on a small rough
/// patch, `protocol` with a 0.5 s drive), one on rigid ground and one on the firm gravel
/// written out above: a run on rough ground is chaotic, so most changes to the simulator's
/// arithmetic, rigid or soil, show in them, while changes that keep every result (culling) do
/// not.
pub fn physics_fingerprint(protocol: &Protocol) -> u64 {
    let grid = GridSpec::new(64, 64, 0.5, 0.5).expect("valid grid");
    let fbm = FbmParams::new(0.36, 0.008, Band::ALL).expect("valid fBm");
    let map = generate(&fbm, &grid, 1);
    let (d, mut p) = Preset::PaperD90.build(Joint::Free);
    // Its own disks, five, as the soil above is its own: a change of the default parameters,
    // which journal keys already hold, is not a change of arithmetic.
    p.disk_pitch = None;
    let protocol = Protocol {
        time_limit: 0.5,
        ..*protocol
    };
    let start = StartPose {
        x: 0.1,
        y: 0.25,
        yaw: 0.05,
    };
    let model = RoverModel::new(&d, &p);
    let mut h = Fnv::default();
    h.write(&REVISION.to_le_bytes());
    for soil in [None, Some(REFERENCE_SOIL)] {
        let outcome = run_trial(
            &model,
            &Ground::new(&map).with_soil(soil),
            start,
            &protocol,
            p.omega_desired,
            None,
        );
        match outcome {
            Ok(o) => {
                h.write(o.outcome.name().as_bytes());
                for v in [o.distance, o.time, o.energy, o.peak_pitch, o.peak_roll] {
                    h.write(&v.to_bits().to_le_bytes());
                }
            }
            Err(e) => h.write(e.to_string().as_bytes()),
        }
    }
    h.0
}
