//! A fingerprint of the simulator's arithmetic, for journals: a result journalled under another
//! fingerprint came from different physics and is not resumed.

use super::{Protocol, RoverModel, StartPose, run_trial};
use crate::fnv::Fnv;
use crate::rover::{Joint, Preset};
use crate::terrain::{Band, FbmParams, GridSpec, Ground, Soil, generate};

/// The bits of two short reference trials (paper-d90 on a small rough patch, `protocol` with
/// a 0.5 s drive), one on rigid ground and one on the `gravel` soil: a run on rough ground is
/// chaotic, so any change to the simulator's arithmetic, rigid or soil, shows in them, while
/// changes that keep every result (culling) do not.
pub fn physics_fingerprint(protocol: &Protocol) -> u64 {
    let grid = GridSpec::new(64, 64, 0.5, 0.5).expect("valid grid");
    let fbm = FbmParams::new(0.36, 0.008, Band::ALL).expect("valid fBm");
    let map = generate(&fbm, &grid, 1);
    let (d, p) = Preset::PaperD90.build(Joint::Free);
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
    for soil in [None, Soil::preset("gravel")] {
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
