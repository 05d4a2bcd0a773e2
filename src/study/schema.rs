//! The study file as written: serde structs that mirror the TOML, unknown keys rejected, every
//! value that is range-checked kept with its span so an error can name its line.
//!
//! Keys are snake_case like the `--set` keys; a unit suffix (`_m`, `_s`, `_deg`, `_mb`) says
//! the unit where a key's value is not plainly SI.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

use crate::estimate::Method;
use crate::rover::{Joint, Preset};

pub(super) type S<T> = Spanned<T>;

/// A value spelled by its name (`paper-d90`, `free`): read through its `FromStr`, so every
/// name has one spelling in a study file (batch files, machine-written, use serde's own).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Name<T>(pub T);

impl<'de, T: std::str::FromStr<Err = crate::names::UnknownName>> Deserialize<'de> for Name<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map(Name).map_err(serde::de::Error::custom)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStudy {
    pub name: Option<S<String>>,
    pub description: Option<String>,
    pub terrain: Vec<RawTerrain>,
    pub rover: Option<RawRover>,
    pub protocol: Option<RawProtocol>,
    pub estimator: RawEstimator,
    pub cases: Option<RawCases>,
    pub robustness: Option<RawRobustness>,
    pub search: Option<RawSearch>,
    pub output: Option<RawOutput>,
    pub backend: Option<RawBackend>,
    /// A `calibrated.toml` written by `rover-opt calibrate`, whose values this study uses.
    pub calibration: Option<S<String>>,
    /// Field counts as a CSV (terrain, preset, joint, successes, trials[, paper_sim_pct]).
    pub observed_csv: Option<S<String>>,
    #[serde(default)]
    pub observed: Vec<RawObserved>,
    pub calibrate: Option<RawCalibrate>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObserved {
    pub terrain: S<String>,
    pub preset: S<Name<Preset>>,
    pub joint: S<Name<Joint>>,
    pub successes: Option<S<i64>>,
    pub trials: Option<S<i64>>,
    #[serde(default)]
    pub set: BTreeMap<S<String>, S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCalibrate {
    pub parameter: Vec<RawParameter>,
    pub grid: Option<S<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawParameter {
    pub name: S<String>,
    pub range: S<[f64; 2]>,
}

/// `calibrated.toml`: the fitted values, by parameter name.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCalibrated {
    pub source: Option<String>,
    pub values: BTreeMap<S<String>, S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSearch {
    pub joints: Vec<S<Name<Joint>>>,
    pub diameter_m: S<[f64; 2]>,
    pub width_m: S<[f64; 2]>,
    pub clearance_m: S<[f64; 2]>,
    pub stiffness_n_per_m: S<[f64; 2]>,
    pub mass: Option<RawMass>,
    pub mass_budget_kg: S<f64>,
    pub envelope_m: S<[f64; 3]>,
    pub budgets: S<i64>,
    pub swarm_particles: S<i64>,
    pub swarm_iterations: S<i64>,
    pub nelder_mead_iterations: S<i64>,
    pub first_trials: S<i64>,
    pub full_trials: S<i64>,
    pub final_trials: S<i64>,
    pub max_rounds: Option<S<i64>>,
    pub plateau: Option<S<f64>>,
    pub objectives: Option<S<Vec<String>>>,
    pub required_mean_free_path_m: Option<S<f64>>,
    pub quick: Option<RawQuick>,
}

/// A patch's size: one side of a square, or [along the course, across it], m.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
pub(super) enum Size {
    Square(f64),
    Sides([f64; 2]),
}

/// The mass model's coefficients (`docs/design.md`, "Mass model"); each has a default.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMass {
    pub tread_kg_per_m2: Option<S<f64>>,
    pub hub_kg: Option<S<f64>>,
    pub torque_density_n_m_per_kg: Option<S<f64>>,
    pub traction_margin: Option<S<f64>>,
    pub strut_kg_per_m: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawQuick {
    pub budgets: S<i64>,
    pub swarm_particles: S<i64>,
    pub swarm_iterations: S<i64>,
    pub nelder_mead_iterations: S<i64>,
    pub first_trials: S<i64>,
    pub full_trials: S<i64>,
    pub final_trials: S<i64>,
    pub robustness_trials: S<i64>,
    pub max_rounds: Option<S<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTerrain {
    pub name: S<String>,
    pub hurst: Option<S<f64>>,
    pub sigma: Option<S<f64>>,
    pub scan: Option<S<String>>,
    pub size_m: Option<S<Size>>,
    pub samples: Option<S<i64>>,
    pub band_per_m: Option<S<[f64; 2]>>,
    /// A soil preset's name, or a table of soil parameters (with an optional `preset` base).
    pub soil: Option<RawSoil>,
}

/// `soil = "name"` or a `[terrain.soil]` table.
#[derive(Debug)]
pub(super) enum RawSoil {
    /// A preset's name (its line is the terrain's: a bare string carries no span here).
    Preset(String),
    Table(Box<RawSoilTable>),
}

/// A soil table: a preset to start from (optional) and parameters, SI unless named.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSoilTable {
    pub preset: Option<S<String>>,
    pub n: Option<S<f64>>,
    pub k_c: Option<S<f64>>,
    pub k_phi: Option<S<f64>>,
    pub cohesion_pa: Option<S<f64>>,
    pub friction_deg: Option<S<f64>>,
    pub shear_modulus_m: Option<S<f64>>,
    pub shear_modulus_lateral_m: Option<S<f64>>,
    pub density_kg_per_m3: Option<S<f64>>,
    pub a0: Option<S<f64>>,
    pub a1: Option<S<f64>>,
    pub unload_modulus_pa_per_m: Option<S<f64>>,
}

impl<'de> Deserialize<'de> for RawSoil {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // A string is a preset; a table goes through the table's own deserializer, so an
        // unknown key or a wrong type is reported as such, with its place.
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = RawSoil;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a soil preset's name or a table of soil parameters")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RawSoil, E> {
                Ok(RawSoil::Preset(v.to_owned()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<RawSoil, A::Error> {
                let t =
                    RawSoilTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(RawSoil::Table(Box::new(t)))
            }
        }
        d.deserialize_any(Visitor)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRover {
    pub preset: Option<S<Name<Preset>>>,
    pub joint: Option<S<Name<Joint>>>,
    #[serde(default)]
    pub set: BTreeMap<S<String>, S<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawProtocol {
    pub start_x: Option<S<f64>>,
    pub start_half_width: Option<S<f64>>,
    pub start_yaw_deg: Option<S<f64>>,
    pub goal_x: Option<S<f64>>,
    pub stuck_window_s: Option<S<f64>>,
    pub stuck_progress_m: Option<S<f64>>,
    pub time_limit_s: Option<S<f64>>,
    pub tip_angle_deg: Option<S<f64>>,
    pub settle_s: Option<S<f64>>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum RawMethod {
    Wilson,
    ClopperPearson,
    Jeffreys,
}

impl From<RawMethod> for Method {
    fn from(m: RawMethod) -> Self {
        match m {
            RawMethod::Wilson => Method::Wilson,
            RawMethod::ClopperPearson => Method::ClopperPearson,
            RawMethod::Jeffreys => Method::Jeffreys,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEstimator {
    pub seed: S<i64>,
    pub trials: S<i64>,
    pub interval: Option<S<RawMethod>>,
    pub level: Option<S<f64>>,
    pub required: Option<S<f64>>,
    pub mission_distance_m: Option<S<f64>>,
    pub cache_mb: Option<S<f64>>,
    pub stopping: Option<RawStopping>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStopping {
    pub batch: S<i64>,
    pub half_width: S<f64>,
    pub max_trials: S<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCases {
    pub terrains: Vec<S<String>>,
    pub presets: Vec<S<Name<Preset>>>,
    pub joints: Vec<S<Name<Joint>>>,
    pub reading: Option<RawReading>,
    pub other_reading: Option<RawReading>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawReading {
    pub label: String,
    pub sigma_scale: Option<S<f64>>,
    /// Use the included calibration's `sigma_scale` instead.
    pub calibrated: Option<S<bool>>,
    pub why: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRobustness {
    pub factors: Option<S<Vec<f64>>>,
    pub hurst_delta: Option<S<f64>>,
    pub trials: Option<S<i64>>,
    pub terrain: Option<S<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOutput {
    pub dir: Option<S<String>>,
}

/// `[backend]`: how `--backend slurm` puts the study's work on the cluster.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBackend {
    pub partition: Option<S<String>>,
    pub account: Option<S<String>>,
    pub time_limit: Option<S<String>>,
    pub tasks_per_array: Option<S<i64>>,
    pub trials_per_task: Option<S<i64>>,
    pub cpus_per_task: Option<S<i64>>,
    pub max_attempts: Option<S<i64>>,
    #[serde(default)]
    pub extra_args: Vec<S<String>>,
}
