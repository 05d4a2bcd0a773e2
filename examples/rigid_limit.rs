//! The rigid limit on rough ground (docs/soil.md): the D90 rover on brick-like fBm, rigid and on
//! a very stiff soil, seed by seed, with the crossing times' ratio, the motors' energy per metre
//! and the pressed depths.
//!
//! ```text
//! cargo run --release --example rigid_limit -- SIGMA_M JOINT [SEEDS] [K_PHI] [K_M] [SECTORS] [DISKS] [TAN_PHI] [A0] [A1]
//! cargo run --release --example rigid_limit -- 0.008 fixed        # Table 1's brick, 16 seeds
//! cargo run --release --example rigid_limit -- 0.008 fixed 16 1e12 3e-4
//! cargo run --release --example rigid_limit -- 0.012 fixed 16 1e12 1e-6 36 1   # one disk
//! ```
//!
//! The soil is `Soil::rigid_limit` with k_φ = K_PHI N/m³ (default 1e12), elastic (unloading
//! line = loading line), c = 0, Janosi K = K_M m (default 1 µm) and tan φ = TAN_PHI (default
//! 1.2, the D 90 mm tread's larger μ) and Wong–Reece's a0, a1 (default 0.4, 0.15). SECTORS and
//! DISKS set the wheels' rays and disks on both grounds (default 36 rays and the default
//! pitch's disks, 15 on Table 2's 55 mm wheel). The environment's `TYRE_STIFFNESS_SCALE` and
//! `TYRE_DAMPING_SCALE` scale the tyre's radial spring and damper on both grounds. Each stop's
//! cause is printed as the trial protocol names it.

use rover_opt::rover::{Joint, Preset};
use rover_opt::sim::{Outcome, Protocol, RoverModel, run_trial_with_ruts};
use rover_opt::terrain::{Band, FbmParams, GridSpec, Ground, Soil, generate};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).map_or(default, String::as_str).to_owned();
    let number = |i: usize, default: &str| -> f64 {
        let text = arg(i, default);
        text.parse()
            .unwrap_or_else(|_| panic!("argument {}: {text:?} is not a number", i + 1))
    };
    if args.len() < 2 {
        eprintln!(
            "usage: rigid_limit SIGMA_M free|fixed [SEEDS] [K_PHI] [K_M] [SECTORS] [DISKS] [TAN_PHI] [A0] [A1]"
        );
        std::process::exit(2);
    }
    let sigma = number(0, "");
    let joint = match arg(1, "").as_str() {
        "free" => Joint::Free,
        "fixed" => Joint::Fixed,
        other => panic!("joint {other:?}: free or fixed"),
    };
    let seeds = number(2, "16") as u64;
    let (k_phi, k) = (number(3, "1e12"), number(4, "1e-6"));
    let soil = Soil {
        k_phi,
        unload_modulus: k_phi,
        shear_modulus: k,
        shear_modulus_lateral: k,
        friction: number(7, "1.2").atan(),
        a0: number(8, "0.4"),
        a1: number(9, "0.15"),
        ..Soil::rigid_limit()
    }
    .validated()
    .expect("a valid soil");
    let (mut d, mut p) = Preset::PaperD90.build(joint);
    // The wheels' discretisation, on both grounds.
    let count = |i: usize, default: usize| -> usize {
        args.get(i).map_or(default, |text| {
            text.parse()
                .unwrap_or_else(|_| panic!("argument {}: {text:?} is not a count", i + 1))
        })
    };
    p.sectors = count(5, p.sectors);
    if args.get(6).is_some() {
        // Exactly the disks asked for, not the default pitch's.
        p.disks = count(6, p.disks);
        p.disk_pitch = None;
    }
    // The tyre's radial spring and damper scaled on both grounds (the residual of the limit
    // is the tyre's damper: docs/soil.md).
    let scale = |name: &str| -> f64 {
        std::env::var(name).map_or(1.0, |text| {
            text.parse()
                .unwrap_or_else(|_| panic!("{name}: {text:?} is not a number"))
        })
    };
    d.radial_stiffness *= scale("TYRE_STIFFNESS_SCALE");
    p.radial_damping *= scale("TYRE_DAMPING_SCALE");
    let model = RoverModel::new(&d, &p);
    let protocol = Protocol::default();
    let params = FbmParams::new(0.36, sigma, Band::ALL).expect("a valid fBm");
    let grid = GridSpec::new(256, 256, 1.0, 1.0).expect("a valid grid");
    let (mut crossed, mut ratios, mut pressed) = ((0, 0), Vec::new(), Vec::new());
    let mut lifts = (Vec::new(), Vec::new());
    let mut energies = (Vec::new(), Vec::new());
    for seed in 0..seeds {
        let map = generate(&params, &grid, seed);
        let rigid_ground = Ground::new(&map);
        let soil_ground = Ground::new(&map).with_soil(Some(soil));
        let start = protocol.start_pose(&rigid_ground, seed, 0);
        let run = |g: &Ground| {
            run_trial_with_ruts(&model, g, start, &protocol, p.omega_desired, None)
                .expect("a finite run")
        };
        let ((rigid, _), (on_soil, ruts)) = (run(&rigid_ground), run(&soil_ground));
        // Each ground's outcome, crossing time and the share of wheel-time off the ground.
        let line = |o: &rover_opt::sim::TrialOutcome| {
            let cause = o
                .cause
                .map_or(String::new(), |c| format!(" ({})", c.name()));
            format!(
                "{}{cause} in {:.2} s, lift {:.2}",
                o.outcome.name(),
                o.time,
                o.wheel_lift
            )
        };
        println!(
            "seed {seed}: rigid {} | soil {}",
            line(&rigid),
            line(&on_soil)
        );
        lifts.0.push(rigid.wheel_lift);
        lifts.1.push(on_soil.wheel_lift);
        crossed.0 += u32::from(rigid.outcome == Outcome::Success);
        crossed.1 += u32::from(on_soil.outcome == Outcome::Success);
        if rigid.outcome == Outcome::Success && on_soil.outcome == Outcome::Success {
            ratios.push(on_soil.time / rigid.time);
            energies.0.push(rigid.energy / rigid.distance);
            energies.1.push(on_soil.energy / on_soil.distance);
        }
        let ruts = ruts.expect("ruts on soil");
        pressed.extend(ruts.map().samples().iter().copied().filter(|&z| z > 0.0));
    }
    println!(
        "crossed: rigid {}/{seeds}, soil {}/{seeds}",
        crossed.0, crossed.1
    );
    let quantile = |v: &mut Vec<f64>, f: f64| {
        v.sort_by(f64::total_cmp);
        v.get(((v.len().max(1) - 1) as f64 * f) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    println!(
        "time on soil / rigid where both cross: {:.2}–{:.2}, median {:.2}",
        quantile(&mut ratios, 0.0),
        quantile(&mut ratios, 1.0),
        quantile(&mut ratios, 0.5)
    );
    println!(
        "motors' energy per metre where both cross, median: rigid {:.2} J/m, soil {:.2} J/m",
        quantile(&mut energies.0, 0.5),
        quantile(&mut energies.1, 0.5)
    );
    println!(
        "share of wheel-time off the ground: rigid {:.2}–{:.2}, soil {:.2}–{:.2}",
        quantile(&mut lifts.0, 0.0),
        quantile(&mut lifts.0, 1.0),
        quantile(&mut lifts.1, 0.0),
        quantile(&mut lifts.1, 1.0)
    );
    println!(
        "pressed depths: median {:.2} mm, 90th percentile {:.2} mm, 99th {:.2} mm",
        1e3 * quantile(&mut pressed, 0.5),
        1e3 * quantile(&mut pressed, 0.9),
        1e3 * quantile(&mut pressed, 0.99)
    );
}
