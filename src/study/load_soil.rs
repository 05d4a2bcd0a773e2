//! The soil of a terrain: `soil = "preset"` or a `[terrain.soil]` table, and soil files
//! (`[soil]`) for `simulate --soil-file` and `wheel-rig --soil-file`.

use std::path::Path;

use serde::Deserialize;

use super::LoadError;
use super::StudyError;
use super::load::Validator;
use super::schema::{RawSoil, RawSoilTable, S};
use crate::terrain::{Soil, SoilError};

/// A soil file: one `[soil]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SoilFile {
    soil: RawSoil,
}

/// Reads a soil file's `[soil]` table.
pub fn read_soil_file(path: &Path) -> Result<Soil, StudyError> {
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Read {
        path: path.to_owned(),
        source,
    })?;
    let v = Validator { path, text: &text };
    let raw: SoilFile = toml::from_str(&text).map_err(|e| v.syntax(&e))?;
    v.soil(&raw.soil, "soil", 0..0)
}

impl Validator<'_> {
    /// The soil `raw` at `key`; `at` is the span errors point to for a preset's name.
    pub(super) fn soil(
        &self,
        raw: &RawSoil,
        key: &str,
        at: std::ops::Range<usize>,
    ) -> Result<Soil, StudyError> {
        let preset = |name: &str, span| {
            Soil::preset(name).ok_or_else(|| {
                self.bad(
                    span,
                    key,
                    format!("{name:?}"),
                    format!("a soil preset: {}", Soil::preset_names()),
                )
            })
        };
        let t: &RawSoilTable = match raw {
            RawSoil::Preset(name) => return preset(name, at),
            RawSoil::Table(t) => t,
        };
        let base = match &t.preset {
            Some(p) => Some(preset(p.get_ref(), p.span())?),
            None => None,
        };
        let fields: [(&Option<S<f64>>, &str); 11] = [
            (&t.n, "n"),
            (&t.k_c, "k_c"),
            (&t.k_phi, "k_phi"),
            (&t.cohesion_pa, "cohesion_pa"),
            (&t.friction_deg, "friction_deg"),
            (&t.shear_modulus_m, "shear_modulus_m"),
            (&t.shear_modulus_lateral_m, "shear_modulus_lateral_m"),
            (&t.density_kg_per_m3, "density_kg_per_m3"),
            (&t.a0, "a0"),
            (&t.a1, "a1"),
            (&t.unload_modulus_pa_per_m, "unload_modulus_pa_per_m"),
        ];
        // Without a preset the soil's own numbers are required; the Wong–Reece coefficients,
        // the lateral modulus and the unloading line have defaults (docs/soil.md).
        let required = [
            "n",
            "k_c",
            "k_phi",
            "cohesion_pa",
            "friction_deg",
            "shear_modulus_m",
            "density_kg_per_m3",
        ];
        let mut soil = base.unwrap_or(Soil {
            n: f64::NAN,
            k_c: f64::NAN,
            k_phi: f64::NAN,
            cohesion: f64::NAN,
            friction: f64::NAN,
            shear_modulus: f64::NAN,
            shear_modulus_lateral: f64::NAN,
            density: f64::NAN,
            a0: 0.4,
            a1: 0.15,
            unload_modulus: 2e8,
        });
        let lateral_given = t.shear_modulus_lateral_m.is_some();
        let span_of = |name: &str| -> std::ops::Range<usize> {
            fields
                .iter()
                .find(|f| f.1 == name)
                .and_then(|f| f.0.as_ref())
                .map_or(at.clone(), |v| v.span())
        };
        for (v, name) in fields {
            let Some(v) = v else {
                if base.is_none() && required.contains(&name) {
                    return Err(self.bad(
                        at.clone(),
                        &format!("{key}.{name}"),
                        "(missing)",
                        "a number (or a `preset` to start from)",
                    ));
                }
                continue;
            };
            let x = *v.get_ref();
            assert!(soil.set(name, x), "{name} is one of Soil::KEYS");
            if name == "shear_modulus_m" && !lateral_given && base.is_none() {
                soil.shear_modulus_lateral = x;
            }
        }
        soil.validated().map_err(
            |SoilError {
                 key: k,
                 value,
                 allowed,
             }| { self.bad(span_of(k), &format!("{key}.{k}"), value, allowed) },
        )
    }
}
