//! Tyre forces of one contact section: the Gim–Nikravesh model as the paper uses it (§4.1,
//! STEPs 1–3, eqs 12–19).
//!
//! The slip ratio compares the ground speed of the wheel centre along the contact tangent,
//! `v`, with the tread speed `v_w = Rω`. The adhesion ratio `l` is the part of the contact patch
//! that still sticks; the force is the sticking part's elastic term plus the sliding part's
//! friction. Eqs 18–19 as printed read `μ f_v (1 − 3l²)`; Gim's model, whose limits the paper
//! states (`C|S|` at small slip, `μ f_v` at full slide), is `μ f_v (1 − 3l² + 2l³)`: the `2l³`
//! term was lost in print, and without it the force at small slip would be −2μ f_v.

/// Tyre parameters for one wheel (Table 2 (b)).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TyreParams {
    /// Longitudinal stiffness C_t, N per unit slip (> 0). Table 2: 150 (D 60 mm), 50 (D 90 mm).
    pub longitudinal_stiffness: f64,
    /// Lateral stiffness C_α, N per unit lateral slip (> 0). Table 2: 500.
    pub lateral_stiffness: f64,
    /// Longitudinal friction coefficient μ_x (> 0). Table 2: 0.6 (D 60), 0.9 (D 90).
    pub mu_x: f64,
    /// Lateral friction coefficient μ_y (> 0). Table 2: 0.8 (D 60), 1.2 (D 90).
    pub mu_y: f64,
}

/// Slip of one contact section (STEP 1, eqs 12–13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slip {
    /// Longitudinal slip ratio S_t in [−1, 1]: negative when the tread outruns the ground
    /// (driving), positive when the ground outruns it (braking).
    pub longitudinal: f64,
    /// Lateral slip ratio S_α ≥ 0.
    pub lateral: f64,
}

/// Speeds below this (m/s) count as zero when forming ratios: a wheel at rest has no slip.
const SPEED_EPS: f64 = 1e-9;
/// Slip ratios are formed against at least this speed, m/s: without it the tyre's effective
/// damping, C/|v|, is unbounded as a wheel starts from rest (the usual low-speed
/// regularisation; at 1 mm/s it changes no force above a crawl).
const SPEED_FLOOR: f64 = 1e-3;
/// tan α standing for a wheel that slides sideways without rolling (α = 90°).
const SIDEWAYS: f64 = 1e3;

impl Slip {
    /// Slip from the centre's ground speed along the contact tangent `v` (m/s, forward
    /// positive), across it `v_lat` (m/s) and the tread speed `v_w = Rω` (m/s).
    pub fn new(v: f64, v_lat: f64, v_w: f64) -> Self {
        Self::with_rates(v, v_lat, v_w).0
    }
}

/// Partial derivatives of a quantity in the centre's speed v, the sideways speed's magnitude
/// |v_lat| and the tread speed v_w, in that order.
pub type Rates = [f64; 3];

impl Slip {
    /// The slip (as [`Slip::new`]) and the partial derivatives of its longitudinal and
    /// lateral ratios in (v, |v_lat|, v_w), s/m: the linearisation the spin update and the
    /// implicit tyre dampers need. Where a ratio is clamped the derivative is zero; at a kink
    /// it is the one on the side [`Slip::new`] takes.
    #[inline]
    pub fn with_rates(v: f64, v_lat: f64, v_w: f64) -> (Self, [Rates; 2]) {
        let scale = v.abs().max(v_w.abs());
        if scale < SPEED_EPS {
            let none = Self {
                longitudinal: 0.0,
                lateral: 0.0,
            };
            return (none, [[0.0; 3]; 2]);
        }
        // Eq 12: normalised by the larger of the two speeds, so |S| ≤ 1 in both regimes.
        let inv_scale = 1.0 / scale.max(SPEED_FLOOR);
        let raw = (v - v_w) * inv_scale;
        let longitudinal = raw.clamp(-1.0, 1.0);
        let d_long = if raw.abs() > 1.0 {
            [0.0; 3]
        } else if scale <= SPEED_FLOOR {
            [inv_scale, 0.0, -inv_scale]
        } else if v.abs() >= v_w.abs() {
            // S = (v − v_w)/|v|.
            [v_w * v.signum() * inv_scale * inv_scale, 0.0, -inv_scale]
        } else {
            // S = (v − v_w)/|v_w|.
            [inv_scale, 0.0, -v * v_w.signum() * inv_scale * inv_scale]
        };
        // Eq 13: tan α = v_lat / v; when driving the sliding part shrinks it by (1 − |S|).
        let (tan_alpha, d_tan) = if v.abs() >= SPEED_EPS {
            let inv_speed = if v.abs() >= v_w.abs() {
                inv_scale // the same 1/max(|v|, floor)
            } else {
                1.0 / v.abs().max(SPEED_FLOOR)
            };
            let tan_alpha = v_lat.abs() * inv_speed;
            let d_v = if v.abs() > SPEED_FLOOR {
                -tan_alpha * v.signum() * inv_speed
            } else {
                0.0
            };
            (tan_alpha, [d_v, inv_speed, 0.0])
        } else if v_lat.abs() >= SPEED_EPS {
            // Pure sideways sliding: the lateral force saturates whatever the value.
            (SIDEWAYS, [0.0; 3])
        } else {
            (0.0, [0.0; 3])
        };
        let (lateral, d_lat) = if v >= v_w {
            (tan_alpha, d_tan)
        } else {
            // (1 − |S|) tan α with S ≤ 0: (1 + S) tan α.
            let keep = 1.0 - longitudinal.abs();
            (
                keep * tan_alpha,
                [0, 1, 2].map(|k| d_long[k] * tan_alpha + keep * d_tan[k]),
            )
        };
        let slip = Self {
            longitudinal,
            lateral,
        };
        (slip, [d_long, d_lat])
    }
}

/// One direction's force law (eqs 14–19 for t or α) at a given normal force.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DirectionLaw {
    /// Stiffness C, N per unit slip.
    c: f64,
    /// 1 / critical slip (eqs 14–15: S* = 3 μ f_v / C).
    inv_critical: f64,
    /// Full-slide force μ f_v, N.
    sliding: f64,
}

impl DirectionLaw {
    fn new(c: f64, mu: f64, fv: f64) -> Self {
        Self {
            c,
            inv_critical: c / (3.0 * mu * fv),
            sliding: mu * fv,
        }
    }

    /// Force magnitude at slip `s`, ≥ 0, and its derivative in |s|.
    #[inline]
    fn force(&self, s: f64) -> (f64, f64) {
        let s = s.abs();
        // Eqs 16–17: the part of the patch that still sticks.
        let l = 1.0 - s * self.inv_critical;
        if l <= 0.0 {
            return (self.sliding, 0.0); // eqs 18–19, second case: full slide
        }
        let l2 = l * l;
        // d/ds of the sum below: with dl/ds = −C/(3μ f_v) the friction term's derivative
        // cancels the stiffness term's, leaving C l².
        (
            self.c * s * l2 + self.sliding * (1.0 - 3.0 * l2 + 2.0 * l2 * l),
            self.c * l2,
        )
    }
}

/// The tyre law of one contact section at its normal force: evaluated many times per step
/// (the spin solve and the dampers' slopes) with the normal force fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionLaw {
    /// `None` when the section carries no load.
    laws: Option<(DirectionLaw, DirectionLaw)>,
}

impl SectionLaw {
    /// The law of a section pressed with `fv` N (≤ 0: no force) on a wheel whose sections
    /// carry `wheel_load` N in all.
    ///
    /// C_t and C_α are the wheel's (Table 2: "wheel stiffness"), so a section gets the share
    /// of them that it carries of the load: on level ground the sections' forces then sum to
    /// Gim's law for the whole wheel, whatever the disks. (Eqs 14–19 applied to each section
    /// with the wheel's C make the wheel's slip stiffness N·C_t on N disks: five disks made
    /// the D90 wheel five times stiffer than Table 2, fifteen disks fifteen.) Every section's
    /// critical slip is then the wheel's, 3μ·wheel_load / C.
    pub fn new(tyre: &TyreParams, fv: f64, wheel_load: f64) -> Self {
        let laws = (fv > 0.0 && wheel_load > 0.0).then(|| {
            let share = (fv / wheel_load).min(1.0);
            (
                DirectionLaw::new(share * tyre.longitudinal_stiffness, tyre.mu_x, fv),
                DirectionLaw::new(share * tyre.lateral_stiffness, tyre.mu_y, fv),
            )
        });
        Self { laws }
    }

    /// Longitudinal and lateral force on the wheel (STEP 3), N. The longitudinal force
    /// opposes the slip velocity (forward when driving); the lateral force's sign is the
    /// caller's (it opposes `v_lat`).
    pub fn forces(&self, slip: Slip) -> (f64, f64) {
        let ((ft, fa), _) = self.forces_and_slopes(slip);
        (ft, fa)
    }

    /// The forces at the centre's speed `v`, sideways speed `v_lat` and tread speed `v_w`
    /// (m/s), as [`SectionLaw::forces`], with their partial derivatives in (v, |v_lat|, v_w),
    /// N·s/m.
    #[inline]
    pub fn response(&self, v: f64, v_lat: f64, v_w: f64) -> ((f64, f64), [Rates; 2]) {
        let (slip, [d_long, d_lat]) = Slip::with_rates(v, v_lat, v_w);
        let (forces, (slope_t, slope_a)) = self.forces_and_slopes(slip);
        // The forward force is +F(|S|) for S < 0 and −F(S) for S > 0: slope −F′(|S|) both
        // sides (F′(0) = C_t, so it is smooth through S = 0).
        (
            forces,
            [d_long.map(|d| -slope_t * d), d_lat.map(|d| slope_a * d)],
        )
    }

    /// The force magnitudes at slip magnitudes |S_t| and S_α, N, and their slopes in each:
    /// the tread's law, for the soil model, which puts it in series with the soil's shear.
    #[inline]
    pub fn magnitudes(&self, s_long: f64, s_lat: f64) -> ((f64, f64), (f64, f64)) {
        let Some((long, lat)) = &self.laws else {
            return ((0.0, 0.0), (0.0, 0.0));
        };
        let (ft, slope_t) = long.force(s_long);
        let (fa, slope_a) = lat.force(s_lat);
        ((ft, fa), (slope_t, slope_a))
    }

    /// The forces and the magnitudes' slopes in |S_t| and S_α.
    #[inline]
    fn forces_and_slopes(&self, slip: Slip) -> ((f64, f64), (f64, f64)) {
        let Some((long, lat)) = &self.laws else {
            return ((0.0, 0.0), (0.0, 0.0));
        };
        let (ft, slope_t) = long.force(slip.longitudinal);
        let (fa, slope_a) = lat.force(slip.lateral);
        let forward = if slip.longitudinal < 0.0 {
            ft
        } else if slip.longitudinal > 0.0 {
            -ft
        } else {
            0.0
        };
        ((forward, fa), (slope_t, slope_a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const D90: TyreParams = TyreParams {
        longitudinal_stiffness: 50.0,
        lateral_stiffness: 500.0,
        mu_x: 0.9,
        mu_y: 1.2,
    };

    fn directional_force(c: f64, mu: f64, fv: f64, s: f64) -> f64 {
        DirectionLaw::new(c, mu, fv).force(s).0
    }

    #[test]
    fn small_slip_gives_the_linear_stiffness_and_large_slip_full_friction() {
        let fv = 10.0;
        // Small slip: F ≈ C_t |S| (l → 1).
        let s = 1e-4;
        assert_relative_eq!(
            directional_force(50.0, 0.9, fv, s),
            50.0 * s,
            max_relative = 1e-3
        );
        // Beyond the critical slip 3μf_v/C_t = 0.54: full slide.
        assert_relative_eq!(directional_force(50.0, 0.9, fv, 0.6), 9.0, epsilon = 1e-12);
    }

    #[test]
    fn force_is_continuous_and_monotone_up_to_full_slide() {
        let (c, mu, fv) = (150.0, 0.6, 7.0);
        let critical = 3.0 * mu * fv / c;
        let mut last = 0.0;
        for k in 1..=1000 {
            let s = critical * k as f64 / 1000.0;
            let f = directional_force(c, mu, fv, s);
            assert!(f >= last - 1e-12, "not monotone at s = {s}");
            assert!(f <= mu * fv + 1e-12);
            last = f;
        }
        assert_relative_eq!(last, mu * fv, epsilon = 1e-9);
    }

    /// A wheel's load split over any number of equally loaded sections at one slip gives the
    /// force of the wheel's law on one section carrying it all: C_t and C_α are the wheel's.
    #[test]
    fn sections_sharing_a_wheels_load_sum_to_the_wheels_own_law() {
        let load = 10.0;
        for slip in [
            Slip::new(0.134, 0.0, 0.135),
            Slip::new(0.12, 0.004, 0.135),
            Slip::new(0.05, 0.02, 0.135),
            Slip::new(0.0, 0.0, 0.135),
        ] {
            let (whole_t, whole_a) = SectionLaw::new(&D90, load, load).forces(slip);
            assert!(whole_t > 0.0, "{slip:?}");
            for n in [2, 5, 15, 64] {
                let part = SectionLaw::new(&D90, load / n as f64, load).forces(slip);
                assert_relative_eq!(n as f64 * part.0, whole_t, max_relative = 1e-12);
                assert_relative_eq!(n as f64 * part.1, whole_a, max_relative = 1e-12);
            }
        }
        // Unequal shares: every section's critical slip is the wheel's, 3 μ_x W / C_t = 0.54,
        // so each carries its load's share of the wheel's force, and the sum is the wheel's.
        let slip = Slip::new(0.12, 0.0, 0.135);
        let parts: f64 = [1.0, 2.5, 6.5]
            .iter()
            .map(|&f| SectionLaw::new(&D90, f, load).forces(slip).0)
            .sum();
        let whole = SectionLaw::new(&D90, load, load).forces(slip).0;
        assert_relative_eq!(parts, whole, max_relative = 1e-12);
    }

    #[test]
    fn driving_pushes_forward_and_braking_backward() {
        // Tread faster than ground: driving, S < 0, force forward.
        let drive = Slip::new(0.10, 0.0, 0.135);
        assert!(drive.longitudinal < 0.0);
        let (ft, _) = SectionLaw::new(&D90, 5.0, 5.0).forces(drive);
        assert!(ft > 0.0);
        let brake = Slip::new(0.135, 0.0, 0.10);
        let (fb, _) = SectionLaw::new(&D90, 5.0, 5.0).forces(brake);
        assert!(fb < 0.0);
        // No relative motion, no force.
        let (f0, fa0) = SectionLaw::new(&D90, 5.0, 5.0).forces(Slip::new(0.1, 0.0, 0.1));
        assert_relative_eq!(f0, 0.0);
        assert_relative_eq!(fa0, 0.0);
    }

    #[test]
    fn slip_ratios_follow_eqs_12_and_13() {
        // Driving: S = (v − v_w)/v_w.
        let s = Slip::new(0.08, 0.008, 0.1);
        assert_relative_eq!(s.longitudinal, -0.2, epsilon = 1e-12);
        assert_relative_eq!(s.lateral, 0.8 * 0.1, epsilon = 1e-12);
        // Braking: S = (v − v_w)/v.
        let s = Slip::new(0.1, 0.01, 0.08);
        assert_relative_eq!(s.longitudinal, 0.2, epsilon = 1e-12);
        assert_relative_eq!(s.lateral, 0.1, epsilon = 1e-12);
        // A wheel spinning in place is fully slipping.
        assert_relative_eq!(Slip::new(0.0, 0.0, 0.1).longitudinal, -1.0);
    }

    #[test]
    fn response_slopes_match_finite_differences_of_the_forces() {
        // Points in every regime: driving and braking, above and below the speed floor,
        // sticking and fully sliding, with and without sideways motion.
        let law = SectionLaw::new(&D90, 6.0, 6.0);
        let (mut checked, mut total) = (0, 0);
        for &v in &[-0.05, -0.0004, 0.0003, 0.02, 0.1, 0.13] {
            for &v_lat in &[0.0, 0.003, -0.01, 0.04] {
                for &v_w in &[-0.02, 0.0002, 0.05, 0.11, 0.135, 0.3] {
                    let ((ft, fa), rates) = law.response(v, v_lat, v_w);
                    assert_eq!((ft, fa), law.forces(Slip::new(v, v_lat, v_w)));
                    // Forces at (v, |v_lat|, v_w), the sideways speed keeping its sign.
                    let side = if v_lat < 0.0 { -1.0 } else { 1.0 };
                    let f = |x: [f64; 3]| {
                        let (t, a) = law.forces(Slip::new(x[0], side * x[1], x[2]));
                        [t, a]
                    };
                    let x = [v, v_lat.abs(), v_w];
                    // |v_lat| cannot be stepped below 0.
                    for k in (0..3).filter(|&k| k != 1 || v_lat != 0.0) {
                        let h = 1e-7;
                        let (mut lo, mut hi) = (x, x);
                        lo[k] -= h;
                        hi[k] += h;
                        let (f_lo, f_hi) = (f(lo), f(hi));
                        for (c, value) in [ft, fa].into_iter().enumerate() {
                            total += 1;
                            let forward = (f_hi[c] - value) / h;
                            let backward = (value - f_lo[c]) / h;
                            // A kink within h of the point: the two sides disagree and
                            // there is no derivative to compare with.
                            if (forward - backward).abs() > 1e-4 * (1.0 + forward.abs()) {
                                continue;
                            }
                            let central = 0.5 * (forward + backward);
                            assert!(
                                (rates[c][k] - central).abs() < 1e-4 * (1.0 + central.abs()),
                                "d(force {c})/d(x{k}) at {x:?}: {} vs {central}",
                                rates[c][k]
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        // Kinks (the speed floor, full slide, |S| = 1) are few among these points.
        assert!(checked > 9 * total / 10, "{checked} of {total} compared");
    }
}
