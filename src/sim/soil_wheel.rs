//! One wheel's step on soil: the Wong–Reece sections ([`crate::rover::SoilSection`]), the
//! backward-Euler spin update on their shear torque, the forces on the carrier, the implicit
//! dampers from their slip slopes, and the ruts the wheel leaves.

use nalgebra::{Matrix3, Vector3};

use super::dynamics::{Damper, State, StepReport, Wrenches};
use super::model::RoverModel;
use crate::rover::{
    ContactCache, DiskTyre, MAX_DISKS, SectionLaw, Slip, SoilForces, SoilSection, TyreElement,
    WheelPose,
};
use crate::terrain::{Disk, Ground, Ruts, Soil};

/// The soil's force on the tread ring as the ring rises, from one sample: a Bekker wheel's
/// load grows as zⁿ⁺¹ᐟ² with the depth z it reaches below the soil (pressure zⁿ over a chord
/// that grows as √z), so F(δ) = F₀ ((δ_top − δ)/z₀)^(n+½), where the sample at deflection
/// `at` carried `load` and reached `reach` = z₀ below the soil, and δ_top = `at` + z₀ is
/// where the ring would leave it.
struct Ring {
    load: f64,
    reach: f64,
    exponent: f64,
    at: f64,
}

impl Ring {
    fn remaining(&self, deflection: f64) -> f64 {
        (self.at + self.reach - deflection).max(0.0)
    }

    fn force(&self, deflection: f64) -> f64 {
        let u = self.remaining(deflection) / self.reach;
        // n = 1 (most presets): u^1.5 without a general power.
        let power = if self.exponent.to_bits() == 1.5f64.to_bits() {
            u * u.sqrt()
        } else {
            u.powf(self.exponent)
        };
        self.load * power
    }

    /// −dF/dδ, N/m.
    fn stiffness(&self, deflection: f64) -> f64 {
        let u = self.remaining(deflection);
        if u > 0.0 {
            self.exponent * self.force(deflection) / u
        } else {
            0.0
        }
    }

    /// The deflection at which the tyre carries what the soil does: the root of
    /// F(δ) − T(δ) on [0, δ_top), F falling and the tyre's elastic force T rising with δ, by
    /// Newton kept inside a shrinking bracket.
    fn settle(&self, tyre: &DiskTyre) -> f64 {
        let (mut lo, mut hi) = (0.0, self.at + self.reach);
        let mut x = self.at.min(hi);
        for _ in 0..60 {
            let t = tyre.at(x);
            let g = self.force(x) - t.magnitude;
            if g > 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let slope = self.stiffness(x) + t.stiffness;
            let next = x + g / slope;
            let next = if next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
            if (next - x).abs() <= 1e-12 * (1.0 + hi) {
                return next;
            }
            x = next;
        }
        x
    }
}

/// Where the split of the slip between tread and soil is taken as found: the tread's force
/// and the soil's within this fraction of the section's load, a hundredth of the quadrature's
/// error (10⁻⁶ took a third more evaluations, for nothing the forces show).
const SPLIT_TOLERANCE: f64 = 1e-4;

/// Evaluations of the split at most. From the spin solve's prediction one or two do; a new
/// contact, whose split starts from nothing, may bisect the slip's range [−1, 1] for longer.
const SPLIT_ITERATIONS: usize = 60;

/// The tyre's tread in series with the soil's shear, for one section. The tread's law is the
/// rigid model's (Gim's, per section, at the section's load), and it carries what the soil's
/// shear carries, so the slip splits between them: the soil's x where the soil's shear force
/// share·T(x)/r equals the tread's at s − x, and sideways the soil's y where share·L(y)
/// equals the tread's at s_lat − y. Soil much stiffer in shear than the tread leaves the
/// tread's law (the rigid limit); a tread much stiffer than the soil leaves the soil's.
struct Tread<'a> {
    sec: &'a SoilSection,
    soil: &'a Soil,
    law: SectionLaw,
    /// What the section's sample is scaled by ([`SoilWheel::step`]).
    share: f64,
    radius: f64,
    /// The section's load as its disk carries it, N.
    load: f64,
}

/// The tread's split of a step's slip.
#[derive(Clone, Copy)]
struct Split {
    /// The soil's slip and lateral slip ratio.
    soil: (f64, f64),
    /// The soil's shares of a change in the slip and in the lateral slip ratio: the tread's
    /// slope over the sum of both (springs in series).
    shares: (f64, f64),
}

impl Tread<'_> {
    /// The tread's longitudinal force at tread slip `u` (positive driving), N, and its slope.
    fn longitudinal(&self, u: f64) -> (f64, f64) {
        let ((f, _), (slope, _)) = self.law.magnitudes(u.abs(), 0.0);
        (if u >= 0.0 { f } else { -f }, slope)
    }

    /// The shear torque resisting the spin at slip `s` (positive driving) and its slope in s
    /// (N·m, N·m per unit slip), with the split found at s: the soil's x and its share of a
    /// change in s. From `x`, the slip the section was sampled at (the last step's split),
    /// whose torque the sample took. The spin's backward-Euler solve linearises about it: the
    /// split must be found, not guessed, or on soil stiff in shear the spin would feel a
    /// torque the carrier's force does not match.
    fn spin_torque(&self, s: f64, x: f64) -> ((f64, f64), (f64, f64)) {
        let tolerance = SPLIT_TOLERANCE * self.load.max(0.0);
        let (share, r) = (self.share, self.radius);
        let (_, t0, d0) = self.sec.start;
        let mut torque = (t0, d0);
        let mut sampled = Some(x);
        let (x, soil_share) = series_root((-1.0, 1.0), x, tolerance, |at| {
            if sampled.take() != Some(at) {
                let f = self.sec.in_series(self.soil, at, s);
                torque = (f.torque, f.d_torque);
            }
            let (tread, tread_slope) = self.longitudinal(s - at);
            (
                share * torque.0 / r - tread,
                share * torque.1 / r,
                tread_slope,
            )
        });
        (
            (share * torque.0, share * torque.1 * soil_share),
            (x, soil_share),
        )
    }

    /// The split at slip `s` and lateral slip ratio `s_lat` ≥ 0 from a guess, and the soil's
    /// forces there (unscaled, as [`SoilSection::forces`] gives them). The two do not couple:
    /// each is solved on its own, so that one found at its guess costs no more evaluations.
    fn split(&self, s: f64, s_lat: f64, side: f64, guess: (f64, f64)) -> (SoilForces, Split) {
        let tolerance = SPLIT_TOLERANCE * self.load.max(0.0);
        let (share, r) = (self.share, self.radius);
        let mut f = SoilForces::default();
        let (x, long_share) = series_root((-1.0, 1.0), guess.0, tolerance, |x| {
            f = self.sec.in_series(self.soil, x, s);
            let (tread, tread_slope) = self.longitudinal(s - x);
            (
                share * f.torque / r - tread,
                share * f.d_torque / r,
                tread_slope,
            )
        });
        let mut side_force = (0.0, 0.0);
        let (y, lat_share) = series_root((0.0, s_lat), guess.1, tolerance, |y| {
            side_force = self.sec.lateral(self.soil, y, s, side);
            let ((_, tread), (_, tread_slope)) = self.law.magnitudes(0.0, (s_lat - y).max(0.0));
            (
                share * side_force.0 - tread,
                share * side_force.1,
                tread_slope,
            )
        });
        (f.lateral, f.d_lateral) = side_force;
        (
            f,
            Split {
                soil: (x, y),
                shares: (long_share, lat_share),
            },
        )
    }
}

/// The soil's part of a slip split between soil and tread in series, on `bracket`, from
/// `start`: `residual` gives the soil's force less the tread's at the soil's part, and the
/// soil's and the tread's slopes there (the residual increases). Newton kept inside a
/// bracket that shrinks, until the residual is within `tolerance`; returns the last point
/// evaluated and the soil's share of a change in the slip there.
fn series_root(
    (mut lo, mut hi): (f64, f64),
    start: f64,
    tolerance: f64,
    mut residual: impl FnMut(f64) -> (f64, f64, f64),
) -> (f64, f64) {
    let mut x = start.clamp(lo, hi);
    let (mut g, mut soil, mut tread) = residual(x);
    for _ in 0..SPLIT_ITERATIONS {
        if g.abs() <= tolerance {
            break;
        }
        if g > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let newton = x - g / (soil + tread);
        let next = if newton >= lo && newton <= hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        // The bracket has closed on x in floating point: nothing nearer to evaluate.
        #[allow(clippy::float_cmp)]
        if next == x {
            break;
        }
        x = next;
        (g, soil, tread) = residual(x);
    }
    (x, share_of(tread, soil))
}

/// The soil's share of a change in slip, for springs in series of slopes `tread` and `soil`
/// (N per unit slip): the tread's slope over the sum (0 where both slide).
fn share_of(tread: f64, soil: f64) -> f64 {
    if tread + soil > 0.0 {
        tread / (tread + soil)
    } else {
        0.0
    }
}

/// Samples at most, after the first, to bring the soil's sample near the ring's rest. Each
/// either raises the sample by at least the sampling margin or halves the bracket below the
/// height found clear. Four were too few on jagged ground: after a sample that missed the
/// soil, the one at the hub could end millimetres below the rest, and the rest was then the
/// power law's extrapolation over that distance (σ 12 mm brick-like fBm on stiff soil: three
/// quarters of the rests that left a rim point over 1 mm deep).
const RESAMPLES: usize = 16;

/// Where the soil law's load at the ring's rest is taken to meet the tyre's: within this
/// fraction of the two loads' mean.
const REST_TOLERANCE: f64 = 0.03;

/// Raises of the sample's sections at most in the search for the soil law's rest.
const REST_ITERATIONS: usize = 12;

/// A bracket on the ring's rest this narrow, m, ends the search: a micrometre, where the
/// load still differs (a very stiff soil), moves the ruts' press by as much.
const REST_GAP: f64 = 1e-6;

/// What a wheel's step on soil works in: the contact bounds at its tread rings and at its hub,
/// the sections, and the elements of the disk being stepped.
pub(super) struct SoilScratch<'s> {
    pub(super) cache: &'s mut ContactCache,
    pub(super) sections: &'s mut Vec<SoilSection>,
    pub(super) tyre_cache: &'s mut ContactCache,
    pub(super) elements: &'s mut Vec<TyreElement>,
    pub(super) plates: &'s mut Vec<PlatePress>,
}

/// A tyre element bearing on the soil alone, whose plate presses the ruts after the step:
/// its disk, the distance of its tip from the hub along its ray, cos θ and sin θ of its
/// angle from straight down, and its tip's depth.
#[derive(Debug, Clone, Copy)]
pub(super) struct PlatePress {
    disk: usize,
    tip: f64,
    cos: f64,
    sin: f64,
    /// Its tip's depth below the original surface, m.
    depth: f64,
}

/// A wheel on soil for one step.
pub(super) struct SoilWheel<'a> {
    pub(super) model: &'a RoverModel,
    pub(super) ground: &'a Ground<'a>,
    pub(super) soil: &'a Soil,
    pub(super) pose: &'a WheelPose,
    /// The half carrying it, and that half's centre of mass.
    pub(super) half: usize,
    pub(super) com: Vector3<f64>,
    /// The carrier's angular velocity about the axle, rad/s.
    pub(super) carrier_spin: f64,
}

/// The tread ring's rest for a step, and the soil sample its forces come from.
struct Rest {
    /// The deflection the sections were taken at, m: the rest's once they are found again
    /// there, else the sample's.
    sampled: f64,
    /// The ring's deflection at rest, m.
    deflection: f64,
    /// The sections' normal force (the load the tyre's spring meets), N (zero: no contact).
    plane: Vector3<f64>,
    /// The soil's stiffness under the ring at rest, N/m.
    stiffness: f64,
    /// The tyre's there (its elements bearing on the ring), N/m.
    tyre_stiffness: f64,
}

/// Samples the soil under one disk's tread ring at a deflection.
struct Sampler<'w, 'a> {
    wheel: &'w SoilWheel<'a>,
    disk: usize,
    /// Where the disk's sections start in the wheel's (those before are other disks').
    from: usize,
    /// The disk's tyre: its elements that reach the soil from the hub.
    tyre: DiskTyre<'w>,
    up: Vector3<f64>,
    /// The soil's part of the wheel's slip at the step's start.
    slip: f64,
    /// The wheel's slip at the step's start (the shear's kinematics, `SoilSection::in_series`).
    wheel_slip: f64,
    climb: f64,
}

impl Sampler<'_, '_> {
    /// The sections of the ring raised `deflection` m above the hub, into `sections` from
    /// `from` on (replacing the disk's last sample), with their normal force and how far they
    /// reach into the soil.
    fn sample(
        &self,
        deflection: f64,
        ruts: &Ruts,
        cache: &mut ContactCache,
        sections: &mut Vec<SoilSection>,
    ) -> (Vector3<f64>, f64) {
        let w = self.wheel;
        let ring = WheelPose {
            centre: w.pose.centre + self.up * deflection,
            ..*w.pose
        };
        let disks = self.disk..self.disk + 1;
        sections.truncate(self.from);
        w.model.wheel.disks_soil_sections(
            w.ground, w.soil, ruts, &ring, self.slip, cache, disks, sections,
        );
        self.bear(&mut sections[self.from..])
    }

    /// Each section's start: its normal load, and its shear torque at the step's starting
    /// slip with that torque's slope. Taken once a step, for the sections the step keeps (a
    /// sample the rest replaces needs only its normal force).
    fn start(&self, sections: &mut [SoilSection]) {
        for sec in sections {
            let f = sec.in_series(self.wheel.soil, self.slip, self.wheel_slip);
            let (up, forward) = sec.normal_resultant();
            sec.start = (up.hypot(forward), f.torque, f.d_torque);
        }
    }

    /// The disk's sections' normal force, the load the tyre's spring meets, and how far the
    /// deepest reaches into the soil.
    fn bear(&self, sections: &mut [SoilSection]) -> (Vector3<f64>, f64) {
        let (mut plane, mut reach) = (Vector3::zeros(), 0.0_f64);
        for sec in sections {
            sec.climb = self.climb;
            let (up, forward) = sec.normal_resultant();
            plane += sec.up * up + sec.forward * forward;
            reach = reach.max(sec.reach);
        }
        if reach > 0.0 {
            (plane, reach)
        } else {
            (Vector3::zeros(), 0.0)
        }
    }

    /// The tyre in series: a rigid tread ring, massless, on the rigid-ground model's radial
    /// elements ([`crate::rover::DiskTyre`]), so it rests where the force T(δ) of the
    /// elements bearing on it (not those bearing on the soil alone, as plates) meets the
    /// soil's under it, F_soil(δ). A tyre much stiffer than the soil
    /// leaves the soil's law; soil much stiffer than the tyre leaves the tyre's elements (the
    /// rigid limit). The soil is sampled below the predicted rest, so that the sample finds
    /// the arc however stiff the soil (on stiff soil the ring rests a micrometre deep, and
    /// so shallow an arc falls between the sectors' rays); the power law of [`Ring`] carries
    /// the load from the sample up towards the rest. A sample far below the rest (the ground
    /// fell away) is taken again nearer it, halving towards the sample while the ring finds
    /// no soil, so that the power law is not stretched; then the sample's sections are found
    /// again on the rim where the soil law carries the tyre's load ([`Self::settle_raised`]),
    /// so that the rest and the stresses are those of the arc the ring bears on.
    fn rest(
        &self,
        predicted: f64,
        ruts: &Ruts,
        cache: &mut ContactCache,
        sections: &mut Vec<SoilSection>,
    ) -> Rest {
        let w = self.wheel;
        let tyre = &self.tyre;
        let depth = w.model.wheel.soil_sample_margin();
        let mut sampled = (predicted - depth).max(0.0);
        let (mut plane, mut reach) = self.sample(sampled, ruts, cache, sections);
        // Where the ring was found clear of the soil: its rest lies below.
        let mut clear = f64::INFINITY;
        if plane == Vector3::zeros() && sampled > 0.0 {
            // The ground fell away under the ring: it extends to the hub's own position.
            clear = sampled;
            sampled = 0.0;
            (plane, reach) = self.sample(0.0, ruts, cache, sections);
        }
        if plane == Vector3::zeros() {
            self.start(&mut sections[self.from..]);
            return Rest {
                sampled,
                deflection: 0.0,
                plane,
                stiffness: 0.0,
                tyre_stiffness: 0.0,
            };
        }
        let ring_at = |at: f64, load: f64, reach: f64| Ring {
            load,
            reach,
            exponent: w.soil.n + 0.5,
            at,
        };
        let mut ring = ring_at(sampled, plane.norm(), reach);
        let mut deflection = ring.settle(tyre).min(clear);
        let mut stale = false;
        for _ in 0..RESAMPLES {
            let mut target = deflection - depth;
            if target >= clear - depth {
                target = 0.5 * (sampled + clear);
            }
            if target < sampled + depth {
                break;
            }
            let (moved, moved_reach) = self.sample(target, ruts, cache, sections);
            stale = moved == Vector3::zeros();
            if stale {
                clear = target;
            } else {
                (sampled, plane) = (target, moved);
                ring = ring_at(target, moved.norm(), moved_reach);
            }
            deflection = ring.settle(tyre).min(clear);
        }
        if stale {
            // The last sample found no soil: the sections are to be the last bearing one's.
            plane = self.sample(sampled, ruts, cache, sections).0;
        }
        let mut stiffness = ring.stiffness(deflection);
        if deflection > sampled {
            let top = (ring.at + ring.reach).min(clear);
            let sample = (sampled, plane.norm());
            // The last step's rest, carried with the hub, is nearer the soil law's than the
            // power law's is, but for a ring that was in the air.
            let first = if predicted > sampled && predicted < top {
                predicted
            } else {
                deflection
            };
            let raised = self.settle_raised(sample, first, top, ruts, sections);
            if let Some((at, load_plane, k)) = raised {
                (sampled, deflection, plane, stiffness) = (at, at, load_plane, k);
            }
        }
        self.start(&mut sections[self.from..]);
        Rest {
            sampled,
            deflection,
            plane,
            stiffness,
            tyre_stiffness: tyre.at(deflection).stiffness,
        }
    }

    /// The sample's sections (at deflection `sampled`, carrying `load`) found again on the
    /// rim where the soil law itself carries the tyre's load: false position (Illinois) on
    /// g(δ) = L(δ) − T(δ) over [`sampled`, `top`], each L the normal force of the sample's
    /// sections raised to δ ([`crate::rover::WheelContactModel::raise_soil_sections`]),
    /// from `first`, until the two loads agree within [`REST_TOLERANCE`]. The first step
    /// after `first` refits the power law of [`Ring`] where that raise bore, the later ones
    /// take the secant through the last two raises, each kept inside the bracket.
    ///
    /// Why not the power law's rest: the power law is a virgin-soil law, and at rest the
    /// ring bears mostly on soil it pressed the step before, on the stiffer reloading line,
    /// where the power law's rest left the sections carrying 0.35–3.5 times the tyre's load
    /// and the ring 7.7% deeper on `mars_gravel`'s ground (docs/soil.md). The sample's sections are raised,
    /// not sampled afresh at the ring, so that an arc the sample found a margin below is not
    /// lost between rays at the ring (the reason the earlier attempts failed the rigid
    /// limit). Returns the rest, the sections' normal force there and the soil's stiffness
    /// under the ring (the power law's, refitted there), or `None` where no raised section
    /// bears (the sample's sections are then kept).
    fn settle_raised(
        &self,
        (sampled, load): (f64, f64),
        first: f64,
        top: f64,
        ruts: &Ruts,
        sections: &mut Vec<SoilSection>,
    ) -> Option<(f64, Vector3<f64>, f64)> {
        let w = self.wheel;
        let base: Vec<SoilSection> = sections[self.from..].to_vec();
        let raise = |at: f64, sections: &mut Vec<SoilSection>| -> Option<(Vector3<f64>, f64)> {
            sections.truncate(self.from);
            sections.extend_from_slice(&base);
            let pose = WheelPose {
                centre: w.pose.centre + self.up * at,
                ..*w.pose
            };
            let rise = at - sampled;
            w.model
                .wheel
                .raise_soil_sections(
                    w.ground,
                    w.soil,
                    ruts,
                    &pose,
                    self.slip,
                    rise,
                    (sections, self.from),
                )
                .then(|| self.bear(&mut sections[self.from..]))
        };
        // g(δ) = L(δ) − T(δ) falls with δ: positive at the sample (the power law fitted
        // there meets the tyre above it), negative where the sample's arcs end.
        // Illinois: the bracket's ends with their residuals as weighed (a stale end's halved).
        let (mut lo, mut w_lo) = (sampled, load - self.tyre.at(sampled).magnitude);
        let (mut hi, mut w_hi) = (top, -self.tyre.at(top).magnitude);
        // The last raise that bore: its deflection, normal force and reach.
        let mut bore: Option<(f64, Vector3<f64>, f64)> = None;
        let mut at = first.clamp(lo, hi);
        let mut side = 0;
        // Whether the sections hold the last bearing raise's.
        let mut current = false;
        // The last evaluation, for the secant.
        let mut last: Option<(f64, f64)> = None;
        // Loads this small against a disk's share of the weight are met as well.
        let floor = w.model.mass() * crate::STANDARD_GRAVITY / (4 * w.model.wheel.disks()) as f64;
        for _ in 0..REST_ITERATIONS {
            let found = raise(at, sections);
            current = false;
            let l = found.map_or(0.0, |(p, _)| p.norm());
            let t = self.tyre.at(at).magnitude;
            let g = l - t;
            if let Some((p, reach)) = found {
                bore = Some((at, p, reach));
                current = true;
                if g.abs() <= REST_TOLERANCE * (0.5 * (l + t)).max(floor) {
                    break;
                }
            } else if t <= REST_TOLERANCE * floor {
                break;
            }
            if g > 0.0 {
                (lo, w_lo) = (at, g);
                if side == 1 {
                    w_hi *= 0.5;
                }
                side = 1;
            } else {
                (hi, w_hi) = (at, g);
                if side == -1 {
                    w_lo *= 0.5;
                }
                side = -1;
            }
            if hi - lo <= REST_GAP {
                break;
            }
            // The power law refitted where the first raise bore, then the secant through
            // the last two raises, kept inside the bracket by false position.
            let next = match (last, found) {
                (None, Some((p, reach))) => Ring {
                    load: p.norm(),
                    reach,
                    exponent: w.soil.n + 0.5,
                    at,
                }
                .settle(&self.tyre),
                // Equal residuals give no finite secant: false position then.
                (Some((a, g_a)), _) => at - g * (at - a) / (g - g_a),
                _ => f64::NAN,
            };
            last = Some((at, g));
            at = if next > lo && next < hi {
                next
            } else {
                lo + (hi - lo) * w_lo / (w_lo - w_hi)
            };
        }
        let (at, plane, reach) = bore?;
        // The sections are to be the last bearing raise's.
        if !current {
            raise(at, sections)?;
        }
        // A raise that bears reaches below the soil (`raise_soil_sections`), so reach > 0.
        let stiffness = if reach > 0.0 {
            (w.soil.n + 0.5) * plane.norm() / reach
        } else {
            0.0
        };
        Some((at, plane, stiffness))
    }
}

impl SoilWheel<'_> {
    /// Steps wheel `i`: sections, spin, forces, dampers and ruts.
    pub(super) fn step(
        &self,
        state: &mut State,
        i: usize,
        ruts: &mut Ruts,
        scratch: SoilScratch,
        (wrench, dampers, report): (&mut Wrenches, &mut Vec<Damper>, &mut StepReport),
    ) {
        let (model, pose) = (self.model, self.pose);
        let SoilScratch {
            cache,
            sections,
            tyre_cache,
            elements,
            plates,
        } = scratch;
        let dt = model.params.dt;
        let axle = pose.axle;
        let forward = axle.cross(&Vector3::z()).normalize();
        let v = pose.velocity.dot(&forward);
        let v_lat = pose.velocity.dot(&axle);
        let side = if v_lat > 0.0 {
            1.0
        } else if v_lat < 0.0 {
            -1.0
        } else {
            0.0
        };
        let tread = |spin: f64| (spin + self.carrier_spin) * model.radius;
        let spin = state.spin[i];
        let slip0 = -Slip::new(v, v_lat, tread(spin)).longitudinal;
        let up = forward.cross(&axle);
        // Each disk's tread ring deflects apart, on its own elements (as the rigid model's
        // disks comply apart): on an asperity under one disk, that disk's elements bear it.
        let disks = model.wheel.disks();
        let mut share = [0.0; MAX_DISKS];
        // Each disk's ring's own share of its sections' normal force (the rest of their
        // shear's scale is the plates' load, whose normal part bears on the tread's normal,
        // `on_plates`).
        let mut ring_share = [0.0; MAX_DISKS];
        // The plates' mean normal, where they bear (the direction of their load).
        let mut plate_normal: [Option<Vector3<f64>>; MAX_DISKS] = [None; MAX_DISKS];
        let mut lifted = [(0.0, 0.0); MAX_DISKS];
        let mut tyre = 0.0;
        let mut sinkage: f64 = 0.0;
        // The hub's rise over the tread speed, for the shear's kinematics (fixed for the step,
        // as θm is), normalised as the slip is.
        let climb =
            (pose.velocity.dot(&up) / v.abs().max(tread(spin).abs()).max(1e-3)).clamp(-1.0, 1.0);
        // The soil's part of the slip at the step's start, by disk: the last step's split.
        let previous = state.tread_split[i];
        let soil_slip0 = previous.map(|[tread, _]| (slip0 - tread).clamp(-1.0, 1.0));
        sections.clear();
        plates.clear();
        // The plates' force on the tread's normal, each taken at its disk's centre, and its
        // moment about the half's centre of mass.
        let (mut on_plates, mut plates_moment) = (Vector3::zeros(), Vector3::zeros());
        for d in 0..disks {
            model.wheel.soil_tyre_elements(
                self.ground,
                self.soil,
                ruts,
                pose,
                tyre_cache,
                d,
                elements,
            );
            let sampler = Sampler {
                wheel: self,
                disk: d,
                from: sections.len(),
                tyre: model.wheel.disk_tyre(elements, axle),
                up,
                slip: soil_slip0[d],
                wheel_slip: slip0,
                climb,
            };
            // The ring rests on the ground while the hub moves: its deflection is predicted
            // from where it was in the world, less the hub's rise since the last step.
            // (Predicted from the hub it would be lifted off the ground with the hub, and the
            // load would chatter.)
            let predicted = (state.tyre_deflection[i][d] - pose.velocity.dot(&up) * dt).max(0.0);
            let rest = sampler.rest(predicted, ruts, cache, sections);
            let soil_up = rest.plane.norm();
            // The elements' dampers see the hub's approach to the ground, those bearing on
            // the ring the tyre's share of it as springs in series share a displacement (all
            // of it on rigid ground: the rigid model's c ḣ).
            let both = rest.stiffness + rest.tyre_stiffness;
            // Neither stiff (a ring that rests where the soil lets go): the tyre's own.
            let series = if both > 0.0 {
                rest.stiffness / both
            } else {
                1.0
            };
            let carried = sampler.tyre.carried(rest.deflection, series);
            tyre += carried.magnitude();
            on_plates += carried.on_surface;
            plate_normal[d] = carried.on_surface.try_normalize(0.0);
            let disk_centre = pose.centre + axle * model.wheel.disk_offset(d);
            plates_moment += (disk_centre - self.com).cross(&carried.on_surface);
            if soil_up > 0.0 {
                // The sections' shear carries the whole load's (the plates' shear taken at
                // the ring's mobilisation, as the tread's law takes a section's), their normal
                // stresses the ring's own.
                share[d] = carried.magnitude() / soil_up;
                ring_share[d] = carried.on_ring.norm() / soil_up;
            }
            // The patch's front: the front-most plate's footprint, where it lies ahead of the
            // ring's arcs, is where the soil under them began to slip.
            let mut front = f64::NEG_INFINITY;
            for e in sampler.tyre.plates(rest.deflection) {
                front = front.max(e.theta() + model.wheel.half_sector());
                let (cos, sin) = e.angle();
                plates.push(PlatePress {
                    disk: d,
                    tip: e.tip(),
                    cos,
                    sin,
                    depth: e.depth(),
                });
                // Vertical: on a face of α it overstates the sinkage along the normal by
                // 1/cos α (the arcs' is taken along it, below).
                sinkage = sinkage.max(e.depth());
            }
            let mut moved = false;
            for sec in &mut sections[sampler.from..] {
                moved |= sec.shear_from(front);
            }
            if moved {
                sampler.start(&mut sections[sampler.from..]);
            }
            state.tyre_deflection[i][d] = rest.deflection;
            lifted[d] = (rest.deflection, rest.sampled);
        }
        // Each section's tread, at the section's load as its disk carries it, with its share
        // of the wheel's tread stiffness.
        let wheel_load: f64 = (sections.iter())
            .map(|sec| (share[sec.disk] * sec.start.0).max(0.0))
            .sum();
        let treads: Vec<Tread> = sections
            .iter()
            .map(|sec| {
                let share = share[sec.disk];
                let load = share * sec.start.0;
                Tread {
                    sec,
                    soil: self.soil,
                    law: SectionLaw::new(&model.tyre, load, wheel_load),
                    share,
                    radius: model.radius,
                    load,
                }
            })
            .collect();
        // The shear torque on the spin (resisting forward spin) and its slope in spin, at
        // the step's starting slip, split between tread and soil from the last step's split.
        let [d_long0, _] = Slip::with_rates(v, v_lat, tread(spin)).1;
        let mut predicted = Vec::with_capacity(treads.len());
        let (mut tau, mut slope) = (0.0, 0.0);
        for t in &treads {
            let ((torque, d_torque), prediction) = t.spin_torque(slip0, soil_slip0[t.sec.disk]);
            predicted.push(prediction);
            // s = −S_t: ∂s/∂v_w = −∂S_t/∂v_w, and ∂v_w/∂ω = R.
            tau -= torque;
            slope += d_torque * d_long0[2] * model.radius;
        }
        let motor = state.motor_torque[i];
        let new_spin = spin + dt * (motor + tau) / (model.spin_inertia - dt * slope.min(0.0));
        let v_w = tread(new_spin);
        let (slip, [d_long, d_lat]) = Slip::with_rates(v, v_lat, v_w);
        let mut damping = Matrix3::zeros();
        // The wheel turns about the hub: the carrier sheds the moments about the hub's axle.
        let centre = pose.centre;
        let (s1, s_lat) = (-slip.longitudinal, slip.lateral);
        for (tr, &(x0, soil_share)) in treads.iter().zip(&predicted) {
            let (sec, share) = (tr.sec, tr.share);
            // The split at the new slip, from the spin solve's prediction of it.
            let guess = (
                x0 + soil_share * (s1 - slip0),
                s_lat * previous[sec.disk][1],
            );
            let (f, split) = tr.split(s1, s_lat, side, guess);
            state.tread_split[i][sec.disk] = [
                s1 - split.soil.0,
                if s_lat > 0.0 {
                    split.soil.1 / s_lat
                } else {
                    previous[sec.disk][1]
                },
            ];
            let (long_share, lat_share) = split.shares;
            let (up_s, forward_s) = (sec.up, sec.forward);
            // The arc's normal stresses and its shear in the wheel's plane: the ring's own
            // share bears on the arc; the plates' share of the shear (their load's, at the
            // ring's mobilisation) bears on the plates' tread, turned from the arc's normal to
            // theirs (`plate_normal`), as their normal load bears along it (`on_plates`).
            let (normal_up, normal_forward) = sec.normal_resultant();
            let normal = up_s * normal_up + forward_s * normal_forward;
            let shear = up_s * (f.up - normal_up) + forward_s * (f.forward - normal_forward);
            let mut force =
                (normal + shear) * ring_share[sec.disk] - axle * (f.lateral * side) * share;
            if let Some(to) = plate_normal[sec.disk] {
                let from = normal.try_normalize(0.0).unwrap_or(up_s);
                let (t_from, t_to) = (axle.cross(&from), axle.cross(&to));
                force += (t_to * shear.dot(&t_from) + to * shear.dot(&from))
                    * (share - ring_share[sec.disk]);
            }
            // The carrier takes the force but not its moment about the axle: the shear's
            // torque turns the wheel (above), the motor's reaction closes the balance.
            wrench.force[self.half] += force;
            wrench.torque[self.half] += (sec.point - self.com).cross(&force)
                - axle * (sec.point - centre).cross(&force).dot(&axle);
            // ∂F_fwd/∂v = −(∂F_fwd/∂s)(∂S_t/∂v); the damper is the force's fall with speed.
            let c_long = (share * f.d_forward * long_share * d_long[0]).max(0.0);
            let c_lat = (share * f.d_lateral * lat_share * d_lat[1]).max(0.0);
            damping += forward_s * forward_s.transpose() * c_long + axle * axle.transpose() * c_lat;
            // The sample lies below the ring's rest by the difference in deflection; depths
            // are vertical, sinkage is along the ground's normal (on a face of α, a vertical
            // depth is 1/cos α of the rim's sinkage into it).
            let (deflection, sampled) = lifted[sec.disk];
            let vertical = sec.sinkage - (deflection - sampled);
            sinkage = sinkage.max(vertical * sec.normal.cos());
        }
        if !sections.is_empty() {
            dampers.push(Damper {
                half: self.half,
                point: centre,
                c: damping,
            });
        }
        // The plates' force, at the disks' centres: as for the arcs, the carrier takes no
        // moment about the axle (on the tread's normal a plate's push misses the hub by
        // little; the shear's torque is the spin's).
        wrench.force[self.half] += on_plates;
        wrench.torque[self.half] += plates_moment;
        self.press(ruts, (sections, plates), up, (&lifted, &ring_share));
        wrench.torque[self.half] -= axle * motor;
        report.wheel_load[i] = tyre;
        report.wheel_sinkage[i] = sinkage;
        report.wheel_slip[i] = (v_w - v) / v_w.abs().max(v.abs()).max(1e-3);
        report.motor_power += motor * new_spin;
        state.spin[i] = new_spin;
    }

    /// Presses into the ruts each section's arc, from its disk's ring at rest (`lifted`: each
    /// disk's deflection along `up`, and where it was sampled) where the ring carries load of
    /// its own (`ring_share`), and each plate's footprint at its tip's depth (one sinkage, a
    /// Bekker plate's): the disk's width by its element's arc, θ ± half the rays' spacing.
    fn press(
        &self,
        ruts: &mut Ruts,
        (sections, plates): (&[SoilSection], &[PlatePress]),
        up: Vector3<f64>,
        (lifted, ring_share): (&[(f64, f64)], &[f64]),
    ) {
        let wheel = &self.model.wheel;
        let axle = self.pose.axle;
        let slice = wheel.width() / wheel.disks() as f64;
        let r = wheel.radius();
        for sec in sections.iter().filter(|sec| ring_share[sec.disk] > 0.0) {
            let c = self.pose.centre + up * lifted[sec.disk].0 + axle * wheel.disk_offset(sec.disk);
            let disk = Disk {
                centre: [c.x, c.y, c.z],
                radius: r,
                width: slice,
                axle: [axle.x, axle.y, axle.z],
            };
            ruts.press(
                self.ground.map(),
                &disk,
                (r * sec.exit.sin(), r * sec.entry.sin()),
            );
        }
        // A plate's footprint: its element's arc, θ ± half the rays' spacing, seen from above,
        // 2 t cos θ sin(Δθ/2) along the track, the disk's width across.
        let sin_h = wheel.half_sector().sin();
        let forward = axle.cross(&Vector3::z()).normalize();
        let along = [forward.x, forward.y];
        for p in plates {
            let c = self.pose.centre
                + axle * wheel.disk_offset(p.disk)
                + (forward * p.sin - up * p.cos) * p.tip;
            ruts.press_plate(
                self.ground.map(),
                [c.x, c.y],
                along,
                (p.tip * p.cos.abs() * sin_h, 0.5 * slice),
                p.depth,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rover::{ContactCache, Joint, Preset, TyreParams};
    use crate::sim::dynamics::{StepReport, Wrenches};
    use crate::terrain::{Disk, Heightmap};

    /// Runs `f` with a sampler of disk `disk` of `model`'s wheel at `pose` on `ground`, its
    /// elements found as a step finds them, and a fresh contact cache.
    fn with_sampler<R>(
        (model, ground, ruts): (&RoverModel, &Ground, &Ruts),
        pose: &WheelPose,
        (disk, up): (usize, Vector3<f64>),
        f: impl FnOnce(&Sampler, &mut ContactCache) -> R,
    ) -> R {
        let soil = ground.soil().expect("soil");
        let wheel = SoilWheel {
            model,
            ground,
            soil,
            pose,
            half: 0,
            com: Vector3::zeros(),
            carrier_spin: 0.0,
        };
        let mut elements = Vec::new();
        let (mut cache, mut tyre_cache) = (ContactCache::default(), ContactCache::default());
        model.wheel.soil_tyre_elements(
            ground,
            soil,
            ruts,
            pose,
            &mut tyre_cache,
            disk,
            &mut elements,
        );
        let sampler = Sampler {
            wheel: &wheel,
            disk,
            from: 0,
            tyre: model.wheel.disk_tyre(&elements, pose.axle),
            up,
            slip: 0.0,
            wheel_slip: 0.0,
            climb: 0.0,
        };
        f(&sampler, &mut cache)
    }

    /// In its own rut the ring rests where the soil law carries the tyre's load: on level
    /// gravel pressed 3 mm by the disk the step before, the sections found at the rest bear
    /// the tyre's load within the search's tolerance. The virgin-soil power law fitted to the
    /// sample a margin below (the rest until 2026-12-24) sinks the ring deeper, where they
    /// bear more than the tyre: the soil it reloads is stiffer than virgin soil.
    #[test]
    fn in_its_own_rut_the_ring_rests_where_the_soil_law_carries_the_tyre() {
        let (d, p) = Preset::PaperD90.build(Joint::Free);
        let model = RoverModel::new(&d, &p);
        let (n, dx) = (201, 0.0025);
        let map =
            Heightmap::new(n, n, (dx, dx), (-0.25, -0.25), vec![0.0; n * n]).expect("a valid map");
        let soil = Soil::preset("gravel").expect("a preset");
        let ground = Ground::new(&map).with_soil(Some(soil));
        let mut ruts = Ruts::new(&ground);
        let r = model.wheel.radius();
        let disk = model.wheel.disks() / 2;
        let slice = model.wheel.width() / model.wheel.disks() as f64;
        let pressed = 0.003;
        ruts.press(
            &map,
            &Disk {
                centre: [0.0, 0.0, r - pressed],
                radius: r,
                width: slice,
                axle: [0.0, 1.0, 0.0],
            },
            (-0.3 * r, 0.3 * r),
        );
        // (6 mm under, the tyre's elements bear on the rut alone, as plates on its reloading
        // line, and the ring carries nothing.)
        for below in [0.002, 0.004] {
            // The hub `below` m under the ring that sits at the rut's bottom.
            let pose = WheelPose {
                centre: Vector3::new(0.0, 0.0, r - pressed - below),
                axle: Vector3::y(),
                velocity: Vector3::zeros(),
                angular_velocity: Vector3::zeros(),
            };
            with_sampler(
                (&model, &ground, &ruts),
                &pose,
                (disk, Vector3::z()),
                |sampler, cache| {
                    let mut sections = Vec::new();
                    let rest = sampler.rest(below, &ruts, cache, &mut sections);
                    let (load, tyre) = (
                        rest.plane.norm(),
                        sampler.tyre.at(rest.deflection).magnitude,
                    );
                    assert!(tyre > 0.1, "{below}: the tyre carries {tyre} N");
                    assert!(
                        (load - tyre).abs() <= REST_TOLERANCE * 0.5 * (load + tyre),
                        "{below}: the soil carries {load:.3} N at the rest, the tyre {tyre:.3} N"
                    );
                    // The power law's rest from the same sample, and what the sections found there bear.
                    let sampled = below - model.wheel.soil_sample_margin();
                    let (plane, reach) = sampler.sample(sampled, &ruts, cache, &mut sections);
                    let ring = Ring {
                        load: plane.norm(),
                        reach,
                        exponent: soil.n + 0.5,
                        at: sampled,
                    };
                    let at = ring.settle(&sampler.tyre);
                    let raised = WheelPose {
                        centre: pose.centre + Vector3::z() * at,
                        ..pose
                    };
                    assert!(model.wheel.raise_soil_sections(
                        &ground,
                        &soil,
                        &ruts,
                        &raised,
                        0.0,
                        at - sampled,
                        (&mut sections, 0)
                    ));
                    // The reloading line is stiffer than the virgin one: the power law sinks the ring
                    // too deep, where the sections bear more than the tyre (1.6–2.0 times here).
                    let power_law =
                        sampler.bear(&mut sections).0.norm() / sampler.tyre.at(at).magnitude;
                    assert!(
                        power_law > 1.3 && rest.deflection > at,
                        "{below}: the power law's rest {:.4} mm bears {power_law:.3} of the tyre's \
                 load, the soil law's is {:.4} mm",
                        1e3 * at,
                        1e3 * rest.deflection
                    );
                },
            );
        }
    }

    /// The middle disk's section of the D90 wheel with its bottom `depth` m into level `soil`
    /// and its start forces taken at zero slip, with the share that makes it carry `load` N.
    fn level_section(soil: &Soil, depth: f64, load: f64) -> (SoilSection, f64) {
        let (d, p) = Preset::PaperD90.build(Joint::Free);
        let model = RoverModel::new(&d, &p);
        let (n, dx) = (201, 0.0025);
        let map =
            Heightmap::new(n, n, (dx, dx), (-0.25, -0.25), vec![0.0; n * n]).expect("a valid map");
        let ground = Ground::new(&map).with_soil(Some(*soil));
        let ruts = Ruts::new(&ground);
        let pose = WheelPose {
            centre: Vector3::new(0.0, 0.0, model.wheel.radius() - depth),
            axle: Vector3::y(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        let (mut cache, mut out) = (ContactCache::default(), Vec::new());
        model
            .wheel
            .soil_sections(&ground, soil, &ruts, &pose, 0.0, &mut cache, &mut out);
        let mut sec = out[model.wheel.disks() / 2];
        let f = sec.in_plane(soil, 0.0);
        sec.start = (f.up, f.torque, f.d_torque);
        (sec, load / f.up)
    }

    /// The tread in series with the soil's shear is two springs in series: where the soil is
    /// far stiffer in shear than the tread (the rigid limit's soil under a tread a thousand
    /// times softer than Table 2's), the tread takes the slip and the section carries the
    /// tread's force; where the tread is far stiffer (ten thousand times, on gravel), the soil
    /// takes it and the section carries the soil's force; between, the two forces agree at
    /// the split, and the soil's share of a change in slip, the tread's slope over the sum, is
    /// what a finite difference of the split gives, along the track and across it.
    #[test]
    fn the_tread_in_series_takes_the_slip_where_it_is_the_softer() {
        let (d, p) = Preset::PaperD90.build(Joint::Free);
        let tyre = RoverModel::new(&d, &p).tyre;
        let scaled = |by: f64| TyreParams {
            longitudinal_stiffness: by * tyre.longitudinal_stiffness,
            lateral_stiffness: by * tyre.lateral_stiffness,
            ..tyre
        };
        let (stiff, gravel) = (
            Soil::rigid_limit(),
            Soil::preset("gravel").expect("a preset"),
        );
        let r = d.wheel_diameter / 2.0;
        let load = 2.0; // a disk's share of the D90 wheel's 10 N
        let tread_on = |soil: &Soil, params: &TyreParams, depth: f64| {
            let (sec, share) = level_section(soil, depth, load);
            (sec, SectionLaw::new(params, load, load), share)
        };
        let (s, s_lat) = (0.05, 0.04);
        for (soil, params, depth, tread_takes) in [
            (&stiff, &scaled(1e-3), 1e-5, true),
            (&gravel, &scaled(1e4), 1e-3, false),
        ] {
            let (sec, law, share) = tread_on(soil, params, depth);
            let tread = Tread {
                sec: &sec,
                soil,
                law,
                share,
                radius: r,
                load,
            };
            let (f, split) = tread.split(s, s_lat, 1.0, (0.0, 0.0));
            let (x, y) = split.soil;
            let ((long, lat), _) = tread.law.magnitudes(s - x, s_lat - y);
            // The two agree at the split.
            assert!(
                (share * f.torque / r - long).abs() <= 1e-4 * load,
                "{soil:?}"
            );
            assert!((share * f.lateral - lat).abs() <= 1e-4 * load, "{soil:?}");
            if tread_takes {
                assert!(
                    x.abs() < 0.02 * s && y < 0.02 * s_lat,
                    "soil's part {x}, {y}"
                );
            } else {
                assert!(
                    s - x < 0.01 * s && s_lat - y < 0.01 * s_lat,
                    "tread's {}",
                    s - x
                );
            }
        }
        // Between: the tread on gravel whose K is a thirtieth of the preset's, so that the two
        // are of a stiffness (the preset's leaves the tread a twentieth of the slip), and the
        // shares against a finite difference.
        let firm = Soil {
            shear_modulus: 1e-4,
            shear_modulus_lateral: 1e-4,
            ..gravel
        };
        let (sec, law, share) = tread_on(&firm, &tyre, 1e-3);
        let tread = Tread {
            sec: &sec,
            soil: &firm,
            law,
            share,
            radius: r,
            load,
        };
        // The split is found to 1e-4 of the load, a few µ of slip: h well above that.
        let h = 1e-3;
        let at = |s: f64, s_lat: f64| tread.split(s, s_lat, 1.0, (s, s_lat)).1;
        let mid = at(s, s_lat);
        let (up, down) = (at(s + h, s_lat + h), at(s - h, s_lat - h));
        let (dx, dy) = (
            (up.soil.0 - down.soil.0) / (2.0 * h),
            (up.soil.1 - down.soil.1) / (2.0 * h),
        );
        assert!(
            mid.soil.0 > 0.2 * s && s - mid.soil.0 > 0.2 * s,
            "{:?}",
            mid.soil
        );
        assert!(
            (dx - mid.shares.0).abs() < 0.02 * mid.shares.0,
            "{dx} vs {:?}",
            mid.shares
        );
        assert!(
            (dy - mid.shares.1).abs() < 0.02 * mid.shares.1,
            "{dy} vs {:?}",
            mid.shares
        );
    }

    /// The wheel's force from one step on `ground` (soil) at `pose`, at rest with no spin.
    fn stepped_force(model: &RoverModel, ground: &Ground, pose: &WheelPose) -> Vector3<f64> {
        let soil = ground.soil().expect("soil");
        let wheel = SoilWheel {
            model,
            ground,
            soil,
            pose,
            half: 0,
            com: pose.centre,
            carrier_spin: 0.0,
        };
        let mut state = State::at_rest(pose.centre, 0.0);
        let mut ruts = Ruts::new(ground);
        let (mut cache, mut tyre_cache) = (ContactCache::default(), ContactCache::default());
        let (mut sections, mut elements) = (Vec::new(), Vec::new());
        let mut wrench = Wrenches::default();
        let mut report = StepReport::default();
        wheel.step(
            &mut state,
            0,
            &mut ruts,
            SoilScratch {
                cache: &mut cache,
                sections: &mut sections,
                tyre_cache: &mut tyre_cache,
                elements: &mut elements,
                plates: &mut Vec::new(),
            },
            (&mut wrench, &mut Vec::new(), &mut report),
        );
        wrench.force[0]
    }

    /// A wheel on level ground with a steep face cutting its front (σ 12 mm brick-like fBm
    /// stalled the rigid-limit rover against such faces): the ring, which can only rise along
    /// the wheel's up, clears the bottom to lean on the face, while most elements bear on the
    /// level ground below it. On soil as stiff as the rigid ground, nearly frictionless (so
    /// that the forces are the normal ones), the wheel is pushed as the rigid model pushes it:
    /// up by the level ground and back by the face. (With the load of the elements bearing on
    /// the level ground carried along the ring's arc on the face, it was pushed back three
    /// times as hard as up, 32° off.)
    #[test]
    fn the_load_of_elements_bearing_below_a_ring_on_a_face_bears_where_they_are() {
        let (d, p) = Preset::PaperD90.build(Joint::Fixed);
        let model = RoverModel::new(&d, &p);
        let r = model.wheel.radius();
        // Level until x = 0.03 m, then rising 3 in 1 (a 72° face) to a plateau 60 mm up.
        let (n, dx, origin) = (241, 0.001, (-0.12, -0.12));
        let z = (0..n * n)
            .map(|k| {
                let x = origin.0 + (k % n) as f64 * dx;
                (3.0 * (x - 0.03)).clamp(0.0, 0.06)
            })
            .collect();
        let map = Heightmap::new(n, n, (dx, dx), origin, z).expect("a valid map");
        let soil = Soil {
            friction: 0.01_f64.atan(),
            ..Soil::rigid_limit()
        };
        // The hub 3 mm lower than the rim resting on the level ground.
        let pose = WheelPose {
            centre: Vector3::new(0.0, 0.0, r - 0.003),
            axle: Vector3::y(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        let rigid_ground = Ground::new(&map);
        let mut rigid = Vec::new();
        let mut cache = ContactCache::default();
        model
            .wheel
            .sections(&rigid_ground, &pose, &mut cache, &mut rigid);
        let expected: Vector3<f64> = rigid.iter().map(|s| s.force).sum();
        // Both contacts bear: the face pushes back, the level ground up.
        assert!(
            expected.z > 0.0 && expected.x < -0.2 * expected.z,
            "{expected:?}"
        );
        let on_soil = stepped_force(&model, &Ground::new(&map).with_soil(Some(soil)), &pose);
        let angle = on_soil.angle(&expected).to_degrees();
        assert!(
            angle < 3.0 && (on_soil.norm() / expected.norm() - 1.0).abs() < 0.05,
            "soil {on_soil:?} against rigid {expected:?}: {angle:.1}° apart"
        );
    }

    /// A ring whose up leans 15° uphill on a face rising 3 in 1 across the track: raising it
    /// relieves its depth at 0.19 of the rise (cos 15° − 3 sin 15°), where the power law of
    /// [`Ring`] assumes all of it, so each sample's rest lies short and the sample is taken
    /// again, more than four times before it lies within two margins of the rest. Stopped
    /// after four, as before, the ring rested 16 mm up where 26 mm clears the face: 2 mm
    /// deep in soil stiff enough to bear its load a micrometre deep.
    #[test]
    fn a_ring_leaning_into_a_steep_face_rests_on_the_face_not_inside_it() {
        let (d, p) = Preset::PaperD90.build(Joint::Free);
        let model = RoverModel::new(&d, &p);
        let (n, dx, origin) = (241, 0.0025, (-0.3, -0.3));
        let z = (0..n * n)
            .map(|k| 3.0 * (origin.1 + (k / n) as f64 * dx))
            .collect();
        let map = Heightmap::new(n, n, (dx, dx), origin, z).expect("a valid map");
        let soil = Soil::rigid_limit();
        let ground = Ground::new(&map).with_soil(Some(soil));
        let ruts = Ruts::new(&ground);
        // Axle (0, cos ρ, −sin ρ): forward +x, up (0, sin ρ, cos ρ), leaning up the face.
        let lean = 15f64.to_radians();
        let axle = Vector3::new(0.0, lean.cos(), -lean.sin());
        let forward = axle.cross(&Vector3::z()).normalize();
        let up = forward.cross(&axle);
        let r = model.wheel.radius();
        // The middle disk's rim bottom 5 mm into the face; its depth at θ is r cos θ ·
        // (cos ρ − 3 sin ρ) less the hub's height.
        let relief = lean.cos() - 3.0 * lean.sin();
        let pose = WheelPose {
            centre: Vector3::new(0.0, 0.0, relief * r - 0.005),
            axle,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        let disk = model.wheel.disks() / 2;
        let rest = with_sampler(
            (&model, &ground, &ruts),
            &pose,
            (disk, up),
            |sampler, cache| sampler.rest(0.0, &ruts, cache, &mut Vec::new()),
        );
        // The middle disk's line is the hub's; its rim, raised to the rest, against the face.
        let centre = pose.centre + up * rest.deflection;
        let deepest = (0..=600)
            .map(|q| {
                let theta = -1.5 + 3.0 * f64::from(q) / 600.0;
                let p = centre + (forward * theta.sin() - up * theta.cos()) * r;
                map.height(p.x, p.y) - p.z
            })
            .fold(f64::NEG_INFINITY, f64::max);
        let margin = model.wheel.soil_sample_margin();
        // Clearing 5 mm at 0.19 of the rise takes 26 mm; the spring then bears 16 N.
        assert!(
            (rest.deflection - 0.005 / relief).abs() < 2.0 * margin / relief,
            "rest {:.2} mm",
            1e3 * rest.deflection
        );
        // The sample lies within two margins below the rest, and the rest is the sample's.
        assert!(
            deepest < 2.0 * margin,
            "{:.3} mm deep at rest (margin {:.3} mm)",
            1e3 * deepest,
            1e3 * margin
        );
    }
}
