//! The single-wheel test rig of terramechanics papers: one rigid wheel under a fixed vertical
//! load, driven at a fixed slip along flat soil, to steady state.
//!
//! The carriage is quasi-static: at each 1 mm of travel the wheel's height is solved (by
//! bisection) so the soil carries the load, then the wheel presses the soil it stands on into
//! the ruts, so the soil ahead is virgin and the soil behind rebounds as it would under a
//! rolling wheel. The figures are averaged over the last quarter of a run of four diameters,
//! well past the initial sinkage transient (the front stress reaches virgin soil after θ₁·r).

use nalgebra::Vector3;

use crate::rover::{ContactCache, SoilSection, WheelContactModel, WheelPose};
use crate::terrain::{Disk, Ground, Heightmap, Ruts, Soil};

/// A rig: wheel size, load and the soil.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rig {
    /// Wheel diameter, m.
    pub diameter: f64,
    /// Wheel width, m.
    pub width: f64,
    /// Vertical load, N.
    pub load: f64,
    /// The soil.
    pub soil: Soil,
    /// Disks across the wheel and sectors round it (the rover's discretisation).
    pub disks: usize,
    /// See `disks`.
    pub sectors: usize,
}

/// The rig at one slip, in steady state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigPoint {
    /// Slip ratio s = 1 − v/(rω).
    pub slip: f64,
    /// The wheel bottom's depth below the original surface, m.
    pub sinkage: f64,
    /// Horizontal force on the wheel (drawbar pull), N.
    pub drawbar_pull: f64,
    /// Driving torque, N·m.
    pub torque: f64,
    /// Vertical force the soil carries, N (the load, to the bisection's tolerance).
    pub normal_load: f64,
    /// Entry and exit angles, rad.
    pub entry: f64,
    /// See `entry`.
    pub exit: f64,
}

/// Why the rig could not reach equilibrium.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// The wheel sank to its axle without carrying the load.
    #[error("the soil cannot carry {load} N on this wheel: it sinks past its axle")]
    Sinks {
        /// The load, N.
        load: f64,
    },
}

/// Summed section forces.
#[derive(Debug, Clone, Copy, Default)]
struct Totals {
    vertical: f64,
    horizontal: f64,
    torque: f64,
    sinkage: f64,
    entry: f64,
    exit: f64,
}

impl Rig {
    fn wheel(&self) -> WheelContactModel {
        // The element stiffness is unused on soil; any positive values do.
        WheelContactModel::new(
            self.diameter,
            self.width,
            self.disks,
            self.sectors,
            1e5,
            0.0,
            self.load,
        )
    }

    /// Runs the rig at slip `slip` (0 ≤ s < 1).
    pub fn run(&self, slip: f64) -> Result<RigPoint, RigError> {
        Ok(self.run_passes(slip, 1)?[0])
    }

    /// Runs the rig `passes` times along the same line at slip `slip`, each pass on the soil
    /// the previous ones left (multi-pass): one point per pass.
    pub fn run_passes(&self, slip: f64, passes: usize) -> Result<Vec<RigPoint>, RigError> {
        let r = self.diameter / 2.0;
        let length = 6.0 * self.diameter;
        let dx = (r / 100.0).min(0.002);
        let nx = (length / dx).ceil() as usize + 1;
        let ny = ((self.width * 1.5) / dx).ceil() as usize + 1;
        let map = Heightmap::new(
            nx,
            ny,
            (dx, dx),
            (-self.diameter, -0.75 * self.width),
            vec![0.0; nx * ny],
        )
        .expect("a valid grid");
        let ground = Ground::new(&map).with_soil(Some(self.soil));
        let mut ruts = Ruts::new(&ground);
        let wheel = self.wheel();
        let mut cache = ContactCache::default();
        let mut sections = Vec::new();
        let mut out = Vec::new();
        for _ in 0..passes {
            let travel = 4.0 * self.diameter;
            let step = 0.001_f64.min(r / 20.0);
            let steps = (travel / step).round() as usize;
            let mut sum = Totals::default();
            let mut counted = 0usize;
            let mut z = r; // centre height: start resting on the surface
            for k in 0..=steps {
                let x = k as f64 * step;
                let at = |z: f64, cache: &mut ContactCache, out: &mut Vec<SoilSection>| {
                    let pose = WheelPose {
                        centre: Vector3::new(x, 0.0, z),
                        axle: Vector3::y(),
                        velocity: Vector3::zeros(),
                        angular_velocity: Vector3::zeros(),
                    };
                    wheel.soil_sections(&ground, &self.soil, &ruts, &pose, slip, cache, out);
                    totals(&self.soil, out, slip)
                };
                // Bisection on the centre height: the vertical force falls as the wheel rises.
                let (mut lo, mut hi) = (z - r, z + 0.5 * r);
                if at(lo, &mut cache, &mut sections).vertical < self.load {
                    return Err(RigError::Sinks { load: self.load });
                }
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    if at(mid, &mut cache, &mut sections).vertical > self.load {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                z = 0.5 * (lo + hi);
                let t = at(z, &mut cache, &mut sections);
                if k >= 3 * steps / 4 {
                    sum.vertical += t.vertical;
                    sum.horizontal += t.horizontal;
                    sum.torque += t.torque;
                    sum.sinkage += t.sinkage;
                    sum.entry += t.entry;
                    sum.exit += t.exit;
                    counted += 1;
                }
                for s in &sections {
                    let offset =
                        (s.disk as f64 + 0.5) * self.width / self.disks as f64 - self.width / 2.0;
                    let disk = Disk {
                        centre: [x, offset, z],
                        radius: r,
                        width: self.width / self.disks as f64,
                        axle: [0.0, 1.0, 0.0],
                    };
                    ruts.press(&map, &disk, (r * s.exit.sin(), r * s.entry.sin()));
                }
            }
            let n = counted as f64;
            out.push(RigPoint {
                slip,
                sinkage: sum.sinkage / n,
                drawbar_pull: sum.horizontal / n,
                torque: sum.torque / n,
                normal_load: sum.vertical / n,
                entry: sum.entry / n,
                exit: sum.exit / n,
            });
        }
        Ok(out)
    }
}

/// The sections' forces at slip `s` in the rig's frame (up = z, forward = x).
fn totals(soil: &Soil, sections: &[SoilSection], s: f64) -> Totals {
    let mut t = Totals::default();
    for sec in sections {
        let f = sec.forces(soil, s, 0.0, 0.0);
        let force = sec.up * f.up + sec.forward * f.forward;
        t.vertical += force.z;
        t.horizontal += force.x;
        t.torque += f.torque;
        t.sinkage = t.sinkage.max(sec.sinkage);
        t.entry = t.entry.max(sec.entry);
        t.exit = t.exit.min(sec.exit);
    }
    t
}
