//! The tyre in series with soil: the rigid model's radial elements ([`super::contact`]),
//! between the hub and the ground each bears on.
//!
//! On soil a disk's tread ring, raised δ along the wheel's up from the hub's rim, sinks into
//! the soil where it lies below the soil's surface, and the soil there is pushed down to it.
//! Each element of the disk, on its ray from the hub, bears on whichever lies farther out
//! along its ray: the ring (where the ring has pushed the soil below where the element alone
//! would rest) or the soil under the element's own tip. Its deformation is the rigid model's,
//! (R² − t²)/(2R), from that distance t along its ray, and its force the rigid model's element
//! law. So:
//!
//! - an element bearing on the ring is in series with the soil under the ring, and the ring
//!   rests where the soil's force under it equals the force of *its own* elements
//!   ([`DiskTyre::at`]): it presses its ruts under the load it carries, no more;
//! - an element bearing on the soil alone (the flattened patch's flanks, the ground below a
//!   ring that leans on a face) is a Bekker plate in series with its spring: its footprint
//!   A (the disk's width by the rays' spacing on the rim), the soil's pressure p(z) under it
//!   on the soil law's loading and reloading lines, its tip where its spring's force equals
//!   A p ([`TyreElement::tip`]); the soil takes the part of its push normal to the deformed
//!   tread there ([`DiskTyre::carried`]), and its sinkage presses the ruts under its
//!   footprint. Every newton of the load does its own compaction work, so on level soil the
//!   motors pay for the ruts whoever presses them (docs/soil.md, *The tyre's elements as
//!   plates on the soil*);
//! - on soil so stiff that neither sinks, every element bears on the surface: the tyre
//!   carries the rigid model's load on the flat and on a ridge, on the tread's normal where
//!   the rigid model's elements push along their rays (on a face the two differ: the rigid
//!   limit, docs/soil.md);
//! - on a rim enveloping an asperity few elements bear, so the tyre is softer and less damped
//!   there than on the flat, as the rigid model's is.

use std::f64::consts::TAU;

use nalgebra::Vector3;

use super::contact::{WheelContactModel, WheelPose};
use super::cull::{ContactCache, wheel_plane};
use super::ground_law::NormalLaw;
use super::soil_law::{law_depth, pressure, pressure_slope, rut_slack, surface_depth};
use crate::terrain::{Ground, Ruts, Soil};

/// Iterations of the plate's rest at most ([`Plate::rest`]): Newton kept inside a halving
/// bracket, which from the surface takes a few halvings and then two or three Newton steps.
const PLATE_ITERATIONS: usize = 60;

/// Where the plate's rest is taken as found: the tip moved less than this, m (a nanometre,
/// a millionth of the least deformation a tyre's spring carries a load on).
const PLATE_TOLERANCE: f64 = 1e-9;

/// One radial element of a disk that reaches the soil's surface from the hub.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreElement {
    /// Its ray from the hub, unit (world).
    ray: Vector3<f64>,
    /// Its sector, and its angle from straight down, rad in (−π, π] (the elements are kept
    /// in the order of their angles).
    sector: usize,
    angle: f64,
    /// cos θ, sin θ and sin² θ of its angle θ from straight down in the wheel's plane,
    /// forward positive.
    cos: f64,
    sin: f64,
    sin2: f64,
    /// The distance along the ray from the hub to where its tip rests on the soil alone, m
    /// (< R): its plate's rest ([`Plate::rest`]).
    tip: f64,
    /// The depth of that tip below the original surface, m (vertical).
    depth: f64,
    /// The element's share of the hub's approach to the soil, where it bears alone: the
    /// soil's stiffness under its plate over the sum of both (springs in series share a
    /// displacement; 1 on soil that does not yield), for its damper.
    series: f64,
    /// The element's rate of deformation against the surface it meets, m/s (the rigid
    /// model's ḣ).
    rate: f64,
}

impl TyreElement {
    /// The distance along its ray from the hub to its tip resting on the soil alone, m.
    pub fn tip(&self) -> f64 {
        self.tip
    }

    /// cos θ and sin θ of its angle θ from straight down, forward positive.
    pub fn angle(&self) -> (f64, f64) {
        (self.cos, self.sin)
    }

    /// Its angle from straight down, rad, forward positive.
    pub fn theta(&self) -> f64 {
        self.angle
    }

    /// The depth of its tip below the original surface, m (vertical).
    pub fn depth(&self) -> f64 {
        self.depth
    }
}

/// A Bekker plate in series with an element's spring, on its ray: the spring of stiffness
/// `stiffness` from the rim at `radius`, the plate of footprint `area` on the soil whose
/// pressure at a vertical depth d is the soil law's (virgin line, or reloading line below the
/// law's pressed depth `z_max`), the ray meeting the original surface at `r_m` from the hub
/// and sinking `slope` m below it a metre along it.
struct Plate<'a> {
    soil: &'a Soil,
    k: f64,
    z_max: f64,
    r_m: f64,
    slope: f64,
    radius: f64,
    stiffness: f64,
    area: f64,
}

impl Plate<'_> {
    /// The vertical depth below the original surface of the ray's point `t` from the hub.
    fn depth(&self, t: f64) -> f64 {
        (t - self.r_m) * self.slope
    }

    /// The soil's stiffness under the plate at `t`, N/m along the ray.
    fn soil_stiffness(&self, t: f64) -> f64 {
        self.area * pressure_slope(self.soil, self.k, self.depth(t), self.z_max) * self.slope
    }

    /// Where the tip rests, from the surface `from` (< R): the root of the spring's force
    /// less the plate's, K(R² − t²)/(2R) − A p(d(t)), on [from, R], which falls with t from
    /// the spring's whole force (the soil bears nothing at its surface) to −A p(d(R)) ≤ 0.
    /// Returns the tip and the soil's stiffness there.
    fn rest(&self, from: f64) -> (f64, f64) {
        let (r, k_e) = (self.radius, self.stiffness);
        let (mut lo, mut hi) = (from, r);
        let mut t = from;
        for _ in 0..PLATE_ITERATIONS {
            let d = self.depth(t);
            let g = k_e * (r * r - t * t) / (2.0 * r)
                - self.area * pressure(self.soil, self.k, d, self.z_max);
            if g > 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            let slope = k_e * t / r + self.soil_stiffness(t);
            let newton = t + g / slope;
            let next = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let moved = (next - t).abs();
            t = next;
            if moved <= PLATE_TOLERANCE {
                break;
            }
        }
        (t, self.soil_stiffness(t))
    }
}

/// The force the tyre carries at rest ([`DiskTyre::carried`]), N (world): that of the
/// elements bearing on the ring (along their rays), and that of those bearing on the soil
/// alone (on the deformed tread's normal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Carried {
    /// See the type.
    pub on_ring: Vector3<f64>,
    /// See the type.
    pub on_surface: Vector3<f64>,
}

impl Carried {
    /// The load's magnitude, N.
    pub fn magnitude(&self) -> f64 {
        (self.on_ring + self.on_surface).norm()
    }
}

/// The elements of one disk and their law, for the ring's rest.
#[derive(Debug, Clone, Copy)]
pub struct DiskTyre<'a> {
    elements: &'a [TyreElement],
    radius: f64,
    stiffness: f64,
    damping: f64,
    /// The wheel's axle (unit) and its sectors: the rays between the elements' neighbours.
    axle: Vector3<f64>,
    sectors: usize,
}

/// The ring's elements' force at a deflection ([`DiskTyre::at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreForce {
    /// Its magnitude, N, and that magnitude's rate of change with the deflection, N/m.
    pub magnitude: f64,
    /// See `magnitude`.
    pub stiffness: f64,
}

impl DiskTyre<'_> {
    /// The distance from the hub along an element's ray to the ring raised `deflection`,
    /// and its rate of change with the deflection: the ring is the rim's circle centred
    /// `deflection` up the wheel's plane, t = √(R² − δ² sin²θ) − δ cos θ.
    #[inline]
    fn ring_distance(&self, e: &TyreElement, deflection: f64) -> (f64, f64) {
        let root = (self.radius * self.radius - deflection * deflection * e.sin2).sqrt();
        (
            root - deflection * e.cos,
            -e.cos - deflection * e.sin2 / root,
        )
    }

    /// An element's deformation with the ring raised `deflection` (the rigid model's,
    /// (R² − t²)/(2R), from the farther of the ring and its own tip along its ray), the
    /// ring's distance t along the ray with its rate, and whether it bears on the ring; or
    /// `None` where the element is free.
    #[inline]
    fn deformation(&self, e: &TyreElement, deflection: f64) -> Option<(f64, (f64, f64), bool)> {
        let r = self.radius;
        let ring = self.ring_distance(e, deflection);
        let on_ring = ring.0 > e.tip;
        let distance = if on_ring { ring.0 } else { e.tip };
        let h = (r * r - distance * distance) / (2.0 * r);
        (h > 0.0).then_some((h, ring, on_ring))
    }

    /// The elastic force of the elements bearing on the ring at `deflection`, m ≥ 0: the
    /// load the soil under the ring must carry for the ring to rest there.
    pub fn at(&self, deflection: f64) -> TyreForce {
        let r = self.radius;
        let (mut force, mut slope) = (Vector3::zeros(), Vector3::zeros());
        for e in self.elements {
            let Some((h, (ring, d_ring), true)) = self.deformation(e, deflection) else {
                continue;
            };
            force -= e.ray * (self.stiffness * h);
            // dh/dδ = −(t/R) dt/dδ.
            slope -= e.ray * (self.stiffness * -(ring / r) * d_ring);
        }
        let magnitude = force.norm();
        TyreForce {
            magnitude,
            stiffness: if magnitude > 0.0 {
                force.dot(&slope) / magnitude
            } else {
                0.0
            },
        }
    }

    /// The force the tyre carries at rest at `deflection`, N: the elements' springs and
    /// dampers, each element's damper at its rate against the surface, at the soil's share
    /// of it under what it bears on (the ring's `series` for those on the ring, its plate's
    /// for those on the soil alone; springs in series share a displacement), each element
    /// pushing only (the rigid model's law). An element on the ring bears along its ray (the
    /// ring's own load, which the soil's force under the ring then carries); one on the soil
    /// alone bears on a frictionless contact with the tyre's deformed tread, which takes the
    /// part of its push normal to the tread there (`DiskTyre::tread_normal`): the soil
    /// under a flattened patch is pushed straight down, not along the rays, so that each
    /// plate's force does the work of pressing its rut and no more.
    pub fn carried(&self, deflection: f64, series: f64) -> Carried {
        let (mut on_ring, mut on_surface) = (Vector3::zeros(), Vector3::zeros());
        for (i, e) in self.elements.iter().enumerate() {
            let Some((h, _, ring)) = self.deformation(e, deflection) else {
                continue;
            };
            let share = if ring { series } else { e.series };
            let force = (self.stiffness * h + self.damping * e.rate * share).max(0.0);
            if ring {
                on_ring -= e.ray * force;
            } else {
                let normal = self.tread_normal(i, deflection);
                on_surface += normal * (force * (-e.ray.dot(&normal)).max(0.0));
            }
        }
        Carried {
            on_ring,
            on_surface,
        }
    }

    /// The unit normal of the tyre's deformed tread at element `i` (in the wheel's plane,
    /// pointing out of the soil towards the hub): perpendicular to the chord through its
    /// neighbours' tread points, an element's neighbour on a sector where none bears being
    /// the free rim there. On the undeformed rim this is the element's ray reversed (the
    /// rigid model's direction); under a patch flattened on level ground, straight up.
    fn tread_normal(&self, i: usize, deflection: f64) -> Vector3<f64> {
        // Where the tread lies along an element's ray: at the ring or at its tip, whichever
        // it bears on (the farther).
        let distance = |o: &TyreElement| {
            let ring = self.ring_distance(o, deflection).0;
            if ring > o.tip { ring } else { o.tip }
        };
        let e = &self.elements[i];
        let n = self.sectors;
        let spacing = TAU / n as f64;
        // The tangent along increasing θ: d(ray)/dθ = ray × axle.
        let tangent = e.ray.cross(&self.axle);
        let neighbour = |step: isize| -> Vector3<f64> {
            let sector = (e.sector as isize + step).rem_euclid(n as isize) as usize;
            let j = i as isize + step;
            if let Some(other) = usize::try_from(j).ok().and_then(|j| self.elements.get(j))
                && other.sector == sector
            {
                return other.ray * distance(other).min(self.radius);
            }
            let (sin, cos) = (spacing * step as f64).sin_cos();
            (e.ray * cos + tangent * sin) * self.radius
        };
        let chord = neighbour(1) - neighbour(-1);
        // Perpendicular to the chord in the plane, towards the hub (against the ray).
        let normal = self.axle.cross(&chord);
        let normal = if normal.dot(&e.ray) > 0.0 {
            -normal
        } else {
            normal
        };
        let length = normal.norm();
        if length > 0.0 {
            normal / length
        } else {
            -e.ray
        }
    }

    /// The elements that bear on the soil alone with the ring raised `deflection`: their
    /// plates press the ruts.
    pub fn plates(&self, deflection: f64) -> impl Iterator<Item = &TyreElement> {
        self.elements
            .iter()
            .filter(move |e| matches!(self.deformation(e, deflection), Some((_, _, false))))
    }
}

impl WheelContactModel {
    /// The elements of disk `disk` that reach the soil's surface from the hub at `pose`,
    /// into `out` (cleared first), each with its plate's rest: the rigid model's geometry on
    /// the original ground, each distance carried on to the surface as pressed, which lies
    /// lower by the soil's surface depth at the element's surface point (`surface_depth`,
    /// the surface the soil law bears on; ñ·e of the original ground's plane there), and on
    /// into the soil to where the element's spring and the plate under its tip agree.
    #[allow(clippy::too_many_arguments)]
    pub fn soil_tyre_elements(
        &self,
        ground: &Ground,
        soil: &Soil,
        ruts: &Ruts,
        pose: &WheelPose,
        cache: &mut ContactCache,
        disk: usize,
        out: &mut Vec<TyreElement>,
    ) {
        out.clear();
        let (forward, up) = wheel_plane(pose.axle);
        let r = self.radius;
        let k = soil.modulus(self.width);
        let slack = rut_slack(ground, r);
        let NormalLaw::Elastic { stiffness, .. } = self.law();
        // The disk's width by the rays' spacing on the rim.
        let area = self.width / self.disks as f64 * r * (TAU / self.rays.len() as f64);
        cache.bind(ground, self.disks);
        let Some((centre, rays)) = cache.disk_rays(ground, self, pose, (forward, up), disk) else {
            return;
        };
        for ray in rays {
            let Some(hit) = self.ray_hit(ground, pose, centre, (ray.e, ray.e_r)) else {
                continue;
            };
            let (e, cos, sin) = (ray.e, ray.cos, ray.sin);
            let pressed = ruts.depth(hit.point.x, hit.point.y);
            // The vertical depth a metre along the ray (`along` = ñ·e < 0).
            let slope = -hit.along;
            let to_surface = hit.r_m + surface_depth(soil, k, pressed, slack) / slope;
            if to_surface >= r {
                continue;
            }
            let plate = Plate {
                soil,
                k,
                z_max: law_depth(pressed, slack),
                r_m: hit.r_m,
                slope,
                radius: r,
                stiffness,
                area,
            };
            let (tip, soil_stiffness) = plate.rest(to_surface);
            let both = soil_stiffness + stiffness * tip / r;
            out.push(TyreElement {
                ray: e,
                sector: ray.sector,
                angle: self.angles[ray.sector],
                cos,
                sin,
                sin2: sin * sin,
                tip,
                depth: plate.depth(tip),
                series: if both > 0.0 {
                    soil_stiffness / both
                } else {
                    1.0
                },
                rate: tip * (1.0 / r) * hit.closing / hit.along,
            });
        }
        out.sort_unstable_by(|a, b| a.angle.total_cmp(&b.angle));
    }

    /// A disk's tyre on `elements` ([`WheelContactModel::soil_tyre_elements`]).
    pub fn disk_tyre<'a>(&self, elements: &'a [TyreElement], axle: Vector3<f64>) -> DiskTyre<'a> {
        let NormalLaw::Elastic { stiffness, damping } = self.law();
        DiskTyre {
            elements,
            radius: self.radius,
            stiffness,
            damping,
            axle,
            sectors: self.rays.len(),
        }
    }

    /// Half the angle between two neighbouring rays, rad: a plate's footprint spans its
    /// element's angle ± this.
    pub fn half_sector(&self) -> f64 {
        0.5 * TAU / self.rays.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use approx::assert_relative_eq;

    use super::*;
    use crate::rover::contact::tests::{W4, plane, pose};
    use crate::terrain::Heightmap;

    /// A plate on level virgin soil (n = 1, the ray straight down): the spring's force
    /// K(R² − t²)/(2R) equals A k (t − r_m), a quadratic in t whose root is the tip's rest,
    /// on soil as soft as `gravel` and a hundred times stiffer; the soil's stiffness at the
    /// rest is A k. On the reloading line (the soil pressed deeper before) the tip sinks by
    /// the unloading modulus instead, and stays above the old depth.
    #[test]
    fn a_plate_rests_where_its_spring_and_the_soil_carry_the_same_load() {
        let (r, k_e, area, r_m) = (0.04, 2000.0, 1.4e-5, 0.034);
        let soil = Soil {
            k_c: 0.0,
            k_phi: 3e7,
            ..Soil::rigid_limit()
        };
        let plate = |k: f64, z_max: f64| Plate {
            soil: &soil,
            k,
            z_max,
            r_m,
            slope: 1.0,
            radius: r,
            stiffness: k_e,
            area,
        };
        let k = 3e7;
        for k in [k, 100.0 * k] {
            let (tip, stiffness) = plate(k, 0.0).rest(r_m);
            // (K/2R) t² + A k t − (K R/2 + A k r_m) = 0.
            let (a, b, c) = (k_e / (2.0 * r), area * k, -(k_e * r / 2.0 + area * k * r_m));
            let exact = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
            assert_relative_eq!(tip, exact, epsilon = 1e-9);
            assert_relative_eq!(stiffness, area * k, max_relative = 1e-12);
            assert!(tip > r_m && tip < r, "{tip}");
        }
        // Pressed 5 mm before (the law's depth), rebounded to where the unloading line's
        // pressure is nil: the tip rests on the stiffer reloading line, above the old depth.
        let z_max = 0.005;
        let surface = z_max - k * z_max / soil.unload_modulus;
        let (reload, reload_stiffness) = plate(k, z_max).rest(r_m + surface);
        assert!(reload > r_m + surface && reload < r_m + z_max, "{reload}");
        assert_relative_eq!(
            reload_stiffness,
            area * soil.unload_modulus,
            max_relative = 1e-12
        );
    }

    /// The wheel of the contact tests: 90 mm, 5 disks of 72 sectors, K 3000 N/m, c 200 N·s/m.
    fn wheel() -> WheelContactModel {
        WheelContactModel::new(0.09, 0.055, 5, 72, 3000.0, 200.0, W4)
    }

    /// The tyre's elastic load at the hub `p` with each disk's ring raised `deflection`, its
    /// stiffness, the load it carries with its dampers at `series`, and the rigid model's load
    /// on the same ground (soil in the rigid limit: the surface stands where the map is).
    fn tyre_and_rigid(
        map: &Heightmap,
        p: &WheelPose,
        deflection: f64,
        series: f64,
    ) -> (TyreForce, f64, f64) {
        let wheel = wheel();
        let soil = Soil::rigid_limit();
        let ground = Ground::new(map).with_soil(Some(soil));
        let ruts = Ruts::new(&ground);
        let mut cache = ContactCache::default();
        let mut elements = Vec::new();
        let mut elastic = TyreForce {
            magnitude: 0.0,
            stiffness: 0.0,
        };
        let mut carried = 0.0;
        for disk in 0..wheel.disks() {
            wheel.soil_tyre_elements(&ground, &soil, &ruts, p, &mut cache, disk, &mut elements);
            let tyre = wheel.disk_tyre(&elements, p.axle);
            let f = tyre.at(deflection);
            elastic.magnitude += f.magnitude;
            elastic.stiffness += f.stiffness;
            carried += tyre.carried(deflection, series).magnitude();
        }
        let mut sections = Vec::new();
        let rigid_ground = Ground::new(map);
        wheel.sections(
            &rigid_ground,
            p,
            &mut ContactCache::default(),
            &mut sections,
        );
        let rigid = sections.iter().map(|s| s.force.norm()).sum();
        (elastic, carried, rigid)
    }

    /// On level ground, the hub 1.5 mm low: with the ring raised to the ground (where soil in
    /// the rigid limit rests it) every element bears on the ground as a plate, and the tyre
    /// carries the rigid model's load, δ^1.5 and all, straight up (the flattened tread's
    /// normal); with the ring at the hub's rim the elements bear on it, and carry nothing;
    /// between, the ring's own elements' load rises with its deflection at the stiffness it
    /// reports.
    #[test]
    fn a_ring_resting_on_level_ground_carries_the_rigid_models_load() {
        let (depth, flat) = (0.0015, plane(0.0));
        let p = pose(0.045 - depth);
        let (at_rest, carried_rest, rigid) = tyre_and_rigid(&flat, &p, depth, 1.0);
        assert!(rigid > 0.2 * W4, "{rigid}");
        // The plates sink F/(A k) ≈ 0.1 µm into soil this stiff, a ten-thousandth of the
        // elements' deformation: the load is the rigid model's within 10⁻³. None bears on
        // the ring, which lies on the surface while their tips lie that much below it.
        assert_relative_eq!(carried_rest, rigid, max_relative = 1e-3);
        assert!(at_rest.magnitude.abs() < 1e-12, "{at_rest:?}");
        let (free, carried_free, _) = tyre_and_rigid(&flat, &p, 0.0, 1.0);
        assert!(free.magnitude.abs() < 1e-12 && carried_free.abs() < 1e-12);
        let (mid, h) = (0.6 * depth, 1e-7);
        let (f, up, down) = (
            tyre_and_rigid(&flat, &p, mid, 1.0).0,
            tyre_and_rigid(&flat, &p, mid + h, 1.0).0,
            tyre_and_rigid(&flat, &p, mid - h, 1.0).0,
        );
        assert!(f.magnitude > 0.0 && f.magnitude < rigid, "{f:?}");
        let (_, both, _) = tyre_and_rigid(&flat, &p, mid, 1.0);
        assert!(both > f.magnitude && both < rigid, "{both}");
        assert_relative_eq!(
            (up.magnitude - down.magnitude) / (2.0 * h),
            f.stiffness,
            max_relative = 1e-4
        );
    }

    /// A ridge 3 mm wide under the wheel, the rim 1 mm into it: with the ring clear of the
    /// ground the tyre carries the rigid model's load, springs and dampers (its magnitude:
    /// each element's push taken along the tread's normal, which on the ridge's crest is
    /// nearly its ray); and that load is a fraction of what the disk's share of K_v, the rigid ring's
    /// spring, carried at the same depth (the tyre enveloping the ridge).
    #[test]
    fn on_a_ridge_the_tyre_is_the_rigid_models_and_softer_than_a_ring_on_its_spring() {
        let (n, dx) = (401, 0.0005);
        let z = (0..n * n)
            .map(|k| {
                let x = (k % n) as f64 * dx - 0.1;
                0.005 * (-(x / 0.0015).powi(2)).exp()
            })
            .collect();
        let ridge = Heightmap::new(n, n, (dx, dx), (-0.1, -0.1), z).expect("a valid map");
        let depth = 0.001;
        let falling = WheelPose {
            velocity: Vector3::new(0.0, 0.0, -0.05),
            ..pose(0.045 + 0.005 - depth)
        };
        let (still, carried_still, rigid_still) =
            tyre_and_rigid(&ridge, &pose(0.05 - depth), 0.002, 1.0);
        // Every element bears on the ridge as a plate, none on the ring; their tips sink a
        // few nanometres into soil this stiff (10⁻⁵ of the load).
        assert!(still.magnitude.abs() < 1e-12 && still.stiffness.abs() < 1e-12);
        assert_relative_eq!(carried_still, rigid_still, max_relative = 1e-5);
        let (_, carried, rigid) = tyre_and_rigid(&ridge, &falling, 0.002, 1.0);
        assert!(rigid > 1.5 * rigid_still, "{rigid} vs {rigid_still}");
        assert_relative_eq!(carried, rigid, max_relative = 1e-5);
        // The rigid ring: each disk's share of K_v over the same 1 mm.
        let ring = 3000.0 * depth;
        assert!(rigid_still < 0.3 * ring, "{rigid_still} N against {ring} N");
    }
}
