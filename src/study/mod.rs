//! Study files: the TOML schema, its validation into typed parameters, and the runs a study
//! asks for (the case table, the robustness sweep) with their result files.
//!
//! Every value is checked before anything runs or is written; an error names the file, the line,
//! the key, the value and what is allowed. Relative paths resolve against the study file.

mod calibrate;
mod calibrate_out;
mod calibration;
mod cases;
mod report;
mod robustness;
mod schema;
mod search;
mod search_out;

use std::ops::Range;
use std::path::{Path, PathBuf};

use schema::{RawStudy, RawTerrain, S};

use crate::estimate::{DEFAULT_CACHE_BYTES, IntervalSpec, Method, Stopping, TerrainBank};
use crate::rover::{self, Design, Joint, Preset, RoverParams};
use crate::sim::Protocol;
use crate::terrain::{self, Band, FbmParams, FitOptions, GridSpec};

pub use calibrate::{FieldSimulator, problem, run_calibration};
pub use calibrate_out::{
    CalibrationReport, CellReport, ParameterReport, calibrated_toml, calibration_markdown,
    calibration_report, write_calibration,
};
pub use calibration::{CalibrateSpec, Included, Observed, Parameter, Target, read_observed_csv};
pub use cases::{CaseResult, CasesResult, Reading, planned_trials, run_cases, write_cases};
pub use cases::{joint_name, preset_name, summary_json};
pub use robustness::{
    RobustnessResult, RobustnessRow, margin_text, run_robustness, write_robustness,
};
pub use search::{
    Evaluated, FrontDesign, SearchResult, Simulator, Status, TrialRunner, fresh_seed, run_search,
    search_params,
};
pub use search_out::{designs_csv, pareto_csv, write_search};

/// A study that cannot be read, validated, run or written.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The study file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid TOML for the schema: a syntax error, an unknown key, a wrong type.
    #[error("{path}:{line}: {key}{message}")]
    Syntax {
        /// The study file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// "`key`: " when the key is known, else empty.
        key: String,
        /// The parser's message.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{path}:{line}: `{key}` = {value}: {allowed}")]
    Value {
        /// The study file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The key, dotted (`terrain[1].sigma`).
        key: String,
        /// The value as given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A trial failed.
    #[error(transparent)]
    Estimate(#[from] crate::estimate::EstimateError),
    /// A climb figure could not be computed.
    #[error(transparent)]
    Climb(#[from] crate::optimize::ClimbError),
    /// The optimiser failed.
    #[error("design search: {0}")]
    Search(String),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A journal cannot be resumed: it was written for other settings or another simulator.
    #[error(
        "{path}: written for a different study or simulator build (journal fingerprint {found}, this run {expected}); run without --resume to start again"
    )]
    JournalMismatch {
        /// The journal.
        path: PathBuf,
        /// Its fingerprint, or "none" for a file without a header.
        found: String,
        /// This run's.
        expected: String,
    },
    /// A result file could not be written.
    #[error("{path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Where a terrain model came from.
#[derive(Debug, Clone, PartialEq)]
pub enum TerrainSource {
    /// H and σ given in the study.
    Given,
    /// Fitted to a scan.
    Fitted {
        /// The scan.
        scan: PathBuf,
        /// 95% interval of H.
        hurst_ci: [f64; 2],
        /// 95% interval of σ.
        sigma_ci: [f64; 2],
    },
}

/// One terrain kind of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainSpec {
    /// Its name in the study.
    pub name: String,
    /// The fBm model.
    pub params: FbmParams,
    /// The grid terrains are generated on.
    pub grid: GridSpec,
    /// Given or fitted.
    pub source: TerrainSource,
}

/// The baseline rover of a study: a preset, a joint mode and overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct RoverSpec {
    /// The preset.
    pub preset: Preset,
    /// The body joint.
    pub joint: Joint,
    /// `key = value` overrides, SI, applied in order after the preset.
    pub overrides: Vec<(String, f64)>,
}

impl RoverSpec {
    /// The design and parameters of `preset` with `joint` and this spec's overrides (which the
    /// study validated against every preset it uses).
    pub fn build_with(&self, preset: Preset, joint: Joint) -> (Design, RoverParams) {
        let (mut d, mut p) = preset.build(joint);
        for (k, v) in &self.overrides {
            rover::set(&mut d, &mut p, k, *v).expect("overrides validated at load");
        }
        (d, p)
    }

    /// The baseline design and parameters.
    pub fn build(&self) -> (Design, RoverParams) {
        self.build_with(self.preset, self.joint)
    }
}

/// Estimator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSpec {
    /// The study seed: terrain k and start k derive from (seed, k).
    pub seed: u64,
    /// Trials per estimate (the first batch limit when `stopping` is set).
    pub trials: u64,
    /// Interval method and level.
    pub interval: IntervalSpec,
    /// Required success rate, for decisions and the σ margin.
    pub required: f64,
    /// Terrain cache budget, bytes.
    pub cache_bytes: usize,
    /// Sequential stopping, if asked for.
    pub stopping: Option<Stopping>,
}

/// The case table: every terrain × preset × joint.
#[derive(Debug, Clone, PartialEq)]
pub struct CasesSpec {
    /// Indices into [`Study::terrains`].
    pub terrains: Vec<usize>,
    /// The presets.
    pub presets: Vec<Preset>,
    /// The joint modes.
    pub joints: Vec<Joint>,
    /// The σ reading the study argues for (scale 1 unless stated).
    pub reading: ReadingSpec,
    /// Another reading of σ, run beside it.
    pub other_reading: Option<ReadingSpec>,
}

/// A reading of the terrains' σ: the scale applied to it and the argument for it.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadingSpec {
    /// A short label.
    pub label: String,
    /// σ used = σ in the file × this.
    pub sigma_scale: f64,
    /// Why (for the report).
    pub why: String,
}

/// The robustness sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessSpec {
    /// σ factors, ascending, ≥ 1 first.
    pub factors: Vec<f64>,
    /// Hurst offset of an extra, rougher-at-short-wavelength series (0: none).
    pub hurst_delta: f64,
    /// Trials per point.
    pub trials: u64,
    /// The terrain swept (index into [`Study::terrains`]).
    pub terrain: usize,
}

/// How hard the search works (the file's values, or its `[search.quick]` ones).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchEffort {
    /// Mass budgets of the ε-constraint sweep.
    pub budgets: usize,
    /// Particles of the global swarm pass.
    pub swarm_particles: usize,
    /// Iterations of the swarm pass.
    pub swarm_iterations: u64,
    /// Nelder–Mead iterations per budget.
    pub nelder_mead_iterations: u64,
    /// Trials every candidate gets first.
    pub first_trials: u64,
    /// Trials a candidate gets if it may beat the incumbent.
    pub full_trials: u64,
    /// Fresh trials of each front design (and the baseline).
    pub final_trials: u64,
    /// Trials per robustness point.
    pub robustness_trials: u64,
}

/// The design search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSpec {
    /// Joint modes, each searched.
    pub joints: Vec<Joint>,
    /// Bounds of the continuous variables.
    pub space: crate::optimize::DesignSpace,
    /// Wheel mass law ρ_A, kg/m² (m = ρ_A D w; docs/design.md's fit of Table 2 is 20).
    pub wheel_areal_density: f64,
    /// Mass budget and envelope.
    pub constraints: crate::optimize::Constraints,
    /// Default effort.
    pub effort: SearchEffort,
    /// `--quick` effort.
    pub quick: Option<SearchEffort>,
}

/// A validated study.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The study file.
    pub path: PathBuf,
    /// Its text, copied into the results as run.
    pub text: String,
    /// Study name (default: the file stem).
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Terrain kinds, in file order.
    pub terrains: Vec<TerrainSpec>,
    /// The baseline rover.
    pub rover: RoverSpec,
    /// The trial protocol.
    pub protocol: Protocol,
    /// Estimator settings.
    pub estimator: EstimatorSpec,
    /// The case table, if any.
    pub cases: Option<CasesSpec>,
    /// The robustness sweep (defaults when the file has none).
    pub robustness: RobustnessSpec,
    /// The design search, if any.
    pub search: Option<SearchSpec>,
    /// Results folder.
    pub out_dir: PathBuf,
    /// Field cells (to compare against, or to calibrate on).
    pub observed: Vec<Observed>,
    /// What `rover-opt calibrate` fits, if this is a calibration file.
    pub calibrate: Option<CalibrateSpec>,
    /// Calibrated values this study includes.
    pub calibration: Option<Included>,
}

impl Study {
    /// The σ scale of the reading the study argues for (1 without a case table).
    pub fn sigma_scale(&self) -> f64 {
        self.cases.as_ref().map_or(1.0, |c| c.reading.sigma_scale)
    }

    /// A terrain bank of terrain kind `i`, its σ scaled by `sigma_scale` (H shifted by
    /// `hurst_delta`).
    pub fn bank(&self, i: usize, sigma_scale: f64, hurst_delta: f64) -> TerrainBank {
        let t = &self.terrains[i];
        let params = FbmParams {
            hurst: t.params.hurst - hurst_delta,
            sigma: t.params.sigma * sigma_scale,
            band: t.params.band,
        };
        TerrainBank::new(
            params,
            t.grid,
            self.estimator.seed,
            self.estimator.cache_bytes,
        )
    }
}

/// Reads and validates a study file.
pub fn load(path: &Path) -> Result<Study, StudyError> {
    let text = std::fs::read_to_string(path).map_err(|source| StudyError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse(path, &text)
}

/// Validates study `text` as if read from `path`.
pub fn parse(path: &Path, text: &str) -> Result<Study, StudyError> {
    let v = Validator { path, text };
    let raw: RawStudy = toml::from_str(text).map_err(|e| v.syntax(&e))?;
    v.study(raw)
}

/// A protocol key: its value, name, target field, allowed range and unit factor to SI.
type ProtocolField<'a> = (&'a Option<S<f64>>, &'a str, &'a mut f64, f64, f64, f64);

/// Validation context: the file and its text, to turn spans into lines.
struct Validator<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Validator<'_> {
    fn line(&self, span: Range<usize>) -> usize {
        let at = span.start.min(self.text.len());
        self.text[..at].matches('\n').count() + 1
    }

    fn syntax(&self, e: &toml::de::Error) -> StudyError {
        let span = e.span().unwrap_or(0..0);
        let line = self.line(span.clone());
        // The key is on the error's line, left of `=`, under the nearest table header above.
        let line_text = self.text.lines().nth(line - 1).unwrap_or("");
        let key = line_text
            .split_once('=')
            .map(|(k, _)| k.trim())
            .filter(|k| !k.is_empty() && !k.starts_with('['))
            .map(|k| {
                let table = self
                    .text
                    .lines()
                    .take(line - 1)
                    .filter_map(|l| {
                        let l = l.trim();
                        l.starts_with('[')
                            .then(|| l.trim_matches(['[', ']']).to_owned())
                    })
                    .last();
                match table {
                    Some(t) => format!("`{t}.{k}`: "),
                    None => format!("`{k}`: "),
                }
            })
            .unwrap_or_default();
        StudyError::Syntax {
            path: self.path.to_owned(),
            line,
            key,
            message: e
                .message()
                .trim()
                .replace('\n', " ")
                .replace("expected i64", "expected an integer")
                .replace("expected f64", "expected a number"),
        }
    }

    fn bad(
        &self,
        span: Range<usize>,
        key: &str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> StudyError {
        StudyError::Value {
            path: self.path.to_owned(),
            line: self.line(span),
            key: key.to_owned(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// A finite float in `[lo, hi]` (bounds may be infinite); `open` excludes the ends.
    fn real(&self, v: &S<f64>, key: &str, lo: f64, hi: f64, open: bool) -> Result<f64, StudyError> {
        let x = *v.get_ref();
        let inside = if open {
            x > lo && x < hi
        } else {
            x >= lo && x <= hi
        };
        if x.is_finite() && inside {
            Ok(x)
        } else {
            let (l, r) = if open { ('(', ')') } else { ('[', ']') };
            Err(self.bad(
                v.span(),
                key,
                x,
                format!("a finite number in {l}{lo}, {hi}{r}"),
            ))
        }
    }

    fn count(&self, v: &S<i64>, key: &str, lo: i64, hi: i64) -> Result<u64, StudyError> {
        let x = *v.get_ref();
        if (lo..=hi).contains(&x) {
            Ok(x as u64)
        } else {
            Err(self.bad(v.span(), key, x, format!("an integer in [{lo}, {hi}]")))
        }
    }

    fn resolve(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            return p.to_owned();
        }
        // Lexically: `studies/../results` → `results` (no file-system access, no symlinks).
        let mut out = PathBuf::new();
        for c in self
            .path
            .parent()
            .unwrap_or(Path::new(""))
            .join(p)
            .components()
        {
            match c {
                std::path::Component::ParentDir
                    if matches!(
                        out.components().next_back(),
                        Some(std::path::Component::Normal(_))
                    ) =>
                {
                    out.pop();
                }
                std::path::Component::CurDir => {}
                other => out.push(other),
            }
        }
        if out.as_os_str().is_empty() {
            out.push(".");
        }
        out
    }

    fn study(&self, raw: RawStudy) -> Result<Study, StudyError> {
        let name = match &raw.name {
            Some(n) => {
                let s = n.get_ref();
                let ok = !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if !ok {
                    return Err(self.bad(
                        n.span(),
                        "name",
                        format!("{s:?}"),
                        "letters, digits, `_` or `-` (it names the results folder)",
                    ));
                }
                s.clone()
            }
            None => self
                .path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "study".into()),
        };
        if raw.terrain.is_empty() {
            return Err(self.bad(0..0, "terrain", "[]", "at least one [[terrain]] table"));
        }
        let mut terrains: Vec<TerrainSpec> = Vec::new();
        for (i, t) in raw.terrain.iter().enumerate() {
            let spec = self.terrain(i, t)?;
            if terrains.iter().any(|o| o.name == spec.name) {
                return Err(self.bad(
                    t.name.span(),
                    &format!("terrain[{i}].name"),
                    format!("{:?}", spec.name),
                    "a name not used by another terrain",
                ));
            }
            terrains.push(spec);
        }
        if let (Some(c), Some(_)) = (&raw.calibration, &raw.calibrate) {
            return Err(self.bad(
                c.span(),
                "calibration",
                format!("{:?}", c.get_ref()),
                "no included calibration in a file that has [calibrate] (it fits its own values)",
            ));
        }
        let included = match &raw.calibration {
            Some(f) => Some(self.included(f, &terrains)?),
            None => None,
        };
        for (name, v) in included.iter().flat_map(|i| &i.values) {
            if let Some(t) = name.strip_prefix("sigma_scale.") {
                let i = terrains.iter().position(|x| x.name == t).expect("checked");
                terrains[i].params.sigma *= v;
            }
        }
        let mut rover = self.rover(raw.rover.as_ref(), raw.cases.as_ref())?;
        if let Some(inc) = &included {
            let set: Vec<_> = (inc.values.iter())
                .filter(|(n, _)| !n.starts_with("sigma_scale"))
                .cloned()
                .collect();
            for (k, v) in &set {
                for preset in [Preset::PaperD90, Preset::PaperD60] {
                    for joint in [Joint::Free, Joint::Fixed] {
                        let (mut d, mut p) = preset.build(joint);
                        rover::set(&mut d, &mut p, k, *v).map_err(|e| StudyError::Value {
                            path: inc.path.clone(),
                            line: 1,
                            key: format!("values.{k}"),
                            value: v.to_string(),
                            allowed: e.to_string(),
                        })?;
                    }
                }
            }
            // The file's own overrides come after, so they win.
            rover.overrides.splice(0..0, set);
        }
        let protocol = self.protocol(raw.protocol.unwrap_or_default())?;
        let estimator = self.estimator(&raw.estimator)?;
        let find_terrain = |n: &S<String>, key: &str| self.terrain_index(n, key, &terrains);
        let cases = match &raw.cases {
            None => None,
            Some(c) => {
                let terrains = c
                    .terrains
                    .iter()
                    .map(|n| find_terrain(n, "cases.terrains"))
                    .collect::<Result<Vec<_>, _>>()?;
                for (key, empty) in [
                    ("cases.terrains", c.terrains.is_empty()),
                    ("cases.presets", c.presets.is_empty()),
                    ("cases.joints", c.joints.is_empty()),
                ] {
                    if empty {
                        return Err(self.bad(0..0, key, "[]", "a non-empty list"));
                    }
                }
                let reading = |r: &schema::RawReading,
                               key: &str|
                 -> Result<ReadingSpec, StudyError> {
                    let calibrated = r.calibrated.as_ref().filter(|c| *c.get_ref());
                    let sigma_scale = match (&r.sigma_scale, calibrated) {
                            (Some(s), None) => {
                                self.real(s, &format!("{key}.sigma_scale"), 0.0, 100.0, true)?
                            }
                            (None, Some(c)) => included
                                .as_ref()
                                .and_then(|i| i.get("sigma_scale"))
                                .ok_or_else(|| {
                                    self.bad(
                                        c.span(),
                                        &format!("{key}.calibrated"),
                                        true,
                                        "a study with `calibration = FILE` whose values include sigma_scale",
                                    )
                                })?,
                            (Some(s), Some(_)) => {
                                return Err(self.bad(
                                    s.span(),
                                    &format!("{key}.sigma_scale"),
                                    s.get_ref(),
                                    "either sigma_scale or calibrated = true, not both",
                                ));
                            }
                            (None, None) => {
                                return Err(self.bad(
                                    0..0,
                                    &format!("{key}.sigma_scale"),
                                    "missing",
                                    "sigma_scale = x, or calibrated = true",
                                ));
                            }
                        };
                    Ok(ReadingSpec {
                        label: r.label.clone(),
                        sigma_scale,
                        why: r.why.clone(),
                    })
                };
                Some(CasesSpec {
                    terrains,
                    presets: c.presets.iter().map(|p| *p.get_ref()).collect(),
                    joints: c.joints.iter().map(|j| *j.get_ref()).collect(),
                    reading: match &c.reading {
                        Some(r) => reading(r, "cases.reading")?,
                        None => ReadingSpec {
                            label: "σ as given".into(),
                            sigma_scale: 1.0,
                            why: String::new(),
                        },
                    },
                    other_reading: c
                        .other_reading
                        .as_ref()
                        .map(|r| reading(r, "cases.other_reading"))
                        .transpose()?,
                })
            }
        };
        let robustness = match &raw.robustness {
            None => RobustnessSpec {
                factors: vec![1.0, 1.25, 1.5, 2.0],
                hurst_delta: 0.0,
                trials: estimator.trials,
                terrain: 0,
            },
            Some(r) => {
                let factors = match &r.factors {
                    None => vec![1.0, 1.25, 1.5, 2.0],
                    Some(f) => {
                        let list = f.get_ref();
                        let ok = !list.is_empty()
                            && list.iter().all(|x| x.is_finite() && *x > 0.0 && *x <= 10.0)
                            && list.windows(2).all(|w| w[0] < w[1]);
                        if !ok {
                            return Err(self.bad(
                                f.span(),
                                "robustness.factors",
                                format!("{list:?}"),
                                "a non-empty, strictly ascending list of factors in (0, 10]",
                            ));
                        }
                        list.clone()
                    }
                };
                let hurst_delta = match &r.hurst_delta {
                    None => 0.0,
                    Some(d) => self.real(d, "robustness.hurst_delta", 0.0, 0.5, false)?,
                };
                let terrain = match &r.terrain {
                    None => 0,
                    Some(n) => find_terrain(n, "robustness.terrain")?,
                };
                if let Some(d) = &r.hurst_delta {
                    let h = terrains[terrain].params.hurst;
                    if h - hurst_delta <= 0.0 {
                        return Err(self.bad(
                            d.span(),
                            "robustness.hurst_delta",
                            hurst_delta,
                            format!("less than the swept terrain's H = {h}"),
                        ));
                    }
                }
                RobustnessSpec {
                    factors,
                    hurst_delta,
                    trials: match &r.trials {
                        None => estimator.trials,
                        Some(n) => self.count(n, "robustness.trials", 1, 1_000_000)?,
                    },
                    terrain,
                }
            }
        };
        let out_dir = match raw.output.as_ref().and_then(|o| o.dir.as_ref()) {
            Some(d) => self.resolve(d.get_ref()),
            None => PathBuf::from("results").join(&name),
        };
        let search = match &raw.search {
            Some(r) => Some(self.search(r, &robustness, &rover)?),
            None => None,
        };
        let observed = self.observed(&raw.observed, raw.observed_csv.as_ref(), &terrains)?;
        let calibrate = match &raw.calibrate {
            Some(c) => {
                let builds: Vec<_> = observed
                    .iter()
                    .map(|o| rover.build_with(o.preset, o.joint))
                    .collect();
                Some(self.calibrate(c, &terrains, &observed, &builds)?)
            }
            None => None,
        };
        Ok(Study {
            path: self.path.to_owned(),
            text: self.text.to_owned(),
            name,
            description: raw.description.unwrap_or_default(),
            terrains,
            rover,
            protocol,
            estimator,
            search,
            cases,
            robustness,
            out_dir,
            observed,
            calibrate,
            calibration: included,
        })
    }

    fn range(&self, v: &S<[f64; 2]>, key: &str, lo: f64, hi: f64) -> Result<[f64; 2], StudyError> {
        let [a, b] = *v.get_ref();
        if a.is_finite() && b.is_finite() && lo <= a && a < b && b <= hi {
            Ok([a, b])
        } else {
            Err(self.bad(
                v.span(),
                key,
                format!("[{a}, {b}]"),
                format!("[min, max] with {lo} ≤ min < max ≤ {hi}"),
            ))
        }
    }

    fn search(
        &self,
        r: &schema::RawSearch,
        robustness: &RobustnessSpec,
        rover: &RoverSpec,
    ) -> Result<SearchSpec, StudyError> {
        use crate::optimize::{Constraints, DesignSpace};
        if r.joints.is_empty() {
            return Err(self.bad(0..0, "search.joints", "[]", "a non-empty list"));
        }
        let space = DesignSpace {
            diameter: self.range(&r.diameter_m, "search.diameter_m", 0.02, 0.5)?,
            width: self.range(&r.width_m, "search.width_m", 0.005, 0.3)?,
            clearance: self.range(&r.clearance_m, "search.clearance_m", 0.01, 0.7)?,
            stiffness: self.range(&r.stiffness_n_per_m, "search.stiffness_n_per_m", 100.0, 1e6)?,
        };
        if space.clearance[1] < space.diameter[0] / 2.0 {
            return Err(self.bad(
                r.clearance_m.span(),
                "search.clearance_m",
                format!("{:?}", space.clearance),
                "a range reaching at least half the smallest diameter (gear units above the hub)",
            ));
        }
        let env = *r.envelope_m.get_ref();
        if !env.iter().all(|v| v.is_finite() && *v > 0.0 && *v <= 10.0) {
            return Err(self.bad(
                r.envelope_m.span(),
                "search.envelope_m",
                format!("{env:?}"),
                "[length, width, height] in (0, 10] m",
            ));
        }
        let effort = |b: &S<i64>,
                      p: &S<i64>,
                      si: &S<i64>,
                      nm: &S<i64>,
                      f: &S<i64>,
                      full: &S<i64>,
                      fin: &S<i64>,
                      rob: u64,
                      prefix: &str|
         -> Result<SearchEffort, StudyError> {
            let k = |name: &str| format!("{prefix}.{name}");
            let first_trials = self.count(f, &k("first_trials"), 1, 100_000)?;
            Ok(SearchEffort {
                budgets: self.count(b, &k("budgets"), 1, 50)? as usize,
                swarm_particles: self.count(p, &k("swarm_particles"), 2, 200)? as usize,
                swarm_iterations: self.count(si, &k("swarm_iterations"), 0, 1000)?,
                nelder_mead_iterations: self.count(nm, &k("nelder_mead_iterations"), 0, 10_000)?,
                first_trials,
                full_trials: self.count(full, &k("full_trials"), first_trials as i64, 100_000)?,
                final_trials: self.count(fin, &k("final_trials"), 1, 100_000)?,
                robustness_trials: rob,
            })
        };
        let main = effort(
            &r.budgets,
            &r.swarm_particles,
            &r.swarm_iterations,
            &r.nelder_mead_iterations,
            &r.first_trials,
            &r.full_trials,
            &r.final_trials,
            robustness.trials,
            "search",
        )?;
        let quick = match &r.quick {
            None => None,
            Some(q) => Some(effort(
                &q.budgets,
                &q.swarm_particles,
                &q.swarm_iterations,
                &q.nelder_mead_iterations,
                &q.first_trials,
                &q.full_trials,
                &q.final_trials,
                self.count(
                    &q.robustness_trials,
                    "search.quick.robustness_trials",
                    1,
                    100_000,
                )?,
                "search.quick",
            )?),
        };
        let density = self.real(
            &r.wheel_areal_density_kg_per_m2,
            "search.wheel_areal_density_kg_per_m2",
            0.0,
            1e4,
            true,
        )?;
        let budget = self.real(&r.mass_budget_kg, "search.mass_budget_kg", 0.0, 1e4, true)?;
        // Something must be feasible: the smallest design must fit the budget and envelope.
        let (_, p) = rover.build();
        let lightest =
            2.0 * p.half_mass + p.link_mass + 4.0 * density * space.diameter[0] * space.width[0];
        if budget <= lightest {
            return Err(self.bad(
                r.mass_budget_kg.span(),
                "search.mass_budget_kg",
                budget,
                format!("more than the lightest design in the space, {lightest:.3} kg"),
            ));
        }
        let smallest = [
            p.body_length.max(p.wheelbase + space.diameter[0]),
            p.body_width.max(p.track + space.width[0]),
            space.diameter[0].max(space.clearance[0].max(space.diameter[0] / 2.0) + p.body_height),
        ];
        if (0..3).any(|i| smallest[i] > env[i]) {
            return Err(self.bad(
                r.envelope_m.span(),
                "search.envelope_m",
                format!("{env:?}"),
                format!(
                    "at least the smallest design's size, [{:.3}, {:.3}, {:.3}] m",
                    smallest[0], smallest[1], smallest[2]
                ),
            ));
        }
        Ok(SearchSpec {
            joints: r.joints.iter().map(|j| *j.get_ref()).collect(),
            space,
            wheel_areal_density: density,
            constraints: Constraints {
                mass: budget,
                envelope: env,
            },
            effort: main,
            quick,
        })
    }

    fn terrain(&self, i: usize, t: &RawTerrain) -> Result<TerrainSpec, StudyError> {
        let key = |k: &str| format!("terrain[{i}].{k}");
        let size = match &t.size_m {
            Some(s) => Some(self.real(s, &key("size_m"), 0.0, 1e4, true)?),
            None => None,
        };
        let samples = match &t.samples {
            Some(n) => Some(self.count(n, &key("samples"), 16, 4096)? as usize),
            None => None,
        };
        let band = match &t.band_per_m {
            None => None,
            Some(b) => {
                let [lo, hi] = *b.get_ref();
                Some(Band::new(lo, hi).map_err(|_| {
                    self.bad(
                        b.span(),
                        &key("band_per_m"),
                        format!("[{lo}, {hi}]"),
                        "[fmin, fmax] cycles/m with 0 ≤ fmin < fmax",
                    )
                })?)
            }
        };
        let (params, grid, source) = match (&t.hurst, &t.sigma, &t.scan) {
            (Some(h), Some(s), None) => {
                let hurst = self.real(h, &key("hurst"), 0.0, 1.0, true)?;
                let sigma = self.real(s, &key("sigma"), 0.0, 1.0, true)?;
                let l = size.unwrap_or(1.0);
                let n = samples.unwrap_or(256);
                let params = FbmParams::new(hurst, sigma, band.unwrap_or(Band::ALL))
                    .expect("H and σ checked above");
                let grid = GridSpec::new(n, n, l, l).expect("size and samples checked above");
                (params, grid, TerrainSource::Given)
            }
            (None, None, Some(scan)) => {
                let file = self.resolve(scan.get_ref());
                let scan_error = |msg: String| {
                    self.bad(
                        scan.span(),
                        &key("scan"),
                        format!("{:?}", scan.get_ref()),
                        msg,
                    )
                };
                let map = terrain::io::read(&file, None)
                    .map_err(|e| scan_error(format!("a readable height map ({e})")))?;
                let options = FitOptions {
                    band,
                    ..FitOptions::default()
                };
                let fit = terrain::fit(&map, &options)
                    .map_err(|e| scan_error(format!("a scan that can be fitted ({e})")))?;
                if !(fit.hurst > 0.0 && fit.hurst < 1.0) {
                    return Err(scan_error(format!(
                        "a scan whose fitted H lies in (0, 1) (got {:.3})",
                        fit.hurst
                    )));
                }
                let ((x0, x1), (y0, y1)) = map.extent();
                let (lx, ly) = (x1 - x0, y1 - y0);
                let l = size.unwrap_or(lx.min(ly));
                let n = samples.unwrap_or(((l / map.dx()).round() as usize).max(16));
                let params =
                    FbmParams::new(fit.hurst, fit.sigma, fit.band).expect("fitted in range");
                let grid = GridSpec::new(n, n, l, l).expect("size and samples checked above");
                let source = TerrainSource::Fitted {
                    scan: file,
                    hurst_ci: fit.hurst_ci,
                    sigma_ci: fit.sigma_ci,
                };
                (params, grid, source)
            }
            _ => {
                return Err(self.bad(
                    t.name.span(),
                    &format!("terrain[{i}]"),
                    format!("{:?}", t.name.get_ref()),
                    "either `hurst` and `sigma`, or `scan` (a file to fit), not both",
                ));
            }
        };
        Ok(TerrainSpec {
            name: t.name.get_ref().clone(),
            params,
            grid,
            source,
        })
    }

    fn rover(
        &self,
        raw: Option<&schema::RawRover>,
        cases: Option<&schema::RawCases>,
    ) -> Result<RoverSpec, StudyError> {
        let preset = raw
            .and_then(|r| r.preset.as_ref())
            .map(|p| *p.get_ref())
            .unwrap_or(Preset::PaperD90);
        let joint = raw
            .and_then(|r| r.joint.as_ref())
            .map(|j| *j.get_ref())
            .unwrap_or(Joint::Free);
        let mut overrides = Vec::new();
        // Overrides must hold for every preset and joint the study will build.
        let mut presets = vec![preset];
        let mut joints = vec![joint];
        if let Some(c) = cases {
            presets.extend(c.presets.iter().map(|p| *p.get_ref()));
            joints.extend(c.joints.iter().map(|j| *j.get_ref()));
        }
        let set = raw.map(|r| &r.set);
        let mut builds: Vec<_> = presets
            .iter()
            .flat_map(|&p| joints.iter().map(move |&j| p.build(j)))
            .collect();
        for (k, v) in set.into_iter().flatten() {
            let key = format!("rover.set.{}", k.get_ref());
            for (d, p) in &mut builds {
                rover::set(d, p, k.get_ref(), *v.get_ref()).map_err(|e| {
                    let allowed = match &e {
                        rover::RoverError::UnknownKey { known, .. } => {
                            format!("a rover parameter key ({known})")
                        }
                        other => other.to_string(),
                    };
                    self.bad(v.span(), &key, v.get_ref(), allowed)
                })?;
            }
            overrides.push((k.get_ref().clone(), *v.get_ref()));
        }
        Ok(RoverSpec {
            preset,
            joint,
            overrides,
        })
    }

    fn protocol(&self, raw: schema::RawProtocol) -> Result<Protocol, StudyError> {
        let mut p = Protocol::default();
        // (value, key, field, lowest, highest, unit factor to SI)
        let fields: [ProtocolField; 9] = [
            (&raw.start_x, "start_x", &mut p.start_x, 0.0, 1.0, 1.0),
            (
                &raw.start_half_width,
                "start_half_width",
                &mut p.start_half_width,
                0.0,
                0.45,
                1.0,
            ),
            (
                &raw.start_yaw_deg,
                "start_yaw_deg",
                &mut p.start_yaw,
                0.0,
                90.0,
                1f64.to_radians(),
            ),
            (&raw.goal_x, "goal_x", &mut p.goal_x, 0.0, 1.0, 1.0),
            (
                &raw.stuck_window_s,
                "stuck_window_s",
                &mut p.stuck_window,
                0.05,
                60.0,
                1.0,
            ),
            (
                &raw.stuck_progress_m,
                "stuck_progress_m",
                &mut p.stuck_progress,
                0.0,
                1.0,
                1.0,
            ),
            (
                &raw.time_limit_s,
                "time_limit_s",
                &mut p.time_limit,
                0.1,
                3600.0,
                1.0,
            ),
            (
                &raw.tip_angle_deg,
                "tip_angle_deg",
                &mut p.tip_angle,
                1.0,
                180.0,
                1f64.to_radians(),
            ),
            (&raw.settle_s, "settle_s", &mut p.settle, 0.0, 10.0, 1.0),
        ];
        for (v, key, field, lo, hi, unit) in fields {
            if let Some(v) = v {
                *field = self.real(v, &format!("protocol.{key}"), lo, hi, false)? * unit;
            }
        }
        if p.goal_x <= p.start_x {
            let span = raw.goal_x.as_ref().map(|g| g.span()).unwrap_or(0..0);
            return Err(self.bad(
                span,
                "protocol.goal_x",
                p.goal_x,
                format!("beyond start_x = {}", p.start_x),
            ));
        }
        Ok(p)
    }

    fn estimator(&self, raw: &schema::RawEstimator) -> Result<EstimatorSpec, StudyError> {
        let seed = self.count(&raw.seed, "estimator.seed", 0, i64::MAX)?;
        let trials = self.count(&raw.trials, "estimator.trials", 1, 1_000_000)?;
        let method: Method = raw
            .interval
            .as_ref()
            .map_or(Method::Wilson, |m| (*m.get_ref()).into());
        let level = match &raw.level {
            Some(l) => self.real(l, "estimator.level", 0.5, 1.0, true)?,
            None => 0.95,
        };
        let required = match &raw.required {
            Some(r) => self.real(r, "estimator.required", 0.0, 1.0, false)?,
            None => 0.8,
        };
        let cache_bytes = match &raw.cache_mb {
            Some(c) => (self.real(c, "estimator.cache_mb", 0.0, 1e6, false)? * 1e6) as usize,
            None => DEFAULT_CACHE_BYTES,
        };
        let stopping = match &raw.stopping {
            None => None,
            Some(s) => {
                let batch = self.count(&s.batch, "estimator.stopping.batch", 1, 1_000_000)?;
                let half_width = self.real(
                    &s.half_width,
                    "estimator.stopping.half_width",
                    0.0,
                    0.5,
                    true,
                )?;
                let max_trials = self.count(
                    &s.max_trials,
                    "estimator.stopping.max_trials",
                    batch as i64,
                    1_000_000,
                )?;
                Some(Stopping {
                    batch,
                    half_width,
                    required: raw.required.as_ref().map(|_| required),
                    max_trials,
                })
            }
        };
        Ok(EstimatorSpec {
            seed,
            trials,
            interval: IntervalSpec { method, level },
            required,
            cache_bytes,
            stopping,
        })
    }
}
