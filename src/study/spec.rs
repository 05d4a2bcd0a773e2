//! A validated study: the typed form of every table of a study file.

use std::path::PathBuf;

use super::{CalibrateSpec, Included, Observed};
use crate::cluster::SlurmSpec;
use crate::estimate::{IntervalSpec, Stopping, TerrainBank};
use crate::rover::{self, Design, Joint, MassLaw, Preset, RoverParams, Sizing, TyreLaw};
use crate::sim::Protocol;
use crate::terrain::{FbmParams, GridSpec, Soil};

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
    /// The ground's material: `None` for rigid ground.
    pub soil: Option<Soil>,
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
    /// The traverse a mission asks the rover to cover, m: reported as the chance of covering
    /// it from the immobilisation rate per metre (None: not reported).
    pub mission_distance: Option<f64>,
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
    /// For a terrain fitted to a scan, the factor at the fit's 95% upper bound on σ
    /// (σ_hi/σ̂, one of `factors`): a margin of m over the estimate is m/this over the bound.
    pub fit_upper: Option<f64>,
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
    /// Nelder–Mead iterations per budget and round.
    pub nelder_mead_iterations: u64,
    /// Rounds of Nelder–Mead under every budget at most (the plateau rule may stop sooner).
    pub max_rounds: u64,
    /// A round adding less than this fraction of the hypervolume ends the rounds.
    pub plateau: f64,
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
    /// The mass model: wheel law and sizing (anchored on the baseline rover at load).
    pub mass: MassModel,
    /// Mass budget and envelope.
    pub constraints: crate::optimize::Constraints,
    /// Default effort.
    pub effort: SearchEffort,
    /// `--quick` effort.
    pub quick: Option<SearchEffort>,
    /// The front's objectives: reliability and mass, and energy per metre on request.
    pub objectives: crate::optimize::Objectives,
    /// What reliability is: the success rate on the course (default) or the mean free path.
    pub reliability: crate::optimize::Reliability,
    /// What the recommendation and the σ margin require of `reliability`'s one-sided lower
    /// bound: `estimator.required` (a rate), or `required_mean_free_path_m` (m).
    pub required: f64,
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
    /// How `--backend slurm` runs it (`[backend]`; defaults without one).
    pub backend: SlurmSpec,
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
        .with_soil(t.soil)
    }
}

/// The search's mass model (`docs/design.md`, "Mass model").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassModel {
    /// Wheel mass law ([`MassLaw::Tread`] from the study file).
    pub wheel: MassLaw,
    /// Drives and struts, the fixed body anchored on the baseline rover.
    pub sizing: Sizing,
}

/// The search's rover parameters: the study's rover with the search's mass model and Table 2's
/// tyre interpolation (the presets' fixed Table 2 values would not follow the design).
pub fn search_params(study: &Study, spec: &SearchSpec) -> RoverParams {
    let (_, p) = study.rover.build();
    sized(p, &spec.mass)
}

/// `p` with `mass`'s wheel law and sizing, and Table 2's tyre interpolation.
pub(super) fn sized(mut p: RoverParams, mass: &MassModel) -> RoverParams {
    p.wheel.mass = mass.wheel;
    p.wheel.tyre = TyreLaw::Table2;
    p.sizing = Some(mass.sizing);
    p
}
