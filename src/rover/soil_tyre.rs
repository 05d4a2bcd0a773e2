//! The tyre in series with soil: the rigid model's radial elements ([`super::contact`]),
//! between the hub and the ground each bears on.
//!
//! On soil a disk's tread ring, raised δ along the wheel's up from the hub's rim, sinks into
//! the soil where it lies below the soil's surface, and the soil there is pushed down to it.
//! Each element of the disk, on its ray from the hub, meets whichever it reaches first: the
//! ring (where the ring has pushed the soil below its surface) or the soil's surface as it
//! stands (where the hub's rim reaches it and the ring does not). Its deformation is the
//! rigid model's, (R² − R_m²)/(2R), from the nearer of the two distances along its ray, and
//! its force the rigid model's element law. So:
//!
//! - an element bearing on the ring is in series with the soil under the ring; one bearing on
//!   the surface is not (the soil's own stiffness there is left out);
//! - on soil so stiff that the ring does not sink, the ring only touches the surface and every
//!   element bears on the surface: the tyre is the rigid model's, element for element, on a
//!   ridge as on the flat (the rigid limit, by construction);
//! - on a rim enveloping an asperity few elements bear, so the tyre is softer and less damped
//!   there than on the flat, as the rigid model's is (a rigid ring on the disk's whole spring
//!   and damper was stiffer and damped the asperities' blows at the full rate);
//! - the load bears where the elements carry it ([`Carried::turn`]): the ring's part along the
//!   soil's force under the ring, the surface's part along its elements' own rays. (Carried
//!   wholly along the ring's arcs, the load of elements bearing on the ground below a ring
//!   that leaned on a face ahead pushed the wheel back off the face, and on ground rough at
//!   the scale of the rays the arcs' wandering normal cost the rover energy that rigid ground
//!   does not: docs/soil.md.)

use nalgebra::Vector3;

use super::contact::{WheelContactModel, WheelPose};
use super::cull::{ContactCache, wheel_plane};
use super::ground_law::NormalLaw;
use super::soil_law::{rut_slack, surface_depth};
use crate::terrain::{Ground, Ruts, Soil};

/// One radial element of a disk that reaches the soil's surface from the hub.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreElement {
    /// Its ray from the hub, unit (world).
    ray: Vector3<f64>,
    /// cos θ and sin² θ of its angle θ from straight down in the wheel's plane.
    cos: f64,
    sin2: f64,
    /// The distance along the ray from the hub to the soil's surface as pressed, m (< R).
    to_surface: f64,
    /// The element's rate of deformation against that surface, m/s (the rigid model's ḣ).
    rate: f64,
}

/// The force the tyre carries at rest ([`DiskTyre::carried`]), N (world): that of the
/// elements bearing on the ring, and that of those bearing on the soil's surface.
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

    /// The angle, rad about `axle`, that turns the soil's normal force `soil` (the ring's
    /// sections' resultant) to where this load bears: the ring's part along the soil's force,
    /// the surface's part along its elements' own rays, as the rigid model's elements bear.
    pub fn turn(&self, soil: Vector3<f64>, axle: Vector3<f64>) -> f64 {
        let norm = soil.norm();
        if norm == 0.0 || self.on_surface == Vector3::zeros() {
            return 0.0;
        }
        let to = soil * (self.on_ring.norm() / norm) + self.on_surface;
        let (from, to) = (soil - axle * soil.dot(&axle), to - axle * to.dot(&axle));
        from.cross(&to).dot(&axle).atan2(from.dot(&to))
    }
}

/// The elements of one disk and their law, for the ring's rest.
#[derive(Debug, Clone, Copy)]
pub struct DiskTyre<'a> {
    elements: &'a [TyreElement],
    radius: f64,
    stiffness: f64,
    damping: f64,
}

/// The tyre's force on the ring at a deflection ([`DiskTyre::at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreForce {
    /// Its magnitude, N, and that magnitude's rate of change with the deflection, N/m (the
    /// stiffness of the elements bearing on the ring; those bearing on the surface do not
    /// change with it).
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
    /// (R² − t²)/(2R), from the nearer of the ring and the surface along its ray), and the
    /// ring's distance t along the ray with its rate, or `None` where the element is free.
    #[inline]
    fn deformation(&self, e: &TyreElement, deflection: f64) -> Option<(f64, (f64, f64))> {
        let r = self.radius;
        let ring = self.ring_distance(e, deflection);
        let distance = ring.0.max(e.to_surface);
        let h = (r * r - distance * distance) / (2.0 * r);
        (h > 0.0).then_some((h, ring))
    }

    /// The elastic force at `deflection`, m ≥ 0: the elements' springs along their rays.
    pub fn at(&self, deflection: f64) -> TyreForce {
        let r = self.radius;
        let (mut force, mut slope) = (Vector3::zeros(), Vector3::zeros());
        for e in self.elements {
            let Some((h, (ring, d_ring))) = self.deformation(e, deflection) else {
                continue;
            };
            force -= e.ray * (self.stiffness * h);
            if ring > e.to_surface {
                // dh/dδ = −(t/R) dt/dδ.
                slope -= e.ray * (self.stiffness * -(ring / r) * d_ring);
            }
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
    /// dampers, each element's damper at its rate against the surface, that of an element
    /// bearing on the ring at the tyre's `series` share of it (springs in series share a
    /// displacement), each element pushing only (the rigid model's law).
    pub fn carried(&self, deflection: f64, series: f64) -> Carried {
        let (mut on_ring, mut on_surface) = (Vector3::zeros(), Vector3::zeros());
        for e in self.elements {
            let Some((h, (ring, _))) = self.deformation(e, deflection) else {
                continue;
            };
            if ring > e.to_surface {
                on_ring -= e.ray * (self.stiffness * h + self.damping * e.rate * series).max(0.0);
            } else {
                on_surface -= e.ray * (self.stiffness * h + self.damping * e.rate).max(0.0);
            }
        }
        Carried {
            on_ring,
            on_surface,
        }
    }
}

impl WheelContactModel {
    /// The elements of disk `disk` that reach the soil's surface from the hub at `pose`,
    /// into `out` (cleared first): the rigid model's geometry on the original ground, each
    /// distance carried on to the surface as pressed, which lies lower by the soil's surface
    /// depth at the element's surface point (`surface_depth`, the surface the soil law
    /// bears on; ñ·e of the original ground's plane there).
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
        cache.bind(ground, self.disks);
        let Some((centre, rays)) = cache.disk_rays(ground, self, pose, (forward, up), disk) else {
            return;
        };
        for ray in rays {
            let Some(hit) = self.ray_hit(ground, pose, centre, (ray.e, ray.e_r)) else {
                continue;
            };
            let (e, cos, sin) = (ray.e, ray.cos, ray.sin);
            let pressed = surface_depth(soil, k, ruts.depth(hit.point.x, hit.point.y), slack);
            let to_surface = hit.r_m - pressed / hit.along;
            if to_surface >= r {
                continue;
            }
            out.push(TyreElement {
                ray: e,
                cos,
                sin2: sin * sin,
                to_surface,
                rate: to_surface * (1.0 / r) * hit.closing / hit.along,
            });
        }
    }

    /// A disk's tyre on `elements` ([`WheelContactModel::soil_tyre_elements`]).
    pub fn disk_tyre<'a>(&self, elements: &'a [TyreElement]) -> DiskTyre<'a> {
        let NormalLaw::Elastic { stiffness, damping } = self.law();
        DiskTyre {
            elements,
            radius: self.radius,
            stiffness,
            damping,
        }
    }
}

#[cfg(test)]
mod tests {
    use approx::assert_relative_eq;

    use super::*;
    use crate::rover::contact::tests::{W4, plane, pose};
    use crate::terrain::Heightmap;

    /// The load's turn about the axle (y) from the soil's force: none with no surface part;
    /// the surface part's own direction with no ring part; between them, the angle of their
    /// sum (ring part 30 N along the soil's force tilted 10° back, surface part 30 N straight
    /// up: the sum bisects them, 5° forward of the soil's force); the axle's components left out.
    #[test]
    fn the_load_turns_to_where_its_elements_bear() {
        let axle = Vector3::y();
        let at = |deg: f64, n: f64| {
            let a = deg.to_radians();
            Vector3::new(-a.sin(), 0.0, a.cos()) * n // tilted back by `deg` (about +y: x→ −)
        };
        let soil = at(10.0, 100.0) + Vector3::new(0.0, 7.0, 0.0);
        let only_ring = Carried {
            on_ring: at(0.0, 30.0),
            on_surface: Vector3::zeros(),
        };
        assert_relative_eq!(only_ring.turn(soil, axle), 0.0);
        let only_surface = Carried {
            on_ring: Vector3::zeros(),
            on_surface: at(-25.0, 30.0),
        };
        // From 10° back to 25° forward: 35° about +y (which turns up towards +x).
        assert_relative_eq!(
            only_surface.turn(soil, axle),
            35.0_f64.to_radians(),
            epsilon = 1e-12
        );
        let both = Carried {
            on_ring: at(0.0, 30.0),
            on_surface: at(0.0, 30.0),
        };
        assert_relative_eq!(
            both.turn(at(10.0, 100.0), axle),
            5.0_f64.to_radians(),
            epsilon = 1e-12
        );
        assert_relative_eq!(both.magnitude(), 60.0, max_relative = 1e-12);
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
            let tyre = wheel.disk_tyre(&elements);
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
    /// the rigid limit rests it) every element bears on the ground and the tyre carries the
    /// rigid model's load, δ^1.5 and all; with the ring at the hub's rim it carries nothing;
    /// between, the load rises with the ring's deflection at the stiffness it reports.
    #[test]
    fn a_ring_resting_on_level_ground_carries_the_rigid_models_load() {
        let (depth, flat) = (0.0015, plane(0.0));
        let p = pose(0.045 - depth);
        let (at_rest, _, rigid) = tyre_and_rigid(&flat, &p, depth, 1.0);
        assert!(rigid > 0.2 * W4, "{rigid}");
        assert_relative_eq!(at_rest.magnitude, rigid, max_relative = 1e-9);
        assert!(tyre_and_rigid(&flat, &p, 0.0, 1.0).0.magnitude.abs() < 1e-12);
        let (mid, h) = (0.6 * depth, 1e-7);
        let (f, up, down) = (
            tyre_and_rigid(&flat, &p, mid, 1.0).0,
            tyre_and_rigid(&flat, &p, mid + h, 1.0).0,
            tyre_and_rigid(&flat, &p, mid - h, 1.0).0,
        );
        assert!(f.magnitude > 0.0 && f.magnitude < rigid, "{f:?}");
        assert_relative_eq!(
            (up.magnitude - down.magnitude) / (2.0 * h),
            f.stiffness,
            max_relative = 1e-4
        );
    }

    /// A ridge 3 mm wide under the wheel, the rim 1 mm into it: with the ring clear of the
    /// ground the tyre carries the rigid model's load, springs and dampers, element for
    /// element; and that load is a fraction of what the disk's share of K_v, the rigid ring's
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
        let (still, _, rigid_still) = tyre_and_rigid(&ridge, &pose(0.05 - depth), 0.002, 1.0);
        assert_relative_eq!(still.magnitude, rigid_still, max_relative = 1e-9);
        assert!(still.stiffness.abs() < 1e-12);
        let (_, carried, rigid) = tyre_and_rigid(&ridge, &falling, 0.002, 1.0);
        assert!(rigid > 1.5 * rigid_still, "{rigid} vs {rigid_still}");
        assert_relative_eq!(carried, rigid, max_relative = 1e-9);
        // The rigid ring: each disk's share of K_v over the same 1 mm.
        let ring = 3000.0 * depth;
        assert!(rigid_still < 0.3 * ring, "{rigid_still} N against {ring} N");
    }
}
