//! The wheel–soil law on the single-wheel rig and on the rover, against closed forms, an
//! independent quadrature of Wong–Reece and what ruts must do.

use nalgebra::Vector3;
use rover_opt::rover::{Design, Joint, Preset, RoverParams};
use rover_opt::sim::{Protocol, Rig, RoverModel, StartPose, TrialOutcome, run_trial_with_ruts};
use rover_opt::terrain::{Ground, Heightmap, Ruts, Soil};

fn soil(name: &str) -> Soil {
    Soil::preset(name).expect("a shipped preset")
}

/// Pressure–sinkage alone: no shear (c = 0, φ = 0), no rebound, θm at the bottom — the
/// assumptions of Bekker's closed form for a towed rigid wheel.
fn bekker_only(base: Soil) -> Soil {
    Soil {
        cohesion: 0.0,
        friction: 0.0,
        a0: 0.0,
        a1: 0.0,
        unload_modulus: 1e15,
        ..base
    }
}

fn rig(soil: Soil, diameter: f64, width: f64, load: f64) -> Rig {
    Rig {
        diameter,
        width,
        load,
        soil,
        disks: 5,
        sectors: 36,
    }
}

/// z₀ = [3W / ((3 − n)(k_c + b k_φ) √D)]^(2/(2n+1)) (Bekker, as in Wong's Theory of Ground
/// Vehicles): front arc only, chord approximated to first order in z/D.
fn bekker_sinkage(s: &Soil, d: f64, b: f64, w: f64) -> f64 {
    (3.0 * w / ((3.0 - s.n) * (s.k_c + b * s.k_phi) * d.sqrt())).powf(2.0 / (2.0 * s.n + 1.0))
}

#[test]
fn towed_rigid_wheel_sinks_as_bekkers_closed_form() {
    // z/D ≤ 0.07 in every case: the closed form's chord approximation is good to ~2% there.
    for (name, loads) in [
        ("dry-sand", [30.0, 100.0, 20.0]),
        ("lunar-nominal", [15.0, 40.0, 8.0]),
    ] {
        let s = bekker_only(soil(name));
        for ((d, b), w) in [(0.3, 0.1), (0.3, 0.1), (0.2, 0.05)].into_iter().zip(loads) {
            let z = rig(s, d, b, w).run(0.0).unwrap().sinkage;
            let z0 = bekker_sinkage(&s, d, b, w);
            assert!(z / d < 0.07, "{name}: outside the closed form's range");
            assert!(
                (z / z0 - 1.0).abs() < 0.03,
                "{name} D {d} b {b} W {w}: {z} vs {z0}"
            );
        }
    }
}

/// An independent steady-state Wong–Reece solution: θ₁ from the vertical balance by bisection,
/// θ₂ from the rebound of the unloading line, stresses by composite Simpson over 4000 panels.
/// Returns (sinkage, drawbar pull, torque).
fn wong_reece(s: &Soil, d: f64, b: f64, w: f64, slip: f64) -> (f64, f64, f64) {
    let r = d / 2.0;
    let k = s.k_c / b + s.k_phi;
    let integrate = |t1: f64| -> (f64, f64, f64) {
        let z0 = r * (1.0 - t1.cos());
        let rebound = k * z0.powf(s.n) / s.unload_modulus;
        let t2 = -(1.0 - rebound / r).acos();
        let tm = (s.a0 + s.a1 * slip) * t1;
        let sigma = |t: f64| {
            let t = if t >= tm {
                t
            } else {
                t1 - (t - t2) / (tm - t2) * (t1 - tm)
            };
            k * (r * (t.cos() - t1.cos())).max(0.0).powf(s.n)
        };
        let tau = |t: f64| {
            let j = r * ((t1 - t) - (1.0 - slip) * (t1.sin() - t.sin()));
            (s.cohesion + sigma(t) * s.friction.tan())
                * (1.0 - (-j.abs() / s.shear_modulus).exp())
                * j.signum()
        };
        let n = 4000;
        let h = (t1 - t2) / n as f64;
        let (mut fz, mut fx, mut tq) = (0.0, 0.0, 0.0);
        for i in 0..=n {
            let t = t2 + i as f64 * h;
            let wgt = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            } * h
                / 3.0;
            let (sg, ta) = (sigma(t), tau(t));
            fz += wgt * r * b * (sg * t.cos() + ta * t.sin());
            fx += wgt * r * b * (ta * t.cos() - sg * t.sin());
            tq += wgt * r * r * b * ta;
        }
        (fz, fx, tq)
    };
    let (mut lo, mut hi) = (1e-4, 1.2);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if integrate(mid).0 > w {
            hi = mid
        } else {
            lo = mid
        }
    }
    let t1 = 0.5 * (lo + hi);
    let (_, fx, tq) = integrate(t1);
    (r * (1.0 - t1.cos()), fx, tq)
}

#[test]
fn rig_agrees_with_an_independent_wong_reece_quadrature() {
    for (name, d, b, w) in [
        ("dry-sand", 0.3, 0.1, 100.0),
        ("lunar-nominal", 0.25, 0.08, 60.0),
        ("gravel", 0.09, 0.055, 12.0),
        ("gravel", 0.06, 0.025, 8.0),
    ] {
        let s = soil(name);
        for slip in [0.0, 0.1, 0.3, 0.6, 0.9] {
            let p = rig(s, d, b, w).run(slip).unwrap();
            let (z, dp, t) = wong_reece(&s, d, b, w, slip);
            // The rig finds θ₁ and θ₂ on a gridded surface and integrates with a 6-point rule
            // per region: a few percent, and drawbar pull (a difference of two larger terms)
            // to 4% of the load. (Measured: within 0.07%, and 0.01% of the load, for all three
            // soils; gravel with the paper's two wheels.)
            assert!(
                (p.sinkage / z - 1.0).abs() < 0.03,
                "{name} s {slip}: sinkage {} vs {z}",
                p.sinkage
            );
            assert!(
                (p.torque / t - 1.0).abs() < 0.04,
                "{name} s {slip}: torque {} vs {t}",
                p.torque
            );
            assert!(
                (p.drawbar_pull - dp).abs() < 0.04 * w,
                "{name} s {slip}: pull {} vs {dp}",
                p.drawbar_pull
            );
        }
    }
}

#[test]
fn drawbar_pull_rises_with_slip_and_saturates_and_sinkage_rises() {
    for name in ["dry-sand", "lunar-nominal"] {
        let r = rig(soil(name), 0.3, 0.1, 100.0);
        let pts: Vec<_> = [0.0, 0.15, 0.3, 0.45, 0.6, 0.75, 0.9]
            .iter()
            .map(|&s| r.run(s).unwrap())
            .collect();
        for w in pts.windows(2) {
            assert!(w[1].drawbar_pull > w[0].drawbar_pull, "{name}: {w:?}");
        }
        // Sinkage rises with slip as θm moves forward — past the first step, where on the
        // cohesive lunar soil the shear's lift (τ sin θ, from zero at s = 0) gains more than
        // the shift costs (0.4% less sinkage at s = 0.15 than at 0).
        for w in pts[1..].windows(2) {
            assert!(w[1].sinkage > w[0].sinkage, "{name}: {w:?}");
        }
        assert!(pts[6].sinkage > pts[0].sinkage, "{name}");
        let early = pts[2].drawbar_pull - pts[0].drawbar_pull;
        let late = pts[6].drawbar_pull - pts[4].drawbar_pull;
        assert!(
            late < 0.5 * early,
            "{name}: no saturation ({early} then {late})"
        );
    }
}

#[test]
fn wider_and_larger_wheels_sink_less_with_bekkers_exponents() {
    // n = 1, k_c = 0: z ∝ (W / (b k_φ √D))^(2/3), so z ∝ b^(−2/3) (−37% for twice the width)
    // and z ∝ D^(−1/3); compaction resistance b k_φ z²/2 ∝ b^(−1/3).
    let s = bekker_only(Soil {
        n: 1.0,
        k_c: 0.0,
        k_phi: 1e6,
        ..soil("dry-sand")
    });
    let z = |d, b| rig(s, d, b, 40.0).run(0.0).unwrap();
    let (base, wide, big) = (z(0.3, 0.08), z(0.3, 0.16), z(0.6, 0.08));
    let width_exponent = (wide.sinkage / base.sinkage).log2();
    let diameter_exponent = (big.sinkage / base.sinkage).log2();
    // Tolerance: the closed form's own error (≤ 2% in z, < 0.03 in a log2 ratio).
    assert!(
        (width_exponent + 2.0 / 3.0).abs() < 0.03,
        "{width_exponent}"
    );
    assert!(
        (diameter_exponent + 1.0 / 3.0).abs() < 0.03,
        "{diameter_exponent}"
    );
    let resistance_exponent = (wide.drawbar_pull / base.drawbar_pull).log2();
    assert!(wide.drawbar_pull < 0.0 && base.drawbar_pull < 0.0);
    assert!(
        (resistance_exponent + 1.0 / 3.0).abs() < 0.05,
        "{resistance_exponent}"
    );
}

#[test]
fn a_second_pass_sinks_less_than_the_first() {
    let r = rig(soil("dry-sand"), 0.3, 0.1, 100.0);
    let passes = r.run_passes(0.2, 2).unwrap();
    let (first, second) = (passes[0].sinkage, passes[1].sinkage - passes[0].sinkage);
    assert!(first > 0.005, "{first}");
    // The rut was pressed to the first pass's depth: the second reloads along the unloading
    // line and adds only what its extra shear-free support needs.
    assert!(
        second < 0.3 * first && second > -1e-4,
        "first {first}, then {second} more"
    );
}

/// Flat ground, 1.2 m × 1 m at 2.5 mm.
fn flat() -> Heightmap {
    let (nx, ny) = (481, 401);
    Heightmap::new(nx, ny, (0.0025, 0.0025), (0.0, 0.0), vec![0.0; nx * ny]).unwrap()
}

/// Where the straight runs on [`flat`] start: 0.25 m in, on its centre line, heading +x.
const STRAIGHT: StartPose = StartPose {
    x: 0.25,
    y: 0.5,
    yaw: 0.0,
};

/// The rover `(d, p)` driving straight across `ground` (soil) from [`STRAIGHT`] under the
/// default protocol: its outcome and the ruts it left.
fn drive_straight(ground: &Ground, d: &Design, p: &RoverParams) -> (TrialOutcome, Ruts) {
    let model = RoverModel::new(d, p);
    let (out, ruts) = run_trial_with_ruts(
        &model,
        ground,
        STRAIGHT,
        &Protocol::default(),
        p.omega_desired,
        None,
    )
    .unwrap();
    (out, ruts.expect("soil leaves ruts"))
}

#[test]
fn a_rover_driving_straight_leaves_ruts_of_its_wheels_width() {
    let map = flat();
    let ground = Ground::new(&map).with_soil(Some(soil("gravel")));
    let (d, p) = Preset::PaperD90.build(Joint::Free);
    let (out, ruts) = drive_straight(&ground, &d, &p);
    assert!(out.distance > 0.3, "{out:?}");
    // Across the track at x = 0.45 m: each pressed band is one wheel, as wide as it.
    let i = (0.45 / 0.0025) as usize;
    let pressed: Vec<bool> = (0..ruts.map().ny())
        .map(|j| ruts.map().at(i, j) > 1e-4)
        .collect();
    let bands: Vec<usize> = pressed
        .split(|p| !p)
        .filter(|b| !b.is_empty())
        .map(|b| b.len())
        .collect();
    assert_eq!(
        bands.len(),
        2,
        "two ruts (front wheels in the rear wheels' tracks): {bands:?}"
    );
    for n in bands {
        let width = n as f64 * 0.0025;
        assert!(
            (width - d.wheel_width).abs() <= 2.0 * 0.0025,
            "rut {width} m for a {} m wheel",
            d.wheel_width
        );
    }
    let _ = Vector3::<f64>::zeros();
}

/// The rigid limit's soil (`Soil::rigid_limit`: k_φ 1e12, tan φ 1.2, K 1 µm; at σ 8 mm, 11 of
/// 16 crossings with K 0.3 mm before the tread was in series, 16 with 10 µm).
fn stiff() -> Soil {
    Soil::rigid_limit().validated().unwrap()
}

/// The D90 rover with `joint` and `disks` disks a wheel (`None`: the preset's, at the default
/// pitch) on Table 1's brick (fBm, H 0.36, σ 8 mm), seed by seed: its trial on rigid ground
/// and on the stiff soil of the same terrain.
fn rigid_and_stiff(
    joint: Joint,
    disks: Option<usize>,
    seeds: u64,
) -> Vec<(TrialOutcome, TrialOutcome)> {
    rigid_and_stiff_at(0.008, joint, disks, seeds)
}

/// [`rigid_and_stiff`] on brick-like fBm of σ `sigma` m.
fn rigid_and_stiff_at(
    sigma: f64,
    joint: Joint,
    disks: Option<usize>,
    seeds: u64,
) -> Vec<(TrialOutcome, TrialOutcome)> {
    use rover_opt::terrain::{Band, FbmParams, GridSpec, generate};
    let (d, mut p) = Preset::PaperD90.build(joint);
    if let Some(n) = disks {
        p.disks = n;
        p.disk_pitch = None;
    }
    let model = RoverModel::new(&d, &p);
    let protocol = Protocol::default();
    let params = FbmParams::new(0.36, sigma, Band::ALL).unwrap();
    let grid = GridSpec::new(256, 256, 1.0, 1.0).unwrap();
    let stiff = stiff();
    (0..seeds)
        .map(|seed| {
            let map = generate(&params, &grid, seed);
            let rigid_ground = Ground::new(&map);
            let soil_ground = Ground::new(&map).with_soil(Some(stiff));
            let start = protocol.start_pose(&rigid_ground, seed, 0);
            let run = |g: &Ground| {
                run_trial_with_ruts(&model, g, start, &protocol, p.omega_desired, None)
                    .unwrap()
                    .0
            };
            (run(&rigid_ground), run(&soil_ground))
        })
        .collect()
}

/// The rigid limit on rough ground: on Table 1's brick (fBm, H 0.36, σ 8 mm), the fixed-joint
/// rover on soil stiff and strong in shear crosses where it does on rigid ground, because the
/// tyre's tread is in series with the soil's shear and the soil then leaves the tread's law,
/// the rigid model's. It is not faster there, and at most 15% slower: where the tyre's
/// elements bear on the soil alone they push on the tread's normal, a frictionless contact,
/// and on a face that lends the wheel none of the lift the rigid model's radial law gives it
/// (docs/soil.md, *The rigid limit*). Measured over seeds 0–63: 64 and 64 crossings, the time
/// on soil 1.07–1.13 of rigid's, median 1.10 (seeds 0–7 1.08–1.12). Until 2026-12-24, third
/// evening, the elements on the surface pushed along their rays, and the times agreed within
/// 4% (0.95–1.07 over 64 seeds); that model created energy under a deflected tyre on yielding
/// soil (`on_flat_soil_the_motors_pay_for_the_ruts_they_press`).
#[test]
fn on_very_stiff_soil_the_rover_does_what_it_does_on_rigid_ground() {
    for (seed, (rigid, soil)) in rigid_and_stiff(Joint::Fixed, None, 8).iter().enumerate() {
        assert_eq!(
            rigid.outcome, soil.outcome,
            "seed {seed}: {rigid:?} vs {soil:?}"
        );
        let pace = soil.time / rigid.time;
        assert!(
            (0.99..1.15).contains(&pace),
            "seed {seed}: {} s on soil, {} s rigid",
            soil.time,
            rigid.time
        );
    }
}

/// The same limit in how the tyre meets rough ground: on very stiff soil the share of
/// wheel-time off the ground (a measure of how the tyre's compliance and damping meet the
/// asperities, averaged over the run) agrees with the rigid model's, with one disk a wheel
/// and with five. Each disk's tread ring deflects apart on its own elements, as the rigid
/// model's disks comply apart. (One ring across the width, as before, bore an
/// asperity under one disk with the whole tyre's stiffness: with five disks the wheels were
/// off the ground 0.36–0.37 of the time on soil against 0.12–0.23 rigid, seeds 0–3, and this
/// test failed; docs/soil.md.) Over seeds 0–3 at σ 8 mm the shares differ by at most 0.05
/// with five disks (0.12–0.23 rigid) and 0.04 with one (0.32–0.39 rigid); 0.08 is under the
/// one ring's smallest gap, 0.13.
#[test]
fn the_wheels_leave_stiff_soil_as_often_as_rigid_ground_with_one_disk_or_five() {
    for disks in [1, 5] {
        for (seed, (rigid, soil)) in rigid_and_stiff(Joint::Fixed, Some(disks), 4)
            .iter()
            .enumerate()
        {
            assert!(
                (soil.wheel_lift - rigid.wheel_lift).abs() < 0.08,
                "{disks} disks, seed {seed}: off the ground {:.3} of the time on soil, {:.3} rigid",
                soil.wheel_lift,
                rigid.wheel_lift
            );
        }
    }
}

/// On nearly level ground (brick-like fBm of σ 0.5 mm) the wheels of the fixed-joint rover
/// never leave the stiff soil, as they never leave rigid ground. The tyre's spring and damper
/// meet the sections' normal force; the shear is the tread's, in series. (With the shear at
/// the step's starting slip in that force, as before, its direction swung with the sign of
/// a shear whose K is 1 µm, the damper along it fed the load, and each wheel's load leapt
/// between nothing and four times its share from step to step: the wheels were off the
/// ground 0.09–0.17 of the time over seeds 0–15.)
#[test]
fn on_nearly_level_stiff_soil_the_wheels_stay_on_the_ground() {
    for (seed, (rigid, soil)) in rigid_and_stiff_at(0.0005, Joint::Fixed, None, 2)
        .iter()
        .enumerate()
    {
        assert!(
            rigid.wheel_lift < 0.01 && soil.wheel_lift < 0.01,
            "seed {seed}: off the ground {:.3} of the time on soil, {:.3} rigid",
            soil.wheel_lift,
            rigid.wheel_lift
        );
    }
}

/// Energy on flat soil: the motors' work a metre (their positive work, as `energy` counts it,
/// which is at least their net work) is at least the work of pressing the ruts a metre of
/// travel leaves, per unit area ∫₀^z k z'^n dz' less the elastic energy the unloading
/// line gives back, p²/(2 k_u), p = k z^n (the soil's shear and the tyre's dampers only add to
/// it). Measured on the steady strip the four wheels have rolled over, for tyres from soft to
/// stiff, 80 × 10 mm wheels on `gravel`, and the wide 40 × 70 mm wheel the design studies
/// weigh against them.
///
/// Soft tyres are the test: their flattened patch bears on the soil through the tyre's
/// elements as plates (`DiskTyre`), and under the turn that came before them a 1500 N/m tyre
/// paid 2.22 J/m against 2.90 pressed, 8000 N/m 1.09 against 3.19 (docs/soil.md, *Energy on
/// flat soil*). Now each pays 1.02–1.14 times the ruts' work.
#[test]
fn on_flat_soil_the_motors_pay_for_the_ruts_they_press() {
    let map = flat();
    let gravel = soil("gravel");
    let ground = Ground::new(&map).with_soil(Some(gravel));
    let mut balance = Vec::new();
    for (diameter, width, k_v) in [
        (0.08, 0.01, 1500.0),
        (0.08, 0.01, 8000.0),
        (0.08, 0.01, 1e6),
        (0.04, 0.07, 1500.0),
    ] {
        let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
        for (key, value) in [
            ("wheel_diameter", diameter),
            ("wheel_width", width),
            ("radial_stiffness", k_v),
        ] {
            rover_opt::rover::set(&mut d, &mut p, key, value).unwrap();
        }
        let (out, ruts) = drive_straight(&ground, &d, &p);
        let m = ruts.map();
        let (xa, xb) = (STRAIGHT.x + 0.15, STRAIGHT.x + out.distance - 0.15);
        assert!(xb - xa > 0.2, "{out:?}");
        let k = gravel.k_c / d.wheel_width + gravel.k_phi;
        let mut work = 0.0;
        for j in 0..m.ny() {
            for i in 0..m.nx() {
                let x = m.origin().0 + i as f64 * m.dx();
                let z = m.at(i, j);
                if x < xa || x > xb || z <= 0.0 {
                    continue;
                }
                let pressure = k * z.powf(gravel.n);
                work += (k * z.powf(gravel.n + 1.0) / (gravel.n + 1.0)
                    - pressure * pressure / (2.0 * gravel.unload_modulus))
                    * m.dx()
                    * m.dy();
            }
        }
        let (paid, pressed) = (out.energy / out.distance, work / (xb - xa));
        let tyre = format!("{diameter} × {width} m, K_v {k_v} N/m");
        eprintln!("{tyre}: motors {paid:.3} J/m, ruts {pressed:.3} J/m");
        balance.push((tyre, paid, pressed));
    }
    for (tyre, paid, pressed) in balance {
        assert!(
            paid >= pressed,
            "{tyre}: motors {paid} J/m, ruts {pressed} J/m"
        );
    }
}
