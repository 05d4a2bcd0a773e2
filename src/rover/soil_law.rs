//! The wheel–soil law: a rigid wheel on Bekker–Wong soil, per contact section (Wong & Reece
//! 1967; Wong, *Theory of Ground Vehicles*, ch. 2; Ishigami et al. 2007 for the lateral part).
//!
//! **Geometry.** The broad phase is the rigid ground's ([`super::ContactCache`]): the soil's
//! surface lies at or below the original heights, so a sector that cannot reach those cannot
//! reach the soil. Each disk's candidate sectors are tested against the soil as pressed so far
//! ([`Ruts`]): a rim point at depth d below the original surface, where the node has been
//! pressed to z_max, bears pressure
//!
//! ```text
//! p = k zⁿ                       d ≥ z_max (virgin loading, k = k_c/b + k_φ)
//! p = k z_maxⁿ − k_u (z_max − d)  d < z_max (the unloading/reloading line), ≥ 0
//! ```
//!
//! A run of contiguous sectors that bear pressure is a section; its entry angle θ₁ and exit
//! angle θ₂ are where the bearing ends, found on the rim between sectors by false position.
//! A wheel over a ridge has several sections, each with its own θ₁, θ₂ (the law is applied
//! per section, as if each were a wheel of its own arc). An arc narrower than the rays'
//! spacing (a rim on a sharp asperity) falls between them; each disk also looks for its last
//! sample's arcs where they were ([`ContactCache`] keeps their angles), so that an arc once
//! found is not lost while it bears.
//!
//! **Stresses (Wong–Reece).** θm = θn + (a0 + a1 s)(θ₁ − θn), where θn is the original
//! ground's normal under the arc (0 on level ground, Wong–Reece's own form; α on a slope of
//! α, so a wheel going downhill bears as one on the level does; never ahead of the arc's
//! middle, where no plane puts it: see [`ground_normal_angle`]). In front of θm the normal
//! stress is the pressure at the rim point; behind it, the pressure at the front angle
//! θ₁ − (θ − θ₂)/(θm − θ₂)·(θ₁ − θm). Shear follows Janosi–Hanamoto,
//! τ = (c + σ tan φ)(1 − e^(−|j|/K)) sign j, with
//! j(θ) = r[(θ₁ − θ) − (1 − s)(sin θ₁ − sin θ) + q(cos θ₁ − cos θ)], the rim's slip on the soil
//! from entry to θ for a hub moving forward at (1 − s)rω and upward at q·rω (q = 0 is Wong's
//! level-ground form; on a slope of α rolled along, the q term makes j the level form in the
//! slope's frame, where without it a wheel rolling uphill would see a phantom slip),
//! and sideways τ_y with j_y = r(θ₁ − θ)·S_lat (Ishigami's j_y with the lateral slip ratio of
//! [`Slip`]). Forces on the wheel, per disk of width b_d:
//!
//! ```text
//! F_up = r b_d ∫ (σ cos θ + τ sin θ) dθ,   F_fwd = r b_d ∫ (τ cos θ − σ sin θ) dθ,
//! T = r² b_d ∫ τ dθ (resisting the spin),  F_lat = r b_d ∫ τ_y dθ + bulldozing,
//! ```
//!
//! each a 6-point Gauss–Legendre rule on [θm, θ₁] whose nodes, mapped affinely onto [θ₂, θm],
//! carry the same normal stress behind θm — so the rear region needs no surface lookups.
//! Bulldozing (the soil a sideways-moving wheel pushes with its sidewall) is Rankine's passive
//! resistance over the leading edge disk's chord, mobilised as the side shear is.
//!
//! **Per step.** The geometry and θm are fixed for the step, at the slip the step starts
//! with; the spin solve then varies the slip in the shear alone, with the exact derivatives
//! of F_fwd and T in s (θm's dependence on s is left out of the linearisation only).

use nalgebra::Vector3;

use super::contact::{MAX_RAY_RISE, WheelContactModel, WheelPose};
use super::cull::{ContactCache, wheel_plane};
use crate::terrain::{Ground, Ruts, Soil};

/// Gauss–Legendre nodes and weights on [−1, 1], 6 points (exact for degree 11).
const GAUSS: [(f64, f64); 6] = [
    (-0.932_469_514_203_152, 0.171_324_492_379_170),
    (-0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691),
    (0.238_619_186_083_196_9, 0.467_913_934_572_691),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170),
];

/// Iterations of false position (Illinois) for an arc's end, each one surface lookup, then a
/// last interpolation. From a 10° bracket, 4 left the entry angle 1° off (sinkage 2.5% and
/// torque 7% off an independent quadrature); 8 agree with it to 0.1%.
const END_ITERATIONS: usize = 8;

/// Where false position stops early: the rim point within this of the soil's surface, m. At
/// the arc's end the rim meets the soil at an angle β, its depth changing by r sin β per
/// radian (2 mm at β = 2.6°: a 45 mm wheel sunk 0.05 mm on level soil), so 0.1 µm there is
/// under 5e-5 rad, a few hundredths of a percent of so small an entry angle. (1 nm cost
/// three-quarters of an iteration more per end, for nothing the forces show.)
const END_TOLERANCE: f64 = 1e-7;

/// How far past the last sample's end the search for an end looks first, rad: about twice
/// how far an end moves in a step (a hub at 0.1 m/s moves 50 µm in 0.5 ms, 1.1e-3 rad of a
/// 45 mm rim).
const HINT_STEP: f64 = 2e-3;

/// sin and cos of a rim angle: the Taylor series to x¹⁷ and x¹⁸ where |x| ≤ π/2 (contact
/// angles lie there: rays never rise above the hub), within 5e-14 of the exact values and
/// cheaper than libm's general sincos; libm's beyond.
#[inline]
pub(crate) fn rim_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > std::f64::consts::FRAC_PI_2 {
        return x.sin_cos();
    }
    let x2 = x * x;
    // 1/k! for the odd and even k.
    const S: [f64; 8] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    const C: [f64; 9] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        -1.0 / 6_402_373_705_728_000.0,
    ];
    // Horner in x² (plain products: without a target FMA, mul_add is a libm call).
    let s = S.iter().rev().fold(0.0_f64, |acc, &k| acc * x2 + k);
    let c = C.iter().rev().fold(0.0_f64, |acc, &k| acc * x2 + k);
    (x + x * x2 * s, 1.0 + x2 * c)
}

/// zⁿ for z > 0, without a general power where n = 1 (the common case, and a third of the
/// soil law's time through `powf`).
#[inline]
fn pow_n(z: f64, n: f64) -> f64 {
    // Exactly 1, as a preset or a file gives it: the identity, not a power.
    if n.to_bits() == 1f64.to_bits() {
        z
    } else {
        (n * z.ln()).exp()
    }
}

/// The soil's pressure on a rim point `d` m below the original surface where the soil has
/// been pressed to `z_max`, Pa (module docs).
#[inline]
pub fn pressure(soil: &Soil, k: f64, d: f64, z_max: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    if d >= z_max {
        k * pow_n(d, soil.n)
    } else {
        (k * pow_n(z_max, soil.n) - soil.unload_modulus * (z_max - d)).max(0.0)
    }
}

/// The rate of [`pressure`] with the depth `d`, Pa/m: the virgin line's k n dⁿ⁻¹, the
/// unloading line's k_u where it bears, 0 above the soil.
#[inline]
pub(super) fn pressure_slope(soil: &Soil, k: f64, d: f64, z_max: f64) -> f64 {
    if d <= 0.0 {
        0.0
    } else if d >= z_max {
        soil.n * k * pow_n(d, soil.n) / d
    } else if pressure(soil, k, d, z_max) > 0.0 {
        soil.unload_modulus
    } else {
        0.0
    }
}

/// How far above the pressed depth the rebounded surface lies, m: `z_max` less its spring-back.
#[inline]
fn rebounded(soil: &Soil, k: f64, z_max: f64) -> f64 {
    if z_max <= 0.0 {
        0.0
    } else {
        (z_max - k * pow_n(z_max, soil.n) / soil.unload_modulus).max(0.0)
    }
}

/// How far the ruts' bilinear surface may lie below the rim of radius `radius` that pressed
/// it, between the nodes of `ground`'s grid, m: (grid step)²/(4r), twice the chord sag of a
/// circle of radius r over one step. A rim point within it of its pressed depth is still
/// loading virgin soil, so interpolation never puts a loading point on the stiff unloading
/// line.
pub(super) fn rut_slack(ground: &Ground, radius: f64) -> f64 {
    let m = ground.map();
    m.dx().max(m.dy()).powi(2) / (4.0 * radius)
}

/// The soil's pressed depth as its pressure law reads it, m: the node's depth `pressed` less
/// the slack ([`rut_slack`]).
#[inline]
pub(super) fn law_depth(pressed: f64, slack: f64) -> f64 {
    (pressed - slack).max(0.0)
}

/// How far below the original surface the soil's surface lies where it was pressed to
/// `pressed`, m: the rebounded depth of the law's pressed depth, where its unloading line's
/// pressure falls to zero. The bearing test, the stresses and the tyre's elements all take
/// this one surface, so that a rim point bears exactly where its pressure is positive.
/// (Taken from `pressed` itself, the bearing test put the surface of a rut deeper than the
/// law's zero of pressure: on gravel an arc's end in a rut bore up to 15 kPa, and a section whose
/// deepest sampled point lay in the rut left a raise while the rest of its arc bore,
/// 2026-12-24.)
#[inline]
pub(super) fn surface_depth(soil: &Soil, k: f64, pressed: f64, slack: f64) -> f64 {
    rebounded(soil, k, law_depth(pressed, slack))
}

/// One node of a section's quadrature: angle, weight (r·b_d·dθ, m²), normal stress (Pa).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Node {
    theta: f64,
    sin: f64,
    cos: f64,
    weight: f64,
    sigma: f64,
}

/// One wheel–soil contact section, its geometry and stresses fixed for the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoilSection {
    /// Disk index.
    pub disk: usize,
    /// Entry angle θ₁ and exit angle θ₂, rad from straight down, forward positive.
    pub entry: f64,
    /// See `entry`.
    pub exit: f64,
    /// The angle of maximum stress θm, rad.
    pub peak: f64,
    /// The original ground's normal under the arc θn, rad, in [θ₂, θ₁] (0 on level ground).
    pub normal: f64,
    /// The deepest rim point's depth below the original surface, m.
    pub sinkage: f64,
    /// The stress-weighted contact point, m (world).
    pub point: Vector3<f64>,
    /// The wheel plane's up (towards the axle from the bottom) and forward directions.
    pub up: Vector3<f64>,
    /// See `up`.
    pub forward: Vector3<f64>,
    /// Rankine passive resistance over the disk's chord, N (edge disks only, else 0).
    bulldozing: f64,
    /// +1 for the left edge disk, −1 for the right, 0 inside (±2: a one-disk wheel, both).
    edge: i8,
    radius: f64,
    tan_phi: f64,
    /// sin θ₁ and cos θ₁.
    entry_sin_cos: (f64, f64),
    /// Where the soil under the arc began to be sheared, rad (≥ θ₁), with its sin and cos:
    /// the entry of the contact patch the arc is part of ([`SoilSection::shear_from`]).
    shear_entry: f64,
    shear_entry_sin_cos: (f64, f64),
    nodes: [Node; 2 * GAUSS.len()],
    /// The hub's speed along `up` over the tread speed, v_u/(rω): the shear's kinematics
    /// (0 for a hub that neither rises nor sinks, as on a rig). Set by the caller for the
    /// step; [`WheelContactModel::soil_sections`] leaves it 0.
    pub climb: f64,
    /// How far the arc's deepest rim point lies below the soil's surface as pressed, m: the
    /// wheel, raised by this much, would leave the soil (for the tyre in series).
    pub reach: f64,
    /// The angle of that deepest rim point (of those the section sampled), rad: where the
    /// next sample looks for the arc if no ray finds it.
    pub probe: f64,
    /// The section's normal load (its normal stresses' resultant, N), the shear's torque
    /// resisting forward spin and that torque's slope in s at the slip θm was placed at
    /// (N·m, N·m): set by the caller, for the tread's load and the spin solve.
    pub start: (f64, f64, f64),
}

/// A section's forces at a slip, in the wheel plane's frame, and their slopes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SoilForces {
    /// Along `up`, N.
    pub up: f64,
    /// Along `forward`, N (drawbar pull).
    pub forward: f64,
    /// Sideways, N, opposing the sideways motion (≥ 0).
    pub lateral: f64,
    /// The shear's torque resisting forward spin, N·m.
    pub torque: f64,
    /// ∂forward/∂s and ∂torque/∂s at this slip.
    pub d_forward: f64,
    /// See `d_forward`.
    pub d_torque: f64,
    /// ∂lateral/∂S_lat.
    pub d_lateral: f64,
}

/// The wheel's motion as its slip `s` gives it (positive driving, normalised as
/// [`crate::rover::Slip`] is, by the larger of the hub's speed v and the tread's v_w = rω):
/// (ν, 1/ŵ), the hub's speed and the tread's over that larger one. Driving, ν = 1 − s and
/// ŵ = 1; braking, ν = 1 and ŵ = 1 + s, floored at 10⁻³ for a locked wheel (whose shear is
/// fully mobilised either way).
#[inline]
fn motion(s: f64) -> (f64, f64) {
    if s >= 0.0 {
        (1.0 - s, 1.0)
    } else {
        (1.0, 1.0 / (1.0 + s).max(1e-3))
    }
}

impl SoilSection {
    /// Janosi–Hanamoto at node `n` for the soil's part `x` of the wheel's slip, the wheel
    /// moving as `motion` gives: the shear stress and its slope in x.
    ///
    /// The shear displacement is the slip velocity integrated over the time a soil point
    /// spends under the rim, dt = −dθ/ω: j = ∫(v_s − v cos θ − v_u sin θ) dθ/ω from θ to θ₁,
    /// with v_s = v + x·V the tread's speed where it meets the soil (the tread in series
    /// takes the rest of the slip), V the speed the slip is normalised by. Over r that is
    /// [(ν + x)(θ₁ − θ) − ν(sin θ₁ − sin θ) + (v_u/V)(cos θ₁ − cos θ)]/ŵ. With no tread
    /// slip (x = s) driving, it is Wong–Reece's (θ₁ − θ) − (1 − s)(sin θ₁ − sin θ); braking,
    /// their skid's (θ₁ − θ) − (sin θ₁ − sin θ)/(1 + s). (Until 2026-12-24 the driving form
    /// served braking too, which mobilised a skidding wheel's shear over 1 + s of the
    /// displacement: 80% at s = −0.2.)
    #[inline]
    fn shear(&self, soil: &Soil, n: &Node, x: f64, (nu, inv_w): (f64, f64)) -> (f64, f64) {
        let r = self.radius;
        let (sin1, cos1) = self.shear_entry_sin_cos;
        let inv_k = 1.0 / soil.shear_modulus;
        let arc = self.shear_entry - n.theta;
        let dj = r * inv_w * arc; // ∂j/∂x
        let j = r * inv_w * ((nu + x) * arc - nu * (sin1 - n.sin) + self.climb * (cos1 - n.cos));
        let strength = soil.cohesion + n.sigma * self.tan_phi;
        let e = (-j.abs() * inv_k).exp();
        (strength * (1.0 - e) * j.signum(), strength * e * inv_k * dj)
    }

    /// Takes the soil under the arc to have been sheared from `entry` on (rad, where it lies
    /// ahead of the arc's own entry θ₁): the front of a deflected tyre's contact patch, whose
    /// plates bear on the soil ahead of the ring's arc ([`crate::rover::DiskTyre`]). Soil
    /// under the arc has then slipped under the plates first, as under a rigid wheel it
    /// slips from θ₁ on. Returns whether it moved.
    pub fn shear_from(&mut self, entry: f64) -> bool {
        if entry > self.shear_entry {
            self.shear_entry = entry;
            self.shear_entry_sin_cos = entry.sin_cos();
            true
        } else {
            false
        }
    }

    /// The forces at slip `s` (positive driving, [−1, 1]) and lateral slip ratio `s_lat` ≥ 0,
    /// all of both in the soil (no tread in series), with bulldozing included when the edge
    /// disk leads the sideways motion `side` (±1).
    pub fn forces(&self, soil: &Soil, s: f64, s_lat: f64, side: f64) -> SoilForces {
        let mut out = self.in_plane(soil, s);
        (out.lateral, out.d_lateral) = self.lateral(soil, s_lat, s, side);
        out
    }

    /// The forces in the wheel's plane at slip `s` (positive driving, [−1, 1]), all of it in
    /// the soil: those of [`SoilSection::forces`] but the lateral ones, left 0.
    pub fn in_plane(&self, soil: &Soil, s: f64) -> SoilForces {
        self.in_series(soil, s, s)
    }

    /// The same with the soil taking part `x` of the wheel's slip `s` (the tread in series
    /// the rest), the slopes in x at that s.
    pub fn in_series(&self, soil: &Soil, x: f64, s: f64) -> SoilForces {
        let r = self.radius;
        let motion = motion(s);
        let mut out = SoilForces::default();
        for n in &self.nodes {
            if n.weight == 0.0 {
                continue;
            }
            let (sin, cos) = (n.sin, n.cos);
            let (tau, d_tau) = self.shear(soil, n, x, motion);
            out.up += n.weight * (n.sigma * cos + tau * sin);
            out.forward += n.weight * (tau * cos - n.sigma * sin);
            out.torque += n.weight * r * tau;
            out.d_forward += n.weight * d_tau * cos;
            out.d_torque += n.weight * r * d_tau;
        }
        out
    }

    /// The normal stresses' resultant along `up` and `forward`, N: what the tyre's radial
    /// spring meets. The shear's part is the tread's, in series with it, as on rigid ground
    /// the spring carries the normal force and the tread's law the tangential one. (Taken
    /// with the shear at the step's starting slip, the resultant's direction swung with the
    /// sign of the shear on soil stiff in shear, and the tyre's damper along it with it.)
    pub fn normal_resultant(&self) -> (f64, f64) {
        self.nodes.iter().fold((0.0, 0.0), |(up, forward), n| {
            let load = n.weight * n.sigma;
            (up + load * n.cos, forward - load * n.sin)
        })
    }

    /// The lateral force at the soil's lateral slip ratio `s_lat` ≥ 0 (normalised as the
    /// wheel's slip `s` is) and its slope in s_lat, N: the side shear, and bulldozing when
    /// the edge disk leads the sideways motion `side` (±1). A soil point under the rim at θ
    /// has moved sideways v_lat·(θ₁ − θ)/ω: j_y = r(θ₁ − θ)·s_lat/ŵ (`motion`), Ishigami's
    /// r(1 − s)(θ₁ − θ)tan β when driving.
    pub fn lateral(&self, soil: &Soil, s_lat: f64, s: f64, side: f64) -> (f64, f64) {
        let r = self.radius;
        let t1 = self.shear_entry;
        // 1/(ŵ K_y): j_y/K_y is r(θ₁ − θ)·s_lat times this.
        let inv_ky = motion(s).1 / soil.shear_modulus_lateral;
        let (mut force, mut slope) = (0.0, 0.0);
        for n in &self.nodes {
            if n.weight == 0.0 {
                continue;
            }
            let strength = soil.cohesion + n.sigma * self.tan_phi;
            let jy = r * (t1 - n.theta) * s_lat;
            // No lateral slip (every sample of the ring's rest): e⁰ without the call.
            let ey = if jy == 0.0 { 1.0 } else { (-jy * inv_ky).exp() };
            force += n.weight * strength * (1.0 - ey);
            slope += n.weight * strength * ey * inv_ky * r * (t1 - n.theta);
        }
        let leads = self.edge.abs() == 2 || f64::from(self.edge) * side > 0.0;
        if leads && self.bulldozing > 0.0 {
            // Mobilised as the side shear at the bottom of the arc (the ground's normal) is.
            let arc = t1 - self.normal;
            let jy = r * arc * s_lat;
            let ey = (-jy * inv_ky).exp();
            force += self.bulldozing * (1.0 - ey);
            slope += self.bulldozing * ey * inv_ky * r * arc;
        }
        (force, slope)
    }
}

/// A rim point of a disk: centre `c`, plane (forward `f`, up `u`), radius `r`, at angle θ.
#[derive(Debug, Clone, Copy)]
struct Rim {
    c: Vector3<f64>,
    f: Vector3<f64>,
    u: Vector3<f64>,
    r: f64,
}

impl Rim {
    #[inline]
    fn at(&self, theta: f64) -> Vector3<f64> {
        let (sin, cos) = rim_sin_cos(theta);
        self.at_sin_cos(sin, cos)
    }

    /// The unit direction from the centre to the rim point at θ.
    #[inline]
    fn direction(&self, theta: f64) -> Vector3<f64> {
        let (sin, cos) = rim_sin_cos(theta);
        self.f * sin - self.u * cos
    }

    /// The rim point at the angle whose sine and cosine are given.
    #[inline]
    fn at_sin_cos(&self, sin: f64, cos: f64) -> Vector3<f64> {
        self.c + (self.f * sin - self.u * cos) * self.r
    }
}

/// What the soil law reads: the ground, its soil, the ruts, Bekker's k for the wheel's width.
struct Bearing<'a> {
    ground: &'a Ground<'a>,
    soil: &'a Soil,
    ruts: &'a Ruts,
    k: f64,
    /// The ruts' slack for the wheel's radius ([`rut_slack`]).
    slack: f64,
    /// tan φ and Rankine's N_φ, taken once a sample rather than once a section.
    tan_phi: f64,
    passive: f64,
    /// How far below the ring's rest the soil is sampled (the tyre in series): a rim point
    /// deeper than this below its pressed depth loads virgin soil at the rest.
    margin: f64,
}

impl<'a> Bearing<'a> {
    fn new(
        ground: &'a Ground<'a>,
        soil: &'a Soil,
        ruts: &'a Ruts,
        wheel: &WheelContactModel,
    ) -> Self {
        let (width, radius) = (wheel.width, wheel.radius);
        Self {
            ground,
            soil,
            ruts,
            k: soil.modulus(width),
            slack: rut_slack(ground, radius),
            tan_phi: soil.friction.tan(),
            passive: soil.passive_coefficient(),
            margin: wheel.soil_sample_margin(),
        }
    }
}

impl Bearing<'_> {
    /// Depth of `p` below the original surface and the node's pressed depth there, m.
    #[inline]
    fn depths(&self, p: &Vector3<f64>) -> (f64, f64) {
        let (h, z_max) = self.ruts.height_and_depth(self.ground.map(), p.x, p.y);
        (h - p.z, z_max)
    }

    /// How far the rim point at θ lies below the soil surface as pressed (> 0: it bears).
    #[inline]
    fn below(&self, rim: &Rim, theta: f64) -> f64 {
        self.below_at(&rim.at(theta))
    }

    /// The same at rim point `p`.
    #[inline]
    fn below_at(&self, p: &Vector3<f64>) -> f64 {
        let (d, pressed) = self.depths(p);
        d - surface_depth(self.soil, self.k, pressed, self.slack)
    }

    /// The end of a bearing arc between `inside` (bearing, value `g_in`) and `outside`:
    /// false position (Illinois), safeguarded by bisection. Where the soil's surface falls
    /// away steeply (a face of an asperity), `below` is far from linear in θ, and Illinois
    /// alone keeps a stale end for many steps: after [`END_ITERATIONS`] its last
    /// interpolation, on the halved stale value, could lie millimetres above the soil, and
    /// the section's ends, ground normal and θm with it. So a step that does not halve the
    /// distance from the surface at the end it replaces is followed by a bisection, and the
    /// answer is interpolated on the bracket's true values, so that it lies within the final
    /// bracket. (Bisecting whenever the bracket did not halve cost most ends all their
    /// iterations on smooth ground, where Illinois converges in a few.)
    ///
    /// `hint`, an angle strictly inside the bracket (the last sample's end there), starts the
    /// search: it and a point [`HINT_STEP`] from it towards the surface narrow the bracket
    /// before false position, which then needs one or two lookups where it needed five or
    /// six from the ray's whole spacing (and `outside` none, once a point short of it is
    /// found clear of the soil).
    fn end(&self, rim: &Rim, inside: f64, g_in: f64, outside: f64, hint: Option<f64>) -> f64 {
        let (mut a, mut ga) = (inside, g_in);
        // `outside` is looked up only if no hint point is found outside the soil first.
        let (mut b, mut gb) = (outside, f64::NAN);
        let within = |t: f64, p: f64, q: f64| t > p.min(q) && t < p.max(q);
        if let Some(h) = hint.filter(|&h| within(h, a, b)) {
            let g = self.below(rim, h);
            if g.abs() <= END_TOLERANCE {
                return h;
            }
            // The surface lies between h and the bracket's end of the other sign.
            let towards = if g > 0.0 { b } else { a };
            if g > 0.0 {
                (a, ga) = (h, g);
            } else {
                (b, gb) = (h, g);
            }
            let next = h + HINT_STEP.copysign(towards - h);
            if within(next, h, towards) {
                let g = self.below(rim, next);
                if g.abs() <= END_TOLERANCE {
                    return next;
                }
                if g > 0.0 {
                    (a, ga) = (next, g);
                } else {
                    (b, gb) = (next, g);
                }
            }
        }
        if gb.is_nan() {
            gb = self.below(rim, outside);
            if gb > 0.0 {
                return outside; // still bearing at the next sector's angle (a culled neighbour)
            }
        }
        // The ends' values as the interpolation weighs them (Illinois halves a stale one).
        let (mut wa, mut wb) = (ga, gb);
        let mut side = 0;
        let mut bisect = false;
        for _ in 0..END_ITERATIONS {
            let t = if bisect {
                0.5 * (a + b)
            } else {
                a + (b - a) * wa / (wa - wb)
            };
            let g = self.below(rim, t);
            if g.abs() <= END_TOLERANCE {
                return t;
            }
            // Progress: the end replaced at least halves its distance from the surface.
            let slow;
            if g > 0.0 {
                slow = g > 0.5 * ga;
                (a, ga, wa) = (t, g, g);
                if side == 1 {
                    wb *= 0.5; // Illinois: keep the stale end from stalling the iteration
                }
                side = 1;
            } else {
                slow = g < 0.5 * gb;
                (b, gb, wb) = (t, g, g);
                if side == -1 {
                    wa *= 0.5;
                }
                side = -1;
            }
            if bisect {
                (wa, wb, side) = (ga, gb, 0);
            }
            bisect = slow && !bisect;
        }
        a + (b - a) * ga / (ga - gb)
    }
}

impl WheelContactModel {
    /// The wheel's contact sections on soil at `pose`, with θm placed at slip `slip` (positive
    /// driving), appended to `out` (cleared first). `cache` is the rigid broad phase's.
    #[allow(clippy::too_many_arguments)]
    pub fn soil_sections(
        &self,
        ground: &Ground,
        soil: &Soil,
        ruts: &Ruts,
        pose: &WheelPose,
        slip: f64,
        cache: &mut ContactCache,
        out: &mut Vec<SoilSection>,
    ) {
        out.clear();
        let all = 0..self.disks;
        self.disks_soil_sections(ground, soil, ruts, pose, slip, cache, all, out);
    }

    /// The sections of the disks `disks` alone, appended to `out` (each disk's tread ring is
    /// sampled at its own pose).
    #[allow(clippy::too_many_arguments)]
    pub fn disks_soil_sections(
        &self,
        ground: &Ground,
        soil: &Soil,
        ruts: &Ruts,
        pose: &WheelPose,
        slip: f64,
        cache: &mut ContactCache,
        disks: std::ops::Range<usize>,
        out: &mut Vec<SoilSection>,
    ) {
        let (forward, up) = wheel_plane(pose.axle);
        let r = self.radius;
        let bearing = Bearing::new(ground, soil, ruts, self);
        cache.bind(ground, self.disks);
        let mut bearing_sectors = std::mem::take(&mut cache.bearing);
        let mut runs = std::mem::take(&mut cache.runs);
        for disk in disks {
            let Some((centre, rays)) = cache.disk_rays(ground, self, pose, (forward, up), disk)
            else {
                continue;
            };
            let rim = Rim {
                c: centre,
                f: forward,
                u: up,
                r,
            };
            bearing_sectors.clear();
            for ray in rays.filter(|ray| ray.e.z <= MAX_RAY_RISE) {
                let g = bearing.below_at(&(centre + ray.e_r));
                if g > 0.0 {
                    bearing_sectors.push((ray.sector, g));
                }
            }
            let first = out.len();
            let last = (cache.probes(disk), cache.ends(disk));
            runs_of(&bearing_sectors, self.rays.len(), &mut runs);
            self.disk_sections(&bearing, &rim, disk, slip, (&runs, last), out);
            if out.len() > first {
                let arcs = out[first..].iter().map(|s| (s.probe, (s.exit, s.entry)));
                cache.set_probes(disk, arcs);
            }
        }
        // Keep the allocations.
        (cache.bearing, cache.runs) = (bearing_sectors, runs);
    }

    /// Which edge disk `disk` is: +1 the left, −1 the right, 0 inside, 2 both (one disk).
    fn edge(&self, disk: usize) -> i8 {
        match (disk == 0, disk + 1 == self.disks) {
            (true, true) => 2,
            (true, false) => -1,
            (false, true) => 1,
            (false, false) => 0,
        }
    }

    /// Replaces the sections from `from` on, sampled with the wheel `rise` m lower along its
    /// up than `pose`, with those found again with the wheel at `pose` (where the tyre in
    /// series rests it), θm at slip `slip`: the stresses of the arc the wheel bears on, not
    /// of the deeper one it was sampled on, whose wider arc over-states the motion resistance
    /// on firm soil and mobilises shear of both signs along it. Raising the wheel keeps a
    /// section's deepest rim point inside the arc while it still bears there, and puts the
    /// sampled ends outside, so each end is found between the two, from the power law's
    /// estimate: an arc narrows about its deepest point as √(depth) (the law the tyre in
    /// series rests the wheel by), by λ = √((reach − rise)/reach). A section whose deepest
    /// point bears no longer is left out; if none bears, the sample is kept (returns false).
    #[allow(clippy::too_many_arguments)]
    pub fn raise_soil_sections(
        &self,
        ground: &Ground,
        soil: &Soil,
        ruts: &Ruts,
        pose: &WheelPose,
        slip: f64,
        rise: f64,
        (sections, from): (&mut Vec<SoilSection>, usize),
    ) -> bool {
        let bearing = Bearing::new(ground, soil, ruts, self);
        let slice = self.width / self.disks as f64;
        let end = sections.len();
        for j in from..end {
            let sec = sections[j];
            let rim = Rim {
                c: pose.centre + pose.axle * self.disk_offset(sec.disk),
                f: sec.forward,
                u: sec.up,
                r: self.radius,
            };
            let p = sec.probe;
            let g = bearing.below(&rim, p);
            if g <= 0.0 {
                continue;
            }
            let narrow = if sec.reach > 0.0 {
                ((sec.reach - rise) / sec.reach).clamp(0.0, 1.0).sqrt()
            } else {
                1.0
            };
            let exit = bearing.end(&rim, p, g, sec.exit, Some(p - narrow * (p - sec.exit)));
            let entry = bearing.end(&rim, p, g, sec.entry, Some(p + narrow * (sec.entry - p)));
            let edge = self.edge(sec.disk);
            let mut raised = section(&bearing, &rim, sec.disk, slice, (entry, exit), slip, edge);
            raised.reach = raised.reach.max(g);
            raised.climb = sec.climb;
            sections.push(raised);
        }
        if sections.len() == end {
            return false;
        }
        sections.drain(from..end);
        true
    }

    /// The narrow phase of one disk: the sections of its bearing sectors' runs, then of the
    /// arcs found last time (`probes`, angles) that no bearing sector is within a ray's
    /// spacing of, appended to `out`. Each end's search starts from the last sample's end in
    /// its bracket (`ends`), if any.
    fn disk_sections(
        &self,
        bearing: &Bearing,
        rim: &Rim,
        disk: usize,
        slip: f64,
        (runs, (probes, ends)): (&[Run], LastArcs),
        out: &mut Vec<SoilSection>,
    ) {
        let step = std::f64::consts::TAU / self.rays.len() as f64;
        let slice = self.width / self.disks as f64;
        let edge = self.edge(disk);
        // The last sample's end within a ray's spacing behind (exits) or ahead of (entries)
        // the bearing ray at θ.
        let hint_exit = |theta: f64| {
            let inside = |exit: &f64| *exit < theta && *exit > theta - step;
            ends.iter().map(|e| e.0).find(inside)
        };
        let hint_entry = |theta: f64| {
            let inside = |entry: &f64| *entry > theta && *entry < theta + step;
            ends.iter().map(|e| e.1).find(inside)
        };
        let first = out.len();
        for run in runs {
            let ((first, g_first), (last, g_last)) = (run.rear, run.front);
            let (th_rear, th_front) = (self.angles[first], self.angles[last]);
            let exit = bearing.end(rim, th_rear, g_first, th_rear - step, hint_exit(th_rear));
            let entry = bearing.end(rim, th_front, g_last, th_front + step, hint_entry(th_front));
            let deepest = run.deepest;
            let mut sec = section(bearing, rim, disk, slice, (entry, exit), slip, edge);
            sec.reach = sec.reach.max(deepest);
            out.push(sec);
        }
        // An arc between two rays: its ends lie within a ray's spacing of the probe, or a ray
        // would bear and the arc would have been found above.
        let runs_found = out.len();
        for &probe in probes {
            let known = |s: &SoilSection| probe >= s.exit - step && probe <= s.entry + step;
            if out[first..runs_found].iter().any(known)
                || out[runs_found..]
                    .iter()
                    .any(|s| probe >= s.exit && probe <= s.entry)
            {
                continue;
            }
            if rim.direction(probe).z > MAX_RAY_RISE {
                continue;
            }
            let g = bearing.below(rim, probe);
            if g <= 0.0 {
                continue;
            }
            let exit = bearing.end(rim, probe, g, probe - step, hint_exit(probe));
            let entry = bearing.end(rim, probe, g, probe + step, hint_entry(probe));
            let mut sec = section(bearing, rim, disk, slice, (entry, exit), slip, edge);
            sec.reach = sec.reach.max(g);
            out.push(sec);
        }
    }
}

/// The arcs a disk's last bearing sample found: their deepest angles and their (exit, entry)
/// angles, rad ([`ContactCache`] keeps them).
type LastArcs<'a> = (&'a [f64], &'a [(f64, f64)]);

/// A run of contiguous bearing sectors: its rear-most and front-most sectors with how far
/// each lies below the soil, and the largest of those depths over the run, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Run {
    rear: (usize, f64),
    front: (usize, f64),
    deepest: f64,
}

/// Runs of contiguous sectors (mod `m`) in ascending sector order, each ordered rear to front
/// (a run never reaches the top of the wheel, so angles rise along it).
fn runs_of(sectors: &[(usize, f64)], m: usize, out: &mut Vec<Run>) {
    out.clear();
    for &(j, g) in sectors {
        match out.last_mut() {
            Some(run) if run.front.0 + 1 == j => {
                run.front = (j, g);
                run.deepest = run.deepest.max(g);
            }
            _ => out.push(Run {
                rear: (j, g),
                front: (j, g),
                deepest: g.max(0.0),
            }),
        }
    }
    // A run through sector 0 (straight down) is one run: the last one (ending at m − 1)
    // continues into the first (starting at 0).
    if out.len() > 1 && out[0].rear.0 == 0 && out.last().is_some_and(|r| r.front.0 == m - 1) {
        let tail = out.pop().expect("two runs");
        let head = out[0];
        out[0] = Run {
            rear: tail.rear,
            front: head.front,
            deepest: tail.deepest.max(head.deepest),
        };
    }
}

/// The angle on the rim of the original ground's normal under the arc (θ₁, θ₂), rad: the
/// slope of the chord between the arc's ends, seen in the wheel plane. Level ground gives
/// exactly 0, a plane slope of angle α exactly α (its deepest rim point); an arc too short
/// for a chord, its middle.
///
/// It is kept between the exit and the arc's middle. On a plane the normal lies there: the
/// arc is symmetric about it but for the rebound, which shortens the rear half only. A chord
/// ahead of the middle is not a plane's: the arc bears on a corner (a wheel over the edge of
/// a step, the rear end on its face) or on a rut's wall, and the original ground between
/// its ends is not what it bears on. Left there (up to the entry, as before), θm would sit
/// at the entry, where the pressure is nil, and the section would bear nothing however deep
/// it lay (a fifth of the sections on rough gravel did). The middle is the normal of the
/// chord the arc itself subtends: a corner's contact normal.
fn ground_normal_angle(bearing: &Bearing, rim: &Rim, entry: f64, exit: f64) -> f64 {
    let (front, rear) = (rim.at(entry), rim.at(exit));
    let run = (front - rear).dot(&rim.f);
    if run.abs() < 1e-9 {
        return 0.5 * (entry + exit);
    }
    let map = bearing.ground.map();
    let rise = map.height(front.x, front.y) - map.height(rear.x, rear.y);
    (rise / run).atan().clamp(exit, 0.5 * (entry + exit))
}

/// The section of disk `disk` over (θ₁, θ₂) with θm at slip `slip`.
fn section(
    bearing: &Bearing,
    rim: &Rim,
    disk: usize,
    width: f64,
    (entry, exit): (f64, f64),
    slip: f64,
    edge: i8,
) -> SoilSection {
    let soil = bearing.soil;
    // A run across the top of the wheel (a wheel lying on its side, whose top rays point
    // sideways, not up) has its front's angle past π, which (−π, π] writes as below −π: the
    // arc runs on from the exit through π, so its entry is taken a turn on. (Left as it was,
    // the ends stood reversed and θm's clamp panicked: mars_mission, 2026-12-23.)
    let entry = if entry < exit {
        entry + std::f64::consts::TAU
    } else {
        entry
    };
    // Wong–Reece place θm a fraction (a0 + a1 s) of the way from the bottom of the wheel to
    // the entry, on level ground, where the bottom is the ground's normal. On a slope the
    // ground's normal is tilted: θm is measured from it, or a contact wholly behind the
    // bottom (a wheel going down a slope) would put θm at its entry, where the pressure is
    // nil, and the section would bear nothing.
    let normal = ground_normal_angle(bearing, rim, entry, exit);
    let peak =
        (normal + (soil.a0 + soil.a1 * slip.clamp(0.0, 1.0)) * (entry - normal)).clamp(exit, entry);
    let mut nodes = [Node::default(); 2 * GAUSS.len()];
    let (front, rear) = (0.5 * (entry - peak), 0.5 * (peak - exit));
    let area = rim.r * width;
    let mut sinkage: f64 = 0.0;
    let (mut weighted, mut total) = (Vector3::zeros(), 0.0);
    let mut bulldozing = 0.0;
    // Where a point bears: d below the soil's surface.
    let reach_at = |p: &Vector3<f64>| bearing.below_at(p);
    let mut reach = reach_at(&rim.at(normal)).max(0.0);
    let mut probe = normal;
    // Rankine's ½γh²N_φ + 2ch√N_φ with N_φ taken once.
    let n_phi = bearing.passive;
    let (gamma, two_c_root) = (
        soil.density * crate::STANDARD_GRAVITY,
        2.0 * soil.cohesion * n_phi.sqrt(),
    );
    let n_phi_h = |h: f64| {
        let h = h.max(0.0);
        0.5 * gamma * h * h * n_phi + two_c_root * h
    };
    for (i, &(x, w)) in GAUSS.iter().enumerate() {
        let theta = peak + front * (x + 1.0);
        let (sin, cos) = rim_sin_cos(theta);
        let p = rim.at_sin_cos(sin, cos);
        let (d, pressed) = bearing.depths(&p);
        let z_max = law_depth(pressed, bearing.slack);
        let sigma = pressure(soil, bearing.k, d, z_max);
        sinkage = sinkage.max(d);
        nodes[i] = Node {
            theta,
            sin,
            cos,
            weight: area * front * w,
            sigma,
        };
        // The rear node carrying the same stress: θ₁ − θ maps onto θ − θ₂ in proportion.
        let back = exit + (entry - theta) * if front > 0.0 { rear / front } else { 0.0 };
        let (back_sin, back_cos) = rim_sin_cos(back);
        let back_p = rim.at_sin_cos(back_sin, back_cos);
        // Behind θm Wong–Reece map the front's stress: the rear unloads soil the bottom
        // pressed. A rear point deeper than the soil was pressed (a wheel rolling off a bump)
        // loads it for the first time, and bears at least the virgin line's pressure.
        let (d_b, pressed_b) = bearing.depths(&back_p);
        let z_b = law_depth(pressed_b, bearing.slack);
        let sigma_b = if d_b - bearing.margin > z_b {
            sigma.max(pressure(soil, bearing.k, d_b, z_b))
        } else {
            sigma
        };
        sinkage = sinkage.max(d_b);
        nodes[GAUSS.len() + i] = Node {
            theta: back,
            sin: back_sin,
            cos: back_cos,
            weight: area * rear * w,
            sigma: sigma_b,
        };
        let below = d - rebounded(soil, bearing.k, z_max);
        if below > reach {
            (reach, probe) = (below, theta);
        }
        let below_b = d_b - rebounded(soil, bearing.k, z_b);
        if below_b > reach {
            (reach, probe) = (below_b, back);
        }
        let (load_f, load_b) = (sigma * front * w, sigma_b * rear * w);
        weighted += p * load_f + back_p * load_b;
        total += load_f + load_b;
        if edge != 0 {
            // The sidewall's lower edge is the rim: its chord, r cos θ dθ, bulldozes soil to
            // the rim point's depth, over the whole arc (Ishigami's side force integrates
            // θ₂ to θ₁). Until 2026-12-24 only the front region [θm, θ₁] was summed, which
            // left out the deepest part of the wall: a sixth of the whole was kept on level
            // gravel 4 mm deep (`the_sidewall_bulldozes_over_the_whole_arc`).
            bulldozing += (n_phi_h(d) * cos * front + n_phi_h(d_b) * back_cos * rear) * rim.r * w;
        }
    }
    // The bottom of the arc is the deepest point when it lies inside it.
    if exit < 0.0 && entry > 0.0 {
        sinkage = sinkage.max(bearing.depths(&rim.at(0.0)).0);
    }
    let point = if total > 0.0 {
        weighted / total
    } else {
        rim.at(0.5 * (entry + exit))
    };
    SoilSection {
        disk,
        entry,
        exit,
        peak,
        normal,
        sinkage,
        point,
        up: rim.u,
        forward: rim.f,
        bulldozing,
        edge,
        radius: rim.r,
        tan_phi: bearing.tan_phi,
        entry_sin_cos: entry.sin_cos(),
        shear_entry: entry,
        shear_entry_sin_cos: entry.sin_cos(),
        nodes,
        reach,
        probe,
        climb: 0.0,
        start: (0.0, 0.0, 0.0),
    }
}

#[cfg(test)]
#[path = "soil_law_tests.rs"]
mod tests;
