//! Field observations and calibration settings of a study file, and the calibrated values a
//! study includes: their validated forms and the checks that make them.
//!
//! Observed cells come from `[[observed]]` tables or from `observed_csv`, a CSV of field counts
//! (empty counts: a cell held back, predicted but never fitted). A `[calibrate]` table names
//! one to three parameters; `calibration = FILE` includes the values `rover-opt calibrate`
//! fitted.

use std::path::{Path, PathBuf};

use super::LoadError;
use super::schema::{RawCalibrate, RawCalibrated, RawObserved, S};
use super::{StudyError, TerrainSpec, Validator};
use crate::names::UnknownName;
use crate::rover::{self, Design, Joint, Preset, RoverParams};
use crate::terrain::Soil;

/// One field cell: a terrain, a rover and, unless held back, what the real rover did.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    /// Index into [`super::Study::terrains`].
    pub terrain: usize,
    /// The preset.
    pub preset: Preset,
    /// The joint mode.
    pub joint: Joint,
    /// `key = value` overrides of this cell's design, after the study's own.
    pub overrides: Vec<(String, f64)>,
    /// Successes and trials, or `None` for a held-back cell.
    pub counts: Option<[u64; 2]>,
    /// A peer simulator's success rate for the cell, %, when the CSV gives one.
    pub peer_pct: Option<f64>,
}

/// What a calibration parameter changes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// Every terrain's σ × this.
    Sigma,
    /// One terrain's σ × this (index into the study's terrains).
    SigmaOf(usize),
    /// A rover parameter (`--set` key), SI.
    Set(String),
    /// A soil parameter ([`Soil::KEYS`], in the file's units) of one terrain, or of every
    /// terrain on soil (`None`).
    Soil {
        /// The `[terrain.soil]` key.
        key: String,
        /// The terrain, if named.
        terrain: Option<usize>,
    },
}

/// One parameter fitted by `rover-opt calibrate`.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Its name in files (`sigma_scale`, `sigma_scale.brick`, a `--set` key).
    pub name: String,
    /// What it changes.
    pub target: Target,
    /// The range searched, `[lo, hi]`.
    pub range: [f64; 2],
}

/// The `[calibrate]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrateSpec {
    /// One to three parameters.
    pub parameters: Vec<Parameter>,
    /// Points per parameter of the coarse grid searched first.
    pub grid: usize,
}

/// Values a study includes from a `calibrated.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct Included {
    /// The file.
    pub path: PathBuf,
    /// `(name, value)` in the file's order.
    pub values: Vec<(String, f64)>,
}

impl Included {
    /// The value of `name`, if the file has it.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

impl Validator<'_> {
    /// The observed cells of `[[observed]]` and `observed_csv`, in that order.
    pub(super) fn observed(
        &self,
        tables: &[RawObserved],
        csv: Option<&S<String>>,
        terrains: &[TerrainSpec],
    ) -> Result<Vec<Observed>, StudyError> {
        let mut out = Vec::new();
        for (i, t) in tables.iter().enumerate() {
            let key = |k: &str| format!("observed[{i}].{k}");
            let terrain = self.terrain_index(&t.terrain, &key("terrain"), terrains)?;
            let counts = match (&t.successes, &t.trials) {
                (None, None) => None,
                (Some(k), Some(n)) => {
                    let n_ = self.count(n, &key("trials"), 1, 1_000_000)?;
                    let k_ = self.count(k, &key("successes"), 0, 1_000_000)?;
                    if k_ > n_ {
                        return Err(self.bad(
                            k.span(),
                            &key("successes"),
                            k_,
                            format!("at most `trials` = {n_}"),
                        ));
                    }
                    Some([k_, n_])
                }
                (Some(v), None) | (None, Some(v)) => {
                    return Err(self.bad(
                        v.span(),
                        &key("successes"),
                        v.get_ref(),
                        "`successes` and `trials` together, or neither (a held-back cell)",
                    ));
                }
            };
            let mut overrides = Vec::new();
            let (preset, joint) = (t.preset.get_ref().0, t.joint.get_ref().0);
            for (k, v) in &t.set {
                let (mut d, mut p) = preset.build(joint);
                rover::set(&mut d, &mut p, k.get_ref(), *v.get_ref()).map_err(|e| {
                    self.bad(
                        v.span(),
                        &key(&format!("set.{}", k.get_ref())),
                        v.get_ref(),
                        e.to_string(),
                    )
                })?;
                overrides.push((k.get_ref().clone(), *v.get_ref()));
            }
            out.push(Observed {
                terrain,
                preset,
                joint,
                overrides,
                counts,
                peer_pct: None,
            });
        }
        if let Some(csv) = csv {
            let path = self.resolve(csv.get_ref());
            let text = std::fs::read_to_string(&path).map_err(|source| LoadError::Read {
                path: path.clone(),
                source,
            })?;
            out.extend(read_observed_csv(&path, &text, terrains)?);
        }
        Ok(out)
    }

    pub(super) fn terrain_index(
        &self,
        n: &S<String>,
        key: &str,
        terrains: &[TerrainSpec],
    ) -> Result<usize, StudyError> {
        terrains
            .iter()
            .position(|t| &t.name == n.get_ref())
            .ok_or_else(|| {
                let known: Vec<_> = terrains.iter().map(|t| t.name.as_str()).collect();
                self.bad(
                    n.span(),
                    key,
                    format!("{:?}", n.get_ref()),
                    format!("one of the [[terrain]] names: {}", known.join(", ")),
                )
            })
    }

    /// The `[calibrate]` table, checked against the terrains and the observed cells.
    pub(super) fn calibrate(
        &self,
        raw: &RawCalibrate,
        terrains: &[TerrainSpec],
        observed: &[Observed],
        builds: &[(Design, RoverParams)],
    ) -> Result<CalibrateSpec, StudyError> {
        if !observed.iter().any(|o| o.counts.is_some()) {
            return Err(self.bad(
                0..0,
                "calibrate",
                "no observed cell",
                "at least one [[observed]] cell (or observed_csv row) with counts",
            ));
        }
        if raw.parameter.is_empty() || raw.parameter.len() > 3 {
            return Err(self.bad(
                0..0,
                "calibrate.parameter",
                format!("{} parameters", raw.parameter.len()),
                "one to three [[calibrate.parameter]] tables",
            ));
        }
        let mut parameters: Vec<Parameter> = Vec::new();
        for (i, p) in raw.parameter.iter().enumerate() {
            let key = format!("calibrate.parameter[{i}]");
            let name = p.name.get_ref().clone();
            let target = match (name.strip_prefix("sigma_scale"), name.strip_prefix("soil.")) {
                (Some(""), _) => Target::Sigma,
                (Some(rest), _) if rest.starts_with('.') => {
                    let t = S::new(p.name.span(), rest[1..].to_owned());
                    Target::SigmaOf(self.terrain_index(&t, &format!("{key}.name"), terrains)?)
                }
                (_, Some(rest)) => {
                    let (soil_key, terrain) = match rest.split_once('.') {
                        Some((k, t)) => {
                            let t = S::new(p.name.span(), t.to_owned());
                            (
                                k,
                                Some(self.terrain_index(&t, &format!("{key}.name"), terrains)?),
                            )
                        }
                        None => (rest, None),
                    };
                    if !Soil::KEYS.contains(&soil_key) {
                        return Err(self.bad(
                            p.name.span(),
                            &format!("{key}.name"),
                            format!("{name:?}"),
                            format!(
                                "soil.<key> or soil.<key>.<terrain> with a soil key: {}",
                                Soil::KEYS.join(", ")
                            ),
                        ));
                    }
                    Target::Soil {
                        key: soil_key.to_owned(),
                        terrain,
                    }
                }
                _ => Target::Set(name.clone()),
            };
            let range = match target {
                Target::Set(_) | Target::Soil { .. } => {
                    self.range(&p.range, &format!("{key}.range"), -1e13, 1e13)?
                }
                _ => self.range(&p.range, &format!("{key}.range"), 1e-3, 100.0)?,
            };
            if let Target::Soil { key: k, terrain } = &target {
                // Every soil it changes must stay a soil across the range (ends and middle).
                let soils: Vec<(usize, Soil)> = terrains
                    .iter()
                    .enumerate()
                    .filter(|(i, t)| t.soil.is_some() && terrain.is_none_or(|j| j == *i))
                    .map(|(i, t)| (i, t.soil.expect("filtered")))
                    .collect();
                if soils.is_empty() {
                    return Err(self.bad(
                        p.name.span(),
                        &format!("{key}.name"),
                        format!("{name:?}"),
                        "a soil parameter of a terrain on soil (this one is rigid)",
                    ));
                }
                let middle = 0.5 * (range[0] + range[1]);
                for (_, soil) in &soils {
                    for v in [range[0], middle, range[1]] {
                        let mut s = *soil;
                        s.set(k, v);
                        if let Err(e) = s.validated() {
                            return Err(self.bad(
                                p.range.span(),
                                &format!("{key}.range"),
                                format!("{range:?}"),
                                format!("a range the soil accepts ({}: {})", e.key, e.allowed),
                            ));
                        }
                    }
                }
            }
            if let Target::Set(k) = &target {
                if matches!(k.as_str(), "disks" | "disk_pitch" | "sectors") {
                    return Err(self.bad(
                        p.name.span(),
                        &format!("{key}.name"),
                        format!("{name:?}"),
                        "a continuous parameter (disks, disk_pitch and sectors set the wheel's resolution, not fitted)",
                    ));
                }
                // The ends and the middle: the rover's limits are intervals, so a range whose
                // ends are accepted is accepted throughout.
                let middle = 0.5 * (range[0] + range[1]);
                for (d, rp) in builds {
                    for v in [range[0], middle, range[1]] {
                        let (mut d, mut rp) = (*d, rp.clone());
                        rover::set(&mut d, &mut rp, k, v).map_err(|e| {
                            let allowed = match &e {
                                rover::RoverError::UnknownKey { known, .. } => format!(
                                    "sigma_scale, sigma_scale.<terrain> or a rover parameter key ({known})"
                                ),
                                other => format!("a range the rover accepts ({other})"),
                            };
                            let (span, value) = match e {
                                rover::RoverError::UnknownKey { .. } => {
                                    (p.name.span(), format!("{name:?}"))
                                }
                                _ => (p.range.span(), format!("{range:?}")),
                            };
                            let which = if matches!(e, rover::RoverError::UnknownKey { .. }) {
                                "name"
                            } else {
                                "range"
                            };
                            self.bad(span, &format!("{key}.{which}"), value, allowed)
                        })?;
                    }
                }
            }
            if parameters.iter().any(|q| q.name == name) {
                return Err(self.bad(
                    p.name.span(),
                    &format!("{key}.name"),
                    format!("{name:?}"),
                    "a parameter not already calibrated",
                ));
            }
            parameters.push(Parameter {
                name,
                target,
                range,
            });
        }
        let grid = match &raw.grid {
            None => [9, 5, 3][parameters.len() - 1],
            Some(g) => self.count(g, "calibrate.grid", 3, 41)? as usize,
        };
        Ok(CalibrateSpec { parameters, grid })
    }

    /// Reads the `calibrated.toml` a study includes and checks its names.
    pub(super) fn included(
        &self,
        file: &S<String>,
        terrains: &[TerrainSpec],
    ) -> Result<Included, StudyError> {
        let path = self.resolve(file.get_ref());
        let text = std::fs::read_to_string(&path).map_err(|source| LoadError::Read {
            path: path.clone(),
            source,
        })?;
        let v = Validator {
            path: &path,
            text: &text,
        };
        let raw: RawCalibrated = toml::from_str(&text).map_err(|e| v.syntax(&e))?;
        let _ = raw.source;
        let mut values = Vec::new();
        for (k, x) in &raw.values {
            let key = format!("values.{}", k.get_ref());
            let x_ = v.real(x, &key, -1e9, 1e9, false)?;
            if let Some(rest) = k.get_ref().strip_prefix("sigma_scale.") {
                v.terrain_index(&S::new(k.span(), rest.to_owned()), &key, terrains)?;
            }
            if k.get_ref().starts_with("sigma_scale") {
                v.real(x, &key, 0.0, 100.0, true)?;
            } else if let Some(rest) = k.get_ref().strip_prefix("soil.") {
                // A soil parameter: it must leave every soil it changes a soil.
                let (soil_key, terrain) = match rest.split_once('.') {
                    Some((sk, t)) => (
                        sk,
                        Some(v.terrain_index(&S::new(k.span(), t.to_owned()), &key, terrains)?),
                    ),
                    None => (rest, None),
                };
                for (i, t) in terrains.iter().enumerate() {
                    let Some(mut soil) = t.soil else { continue };
                    if terrain.is_some_and(|j| j != i) {
                        continue;
                    }
                    if !soil.set(soil_key, x_) {
                        return Err(v.bad(
                            k.span(),
                            &key,
                            format!("{:?}", k.get_ref()),
                            format!("a soil key: {}", Soil::KEYS.join(", ")),
                        ));
                    }
                    soil.validated().map_err(|e| {
                        v.bad(x.span(), &key, x_, format!("{}: {}", e.key, e.allowed))
                    })?;
                }
            } else {
                // A rover parameter: it must hold for every rover a study may build.
                for preset in Preset::ALL {
                    for joint in Joint::ALL {
                        let (mut d, mut p) = preset.build(joint);
                        rover::set(&mut d, &mut p, k.get_ref(), x_)
                            .map_err(|e| v.bad(x.span(), &key, x_, e.to_string()))?;
                    }
                }
            }
            values.push((k.get_ref().clone(), x_));
        }
        Ok(Included { path, values })
    }
}

/// Reads a field CSV: header `terrain,preset,joint,successes,trials` with an optional
/// `paper_sim_pct`; a row with both counts empty is a held-back cell.
pub fn read_observed_csv(
    path: &Path,
    text: &str,
    terrains: &[TerrainSpec],
) -> Result<Vec<Observed>, StudyError> {
    let bad = |line: usize, key: &str, value: &str, allowed: String| -> StudyError {
        LoadError::Value {
            path: path.to_owned(),
            line,
            key: key.to_owned(),
            value: format!("{value:?}"),
            allowed,
        }
        .into()
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (_, header) = lines.next().ok_or_else(|| {
        bad(
            1,
            "header",
            "",
            "terrain,preset,joint,successes,trials".into(),
        )
    })?;
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    const NEEDED: [&str; 5] = ["terrain", "preset", "joint", "successes", "trials"];
    for c in &columns {
        if !NEEDED.contains(c) && *c != "paper_sim_pct" {
            return Err(bad(
                1,
                "header",
                c,
                "columns terrain, preset, joint, successes, trials and optionally paper_sim_pct"
                    .into(),
            ));
        }
    }
    let at = |name: &str| columns.iter().position(|c| *c == name);
    let mut index = [0; 5];
    for (i, n) in NEEDED.iter().enumerate() {
        index[i] = at(n).ok_or_else(|| bad(1, n, "missing", format!("a `{n}` column")))?;
    }
    let peer = at("paper_sim_pct");
    let mut out = Vec::new();
    for (line, row) in lines {
        if row.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        if cells.len() != columns.len() {
            return Err(bad(
                line,
                "row",
                row,
                format!("{} comma-separated fields like the header", columns.len()),
            ));
        }
        let field = |i: usize| cells[index[i]];
        let terrain = terrains
            .iter()
            .position(|t| t.name == field(0))
            .ok_or_else(|| {
                let known: Vec<_> = terrains.iter().map(|t| t.name.as_str()).collect();
                bad(
                    line,
                    "terrain",
                    field(0),
                    format!("one of the [[terrain]] names: {}", known.join(", ")),
                )
            })?;
        let preset: Preset = (field(1).parse()).map_err(|e: UnknownName| {
            bad(line, "preset", field(1), format!("one of {}", e.allowed))
        })?;
        let joint: Joint = (field(2).parse()).map_err(|e: UnknownName| {
            bad(line, "joint", field(2), format!("one of {}", e.allowed))
        })?;
        let count = |i: usize, lo: u64| -> Result<Option<u64>, StudyError> {
            let s = field(i);
            if s.is_empty() {
                return Ok(None);
            }
            s.parse::<u64>()
                .ok()
                .filter(|v| *v >= lo && *v <= 1_000_000)
                .map(Some)
                .ok_or_else(|| {
                    bad(
                        line,
                        NEEDED[i],
                        s,
                        format!("an integer in [{lo}, 1000000], or empty for a held-back cell"),
                    )
                })
        };
        let counts = match (count(3, 0)?, count(4, 1)?) {
            (None, None) => None,
            (Some(k), Some(n)) if k <= n => Some([k, n]),
            (Some(k), Some(n)) => {
                return Err(bad(
                    line,
                    "successes",
                    &k.to_string(),
                    format!("at most `trials` = {n}"),
                ));
            }
            _ => {
                return Err(bad(
                    line,
                    "successes",
                    field(3),
                    "`successes` and `trials` both given, or both empty (held back)".into(),
                ));
            }
        };
        let peer_pct = match peer.map(|i| cells[i]).filter(|s| !s.is_empty()) {
            None => None,
            Some(s) => Some(
                s.parse::<f64>()
                    .ok()
                    .filter(|v| (0.0..=100.0).contains(v))
                    .ok_or_else(|| {
                        bad(line, "paper_sim_pct", s, "a percentage in [0, 100]".into())
                    })?,
            ),
        };
        out.push(Observed {
            terrain,
            preset,
            joint,
            overrides: Vec::new(),
            counts,
            peer_pct,
        });
    }
    Ok(out)
}
