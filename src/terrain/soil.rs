//! The ground's material where it is soil: Bekker–Wong pressure–sinkage, Mohr–Coulomb strength,
//! Janosi–Hanamoto shear deformation, the Wong–Reece stress distribution's coefficients and
//! the unloading line that sets elastic rebound. Presets carry their published sources
//! (`docs/soil.md` says which number comes from where).

use std::f64::consts::PI;

/// Soil parameters, SI.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Soil {
    /// Sinkage exponent n (> 0).
    pub n: f64,
    /// Cohesive modulus k_c, N/m^(n+1).
    pub k_c: f64,
    /// Frictional modulus k_φ, N/m^(n+2).
    pub k_phi: f64,
    /// Cohesion c, Pa.
    pub cohesion: f64,
    /// Internal friction angle φ, rad (0 ≤ φ < π/2).
    pub friction: f64,
    /// Janosi–Hanamoto shear deformation modulus K, m, along the wheel's travel.
    pub shear_modulus: f64,
    /// The same across it (K_y), m.
    pub shear_modulus_lateral: f64,
    /// Bulk density ρ, kg/m³.
    pub density: f64,
    /// Wong–Reece coefficients of the angle of maximum stress θm = (a0 + a1 s) θ₁.
    pub a0: f64,
    /// See `a0`.
    pub a1: f64,
    /// Slope of the unloading and reloading line, Pa/m: soil pressed to depth z_max and
    /// unloaded springs back by (k_c/b + k_φ) z_maxⁿ / this (elastic rebound); a rear wheel in
    /// the rut reloads along it until it passes z_max (the multi-pass rule of Chrono's SCM).
    pub unload_modulus: f64,
}

/// A soil parameter out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key} = {value}: allowed {allowed}")]
pub struct SoilError {
    /// The parameter's name in study files.
    pub key: &'static str,
    /// Its value.
    pub value: f64,
    /// What is allowed.
    pub allowed: &'static str,
}

/// A named soil with where its numbers come from.
#[derive(Debug, Clone, Copy)]
pub struct Preset {
    /// Its name in study files and on the command line.
    pub name: &'static str,
    /// The parameters.
    pub soil: Soil,
    /// Where they come from.
    pub source: &'static str,
}

const fn deg(d: f64) -> f64 {
    d * PI / 180.0
}

/// The shipped presets (sources in `docs/soil.md`).
pub const PRESETS: [Preset; 5] = [
    Preset {
        name: "dry-sand",
        soil: Soil {
            n: 1.1,
            k_c: 0.99e3,
            k_phi: 1528.43e3,
            cohesion: 1.04e3,
            friction: deg(28.0),
            shear_modulus: 0.02,
            shear_modulus_lateral: 0.02,
            density: 1600.0,
            a0: 0.4,
            a1: 0.15,
            unload_modulus: 2e8,
        },
        source: "Wong, Theory of Ground Vehicles (LLL dry sand): n, k_c, k_φ, c, φ; K from Wong's 10–25 mm for sand; a0, a1 Ishigami; ρ, unloading assumed",
    },
    Preset {
        name: "lunar-nominal",
        soil: Soil {
            n: 1.0,
            k_c: 1.4e3,
            k_phi: 820e3,
            cohesion: 170.0,
            friction: deg(35.0),
            shear_modulus: 0.0178,
            shear_modulus_lateral: 0.0178,
            density: 1600.0,
            a0: 0.4,
            a1: 0.15,
            unload_modulus: 2e8,
        },
        source: "Carrier 2006 / Lunar Sourcebook nominal (soil B); as set in Chrono's Curiosity SCM demo, K 17.8 mm",
    },
    Preset {
        name: "mars-dlr-simulant",
        soil: Soil {
            n: 0.8,
            k_c: 5.79e3,
            k_phi: 180e3,
            cohesion: 300.0,
            friction: deg(17.8),
            shear_modulus: 0.01,
            shear_modulus_lateral: 0.01,
            density: 1500.0,
            a0: 0.4,
            a1: 0.15,
            unload_modulus: 2e8,
        },
        source: "DLR mechanical Mars simulant as quoted second-hand (not checked at source); K, ρ assumed",
    },
    Preset {
        name: "ishigami-2007",
        soil: Soil {
            n: 1.0,
            k_c: 1.37e3,
            k_phi: 814e3,
            cohesion: 800.0,
            friction: deg(37.2),
            shear_modulus: 0.036,
            shear_modulus_lateral: 0.013,
            density: 1600.0,
            a0: 0.4,
            a1: 0.15,
            unload_modulus: 2e8,
        },
        source: "Ishigami et al. 2007 (lunar regolith simulant test bed) as set in wmrde's wgcParams.m; K at zero slip angle",
    },
    Preset {
        name: "gravel",
        soil: Soil {
            n: 1.0,
            k_c: 0.0,
            k_phi: 3.0e7,
            cohesion: 0.0,
            friction: deg(40.0),
            shear_modulus: 0.001,
            shear_modulus_lateral: 0.001,
            density: 1700.0,
            a0: 0.4,
            a1: 0.15,
            unload_modulus: 2e8,
        },
        source: "argued (n, k, c, φ, ρ), with K from the field's profile over K (docs/soil.md): firm cohesionless granular soil",
    },
];

impl Soil {
    /// The preset called `name`.
    pub fn preset(name: &str) -> Option<Soil> {
        PRESETS.iter().find(|p| p.name == name).map(|p| p.soil)
    }

    /// A soil as stiff and as strong as the ground the rigid model stands for, to test the
    /// rigid limit against (`docs/soil.md`): k_φ 1e12 N/m³, elastic (its unloading line is its
    /// loading line, so it keeps no ruts), no cohesion, tan φ = 1.2 and a Janosi K of 1 µm.
    /// Then the tyre's tread, in series with the soil's shear, carries what it does on rigid
    /// ground: the soil is as strong as the strongest tread friction of Table 2 (μ_y 1.2 of
    /// the D 90 mm wheel) and stiffer in shear than any tread (`docs/soil.md`, the rigid
    /// limit). Rough ground needs every limit: on brick-like fBm
    /// a wheel bears on asperities over arcs of a millimetre or two, where a Bekker plate 2 mm
    /// wide carrying 10 N on a knife-edge sinks √(W/(k b)), 2 mm at k_φ 1e9 and 0.07 mm at 1e12;
    /// and the shear displacement along an arc of length L is about s·L, so a K of 0.3 mm
    /// (enough on flat ground) leaves the shear half mobilised at the slips the tread's law
    /// carries its force at.
    pub fn rigid_limit() -> Soil {
        Soil {
            n: 1.0,
            k_c: 0.0,
            k_phi: 1e12,
            cohesion: 0.0,
            friction: 1.2_f64.atan(),
            shear_modulus: 1e-6,
            shear_modulus_lateral: 1e-6,
            density: 1700.0,
            a0: 0.4,
            a1: 0.15,
            unload_modulus: 1e12,
        }
    }

    /// The preset names, for error messages.
    pub fn preset_names() -> String {
        PRESETS.map(|p| p.name).join(", ")
    }

    /// The parameters' names in files (a `[terrain.soil]` table, `soil.<key>` to calibrate).
    pub const KEYS: [&'static str; 11] = [
        "n",
        "k_c",
        "k_phi",
        "cohesion_pa",
        "friction_deg",
        "shear_modulus_m",
        "shear_modulus_lateral_m",
        "density_kg_per_m3",
        "a0",
        "a1",
        "unload_modulus_pa_per_m",
    ];

    /// Sets the parameter a file names `key` to `value` in the file's units (degrees for
    /// `friction_deg`, SI otherwise); false for an unknown key. The value is not checked:
    /// [`Soil::validated`] does that. On an isotropic soil (the lateral K equal to the
    /// travel K) `shear_modulus_m` moves both, so the soil stays isotropic; a lateral K of its
    /// own is set with `shear_modulus_lateral_m`.
    pub fn set(&mut self, key: &str, value: f64) -> bool {
        // Equal to the bit: the same value set once, as a preset or a file writes it.
        let isotropic = self.shear_modulus_lateral.to_bits() == self.shear_modulus.to_bits();
        if key == "shear_modulus_m" && isotropic {
            self.shear_modulus_lateral = value;
        }
        let slot = match key {
            "n" => &mut self.n,
            "k_c" => &mut self.k_c,
            "k_phi" => &mut self.k_phi,
            "cohesion_pa" => &mut self.cohesion,
            "friction_deg" => {
                self.friction = value.to_radians();
                return true;
            }
            "shear_modulus_m" => &mut self.shear_modulus,
            "shear_modulus_lateral_m" => &mut self.shear_modulus_lateral,
            "density_kg_per_m3" => &mut self.density,
            "a0" => &mut self.a0,
            "a1" => &mut self.a1,
            "unload_modulus_pa_per_m" => &mut self.unload_modulus,
            _ => return false,
        };
        *slot = value;
        true
    }

    /// Checks every parameter's range; the first one out of range is the error.
    pub fn validated(self) -> Result<Self, SoilError> {
        let checks: [(&'static str, f64, bool, &'static str); 11] = [
            ("n", self.n, self.n > 0.0 && self.n <= 3.0, "0 < n ≤ 3"),
            ("k_c", self.k_c, self.k_c >= 0.0, "≥ 0 N/m^(n+1)"),
            ("k_phi", self.k_phi, self.k_phi >= 0.0, "≥ 0 N/m^(n+2)"),
            ("cohesion_pa", self.cohesion, self.cohesion >= 0.0, "≥ 0 Pa"),
            (
                "friction_deg",
                self.friction.to_degrees(),
                (0.0..90.0).contains(&self.friction.to_degrees()),
                "0 ≤ φ < 90°",
            ),
            (
                "shear_modulus_m",
                self.shear_modulus,
                self.shear_modulus > 0.0,
                "> 0 m",
            ),
            (
                "shear_modulus_lateral_m",
                self.shear_modulus_lateral,
                self.shear_modulus_lateral > 0.0,
                "> 0 m",
            ),
            (
                "density_kg_per_m3",
                self.density,
                self.density > 0.0,
                "> 0 kg/m³",
            ),
            ("a0", self.a0, (0.0..=1.0).contains(&self.a0), "0 ≤ a0 ≤ 1"),
            ("a1", self.a1, (0.0..=1.0).contains(&self.a1), "0 ≤ a1 ≤ 1"),
            (
                "unload_modulus_pa_per_m",
                self.unload_modulus,
                self.unload_modulus > 0.0,
                "> 0 Pa/m",
            ),
        ];
        for (key, value, ok, allowed) in checks {
            // NaN fails every comparison above, so it is refused here too.
            if !ok {
                return Err(SoilError {
                    key,
                    value,
                    allowed,
                });
            }
        }
        if self.k_c == 0.0 && self.k_phi == 0.0 {
            return Err(SoilError {
                key: "k_phi",
                value: 0.0,
                allowed: "k_c or k_phi > 0 (soil that bears no pressure)",
            });
        }
        Ok(self)
    }

    /// Bekker's modulus k_c/b + k_φ for a contact of width `b` (m), N/m^(n+2).
    pub fn modulus(&self, b: f64) -> f64 {
        self.k_c / b + self.k_phi
    }

    /// The passive earth pressure coefficient N_φ = tan²(45° + φ/2) (Rankine).
    pub fn passive_coefficient(&self) -> f64 {
        (PI / 4.0 + self.friction / 2.0).tan().powi(2)
    }

    /// Terzaghi's ultimate bearing pressure of a strip footing of width `b` at depth `depth`
    /// (m), Pa, with g = `gravity`: c N_c + γ D N_q + ½ γ b N_γ, the factors in Vesić's form.
    pub fn bearing_capacity(&self, b: f64, depth: f64, gravity: f64) -> f64 {
        let t = self.friction.tan();
        let n_q = (PI * t).exp() * self.passive_coefficient();
        let n_c = if t > 0.0 { (n_q - 1.0) / t } else { 2.0 + PI };
        let n_gamma = 2.0 * (n_q + 1.0) * t;
        let gamma = self.density * gravity;
        self.cohesion * n_c + gamma * depth.max(0.0) * n_q + 0.5 * gamma * b * n_gamma
    }

    /// Rankine's passive pressure on a vertical wall at depth `h` (m), Pa: γ h N_φ + 2c√N_φ.
    pub fn passive_pressure(&self, h: f64, gravity: f64) -> f64 {
        let n_phi = self.passive_coefficient();
        self.density * gravity * h.max(0.0) * n_phi + 2.0 * self.cohesion * n_phi.sqrt()
    }

    /// Rankine's passive resistance of a vertical wall of unit width to depth `h`, N/m:
    /// ½ γ h² N_φ + 2 c h √N_φ (the soil a sidewall or a body face bulldozes).
    pub fn passive_resistance(&self, h: f64, gravity: f64) -> f64 {
        let n_phi = self.passive_coefficient();
        let h = h.max(0.0);
        0.5 * self.density * gravity * h * h * n_phi + 2.0 * self.cohesion * h * n_phi.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_travel_modulus_moves_the_lateral_one_only_on_an_isotropic_soil() {
        let mut gravel = Soil::preset("gravel").unwrap();
        assert!(gravel.set("shear_modulus_m", 0.004));
        assert_eq!(
            (gravel.shear_modulus, gravel.shear_modulus_lateral),
            (0.004, 0.004)
        );
        let mut bed = Soil::preset("ishigami-2007").unwrap();
        assert!(bed.set("shear_modulus_m", 0.002));
        assert_eq!(
            (bed.shear_modulus, bed.shear_modulus_lateral),
            (0.002, 0.013)
        );
        assert!(bed.set("shear_modulus_lateral_m", 0.004));
        assert_eq!(bed.shear_modulus.to_bits(), 0.002f64.to_bits());
    }
}
