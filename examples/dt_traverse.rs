//! Paired traverses at the presets' 0.5 ms step and at the design studies' 1.5 ms: the same
//! 5 m × 1 m patches of `mars_gravel`'s ground (H 0.33, σ 5.3 mm, `gravel`), the traverse
//! studies' 3 m course and 90 s limit, one trial on each terrain at each step. Prints each
//! trial's outcome and distance at both steps, then how many were immobilised at each and at
//! one step only (docs/soil.md, "Speed").
//!
//! `cargo run --release --example dt_traverse -- d60|d90 free|fixed TRIALS [FIRST]`

use rayon::prelude::*;
use rover_opt::rover::{Joint, Preset, set};
use rover_opt::sim::{Outcome, Protocol, RoverModel, run_trial};
use rover_opt::terrain::{Band, FbmParams, GridSpec, Ground, Soil, generate};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: dt_traverse d60|d90 free|fixed TRIALS [FIRST]";
    let preset = match args.get(1).map(String::as_str) {
        Some("d60") => Preset::PaperD60,
        Some("d90") => Preset::PaperD90,
        _ => panic!("{usage}"),
    };
    let joint = match args.get(2).map(String::as_str) {
        Some("free") => Joint::Free,
        Some("fixed") => Joint::Fixed,
        _ => panic!("{usage}"),
    };
    let trials: u64 = args.get(3).and_then(|a| a.parse().ok()).expect(usage);
    let first: u64 = args.get(4).map_or(0, |a| a.parse().expect(usage));
    let soil = Soil::preset("gravel").expect("a shipped preset");
    let params = FbmParams::new(0.33, 0.0053, Band::ALL).expect("valid fBm");
    let grid = GridSpec::new(1280, 256, 5.0, 1.0).expect("valid grid");
    let protocol = Protocol {
        time_limit: 90.0,
        ..Protocol::default()
    };
    let run = |dt: f64, k: u64| {
        let (mut d, mut p) = preset.build(joint);
        set(&mut d, &mut p, "dt", dt).expect("a valid step");
        let model = RoverModel::new(&d, &p);
        let map = generate(&params, &grid, 7000 + k);
        let ground = Ground::new(&map).with_soil(Some(soil));
        let start = protocol.start_pose(&ground, 77, k);
        let r = run_trial(&model, &ground, start, &protocol, p.omega_desired, None)
            .expect("a finite run");
        (r.outcome, r.distance)
    };
    let rows: Vec<_> = (first..first + trials)
        .into_par_iter()
        .map(|k| (k, run(0.0005, k), run(0.0015, k)))
        .collect();
    let stopped = |o: Outcome| matches!(o, Outcome::Stuck | Outcome::Timeout | Outcome::Tipped);
    let (mut fine, mut coarse, mut fine_only, mut coarse_only) = (0, 0, 0, 0);
    for (k, (oa, da), (ob, db)) in &rows {
        let (a, b) = (stopped(*oa), stopped(*ob));
        fine += u32::from(a);
        coarse += u32::from(b);
        fine_only += u32::from(a && !b);
        coarse_only += u32::from(b && !a);
        println!("{k} {oa:?} {da:.3} | {ob:?} {db:.3}");
    }
    println!(
        "immobilised: 0.5 ms {fine}, 1.5 ms {coarse}; at 0.5 ms only {fine_only}, at 1.5 ms only {coarse_only}"
    );
}
