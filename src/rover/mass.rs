//! The mass model a design search needs: the parts that grow with the design
//! (`docs/design.md`, "Mass model").
//!
//! A rover as built (the presets) has the masses Table 2 gives. A searched design is not built:
//! its drive units are sized for the torque its wheels need, its struts are as long as its
//! clearance asks, and its wheels weigh what their tread area does. [`Sizing`] holds the rule
//! and its coefficients; the fixed rest of the body is anchored on the study's baseline rover,
//! so the baseline weighs what it weighs as built.

use super::params::{Design, RoverParams};
use crate::sim::GRAVITY;

/// How a design's drive units and struts are sized.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sizing {
    /// Drive unit (motor + gearbox) stall torque per kilogram, N·m/kg (> 0).
    pub torque_density: f64,
    /// The drive's stall torque is this margin times the torque that spins the wheel at the
    /// tyre's longitudinal friction limit under a quarter of the weight: k·μ_x·r·m g / 4 (> 0).
    pub traction_margin: f64,
    /// Each wheel's strut (its gear unit's leg) per metre of gear offset, kg/m (≥ 0).
    pub strut_kg_per_m: f64,
    /// The fixed part of both halves, kg (> 0): structure, electronics, batteries.
    pub body_kg: f64,
}

/// A design's mass, part by part, kg (and the stall torque it was sized for).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct MassBreakdown {
    /// The halves' fixed part (as built: both halves whole).
    pub body_kg: f64,
    /// The centre joint and link.
    pub link_kg: f64,
    /// Four drive units (0 as built: they are in the halves).
    pub drives_kg: f64,
    /// Four struts (0 as built).
    pub struts_kg: f64,
    /// Four wheels.
    pub wheels_kg: f64,
    /// The sum.
    pub total_kg: f64,
    /// Each drive's stall torque at the wheel, N·m.
    pub stall_torque_nm: f64,
}

/// Why a sizing cannot be anchored or applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SizingError {
    /// The baseline's drives and struts would weigh more than its halves.
    #[error(
        "the baseline's drives and struts ({parts:.3} kg) weigh more than its halves \
         ({halves:.3} kg): raise the torque density or lower the margin"
    )]
    Anchor {
        /// Drives and struts, kg.
        parts: f64,
        /// Both halves as built, kg.
        halves: f64,
    },
    /// The drives would weigh half the rover or more, so sizing has no sensible fixed point.
    #[error(
        "drives sized at {density} N·m/kg for D = {diameter} m would weigh {share:.2} of the \
         rover (allowed: under 0.5): raise the torque density"
    )]
    Runaway {
        /// Torque density, N·m/kg.
        density: f64,
        /// Wheel diameter, m.
        diameter: f64,
        /// Drive share of the total mass.
        share: f64,
    },
}

impl Sizing {
    /// The sizing rule with its coefficients, the fixed body taken from `baseline` as built
    /// (`params` without sizing): its halves less the drives and struts this rule gives it.
    pub fn anchored(
        torque_density: f64,
        traction_margin: f64,
        strut_kg_per_m: f64,
        baseline: &Design,
        params: &RoverParams,
    ) -> Result<Self, SizingError> {
        let mut s = Self {
            torque_density,
            traction_margin,
            strut_kg_per_m,
            body_kg: 0.0,
        };
        let m = 2.0 * params.half_mass + params.link_mass + 4.0 * params.wheel.mass(baseline);
        let parts = 4.0 * (s.drive_share(baseline, params) * m / 4.0 + s.strut(baseline));
        let halves = 2.0 * params.half_mass;
        if parts >= halves {
            return Err(SizingError::Anchor { parts, halves });
        }
        s.body_kg = halves - parts;
        Ok(s)
    }

    /// The drives' share of the total mass: 4·τ/ρ_τ over m, with τ = k μ_x r m g / 4.
    fn drive_share(&self, d: &Design, p: &RoverParams) -> f64 {
        let mu = p.wheel.tyre(d).mu_x;
        self.traction_margin * mu * 0.5 * d.wheel_diameter * GRAVITY / self.torque_density
    }

    fn strut(&self, d: &Design) -> f64 {
        self.strut_kg_per_m * d.gear_offset
    }

    /// Checks that sizing has a fixed point with drives under half the mass at `d`.
    pub fn check(&self, d: &Design, p: &RoverParams) -> Result<(), SizingError> {
        let share = self.drive_share(d, p);
        if share < 0.5 {
            Ok(())
        } else {
            Err(SizingError::Runaway {
                density: self.torque_density,
                diameter: d.wheel_diameter,
                share,
            })
        }
    }

    /// `d`'s mass, part by part. The drives carry the whole mass, themselves included, so the
    /// total is the fixed point m = rest / (1 − share).
    pub fn breakdown(&self, d: &Design, p: &RoverParams) -> MassBreakdown {
        let wheels = 4.0 * p.wheel.mass(d);
        let struts = 4.0 * self.strut(d);
        let rest = self.body_kg + p.link_mass + wheels + struts;
        let share = self.drive_share(d, p).min(0.5);
        let total = rest / (1.0 - share);
        let mu = p.wheel.tyre(d).mu_x;
        MassBreakdown {
            body_kg: self.body_kg,
            link_kg: p.link_mass,
            drives_kg: total - rest,
            struts_kg: struts,
            wheels_kg: wheels,
            total_kg: total,
            stall_torque_nm: self.traction_margin * mu * 0.5 * d.wheel_diameter * total * GRAVITY
                / 4.0,
        }
    }
}

impl RoverParams {
    /// `design`'s mass, part by part.
    pub fn mass_breakdown(&self, design: &Design) -> MassBreakdown {
        match &self.sizing {
            Some(s) => s.breakdown(design, self),
            None => {
                let wheels = 4.0 * self.wheel.mass(design);
                let body = 2.0 * self.half_mass;
                MassBreakdown {
                    body_kg: body,
                    link_kg: self.link_mass,
                    drives_kg: 0.0,
                    struts_kg: 0.0,
                    wheels_kg: wheels,
                    total_kg: body + self.link_mass + wheels,
                    stall_torque_nm: self.stall_torque,
                }
            }
        }
    }

    /// The parameters of `design` as built: a sized rover's halves carry their share of the
    /// fixed body, drives and struts, and its motors stall at the sized torque.
    pub fn for_design(&self, design: &Design) -> RoverParams {
        let mut p = self.clone();
        if self.sizing.is_some() {
            let b = self.mass_breakdown(design);
            p.half_mass = 0.5 * (b.body_kg + b.drives_kg + b.struts_kg);
            p.stall_torque = b.stall_torque_nm;
            p.sizing = None;
        }
        p
    }
}

/// The mass model's default coefficients, each with its source (`docs/design.md`, "Mass
/// model").
pub mod mass_defaults {
    /// A wheel hub: Pololu's universal aluminium mounting hub for a 6 mm shaft, 6.8 g
    /// (pololu.com, product 1083, "Specifications").
    pub const HUB_KG: f64 = 0.0068;

    /// Drive torque per kilogram: the Pololu 25D metal gearmotor family's intermittently
    /// permissible output torque, 8 kg·cm = 0.785 N·m, over the heaviest unit with encoder,
    /// 110 g (Pololu, "25D Metal Gearmotors" datasheet, Rev 1.0, August 2021). Its stall
    /// torques run higher, but the datasheet warns the gearbox cannot take them; the rover's
    /// torque limit is what the gearbox may carry.
    pub const TORQUE_DENSITY_N_M_PER_KG: f64 = 8.0 * 0.098_066_5 / 0.110;

    /// The drive can spin its wheel at the tyre's friction limit with 20% to spare. An
    /// assumption: with Table 2's D = 90 mm rover (4.23 kg, μ_x 0.9) it gives 0.50 N·m, the
    /// preset's torque limit.
    pub const TRACTION_MARGIN: f64 = 1.2;

    /// A strut of 12 × 1 mm aluminium 6061 tube, 2700 kg/m³ × π (6² − 5²) mm² = 0.0933 kg/m: the
    /// minimum gauge carries the lateral load μ_y m g / 4 at this size many times over, so the
    /// strut is sized by gauge, not by bending.
    pub const STRUT_KG_PER_M: f64 = 2700.0 * std::f64::consts::PI * (0.006 * 0.006 - 0.005 * 0.005);

    /// Rim and tread per unit tread area that makes Table 2's D = 90 mm wheel (90 × 55 mm,
    /// 0.10 kg) with a hub of `hub_kg`: (0.10 − hub) / (π · 0.09 · 0.055), kg/m². The same law
    /// gives the D = 60 mm wheel 35 g with the default hub, against Table 2's 0.03 kg (quoted to
    /// one figure).
    pub fn tread_kg_per_m2(hub_kg: f64) -> f64 {
        (0.10 - hub_kg) / (std::f64::consts::PI * 0.09 * 0.055)
    }
}

#[cfg(test)]
mod tests {
    use super::mass_defaults as def;
    use super::*;
    use crate::rover::{Joint, MassLaw, Preset, TyreLaw};
    use approx::assert_relative_eq;

    /// The search's law on the paper's rover, anchored on the D = 90 mm rover as built.
    fn sized() -> (Design, Design, RoverParams) {
        let (d90, built) = Preset::PaperD90.build(Joint::Free);
        let (d60, _) = Preset::PaperD60.build(Joint::Free);
        let s = Sizing::anchored(
            def::TORQUE_DENSITY_N_M_PER_KG,
            def::TRACTION_MARGIN,
            def::STRUT_KG_PER_M,
            &d90,
            &built,
        )
        .unwrap();
        let mut p = built;
        p.wheel.mass = MassLaw::Tread {
            kg_per_m2: def::tread_kg_per_m2(def::HUB_KG),
            hub_kg: def::HUB_KG,
        };
        p.wheel.tyre = TyreLaw::Table2;
        p.sizing = Some(s);
        (d90, d60, p)
    }

    #[test]
    fn the_model_reproduces_table_2s_two_rovers() {
        let (d90, d60, p) = sized();
        // The D = 90 mm rover is the anchor: 2 × 1.8 + 0.23 + 4 × 0.10 kg, to rounding.
        let b = p.mass_breakdown(&d90);
        assert_relative_eq!(b.total_kg, 4.23, epsilon = 1e-12);
        assert_relative_eq!(b.wheels_kg, 0.40, epsilon = 1e-12);
        // Its drives come out at the preset's torque limit, 0.50 N·m, within 1%.
        assert_relative_eq!(b.stall_torque_nm, 0.5, max_relative = 0.01);
        // The D = 60 mm rover is the same rover with other wheels (§5.2.1): its drives and
        // struts are the D = 90 mm rover's. Table 2: 2 × 1.8 + 0.23 + 4 × 0.03 = 3.95 kg; the
        // wheels are quoted to one figure (±5 g each), so ±0.02 kg on the rover.
        let as_built = b.body_kg + b.link_kg + b.drives_kg + b.struts_kg + 4.0 * p.wheel.mass(&d60);
        assert!((as_built - 3.95).abs() <= 0.021, "{as_built}");
    }

    #[test]
    fn the_drives_carry_their_own_mass_and_shrink_with_the_wheel() {
        let (d90, d60, p) = sized();
        for d in [d90, d60] {
            let b = p.mass_breakdown(&d);
            let s = p.sizing.unwrap();
            // The fixed point: drives = 4 τ / ρ_τ with τ sized on the total they are part of.
            assert_relative_eq!(
                b.drives_kg,
                4.0 * b.stall_torque_nm / s.torque_density,
                epsilon = 1e-12
            );
            let mu = p.wheel.tyre(&d).mu_x;
            let tau = s.traction_margin * mu * 0.5 * d.wheel_diameter * b.total_kg * GRAVITY / 4.0;
            assert_relative_eq!(b.stall_torque_nm, tau, epsilon = 1e-12);
            let sum = b.body_kg + b.link_kg + b.drives_kg + b.struts_kg + b.wheels_kg;
            assert_relative_eq!(b.total_kg, sum, epsilon = 1e-12);
            // The model as built carries the same mass and torque.
            let q = p.for_design(&d);
            assert_relative_eq!(q.total_mass(&d), b.total_kg, epsilon = 1e-12);
            assert_relative_eq!(q.stall_torque, b.stall_torque_nm);
        }
        // Sized for its own torque, the D = 60 mm rover is lighter than with the D = 90 mm drives.
        let (b90, b60) = (p.mass_breakdown(&d90), p.mass_breakdown(&d60));
        assert!(b60.drives_kg < 0.6 * b90.drives_kg, "{b60:?} {b90:?}");
    }

    #[test]
    fn a_weak_drive_family_is_refused() {
        let (d90, built) = Preset::PaperD90.build(Joint::Free);
        let e = Sizing::anchored(0.1, 1.2, 0.0, &d90, &built).unwrap_err();
        assert!(matches!(e, SizingError::Anchor { .. }), "{e}");
        let s = Sizing::anchored(4.0, 1.2, 0.0, &d90, &built).unwrap();
        let big = Design {
            wheel_diameter: 0.5,
            ..d90
        };
        assert!(matches!(
            s.check(&big, &built),
            Err(SizingError::Runaway { .. })
        ));
    }
}
