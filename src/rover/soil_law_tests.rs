//! The soil law's broad phase against a brute-force reference.

use super::*;
use crate::terrain::{Band, FbmParams, GridSpec, generate};

/// Every section with no culling: every sector of every disk tested against the soil.
fn unculled(
    model: &WheelContactModel,
    bearing: &Bearing,
    pose: &WheelPose,
    slip: f64,
    probes: &[Vec<f64>],
) -> Vec<SoilSection> {
    let a = pose.axle;
    let forward = a.cross(&Vector3::z()).normalize();
    let up = forward.cross(&a);
    let slice = model.width / model.disks as f64;
    let mut out = Vec::new();
    for (disk, probes) in probes.iter().enumerate().take(model.disks) {
        let centre = pose.centre + a * ((disk as f64 + 0.5) * slice - model.width / 2.0);
        let rim = Rim {
            c: centre,
            f: forward,
            u: up,
            r: model.radius,
        };
        let sectors: Vec<(usize, f64)> = (model.rays.iter().enumerate())
            .filter_map(|(j, &(cos, sin))| {
                let e = -up * cos + forward * sin;
                let g = bearing.below_at(&(centre + e * model.radius));
                (e.z <= MAX_RAY_RISE && g > 0.0).then_some((j, g))
            })
            .collect();
        model.disk_sections(bearing, &rim, disk, slip, (&sectors, probes), &mut out);
    }
    out
}

#[test]
fn culling_never_changes_the_soil_sections_as_the_ruts_deepen() {
    // A wheel rolling, weaving and bobbing over rough soil, pressing ruts as it goes (and
    // passing over its own ruts on the way back): the culled sections equal the unculled
    // ones bit for bit at every step, because the soil only goes down.
    let fbm = FbmParams::new(0.36, 0.008, Band::ALL).unwrap();
    let map = generate(&fbm, &GridSpec::new(128, 128, 0.5, 0.5).unwrap(), 3);
    let soil = Soil::preset("dry-sand").unwrap();
    let ground = Ground::new(&map).with_soil(Some(soil));
    let mut ruts = Ruts::new(&ground);
    let model = WheelContactModel::new(0.09, 0.055, 5, 36, 3000.0, 200.0, 10.0);
    let mut cache = ContactCache::default();
    let (mut out, mut touching, mut pressed) = (Vec::new(), 0, 0.0f64);
    for k in 0..4000 {
        let t = k as f64 * 5e-4;
        let x = -0.15 + 0.15 * (1.0 - (0.8 * t).cos());
        let y = 0.02 * (2.0 * t).sin();
        let z = map.height(x, y) + 0.045 - 0.004 + 0.006 * (7.0 * t).sin();
        let (yaw, roll) = (0.4 * (0.5 * t).sin(), 0.2 * (1.3 * t).sin());
        let axle = Vector3::new(-yaw.sin(), yaw.cos() * roll.cos(), roll.sin()).normalize();
        let pose = WheelPose {
            centre: Vector3::new(x, y, z),
            axle,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        let slip = 0.3;
        // The arcs the last sample found are looked for again, culled or not.
        let probes: Vec<Vec<f64>> = (0..model.disks).map(|d| cache.probes(d).to_vec()).collect();
        model.soil_sections(&ground, &soil, &ruts, &pose, slip, &mut cache, &mut out);
        let bearing = Bearing::new(&ground, &soil, &ruts, model.width, model.radius);
        assert_eq!(
            out,
            unculled(&model, &bearing, &pose, slip, &probes),
            "step {k}"
        );
        touching += usize::from(!out.is_empty());
        for s in &out {
            let c = pose.centre + axle * ((s.disk as f64 + 0.5) * 0.011 - 0.0275);
            let disk = crate::terrain::Disk {
                centre: [c.x, c.y, c.z],
                radius: 0.045,
                width: 0.011,
                axle: [axle.x, axle.y, axle.z],
            };
            ruts.press(&map, &disk, (0.045 * s.exit.sin(), 0.045 * s.entry.sin()));
        }
        pressed = pressed.max(ruts.map().samples().iter().fold(0.0, |a: f64, &b| a.max(b)));
    }
    assert!(touching > 3000, "{touching}");
    assert!(pressed > 0.004, "the ruts deepened: {pressed}");
}

#[test]
fn the_rim_sine_and_cosine_agree_with_libm_over_the_contact_angles() {
    for i in -2000..=2000 {
        let x = f64::from(i) * 1.7 / 2000.0;
        let (s, c) = rim_sin_cos(x);
        let (s0, c0) = x.sin_cos();
        assert!(
            (s - s0).abs() < 5e-14 && (c - c0).abs() < 5e-14,
            "{x}: {s} {s0} {c} {c0}"
        );
    }
}
