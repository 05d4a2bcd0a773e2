//! The broad phase of wheel contact: which elements of a wheel may touch. A disk is skipped
//! while its lowest point clears a kept bound of the ground under its rim, and each disk keeps
//! *candidate* sectors — those that can reach the ground while it stays within `RIM_SLACK` of
//! where they were taken — each skipped while its height above the surface there exceeds how
//! far it has moved times the local slopes. The culls are exact: they never drop an element
//! that touches, whatever law ([`super::NormalLaw`]) then gives its force.

use nalgebra::Vector3;

use super::contact::{Element, MAX_RAY_RISE, WheelContactModel};
use crate::terrain::{Ground, KeptMax, ROUNDING_MARGIN};

/// What one wheel's contact keeps between calls: a ground bound under each disk's rim, and
/// each disk's candidate sectors with what bounds their gaps to the ground. A disk moves a
/// fraction of a millimetre per step, so bounds taken with a little slack stand for many
/// steps; they are only culls, so reusing them changes no force. On soil each disk also
/// keeps where its last arcs were, which does change what is found (see `DiskCache`), so a
/// cache belongs to one trial.
#[derive(Debug, Clone, Default)]
pub struct ContactCache {
    ground: u64,
    disks: Vec<DiskCache>,
    /// The penetrating elements of the disk being gathered, with their sector indices.
    pub(super) elements: Vec<(usize, Element)>,
    /// On soil, the bearing sectors of the disk being sampled (sector, depth below the soil).
    pub(super) bearing: Vec<(usize, f64)>,
    /// Their runs of contiguous sectors.
    pub(super) runs: Vec<super::soil_law::Run>,
}

/// One disk's bounds.
#[derive(Debug, Clone, Default)]
struct DiskCache {
    /// The highest ground under the disk's rim.
    top: KeptMax,
    /// Where the disk was (centre, forward, up) when `candidates` were taken.
    anchor: Option<[Vector3<f64>; 3]>,
    /// The sectors that may touch while the disk stays within `RIM_SLACK` of the anchor, in
    /// ascending order. The others cannot: their rim points were too high above the ground to
    /// reach it, or their rays point too far up.
    candidates: Vec<Candidate>,
    /// Soil only: the angles (rad) of the deepest rim points of the arcs the disk's last
    /// bearing soil sample found. Unlike the culls these change what is found, on purpose: an
    /// arc narrower than the rays' spacing (a rim on a sharp asperity) is looked for where it
    /// was, not lost between the rays. Every arc found this way does bear.
    probes: Vec<f64>,
    /// Soil only: the (exit, entry) angles of those arcs, rad, where the next sample's search
    /// for an end in the same bracket starts.
    ends: Vec<(f64, f64)>,
}

/// A sector that may touch, and what bounds its gap to the ground while the disk stays near
/// the anchor: a rim point moved by d from `rim` is at least
/// `gap − |d_z| − slopes_x |d_x| − slopes_y |d_y|` above the surface.
#[derive(Debug, Clone, Copy)]
pub(super) struct Candidate {
    pub(super) sector: usize,
    /// The rim point at the anchor, m.
    rim: Vector3<f64>,
    /// Its height above the surface there, m.
    gap: f64,
    /// The largest |∂z/∂x| and |∂z/∂y| of the ground within `RIM_SLACK` of it.
    slopes: [f64; 2],
}

impl Candidate {
    /// Whether the rim point, now at `rim`, is certainly above the ground.
    #[inline]
    pub(super) fn clear(&self, rim: Vector3<f64>) -> bool {
        self.clear_after((rim - self.rim).abs())
    }

    /// Whether the rim point is certainly above the ground after moving by at most `moved`
    /// along each axis.
    #[inline]
    pub(super) fn clear_after(&self, moved: Vector3<f64>) -> bool {
        let [sx, sy] = self.slopes;
        self.gap - moved.z - sx * moved.x - sy * moved.y > ROUNDING_MARGIN
    }
}

/// A disk's ray that the broad phase leaves in ([`ContactCache::disk_rays`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Ray {
    pub(super) sector: usize,
    /// cos θ and sin θ of its angle θ from straight down in the wheel's plane.
    pub(super) cos: f64,
    pub(super) sin: f64,
    /// Its unit direction from the disk's centre (world), and that times the radius.
    pub(super) e: Vector3<f64>,
    pub(super) e_r: Vector3<f64>,
}

/// How far (m) a disk footprint may move beyond the one its bound was taken over.
const BOUND_SLACK: f64 = 0.004;
/// How far (m, in x, y and z) a rim point may move from where its bound was taken.
pub(super) const RIM_SLACK: f64 = 0.0015;

/// The plane of a wheel with unit axle `axle`: its forward (horizontal) and up directions.
pub(super) fn wheel_plane(axle: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let forward = axle.cross(&Vector3::z()).normalize();
    (forward, forward.cross(&axle))
}

impl ContactCache {
    /// The centre of disk `disk` of `model` at `pose` (plane `forward`, `up`), or `None` when
    /// the disk's lowest rim point clears the highest ground under its rim's footprint (the
    /// cheap cull; each candidate sector then has a tighter bound of its own). The footprint
    /// is centre + R (−up cos θ + forward sin θ), widened by the slack a rim point may move
    /// while the candidates taken against its bound stand.
    pub(super) fn disk_centre(
        &mut self,
        ground: &Ground,
        model: &WheelContactModel,
        pose: &super::WheelPose,
        (forward, up): (Vector3<f64>, Vector3<f64>),
        disk: usize,
    ) -> Option<(Vector3<f64>, f64)> {
        let r = model.radius();
        let centre = pose.centre + pose.axle * model.disk_offset(disk);
        let reach_x = r * (forward.x.abs() + up.x.abs()) + RIM_SLACK;
        let reach_y = r * (forward.y.abs() + up.y.abs()) + RIM_SLACK;
        let top = self.top(
            ground,
            disk,
            (centre.x - reach_x, centre.x + reach_x),
            (centre.y - reach_y, centre.y + reach_y),
        );
        (centre.z - r < top).then_some((centre, top))
    }

    /// The centre of disk `disk` and its rays that may touch the ground: the broad phase
    /// whole ([`ContactCache::disk_centre`], [`ContactCache::candidates`], then each
    /// candidate's own bound, as moved since it was taken). `None` when the disk clears.
    pub(super) fn disk_rays<'c>(
        &'c mut self,
        ground: &Ground,
        model: &'c WheelContactModel,
        pose: &super::WheelPose,
        (forward, up): (Vector3<f64>, Vector3<f64>),
        disk: usize,
    ) -> Option<(Vector3<f64>, impl Iterator<Item = Ray> + 'c)> {
        let (centre, top) = self.disk_centre(ground, model, pose, (forward, up), disk)?;
        let (candidates, moved) = self.candidates(ground, disk, [centre, forward, up], top, model);
        let r = model.radius();
        let rays = candidates.iter().filter_map(move |c| {
            if c.clear_after(moved) {
                return None; // however its rim point moved
            }
            let (cos, sin) = model.rays[c.sector];
            let e = -up * cos + forward * sin;
            let e_r = e * r;
            (!c.clear(centre + e_r)).then_some(Ray {
                sector: c.sector,
                cos,
                sin,
                e,
                e_r,
            })
        });
        Some((centre, rays))
    }

    /// Where disk `disk`'s last bearing soil sample found its arcs, rad (see `DiskCache`).
    pub(super) fn probes(&self, disk: usize) -> &[f64] {
        self.disks.get(disk).map_or(&[], |d| &d.probes)
    }

    /// The (exit, entry) angles of the arcs of disk `disk`'s last bearing sample, rad.
    pub(super) fn ends(&self, disk: usize) -> &[(f64, f64)] {
        self.disks.get(disk).map_or(&[], |d| &d.ends)
    }

    /// Keeps the deepest angles and the (exit, entry) angles of the arcs disk `disk` bears
    /// on, for the next sample to look at.
    pub(super) fn set_probes(
        &mut self,
        disk: usize,
        arcs: impl Iterator<Item = (f64, (f64, f64))>,
    ) {
        let d = &mut self.disks[disk];
        d.probes.clear();
        d.ends.clear();
        for (probe, ends) in arcs {
            d.probes.push(probe);
            d.ends.push(ends);
        }
    }

    /// Forgets every bound if they were taken on another ground, and makes room for `disks`.
    pub(super) fn bind(&mut self, ground: &Ground, disks: usize) {
        if self.ground != ground.id() {
            self.ground = ground.id();
            self.disks.clear();
        }
        if self.disks.len() < disks {
            self.disks.resize(disks, DiskCache::default());
        }
    }

    /// An upper bound of the ground over [x0, x1] × [y0, y1], for disk `disk`.
    pub(super) fn top(
        &mut self,
        ground: &Ground,
        disk: usize,
        x: (f64, f64),
        y: (f64, f64),
    ) -> f64 {
        self.disks[disk].top.get(ground, x, y, BOUND_SLACK)
    }

    /// The sectors of disk `disk` that may touch: the disk's centre is `frame[0]`, its plane
    /// (forward, up) = `frame[1..]`, and `top` bounds the ground within `RIM_SLACK` of its
    /// rim's footprint.
    pub(super) fn candidates(
        &mut self,
        ground: &Ground,
        disk: usize,
        frame: [Vector3<f64>; 3],
        top: f64,
        model: &WheelContactModel,
    ) -> (&[Candidate], Vector3<f64>) {
        let b = &mut self.disks[disk];
        let radius = model.radius();
        // A rim point c + R(−up cos θ + forward sin θ) has moved along axis i by at most
        // |Δc_i| + R √(Δup_i² + Δforward_i²) since the anchor, and its ray's elevation by at
        // most √(Δup_z² + Δforward_z²): all within the slack, or the candidates are retaken.
        let moved = b.anchor.map(|[c0, f0, u0]| {
            let [c, f, u] = frame;
            let (dc, df, du) = (c - c0, f - f0, u - u0);
            Vector3::from_fn(|i, _| dc[i].abs() + radius * (du[i] * du[i] + df[i] * df[i]).sqrt())
        });
        let within = moved.is_some_and(|d| d.max() <= RIM_SLACK);
        if !within {
            let [c, forward, up] = frame;
            let terrain = ground.map();
            let w = RIM_SLACK + ROUNDING_MARGIN;
            b.candidates.clear();
            for (j, &(cos, sin)) in model.rays.iter().enumerate() {
                let e = -up * cos + forward * sin;
                if e.z - w / radius > MAX_RAY_RISE {
                    continue; // `element` rejects it wherever the disk goes meanwhile
                }
                let rim = c + e * radius;
                if rim.z - w >= top {
                    continue; // stays above all the ground it can reach meanwhile
                }
                let gap = rim.z - terrain.height(rim.x, rim.y);
                let slopes = ground.slopes_near(rim.x, rim.y, w);
                let candidate = Candidate {
                    sector: j,
                    rim,
                    gap,
                    slopes,
                };
                // Clear however it moves within the slack: not a candidate.
                if !candidate.clear(rim + Vector3::repeat(RIM_SLACK)) {
                    b.candidates.push(candidate);
                }
            }
            b.anchor = Some(frame);
        }
        let moved = if within {
            moved.unwrap_or_default()
        } else {
            Vector3::zeros()
        };
        (&b.candidates, moved)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::rover::contact::tests::W4;
    use crate::rover::contact::{Run, Section, WheelPose};

    /// Gathers the elements of a whole rim into sections, walking from a sector out of contact
    /// (the reference the sparse gathering must agree with).
    fn rim_walk(elements: &[Option<Element>], disk: usize, out: &mut Vec<Section>) {
        let m = elements.len();
        let start = elements.iter().position(Option::is_none).unwrap_or(0);
        let mut run: Option<Run> = None;
        for k in 0..m {
            match (elements[(start + k) % m], run.as_mut()) {
                (Some(e), Some(acc)) => acc.add(&e),
                (Some(e), None) => {
                    let mut r = Run::default();
                    r.add(&e);
                    run = Some(r);
                }
                (None, Some(_)) => run.take().expect("open run").push(out, disk),
                (None, None) => {}
            }
        }
        if let Some(r) = run {
            r.push(out, disk);
        }
    }

    /// Every section, with no culling at all: every sector of every disk, in rim order.
    fn unculled(model: &WheelContactModel, ground: &Ground, pose: &WheelPose) -> Vec<Section> {
        let a = pose.axle;
        let forward = a.cross(&Vector3::z()).normalize();
        let up = forward.cross(&a);
        let slice = model.width / model.disks as f64;
        let mut out = Vec::new();
        for disk in 0..model.disks {
            let centre = pose.centre + a * ((disk as f64 + 0.5) * slice - model.width / 2.0);
            let elements: Vec<_> = (model.rays.iter().enumerate())
                .map(|(j, &(cos, sin))| {
                    let e = -up * cos + forward * sin;
                    model.element(ground, pose, centre, (e, e * model.radius), j)
                })
                .collect();
            rim_walk(&elements, disk, &mut out);
        }
        out
    }

    #[test]
    fn culling_and_bounds_kept_between_calls_never_change_the_sections() {
        use crate::terrain::{Band, FbmParams, GridSpec, generate};
        // Rougher than the paper's brick, so that contact comes and goes along the path.
        let fbm = FbmParams::new(0.36, 0.012, Band::ALL).unwrap();
        let map = generate(&fbm, &GridSpec::new(128, 128, 0.5, 0.5).unwrap(), 3);
        let ground = Ground::new(&map);
        let model = WheelContactModel::new(0.09, 0.055, 5, 36, 3000.0, 200.0, W4);
        let mut cache = ContactCache::default();
        let mut out = Vec::new();
        let (mut touching, mut sections) = (0, 0);
        for k in 0..4000 {
            let t = k as f64 * 5e-4;
            // Rolling along x at 0.14 m/s with a jump every 0.5 s, weaving, bobbing about
            // the local ground, yawing and rolling.
            let x = -0.2 + 0.14 * t + 0.05 * (k / 1000) as f64;
            let y = 0.03 * (2.0 * t).sin();
            let z = map.height(x, y) + 0.045 - 0.006 + 0.01 * (7.0 * t).sin();
            let (yaw, roll) = (0.4 * (0.5 * t).sin(), 0.3 * (1.3 * t).sin());
            let axle = Vector3::new(-yaw.sin(), yaw.cos() * roll.cos(), roll.sin());
            let pose = WheelPose {
                centre: Vector3::new(x, y, z),
                axle: axle.normalize(),
                velocity: Vector3::new(0.14, 0.0, 0.01),
                angular_velocity: Vector3::new(0.1, 0.0, 0.2),
            };
            model.sections(&ground, &pose, &mut cache, &mut out);
            assert_eq!(out, unculled(&model, &ground, &pose), "step {k}");
            touching += usize::from(!out.is_empty());
            sections += out.len();
        }
        assert!(
            touching > 2000 && sections > 2 * touching,
            "{touching} {sections}"
        );
    }
}
