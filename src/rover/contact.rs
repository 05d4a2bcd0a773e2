//! Wheel–terrain normal contact: the paper's disk-and-sector elements (§4.1, eqs 9–11).
//!
//! Each wheel is `N` disks across its width, each of `M` sectors around the rim. An element
//! penetrates when its rim lies below the terrain; `R_m` is the distance from the axis to the
//! surface along the sector's centre ray, its deformation `h = (R² − R_m²)/(2R)` (eqs 9–10)
//! and its force `(k h + c ḣ)` pushes along the sector's ray towards the axis (eq 11). Runs of
//! contiguous penetrating sectors of one disk form a *contact section*, to which the tyre model
//! of STEP 1–3 applies.
//!
//! **Culling.** Most elements are far from the ground, and an element is only computed when it
//! may touch: a disk is skipped while its lowest point clears a kept bound of the ground under
//! its rim, and each disk keeps *candidate* sectors — those that can reach the ground while it
//! stays within `RIM_SLACK` of where they were taken — each skipped while its height above the
//! surface there exceeds how far it has moved times the local slopes. The culls are exact:
//! they never drop an element that touches.
//!
//! **Normalisation.** Read literally, eq 11 gives every element the whole wheel's K_v, so the
//! wheel's stiffness would grow with N·M. The element stiffness `k` is instead set so that the
//! wheel, pressed onto flat ground by its nominal load W/4, deflects by exactly (W/4)/K_v — the
//! secant stiffness at the operating point is K_v whatever N and M. Because distributed radial
//! springs on a cylinder engage more rim as they deflect, the load grows as δ^1.5 about that
//! point (Hertz-like), which is the paper's model, not an artefact.

use nalgebra::Vector3;

use crate::terrain::{CellPoint, Ground, Heightmap, KeptMax, ROUNDING_MARGIN};

/// Sector rays pointing up by more than this (the sine of their elevation) never touch: ground
/// there would have buried the axle first.
const MAX_RAY_RISE: f64 = 0.3;

/// Geometry and element laws of one wheel.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelContactModel {
    radius: f64,
    /// 1 / radius, 1/m.
    inv_radius: f64,
    width: f64,
    disks: usize,
    /// (cos θ, sin θ) of each sector's centre ray, θ from straight down. (Averaging R_m² over
    /// two rays a sector converged more slowly in M: a gravel run's time to goal moved 1% from
    /// 72 to 144 sectors, against 0.1% for the centre ray.)
    rays: Vec<(f64, f64)>,
    /// Element stiffness, N/m.
    stiffness: f64,
    /// Element damping, N·s/m.
    damping: f64,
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
}

/// What one wheel's contact keeps between calls: a ground bound under each disk's rim, and
/// each disk's candidate sectors with what bounds their gaps to the ground. A disk moves a
/// fraction of a millimetre per step, so bounds taken with a little slack stand for many
/// steps; they are only culls, so reusing them changes no force.
#[derive(Debug, Clone, Default)]
pub struct ContactCache {
    ground: u64,
    disks: Vec<DiskCache>,
    /// The penetrating elements of the disk being gathered, with their sector indices.
    elements: Vec<(usize, Element)>,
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
}

/// A sector that may touch, and what bounds its gap to the ground while the disk stays near
/// the anchor: a rim point moved by d from `rim` is at least
/// `gap − |d_z| − slopes_x |d_x| − slopes_y |d_y|` above the surface.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    sector: usize,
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
    fn clear(&self, rim: Vector3<f64>) -> bool {
        self.clear_after((rim - self.rim).abs())
    }

    /// Whether the rim point is certainly above the ground after moving by at most `moved`
    /// along each axis.
    #[inline]
    fn clear_after(&self, moved: Vector3<f64>) -> bool {
        let [sx, sy] = self.slopes;
        self.gap - moved.z - sx * moved.x - sy * moved.y > ROUNDING_MARGIN
    }
}

/// How far (m) a disk footprint may move beyond the one its bound was taken over.
const BOUND_SLACK: f64 = 0.004;
/// How far (m, in x, y and z) a rim point may move from where its bound was taken.
const RIM_SLACK: f64 = 0.0015;

impl ContactCache {
    /// Forgets every bound if they were taken on another ground, and makes room for `disks`.
    fn bind(&mut self, ground: &Ground, disks: usize) {
        if self.ground != ground.id() {
            self.ground = ground.id();
            self.disks.clear();
        }
        if self.disks.len() < disks {
            self.disks.resize(disks, DiskCache::default());
        }
    }

    /// An upper bound of the ground over [x0, x1] × [y0, y1], for disk `disk`.
    fn top(&mut self, ground: &Ground, disk: usize, x: (f64, f64), y: (f64, f64)) -> f64 {
        self.disks[disk].top.get(ground, x, y, BOUND_SLACK)
    }

    /// The sectors of disk `disk` that may touch: the disk's centre is `frame[0]`, its plane
    /// (forward, up) = `frame[1..]`, and `top` bounds the ground within `RIM_SLACK` of its
    /// rim's footprint.
    fn candidates(
        &mut self,
        ground: &Ground,
        disk: usize,
        frame: [Vector3<f64>; 3],
        top: f64,
        model: &WheelContactModel,
    ) -> (&[Candidate], Vector3<f64>) {
        let b = &mut self.disks[disk];
        let radius = model.radius;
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
        let radius = diameter / 2.0;
        let mut model = Self {
            radius,
            inv_radius: 1.0 / radius,
            width,
            disks,
            rays,
            stiffness: 1.0,
            damping: 0.0,
        };
        let deflection = nominal_load / radial_stiffness;
        let unit_load = model.flat_load(deflection);
        model.stiffness = nominal_load / unit_load;
        model.damping = radial_damping * model.stiffness / radial_stiffness;
        model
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
        let a = pose.axle;
        let forward = a.cross(&Vector3::z()).normalize();
        let up = forward.cross(&a);
        let slice = self.width / self.disks as f64;
        let r = self.radius;
        let m = self.rays.len();
        // The rim's horizontal footprint: centre + R (−up cos θ + forward sin θ), within these
        // half-widths of the centre, widened by the slack a rim point may move while the
        // candidates taken against the footprint's bound stand.
        let reach_x = r * (forward.x.abs() + up.x.abs()) + RIM_SLACK;
        let reach_y = r * (forward.y.abs() + up.y.abs()) + RIM_SLACK;
        let mut elements = std::mem::take(&mut cache.elements);
        cache.bind(ground, self.disks);
        for disk in 0..self.disks {
            let offset = (disk as f64 + 0.5) * slice - self.width / 2.0;
            let centre = pose.centre + a * offset;
            // Cheap cull: no rim point of a disk lies below the highest ground under the rim
            // (each candidate sector then has a tighter bound of its own).
            let top = cache.top(
                ground,
                disk,
                (centre.x - reach_x, centre.x + reach_x),
                (centre.y - reach_y, centre.y + reach_y),
            );
            if centre.z - r >= top {
                continue;
            }
            elements.clear();
            let (candidates, moved) =
                cache.candidates(ground, disk, [centre, forward, up], top, self);
            for c in candidates {
                if c.clear_after(moved) {
                    continue; // however its rim point moved
                }
                let (cos, sin) = self.rays[c.sector];
                let e = -up * cos + forward * sin;
                let e_r = e * r;
                if c.clear(centre + e_r) {
                    continue;
                }
                if let Some(el) = self.element(ground, pose, centre, (e, e_r)) {
                    elements.push((c.sector, el));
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
    fn gather(elements: &[(usize, Element)], m: usize, disk: usize, out: &mut Vec<Section>) {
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
    fn element(
        &self,
        ground: &Ground,
        pose: &WheelPose,
        centre: Vector3<f64>,
        (e, e_r): (Vector3<f64>, Vector3<f64>),
    ) -> Option<Element> {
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
        let h_dot = r_m * self.inv_radius * n.dot(&v) / along;
        let elastic = self.stiffness * h;
        Some(Element {
            ray: e,
            magnitude: (elastic + self.damping * h_dot).max(0.0),
            elastic,
            point,
        })
    }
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
struct Element {
    ray: Vector3<f64>,
    magnitude: f64,
    elastic: f64,
    point: Vector3<f64>,
}

/// A run of contiguous elements being gathered into a section.
#[derive(Debug, Default)]
struct Run {
    force: Vector3<f64>,
    elastic: Vector3<f64>,
    weighted: Vector3<f64>,
    weight: f64,
}

impl Run {
    fn add(&mut self, e: &Element) {
        self.force -= e.ray * e.magnitude;
        self.elastic -= e.ray * e.elastic;
        self.weighted += e.point * e.elastic;
        self.weight += e.elastic;
    }

    fn push(self, out: &mut Vec<Section>, disk: usize) {
        if let (true, Some(normal)) = (self.weight > 0.0, self.elastic.try_normalize(1e-300)) {
            out.push(Section {
                disk,
                force: self.force,
                normal,
                point: self.weighted / self.weight,
            });
        }
    }
}

/// Distance from `origin` along unit `dir` to the terrain surface, capped at `max`, with
/// `rim` = origin + max·dir located: a Newton step from the rim, falling back to a bracketed
/// search ([`bracketed`]) if it strays.
fn surface_distance(
    terrain: &Heightmap,
    rim: CellPoint,
    origin: Vector3<f64>,
    dir: Vector3<f64>,
    max: f64,
) -> f64 {
    let gap_from =
        |z: f64, (h, [gx, gy]): (f64, [f64; 2])| (z - h, dir.z - gx * dir.x - gy * dir.y);
    let gap = |r: f64| {
        let p = origin + dir * r;
        gap_from(p.z, terrain.height_gradient(p.x, p.y))
    };
    let (g_max, slope) = gap_from((origin + dir * max).z, terrain.surface(rim));
    if g_max >= 0.0 {
        return max;
    }
    // One Newton step from the rim: the surface is planar within a terrain cell, and the
    // penetration (millimetres) rarely reaches across one, so this is exact on a plane and
    // second-order accurate elsewhere. Grazing rays and steps out of range take the bracket.
    if slope < -0.05 {
        let r = max - g_max / slope;
        if (0.0..=max).contains(&r) {
            return r;
        }
    }
    bracketed(gap, max, g_max)
}

/// Root of `gap` (value and slope) on [0, max], given g_max = gap(max) < 0: Newton steps kept
/// inside a shrinking bracket, bisecting when a step would leave it (quadratic on a smooth
/// stretch, and a kink at the root — a ray crossing a crease between cells — costs a few
/// halvings at most). 0 if the origin is below ground.
fn bracketed(gap: impl Fn(f64) -> (f64, f64), max: f64, g_max: f64) -> f64 {
    let (g_lo, _) = gap(0.0);
    if g_lo <= 0.0 {
        return 0.0; // the axis itself is under ground: fully compressed
    }
    let (mut lo, mut hi) = (0.0, max);
    let mut r = max * g_lo / (g_lo - g_max); // the secant through both ends
    for _ in 0..MAX_ROOT_STEPS {
        let (g, slope) = gap(r);
        if g.abs() < ROOT_TOLERANCE {
            return r;
        }
        if g > 0.0 {
            lo = r;
        } else {
            hi = r;
        }
        let newton = r - g / slope;
        r = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    0.5 * (lo + hi)
}

/// A root is taken when the gap is below this, m.
const ROOT_TOLERANCE: f64 = 1e-8;
/// Steps of the bracketed search before it settles for the bracket's middle (bisection alone
/// would shrink a 45 mm bracket to 0.2 µm).
const MAX_ROOT_STEPS: usize = 18;

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn plane(slope_x: f64) -> Heightmap {
        let n = 81;
        let z = (0..n * n)
            .map(|k| slope_x * ((k % n) as f64 * 0.01 - 0.4))
            .collect();
        Heightmap::new(n, n, (0.01, 0.01), (-0.4, -0.4), z).unwrap()
    }

    fn pose(height: f64) -> WheelPose {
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

    const W4: f64 = 4.13 * 9.81 / 4.0; // a quarter of the paper rover's weight, N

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
            let elements: Vec<_> = (model.rays.iter())
                .map(|&(cos, sin)| {
                    let e = -up * cos + forward * sin;
                    model.element(ground, pose, centre, (e, e * model.radius))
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

    #[test]
    fn the_bracketed_root_search_converges_in_a_few_steps_on_smooth_and_kinked_gaps() {
        let count = std::cell::Cell::new(0);
        let counted = |f: fn(f64) -> (f64, f64)| {
            let c = &count;
            move |r: f64| {
                c.set(c.get() + 1);
                f(r)
            }
        };
        // A ray entering a crease: the gap falls steeply, then slowly past the root at 30 mm.
        let kinked = |r: f64| {
            if r < 0.03 {
                (2.0 * (0.03 - r), -2.0)
            } else {
                (0.05 * (0.03 - r), -0.05)
            }
        };
        // A curved surface: gap = (0.02 − r)(1 + 10 r), root at 20 mm.
        let curved = |r: f64| {
            (
                (0.02 - r) * (1.0 + 10.0 * r),
                -(1.0 + 10.0 * r) + 10.0 * (0.02 - r),
            )
        };
        for (f, root) in [(kinked as fn(f64) -> (f64, f64), 0.03), (curved, 0.02)] {
            count.set(0);
            let r = bracketed(counted(f), 0.045, f(0.045).0);
            assert!((r - root).abs() < 1e-7, "{r} vs {root}");
            assert!(count.get() <= 8, "{} evaluations", count.get());
        }
        // The axis under ground.
        assert_eq!(bracketed(|r| (-0.01 - r, -1.0), 0.045, -0.055).to_bits(), 0);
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
