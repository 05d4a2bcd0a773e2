//! The design variables and the rest of the rover's parameters (paper §5.2, Table 2).
//!
//! [`Design`] holds what the optimiser varies; [`RoverParams`] everything else. How the wheel's
//! mass and tyre parameters follow from the design is explicit ([`WheelModel`]): the paper
//! measured two wheels, and between them the model interpolates.

use super::mass::Sizing;
use super::tyre::TyreParams;

/// The most disks a wheel may have (each tread ring on soil keeps its deflection per disk).
pub const MAX_DISKS: usize = 64;

/// The widest a disk may be by default, m: the grid step of every shipped terrain (256 samples
/// a metre). A disk reads the terrain only along its mid-plane, and five disks over a 55 mm
/// wheel are 11 mm apart, so they miss the relief between them: that wheel spends 4% more
/// energy a metre on soil, and 6% more on rigid ground, than it does converged (`docs/soil.md`,
/// *The wheel's disks*). Studies and `simulate` narrow it to a finer terrain's grid step.
pub const DEFAULT_DISK_PITCH: f64 = 1.0 / 256.0;

/// The body joint between the front and rear halves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Joint {
    /// The halves roll freely about the longitudinal axis through the centre link.
    Free,
    /// The halves are one rigid body.
    Fixed,
}

impl Joint {
    /// Both modes.
    pub const ALL: [Joint; 2] = [Joint::Free, Joint::Fixed];

    /// The name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Joint::Free => "free",
            Joint::Fixed => "fixed",
        }
    }
}

impl std::str::FromStr for Joint {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::names::parse(&Joint::ALL, Joint::name, s)
    }
}

/// The design variables.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Design {
    /// Wheel diameter D, m (0.02 ..= 0.5). Paper: 0.09 or 0.06.
    pub wheel_diameter: f64,
    /// Wheel width, m (0.005 ..= 0.3). Paper: 0.055 or 0.025.
    pub wheel_width: f64,
    /// Height of the gear units' bottom above the wheel axis, m (0 ..= 0.2), so that the road
    /// clearance is D/2 + this. Paper: 0.015.
    pub gear_offset: f64,
    /// Radial wheel stiffness K_v: the whole wheel's stiffness on flat ground, N/m
    /// (100 ..= 1e6). Paper: 3000 (D 90 mm), 5000 (D 60 mm).
    pub radial_stiffness: f64,
    /// Body joint.
    pub joint: Joint,
}

impl Design {
    /// Road clearance: ground to the gear units' bottom on flat ground, m.
    pub fn clearance(&self) -> f64 {
        self.wheel_diameter / 2.0 + self.gear_offset
    }

    /// The four search variables as tables and figures give them: wheel diameter, wheel width
    /// and clearance in mm, radial stiffness in N/m.
    pub fn in_report_units(&self) -> [f64; 4] {
        [
            1000.0 * self.wheel_diameter,
            1000.0 * self.wheel_width,
            1000.0 * self.clearance(),
            self.radial_stiffness,
        ]
    }
}

/// How a wheel's mass follows from its size.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum MassLaw {
    /// m = ρ_A · π D w + m_hub: rim and tread by their area, and a hub. `docs/design.md` fits
    /// ρ_A to Table 2's 90 × 55 mm wheel (0.10 kg); the law then gives the 60 × 25 mm wheel
    /// 35 g against Table 2's 0.03 kg.
    Tread {
        /// ρ_A, kg/m² (> 0).
        kg_per_m2: f64,
        /// The hub, kg (≥ 0).
        hub_kg: f64,
    },
    /// A fixed mass, kg (> 0): the presets use Table 2's values exactly.
    Fixed {
        /// The mass, kg.
        kg: f64,
    },
}

/// How the tyre parameters follow from the wheel diameter.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum TyreLaw {
    /// The same parameters whatever the size.
    Fixed(TyreParams),
    /// Table 2's two measured wheels (D 60 and 90 mm), interpolated linearly in D between them
    /// and held at the nearer wheel's values outside. The paper gives no scaling law, and its
    /// two wheels differ in rubber and tread as much as in size (μ 0.6 vs 0.9), so nothing
    /// beyond the measured range is claimed.
    Table2,
}

/// The wheel model: mass, tyre and inertia as functions of the design.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WheelModel {
    /// Mass law.
    pub mass: MassLaw,
    /// Tyre law.
    pub tyre: TyreLaw,
}

/// The tyre of the paper's D = 60 mm wheel (Table 2 (b)).
pub const TABLE2_D60: TyreParams = TyreParams {
    longitudinal_stiffness: 150.0,
    lateral_stiffness: 500.0,
    mu_x: 0.6,
    mu_y: 0.8,
};

/// The tyre of the paper's D = 90 mm wheel (Table 2 (b)).
pub const TABLE2_D90: TyreParams = TyreParams {
    longitudinal_stiffness: 50.0,
    lateral_stiffness: 500.0,
    mu_x: 0.9,
    mu_y: 1.2,
};

impl WheelModel {
    /// Wheel mass, kg.
    pub fn mass(&self, d: &Design) -> f64 {
        match self.mass {
            MassLaw::Tread { kg_per_m2, hub_kg } => {
                kg_per_m2 * std::f64::consts::PI * d.wheel_diameter * d.wheel_width + hub_kg
            }
            MassLaw::Fixed { kg } => kg,
        }
    }

    /// Spin inertia of the wheel about its axle, kg·m²: a solid cylinder, m R²/2.
    pub fn spin_inertia(&self, d: &Design) -> f64 {
        0.5 * self.mass(d) * (d.wheel_diameter / 2.0).powi(2)
    }

    /// Tyre parameters for the design's wheel.
    pub fn tyre(&self, d: &Design) -> TyreParams {
        match self.tyre {
            TyreLaw::Fixed(t) => t,
            TyreLaw::Table2 => {
                let t = ((d.wheel_diameter - 0.06) / 0.03).clamp(0.0, 1.0);
                let mix = |a: f64, b: f64| a + (b - a) * t;
                TyreParams {
                    longitudinal_stiffness: mix(
                        TABLE2_D60.longitudinal_stiffness,
                        TABLE2_D90.longitudinal_stiffness,
                    ),
                    lateral_stiffness: mix(
                        TABLE2_D60.lateral_stiffness,
                        TABLE2_D90.lateral_stiffness,
                    ),
                    mu_x: mix(TABLE2_D60.mu_x, TABLE2_D90.mu_x),
                    mu_y: mix(TABLE2_D60.mu_y, TABLE2_D90.mu_y),
                }
            }
        }
    }
}

/// Everything about the rover that is not a design variable.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoverParams {
    /// Mass of each body half, kg (> 0). Table 2: 1.8.
    pub half_mass: f64,
    /// Mass of the centre joint and link, kg (> 0). Table 2: 0.23.
    pub link_mass: f64,
    /// Body length along the course (both halves), m (> 0). Paper: about 0.25.
    pub body_length: f64,
    /// Body width, m (> 0). Paper: about 0.25.
    pub body_width: f64,
    /// Body height, m (> 0); sets the halves' inertia. Default 0.06 (Figures 10–12).
    pub body_height: f64,
    /// Distance between front and rear axles, m (> 0). Default 0.20 (Figures 10–12).
    pub wheelbase: f64,
    /// Distance between left and right wheel mid-planes, m (> 0). Default 0.25.
    pub track: f64,
    /// Wheel model.
    pub wheel: WheelModel,
    /// Radial wheel damping D_v, N·s/m (≥ 0). Table 2: 200.
    pub radial_damping: f64,
    /// Motor gain K_p on the motor side, N·m·s/rad (> 0). Table 2: 0.002.
    pub motor_gain: f64,
    /// Gear ratio G (≥ 1): the wheel-side gain is K_p G². Default 16 (`docs/design.md`: a general
    /// engine needed about 0.5 N·m·s/rad at the wheel to hold ω_d on rough ground).
    pub gear_ratio: f64,
    /// Stall torque at the wheel, N·m (> 0). Default 0.5.
    pub stall_torque: f64,
    /// Rotor and gear-train inertia on the motor side, kg·m² (≥ 0): reflected to the wheel as
    /// J G². Default 5e-6, a small DC gearmotor; it must keep the sampled motor loop stable,
    /// K_p G² T / (J_wheel + J G²) < 2 (checked).
    pub rotor_inertia: f64,
    /// Desired wheel speed ω_d, rad/s (> 0). Table 2: 3.0.
    pub omega_desired: f64,
    /// Motor control period, s (> 0). Paper: 0.003.
    pub control_period: f64,
    /// Vertical body stiffness K_bv, N/m (> 0). Table 2: 1200.
    pub body_vertical_stiffness: f64,
    /// Vertical body viscosity D_bv, N·s/m (≥ 0). Table 2: 200.
    pub body_vertical_damping: f64,
    /// Longitudinal body stiffness K_bl, N/m (> 0). Table 2: 500.
    pub body_longitudinal_stiffness: f64,
    /// Longitudinal body viscosity D_bl, N·s/m (≥ 0). Table 2: 50.
    pub body_longitudinal_damping: f64,
    /// Dynamic friction coefficient body–terrain μ_bt (≥ 0). Table 2: 0.4.
    pub body_friction: f64,
    /// How the drives and struts follow the design (`None`: as built, with `half_mass` and
    /// `stall_torque` as given). See [`Sizing`].
    pub sizing: Option<Sizing>,
    /// Disks per wheel N (1 ..= [`MAX_DISKS`]). Default 5. With `disk_pitch`, the fewest.
    pub disks: usize,
    /// The widest a disk may be, m (> 0; default [`DEFAULT_DISK_PITCH`]; `None`: `disks`
    /// whatever the width). A wheel gets ⌈width / pitch⌉ disks if that is more than `disks`
    /// (at most [`MAX_DISKS`]): a disk sees the terrain only along its mid-plane, so a disk
    /// wider than the terrain's grid step misses the relief between its neighbours.
    #[serde(default)]
    pub disk_pitch: Option<f64>,
    /// Sectors per disk M (8 ..= 720). Default 36: a gravel run's time to goal moves by under
    /// 0.3% against 144 sectors and 10 disks.
    pub sectors: usize,
    /// Integration step, s (> 0). Paper: 0.0005.
    pub dt: f64,
}

/// A parameter outside its allowed range, or an unknown parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoverError {
    /// A value outside its range.
    #[error("{key} must be {allowed}, got {value}")]
    Range {
        /// The parameter.
        key: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A key that names no parameter.
    #[error("unknown rover parameter `{key}` (known: {known})")]
    UnknownKey {
        /// The key given.
        key: String,
        /// The known keys.
        known: String,
    },
}

/// A named preset: the paper's rover with one of its two wheels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Preset {
    /// D = 90 mm wheels (Table 2, right column).
    PaperD90,
    /// D = 60 mm wheels (Table 2, left column).
    PaperD60,
}

impl std::str::FromStr for Preset {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::names::parse(&Preset::ALL, Preset::name, s)
    }
}

impl Preset {
    /// Both presets.
    pub const ALL: [Preset; 2] = [Preset::PaperD90, Preset::PaperD60];

    /// The name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::PaperD90 => "paper-d90",
            Preset::PaperD60 => "paper-d60",
        }
    }

    /// The preset's design and parameters, reproducing Table 2.
    pub fn build(self, joint: Joint) -> (Design, RoverParams) {
        let (diameter, width, stiffness, mass, tyre) = match self {
            Preset::PaperD90 => (0.09, 0.055, 3000.0, 0.10, TABLE2_D90),
            Preset::PaperD60 => (0.06, 0.025, 5000.0, 0.03, TABLE2_D60),
        };
        let design = Design {
            wheel_diameter: diameter,
            wheel_width: width,
            gear_offset: 0.015,
            radial_stiffness: stiffness,
            joint,
        };
        let params = RoverParams {
            half_mass: 1.8,
            link_mass: 0.23,
            body_length: 0.25,
            body_width: 0.25,
            body_height: 0.06,
            wheelbase: 0.20,
            track: 0.25,
            wheel: WheelModel {
                mass: MassLaw::Fixed { kg: mass },
                tyre: TyreLaw::Fixed(tyre),
            },
            radial_damping: 200.0,
            motor_gain: 0.002,
            gear_ratio: 16.0,
            stall_torque: 0.5,
            rotor_inertia: 5e-6,
            omega_desired: 3.0,
            control_period: 0.003,
            body_vertical_stiffness: 1200.0,
            body_vertical_damping: 200.0,
            body_longitudinal_stiffness: 500.0,
            body_longitudinal_damping: 50.0,
            body_friction: 0.4,
            sizing: None,
            disks: 5,
            disk_pitch: Some(DEFAULT_DISK_PITCH),
            sectors: 36,
            dt: 0.0005,
        };
        (design, params)
    }
}

fn check(key: &'static str, value: f64, ok: bool, allowed: &'static str) -> Result<(), RoverError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(RoverError::Range {
            key,
            value,
            allowed,
        })
    }
}

impl Design {
    /// Checks every variable against its range.
    pub fn validate(&self) -> Result<(), RoverError> {
        let d = self;
        check(
            "wheel_diameter",
            d.wheel_diameter,
            (0.02..=0.5).contains(&d.wheel_diameter),
            "in [0.02, 0.5] m",
        )?;
        check(
            "wheel_width",
            d.wheel_width,
            (0.005..=0.3).contains(&d.wheel_width),
            "in [0.005, 0.3] m",
        )?;
        check(
            "gear_offset",
            d.gear_offset,
            (0.0..=0.2).contains(&d.gear_offset),
            "in [0, 0.2] m above the wheel axis (below it the gear unit would hang under the hub)",
        )?;
        check(
            "radial_stiffness",
            d.radial_stiffness,
            (100.0..=1e6).contains(&d.radial_stiffness),
            "in [100, 1e6] N/m",
        )
    }
}

impl RoverParams {
    /// The disks a wheel of width `width` m gets: `disks`, or more where `disk_pitch` asks
    /// for them (at most [`MAX_DISKS`]).
    pub fn disks_for(&self, width: f64) -> usize {
        match self.disk_pitch {
            // A width a whole number of pitches wide, to rounding, takes that many disks.
            Some(pitch) => {
                let needed = (width / pitch * (1.0 - 1e-9)).ceil();
                self.disks.max(needed.min(MAX_DISKS as f64) as usize)
            }
            None => self.disks,
        }
    }

    /// Narrows `disk_pitch` to a terrain's grid step `step` m where the step is the finer (no
    /// pitch stays none): what `simulate` does unless the pitch is set.
    pub fn fit_disks_to_grid(&mut self, step: f64) {
        if let Some(pitch) = self.disk_pitch.as_mut() {
            *pitch = pitch.min(step);
        }
    }

    /// Total mass of the rover with `design`'s wheels, kg.
    pub fn total_mass(&self, design: &Design) -> f64 {
        self.mass_breakdown(design).total_kg
    }

    /// Checks that the motor's sampled proportional loop is stable for `design`'s wheel: a
    /// zero-order-held gain K on inertia J with period T diverges when K T / J ≥ 2.
    pub fn check_motor_loop(&self, design: &Design) -> Result<(), RoverError> {
        let j = self.wheel.spin_inertia(design) + self.gear_ratio.powi(2) * self.rotor_inertia;
        let loop_gain = self.motor_gain * self.gear_ratio.powi(2) * self.control_period / j;
        check(
            "motor_gain",
            self.motor_gain,
            loop_gain < 2.0,
            "small enough that K_p G² T / (J_wheel + J_rotor G²) < 2 (raise rotor_inertia or lower gear_ratio)",
        )
    }

    /// Checks every parameter against its range.
    pub fn validate(&self) -> Result<(), RoverError> {
        let pos = |key, v: f64| check(key, v, v > 0.0, "> 0");
        let nonneg = |key, v: f64| check(key, v, v >= 0.0, ">= 0");
        pos("half_mass", self.half_mass)?;
        pos("link_mass", self.link_mass)?;
        pos("body_length", self.body_length)?;
        pos("body_width", self.body_width)?;
        pos("body_height", self.body_height)?;
        pos("wheelbase", self.wheelbase)?;
        pos("track", self.track)?;
        match self.wheel.mass {
            MassLaw::Tread { kg_per_m2, hub_kg } => {
                pos("tread_kg_per_m2", kg_per_m2)?;
                nonneg("hub_kg", hub_kg)?;
            }
            MassLaw::Fixed { kg } => pos("wheel_mass", kg)?,
        }
        if let TyreLaw::Fixed(t) = self.wheel.tyre {
            pos("longitudinal_stiffness", t.longitudinal_stiffness)?;
            pos("lateral_stiffness", t.lateral_stiffness)?;
            pos("mu_x", t.mu_x)?;
            pos("mu_y", t.mu_y)?;
        }
        if let Some(z) = &self.sizing {
            pos("torque_density_n_m_per_kg", z.torque_density)?;
            pos("traction_margin", z.traction_margin)?;
            nonneg("strut_kg_per_m", z.strut_kg_per_m)?;
            pos("body_kg", z.body_kg)?;
        }
        nonneg("radial_damping", self.radial_damping)?;
        pos("motor_gain", self.motor_gain)?;
        check(
            "gear_ratio",
            self.gear_ratio,
            self.gear_ratio >= 1.0,
            ">= 1",
        )?;
        pos("stall_torque", self.stall_torque)?;
        nonneg("rotor_inertia", self.rotor_inertia)?;
        pos("omega_desired", self.omega_desired)?;
        pos("control_period", self.control_period)?;
        pos("body_vertical_stiffness", self.body_vertical_stiffness)?;
        nonneg("body_vertical_damping", self.body_vertical_damping)?;
        pos(
            "body_longitudinal_stiffness",
            self.body_longitudinal_stiffness,
        )?;
        nonneg("body_longitudinal_damping", self.body_longitudinal_damping)?;
        nonneg("body_friction", self.body_friction)?;
        let disks = self.disks as f64;
        check(
            "disks",
            disks,
            (1..=MAX_DISKS).contains(&self.disks),
            "a whole number in [1, 64]",
        )?;
        // The text above spells MAX_DISKS out (an error's text is static).
        const _: () = assert!(MAX_DISKS == 64);
        if let Some(pitch) = self.disk_pitch {
            pos("disk_pitch", pitch)?;
        }
        let sectors = self.sectors as f64;
        check(
            "sectors",
            sectors,
            (8..=720).contains(&self.sectors),
            "a whole number in [8, 720]",
        )?;
        check(
            "dt",
            self.dt,
            self.dt > 0.0 && self.dt <= self.control_period,
            "> 0 s and <= control_period",
        )
    }
}

/// A setter of one parameter from an SI value.
type Setter = fn(&mut Design, &mut RoverParams, f64);

/// Every parameter [`set`] accepts, by key: the one list the keys and the setters come from.
const SETTERS: &[(&str, Setter)] = &[
    ("wheel_diameter", |d, _, v| d.wheel_diameter = v),
    ("wheel_width", |d, _, v| d.wheel_width = v),
    ("gear_offset", |d, _, v| d.gear_offset = v),
    ("radial_stiffness", |d, _, v| d.radial_stiffness = v),
    ("wheel_mass", |_, p, v| {
        p.wheel.mass = MassLaw::Fixed { kg: v }
    }),
    ("half_mass", |_, p, v| p.half_mass = v),
    ("link_mass", |_, p, v| p.link_mass = v),
    ("body_length", |_, p, v| p.body_length = v),
    ("body_width", |_, p, v| p.body_width = v),
    ("body_height", |_, p, v| p.body_height = v),
    ("wheelbase", |_, p, v| p.wheelbase = v),
    ("track", |_, p, v| p.track = v),
    ("radial_damping", |_, p, v| p.radial_damping = v),
    ("motor_gain", |_, p, v| p.motor_gain = v),
    ("gear_ratio", |_, p, v| p.gear_ratio = v),
    ("stall_torque", |_, p, v| p.stall_torque = v),
    ("rotor_inertia", |_, p, v| p.rotor_inertia = v),
    ("omega_desired", |_, p, v| p.omega_desired = v),
    ("control_period", |_, p, v| p.control_period = v),
    ("body_vertical_stiffness", |_, p, v| {
        p.body_vertical_stiffness = v
    }),
    ("body_vertical_damping", |_, p, v| {
        p.body_vertical_damping = v
    }),
    ("body_longitudinal_stiffness", |_, p, v| {
        p.body_longitudinal_stiffness = v
    }),
    ("body_longitudinal_damping", |_, p, v| {
        p.body_longitudinal_damping = v
    }),
    ("body_friction", |_, p, v| p.body_friction = v),
    ("disks", |_, p, v| p.disks = whole(v)),
    ("disk_pitch", |_, p, v| p.disk_pitch = Some(v)),
    ("sectors", |_, p, v| p.sectors = whole(v)),
    ("dt", |_, p, v| p.dt = v),
];

/// A whole number from an SI value, or one out of every range (so validation names it).
fn whole(v: f64) -> usize {
    if v >= 0.0 && v.fract() == 0.0 {
        v as usize
    } else {
        usize::MAX
    }
}

/// The keys [`set`] accepts.
pub fn keys() -> impl Iterator<Item = &'static str> {
    SETTERS.iter().map(|(k, _)| *k)
}

/// Sets one parameter by name (SI units), then validates both structs: for `--set key=value`.
pub fn set(
    design: &mut Design,
    params: &mut RoverParams,
    key: &str,
    value: f64,
) -> Result<(), RoverError> {
    let Some((_, setter)) = SETTERS.iter().find(|(k, _)| *k == key) else {
        return Err(RoverError::UnknownKey {
            key: key.to_owned(),
            known: keys().collect::<Vec<_>>().join(", "),
        });
    };
    setter(design, params, value);
    design.validate()?;
    params.validate()?;
    params.check_motor_loop(design)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn presets_reproduce_table_2() {
        let (d, p) = Preset::PaperD90.build(Joint::Free);
        assert_relative_eq!(d.wheel_diameter, 0.09);
        assert_relative_eq!(d.wheel_width, 0.055);
        assert_relative_eq!(d.radial_stiffness, 3000.0);
        assert_relative_eq!(p.wheel.mass(&d), 0.1);
        assert_eq!(p.wheel.tyre(&d), TABLE2_D90);
        assert_relative_eq!(d.clearance(), 0.060, epsilon = 1e-12);
        let (d, p) = Preset::PaperD60.build(Joint::Fixed);
        assert_relative_eq!(d.radial_stiffness, 5000.0);
        assert_relative_eq!(p.wheel.mass(&d), 0.03);
        assert_eq!(p.wheel.tyre(&d), TABLE2_D60);
        assert_relative_eq!(d.clearance(), 0.045, epsilon = 1e-12);
        assert_relative_eq!(p.half_mass, 1.8);
        assert_relative_eq!(p.link_mass, 0.23);
        assert_relative_eq!(p.motor_gain, 0.002);
        assert_relative_eq!(p.omega_desired, 3.0);
        assert_relative_eq!(p.body_vertical_stiffness, 1200.0);
        assert_relative_eq!(p.body_vertical_damping, 200.0);
        assert_relative_eq!(p.body_longitudinal_stiffness, 500.0);
        assert_relative_eq!(p.body_longitudinal_damping, 50.0);
        assert_relative_eq!(p.body_friction, 0.4);
        assert_relative_eq!(p.radial_damping, 200.0);
        assert_relative_eq!(p.control_period, 0.003);
        assert_relative_eq!(p.dt, 0.0005);
        p.validate().unwrap();
        d.validate().unwrap();
        p.check_motor_loop(&d).unwrap();
    }

    #[test]
    fn bad_values_and_unknown_keys_are_refused_with_their_names() {
        let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
        let e = set(&mut d, &mut p, "wheel_diameter", -0.09).unwrap_err();
        assert!(e.to_string().contains("wheel_diameter") && e.to_string().contains("-0.09"));
        let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
        assert!(
            set(&mut d, &mut p, "half_mass", 0.0)
                .unwrap_err()
                .to_string()
                .contains("half_mass")
        );
        let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
        assert!(
            set(&mut d, &mut p, "gear_offset", -0.01)
                .unwrap_err()
                .to_string()
                .contains("below")
        );
        let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
        let e = set(&mut d, &mut p, "wheel_colour", 1.0).unwrap_err();
        assert!(matches!(e, RoverError::UnknownKey { .. }));
        let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
        assert!(set(&mut d, &mut p, "sectors", 36.5).is_err());
        assert!(set(&mut d, &mut p, "dt", f64::NAN).is_err());
        for bad in [0.0, -0.004, f64::NAN, f64::INFINITY] {
            let (mut d, mut p) = Preset::PaperD90.build(Joint::Free);
            let e = set(&mut d, &mut p, "disk_pitch", bad).unwrap_err();
            assert!(e.to_string().contains("disk_pitch"), "{e}");
        }
    }

    #[test]
    fn a_disk_pitch_gives_a_wide_wheel_disks_no_wider_than_it() {
        let (_, mut p) = Preset::PaperD90.build(Joint::Free);
        // By default, the study grids' step, 1/256 m: Table 2's 55 mm wheel 14.08 steps wide.
        let pitch = 1.0 / 256.0;
        assert_eq!(p.disk_pitch, Some(pitch));
        let n = p.disks_for(0.055);
        assert_eq!(n, 15);
        // The fewest disks no wider than the pitch.
        assert!(0.055 / n as f64 <= pitch && 0.055 / (n - 1) as f64 > pitch);
        // A narrow wheel keeps the fewest it is given.
        assert_eq!(p.disks_for(0.010), 5);
        // Exactly ten pitches wide, to rounding: ten disks, not eleven.
        p.disk_pitch = Some(0.0039);
        assert_eq!(p.disks_for(10.0 * 0.0039), 10);
        assert_eq!(p.disks_for(1.0), MAX_DISKS);
        p.disk_pitch = None;
        assert_eq!(p.disks_for(0.055), 5, "no pitch: the disks as given");
    }
}
