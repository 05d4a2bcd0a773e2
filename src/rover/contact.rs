//! Wheel–terrain normal contact: the paper's disk-and-sector elements (§4.1, eqs 9–11).
//!
//! Each wheel is `N` disks across its width, each of `M` sectors around the rim. An element
//! penetrates when its rim lies below the terrain; `R_m` is the distance from the axis to the
//! surface along the sector's centre ray, its deformation `h = (R² − R_m²)/(2R)` (eqs 9–10)
//! and its force `(k h + c ḣ)` pushes along the sector's ray towards the axis (eq 11). Runs of
//! contiguous penetrating sectors of one disk form a *contact section*, to which the tyre model
//! of STEP 1–3 applies.
//!
//! **Phases.** Which elements may touch is the broad phase (`rover/cull.rs`: exact culls kept
//! from step to step, [`ContactCache`]); the element's geometry (R_m, h, ḣ) is here; its force
//! is the wheel's [`NormalLaw`] (the narrow phase, `rover/ground_law.rs`).
//!
//! **Normalisation.** Read literally, eq 11 gives every element the whole wheel's K_v, so the
//! wheel's stiffness would grow with N·M. The element stiffness `k` is instead set so that the
//! wheel, pressed onto flat ground by its nominal load W/4, deflects by exactly (W/4)/K_v — the
//! secant stiffness at the operating point is K_v whatever N and M. Because distributed radial
//! springs on a cylinder engage more rim as they deflect, the load grows as δ^1.5 about that
//! point (Hertz-like), which is the paper's model, not an artefact.

use nalgebra::Vector3;

pub use super::cull::ContactCache;
use super::cull::wheel_plane;
use super::ground_law::NormalLaw;
use super::surface::surface_distance;
use crate::terrain::Ground;
#[cfg(test)]
use crate::terrain::Heightmap;

/// Sector rays pointing up by more than this (the sine of their elevation) never touch: ground
/// there would have buried the axle first.
pub(super) const MAX_RAY_RISE: f64 = 0.3;

/// Geometry and element laws of one wheel.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelContactModel {
    pub(super) radius: f64,
    /// 1 / radius, 1/m.
    inv_radius: f64,
    pub(super) width: f64,
    pub(super) disks: usize,
    /// (cos θ, sin θ) of each sector's centre ray, θ from straight down. (Averaging R_m² over
    /// two rays a sector converged more slowly in M: a gravel run's time to goal moved 1% from
    /// 72 to 144 sectors, against 0.1% for the centre ray.)
    pub(super) rays: Vec<(f64, f64)>,
    /// Each sector's centre-ray angle θ from straight down, forward positive, in (−π, π].
    pub(super) angles: Vec<f64>,
    /// The element law.
    law: NormalLaw,
}

/// One contact section: a run of contiguous penetrating sectors of one disk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Disk index, 0 ..N across the axle.
    pub disk: usize,
    /// Sum of the elements' normal forces on the wheel, N (world frame), damping included.
    pub force: Vector3<f64>,
    /// Unit contact normal: the direction of the elastic part alone, so that damping (which
    /// tilts the force against the motion) does not tilt the tyre's tangent plane.
    pub normal: Vector3<f64>,
    /// Force-weighted contact point on the surface, m (world frame).
    pub point: Vector3<f64>,
    /// The arc it spans: the angles (rad from straight down, forward positive) of its
    /// front-most (entry, for a wheel rolling forward) and rear-most (exit) sector rays.
    pub entry: f64,
    /// See `entry`.
    pub exit: f64,
}

/// The state of a wheel's carrier that the contact needs (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelPose {
    /// Wheel centre, m.
    pub centre: Vector3<f64>,
    /// Unit axle direction (to the rover's left).
    pub axle: Vector3<f64>,
    /// Velocity of the wheel centre, m/s.
    pub velocity: Vector3<f64>,
    /// Angular velocity of the carrier (not including the wheel's spin), rad/s.
    pub angular_velocity: Vector3<f64>,
}

impl WheelContactModel {
    /// A wheel of `diameter` and `width` (m) with `disks × sectors` elements, normalised so
    /// that `nominal_load` (N) deflects it by `nominal_load / radial_stiffness` on flat ground;
    /// `radial_damping` (N·s/m) is shared out in the same proportion.
    pub fn new(
        diameter: f64,
        width: f64,
        disks: usize,
        sectors: usize,
        radial_stiffness: f64,
        radial_damping: f64,
        nominal_load: f64,
    ) -> Self {
        let phi = std::f64::consts::TAU / sectors as f64;
        let rays = (0..sectors)
            .map(|j| ((phi * j as f64).cos(), (phi * j as f64).sin()))
            .collect();
        let angles = (0..sectors)
            .map(|j| {
                let a = phi * j as f64;
                if a > std::f64::consts::PI {
                    a - std::f64::consts::TAU
                } else {
                    a
                }
            })
            .collect();
        let radius = diameter / 2.0;
        let mut model = Self {
            radius,
            inv_radius: 1.0 / radius,
            width,
            disks,
            rays,
            angles,
            law: NormalLaw::Elastic {
                stiffness: 1.0,
                damping: 0.0,
            },
        };
        let deflection = nominal_load / radial_stiffness;
        let unit_load = model.flat_load(deflection);
        let stiffness = nominal_load / unit_load;
        model.law = NormalLaw::Elastic {
            stiffness,
            damping: radial_damping * stiffness / radial_stiffness,
        };
        model
    }

    /// The wheel's radius, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The wheel's width, m.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Disks across the width.
    pub fn disks(&self) -> usize {
        self.disks
    }

    /// How far disk `disk`'s mid-plane lies along the axle from the wheel's, m (disk 0 at
    /// −width/2 + slice/2).
    #[inline]
    pub fn disk_offset(&self, disk: usize) -> f64 {
        let slice = self.width / self.disks as f64;
        (disk as f64 + 0.5) * slice - self.width / 2.0
    }

    /// How deep a flat surface must cut the rim for the cut to hold a sector's ray, m:
    /// r(1 − cos Δθ) for sectors Δθ apart. A shallower contact may fall between two rays.
    pub fn sector_sag(&self) -> f64 {
        self.radius * (1.0 - (std::f64::consts::TAU / self.rays.len() as f64).cos())
    }

    /// How far below the tread ring's predicted rest the soil is sampled (the tyre in
    /// series), m: half a sector's sag, whose cut of ±Δθ/√2 always holds a ray, and 0.1 mm,
    /// more than the ground under a wheel moves in a step (0.2 m/s · 0.5 ms on a 45° face =
    /// 0.07 mm). A rim point deeper than this below its pressed depth in the sample loads
    /// virgin soil at the ring's rest.
    pub fn soil_sample_margin(&self) -> f64 {
        0.5 * self.sector_sag() + 1e-4
    }

    /// The element law.
    pub fn law(&self) -> NormalLaw {
        self.law
    }

    /// Vertical load on flat ground at `deflection` (m) per unit element stiffness.
    fn flat_load(&self, deflection: f64) -> f64 {
        let axis = self.radius - deflection;
        let per_disk: f64 = self
            .rays
            .iter()
            .map(|&(c, _)| {
                let distance = if c > 0.0 { axis / c } else { f64::INFINITY };
                self.deformation(distance) * c
            })
            .sum();
        per_disk * self.disks as f64
    }

    /// Element deformation (eqs 9–10) from the distance to the surface along its ray.
    fn deformation(&self, distance: f64) -> f64 {
        let r = self.radius;
        (r * r - distance.min(r).powi(2)) * (0.5 * self.inv_radius)
    }

    /// Contact sections of the wheel at `pose` on `terrain`, appended to `out` (cleared first);
    /// `cache` keeps this wheel's ground bounds from call to call.
    pub fn sections(
        &self,
        ground: &Ground,
        pose: &WheelPose,
        cache: &mut ContactCache,
        out: &mut Vec<Section>,
    ) {
        out.clear();
        let (forward, up) = wheel_plane(pose.axle);
        let m = self.rays.len();
        let mut elements = std::mem::take(&mut cache.elements);
        cache.bind(ground, self.disks);
        for disk in 0..self.disks {
            let Some((centre, rays)) = cache.disk_rays(ground, self, pose, (forward, up), disk)
            else {
                continue;
            };
            elements.clear();
            for ray in rays {
                if let Some(el) = self.element(ground, pose, centre, (ray.e, ray.e_r), ray.sector) {
                    elements.push((ray.sector, el));
                }
            }
            Self::gather(&elements, m, disk, out);
        }
        cache.elements = elements; // keep the allocation
    }

    /// Gathers the penetrating elements of a disk of `m` sectors (ascending sector indices)
    /// into runs of contiguous sectors, the sections. They are listed, and each summed, in the
    /// order of a walk round the rim from its first free sector at or after θ = 0, so that a
    /// run through sector 0 is one section, not two.
    pub(super) fn gather(
        elements: &[(usize, Element)],
        m: usize,
        disk: usize,
        out: &mut Vec<Section>,
    ) {
        // The first free sector: the first index missing from the ascending list.
        let start = elements
            .iter()
            .enumerate()
            .position(|(k, &(j, _))| j != k)
            .unwrap_or(if elements.len() == m {
                0
            } else {
                elements.len()
            });
        let split = elements.partition_point(|&(j, _)| j < start);
        let mut run: Option<Run> = None;
        let mut last = usize::MAX;
        for &(j, ref e) in elements[split..].iter().chain(&elements[..split]) {
            let contiguous = last != usize::MAX && (j == last + 1 || (last == m - 1 && j == 0));
            if !contiguous && let Some(r) = run.take() {
                r.push(out, disk);
            }
            run.get_or_insert_with(Run::default).add(e);
            last = j;
        }
        if let Some(r) = run {
            r.push(out, disk);
        }
    }

    /// Force on the wheel from one element and its contact point, if it penetrates.
    #[inline]
    pub(super) fn element(
        &self,
        ground: &Ground,
        pose: &WheelPose,
        centre: Vector3<f64>,
        (e, e_r): (Vector3<f64>, Vector3<f64>),
        sector: usize,
    ) -> Option<Element> {
        let hit = self.ray_hit(ground, pose, centre, (e, e_r))?;
        let (magnitude, elastic) = self.law.force(hit.h, hit.h_dot);
        Some(Element {
            ray: e,
            magnitude,
            elastic,
            point: hit.point,
            angle: self.angles[sector],
        })
    }

    /// Where an element's ray meets the ground, if its rim lies below it: the element's
    /// geometry (eqs 9–10) and rate of deformation, whatever law then gives its force.
    #[inline]
    pub(super) fn ray_hit(
        &self,
        ground: &Ground,
        pose: &WheelPose,
        centre: Vector3<f64>,
        (e, e_r): (Vector3<f64>, Vector3<f64>),
    ) -> Option<RayHit> {
        if e.z > MAX_RAY_RISE {
            // Pointing well above horizontal: ground there would have buried the axle.
            return None;
        }
        let rim = centre + e_r;
        let terrain = ground.map();
        let at = terrain.cell_point(rim.x, rim.y);
        // The axis-to-surface distance R_m along the ray, and the deformation from it.
        let r_m = surface_distance(terrain, at, centre, e, self.radius);
        let h = self.deformation(r_m);
        if h <= 0.0 {
            return None;
        }
        let point = centre + e * r_m;
        // The sector is fixed to the carrier, so h changes only as the axis-to-surface
        // distance along its ray does: ṙ = −(n·v)/(n·e) for the surface's normal n, and
        // ḣ = −(r/R) ṙ. Rolling on flat ground leaves h, hence the damping, unchanged. The
        // ratio needs n only up to its length: ñ = (−∂z/∂x, −∂z/∂y, 1). (The surface point
        // usually lies in the rim point's cell: no second search.)
        let [gx, gy] = match terrain.cell_point_near(at, point.x, point.y) {
            Some(here) => terrain.surface(here).1,
            None => terrain.height_gradient(point.x, point.y).1,
        };
        let n = Vector3::new(-gx, -gy, 1.0);
        let v = pose.velocity + pose.angular_velocity.cross(&(point - pose.centre));
        // Grazing rays: bound the rate, with n·e ≤ −0.05 for the unit normal n = ñ/|ñ|.
        let (along, length2) = (n.dot(&e), 1.0 + gx * gx + gy * gy);
        let along = if along <= 0.0 && along * along >= GRAZING * GRAZING * length2 {
            along
        } else {
            grazing(length2)
        };
        let closing = n.dot(&v);
        Some(RayHit {
            r_m,
            h,
            h_dot: r_m * self.inv_radius * closing / along,
            point,
            along,
            closing,
        })
    }
}

/// Where an element's ray meets the ground ([`WheelContactModel::ray_hit`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct RayHit {
    /// The axis-to-surface distance along the ray, m.
    pub(super) r_m: f64,
    /// The element's deformation (eqs 9–10), m, > 0.
    pub(super) h: f64,
    /// Its rate, m/s.
    pub(super) h_dot: f64,
    /// The surface point, m (world).
    pub(super) point: Vector3<f64>,
    /// ñ·e, the ray against the surface's unnormalised normal (< 0, bounded from grazing).
    pub(super) along: f64,
    /// ñ·v, the surface point's velocity against the unnormalised normal, m/s (the rate is
    /// (R_m/R) ñ·v/(ñ·e)).
    pub(super) closing: f64,
}

/// The least |n·e| a ray's rate of deformation is formed with (a grazing ray would make it
/// unbounded).
const GRAZING: f64 = 0.05;

/// ñ·e for a grazing ray, −`GRAZING`·|ñ| given |ñ|²: rare, and kept out of line so that the
/// common case does not wait for the square root.
#[cold]
#[inline(never)]
fn grazing(length2: f64) -> f64 {
    -GRAZING * length2.sqrt()
}

/// One penetrating element: it pushes along −`ray` with `magnitude` N, of which `elastic` N
/// is the spring's, at `point` on the surface.
#[derive(Debug, Clone, Copy)]
pub(super) struct Element {
    ray: Vector3<f64>,
    magnitude: f64,
    elastic: f64,
    point: Vector3<f64>,
    /// Its sector's ray angle, rad.
    angle: f64,
}

/// A run of contiguous elements being gathered into a section.
#[derive(Debug)]
pub(super) struct Run {
    force: Vector3<f64>,
    elastic: Vector3<f64>,
    weighted: Vector3<f64>,
    weight: f64,
    /// The largest and smallest ray angles, rad (a run never reaches the top of the wheel,
    /// so the angles do not wrap within it).
    entry: f64,
    exit: f64,
}

impl Default for Run {
    fn default() -> Self {
        Self {
            force: Vector3::zeros(),
            elastic: Vector3::zeros(),
            weighted: Vector3::zeros(),
            weight: 0.0,
            entry: f64::NEG_INFINITY,
            exit: f64::INFINITY,
        }
    }
}

impl Run {
    pub(super) fn add(&mut self, e: &Element) {
        self.force -= e.ray * e.magnitude;
        self.elastic -= e.ray * e.elastic;
        self.weighted += e.point * e.elastic;
        self.weight += e.elastic;
        self.entry = self.entry.max(e.angle);
        self.exit = self.exit.min(e.angle);
    }

    pub(super) fn push(self, out: &mut Vec<Section>, disk: usize) {
        if let (true, Some(normal)) = (self.weight > 0.0, self.elastic.try_normalize(1e-300)) {
            out.push(Section {
                disk,
                force: self.force,
                normal,
                point: self.weighted / self.weight,
                entry: self.entry,
                exit: self.exit,
            });
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use approx::assert_relative_eq;

    pub(in crate::rover) fn plane(slope_x: f64) -> Heightmap {
        let n = 81;
        let z = (0..n * n)
            .map(|k| slope_x * ((k % n) as f64 * 0.01 - 0.4))
            .collect();
        Heightmap::new(n, n, (0.01, 0.01), (-0.4, -0.4), z).unwrap()
    }

    pub(in crate::rover) fn pose(height: f64) -> WheelPose {
        WheelPose {
            centre: Vector3::new(0.0, 0.0, height),
            axle: Vector3::y(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }

    fn load(model: &WheelContactModel, terrain: &Heightmap, p: &WheelPose) -> Vector3<f64> {
        let mut s = Vec::new();
        model.sections(
            &Ground::new(terrain),
            p,
            &mut ContactCache::default(),
            &mut s,
        );
        s.iter().map(|s| s.force).sum()
    }

    pub(in crate::rover) const W4: f64 = 4.13 * 9.81 / 4.0; // a quarter of the paper rover's weight, N

    #[test]
    fn nominal_load_deflects_the_wheel_by_load_over_k_for_any_discretisation() {
        let flat = plane(0.0);
        for (n, m) in [(1, 18), (5, 36), (10, 72)] {
            let model = WheelContactModel::new(0.09, 0.055, n, m, 3000.0, 200.0, W4);
            let delta = W4 / 3000.0;
            let f = load(&model, &flat, &pose(0.045 - delta));
            assert_relative_eq!(f.z, W4, max_relative = 1e-6);
            assert!(f.x.abs() < 1e-9 * W4 && f.y.abs() < 1e-9 * W4, "{f:?}");
        }
    }

    #[test]
    fn load_grows_as_deflection_to_the_three_halves_and_agrees_across_discretisations() {
        let flat = plane(0.0);
        let delta = W4 / 3000.0;
        let fine = WheelContactModel::new(0.09, 0.055, 10, 720, 3000.0, 0.0, W4);
        let mid = WheelContactModel::new(0.09, 0.055, 5, 72, 3000.0, 0.0, W4);
        for k in [0.5, 2.0] {
            let f_fine = load(&fine, &flat, &pose(0.045 - k * delta)).z;
            let f_mid = load(&mid, &flat, &pose(0.045 - k * delta)).z;
            // Continuum: F ∝ δ^1.5 for small δ/R.
            assert_relative_eq!(f_fine / W4, k.powf(1.5), max_relative = 0.03);
            assert_relative_eq!(f_mid / f_fine, 1.0, max_relative = 0.05);
        }
    }

    #[test]
    fn on_a_slope_the_force_is_along_the_slope_normal() {
        let slope = 10f64.to_radians().tan();
        let terrain = plane(slope);
        let model = WheelContactModel::new(0.09, 0.055, 5, 360, 3000.0, 0.0, W4);
        // Centre at distance R − δ from the plane along its normal.
        let n = Vector3::new(-slope, 0.0, 1.0).normalize();
        let p = WheelPose {
            centre: n * (0.045 - W4 / 3000.0),
            ..pose(0.0)
        };
        let f = load(&model, &terrain, &p);
        let angle = (f.normalize().dot(&n)).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(angle < 0.5, "force {angle}° off the normal");
        assert_relative_eq!(f.norm(), W4, max_relative = 0.02);
    }

    #[test]
    fn a_wheel_above_the_ground_feels_nothing_and_damping_resists_approach() {
        let flat = plane(0.0);
        let model = WheelContactModel::new(0.06, 0.025, 5, 36, 5000.0, 200.0, W4);
        assert_eq!(load(&model, &flat, &pose(0.031)), Vector3::zeros());
        let still = load(&model, &flat, &pose(0.029));
        let falling = WheelPose {
            velocity: Vector3::new(0.0, 0.0, -0.05),
            ..pose(0.029)
        };
        assert!(load(&model, &flat, &falling).z > still.z);
    }

    #[test]
    fn a_section_carries_the_arc_it_spans() {
        // A wheel pressed 4 mm into flat ground: the rays below it reach out to the half-angle
        // of the chord, acos((R − δ)/R) = 24.3°, symmetric fore and aft; the last penetrating
        // sector lies within one sector (5°) of it.
        let model = WheelContactModel::new(0.09, 0.05, 5, 72, 3000.0, 0.0, 10.0);
        let (r, depth) = (0.045, 0.004);
        let mut s = Vec::new();
        let flat = plane(0.0);
        let ground = Ground::new(&flat);
        model.sections(
            &ground,
            &pose(r - depth),
            &mut ContactCache::default(),
            &mut s,
        );
        assert_eq!(s.len(), 5, "one section a disk");
        let half = ((r - depth) / r).acos();
        let step = std::f64::consts::TAU / 72.0;
        for sec in &s {
            assert!((sec.entry + sec.exit).abs() < 1e-12, "{sec:?}");
            assert!(sec.entry <= half && sec.entry > half - step, "{sec:?}");
        }
    }

    #[test]
    fn a_step_edge_makes_two_contact_sections() {
        // Ground at 0 for x < 0.03, at 0.02 beyond: a wheel pressed against the edge touches
        // the lower ground below and the step's top edge in front.
        let n = 201;
        let z = (0..n * n)
            .map(|k| {
                if (k % n) as f64 * 0.001 - 0.1 > 0.03 {
                    0.02
                } else {
                    0.0
                }
            })
            .collect();
        let step = Heightmap::new(n, n, (0.001, 0.001), (-0.1, -0.1), z).unwrap();
        let model = WheelContactModel::new(0.09, 0.055, 1, 180, 3000.0, 0.0, W4);
        let mut s = Vec::new();
        let ground = Ground::new(&step);
        model.sections(&ground, &pose(0.0445), &mut ContactCache::default(), &mut s);
        assert_eq!(s.len(), 2, "{s:?}");
        assert!(
            s.iter().any(|s| s.force.x < -1e-3),
            "the edge pushes back: {s:?}"
        );
    }
}
