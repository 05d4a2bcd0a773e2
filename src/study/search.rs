//! The design search of a study: an ε-constraint sweep over mass budgets, each budget searched
//! with argmin (a seeded particle swarm at the full budget, then Nelder–Mead from the best
//! design so far), candidates raced on the common terrains, the Pareto archive, and the front
//! re-evaluated on fresh terrains and against rougher ground.
//!
//! **Objective.** Under common random terrains the objective is a deterministic function of
//! the design. It is −(k + t)/n for k successes in n trials, where the tie-break t ∈ [0, 1) is
//! the mean progress (fraction of the course) of the failed trials: one more success always
//! outweighs any progress, and among designs with equal k the one that gets further climbs
//! the staircase.
//!
//! **Racing.** Every candidate first gets `first_trials`; only if its interval's upper end
//! reaches the best lower bound found so far under the same budget does it get `full_trials`.
//!
//! **Resume.** Trials are journalled (one JSON line per finished batch, flushed) in
//! `journal.jsonl`; a resumed run replays the journal and recomputes only what is missing. The
//! search is sequential and every trial deterministic, so it takes the same path and writes
//! identical results. The journal opens with a fingerprint of everything else the outcomes
//! depend on (terrain model, rover parameters, protocol, the simulator's arithmetic); a
//! journal with another fingerprint is refused, never mixed in.

use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;

use serde::Serialize;

use super::journal::Journal;
use super::{SearchEffort, SearchSpec, Study, StudyError};
use crate::estimate::{Estimate, IntervalSpec, TerrainBank, TrialRunner, terrain_seed};
use crate::fnv::Fnv;
use crate::optimize::{
    self, Archive, ArchivePoint, ClimbCapability, DIM, Derived, climb_capability, derived,
    feasible, hypervolume,
};
use crate::rover::{Design, Joint, MassLaw, RoverParams, TyreLaw};
use crate::sim::{Outcome, TrialOutcome};

/// The seed of the bank of fresh terrains on which front designs are re-estimated: derived
/// from the study seed at an index the search never reaches, so its terrains are not the
/// search's.
pub fn fresh_seed(study_seed: u64) -> u64 {
    terrain_seed(study_seed, u64::MAX)
}

/// Why a design got no (or few) trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Raced to `full_trials`.
    Full,
    /// Stopped after `first_trials`: its interval could not reach the incumbent.
    RacedOut,
    /// Cannot climb the terrain's typical relief quasi-statically: not simulated.
    Screened,
}

impl Status {
    /// The name in result files.
    pub fn name(self) -> &'static str {
        match self {
            Status::Full => "full",
            Status::RacedOut => "raced_out",
            Status::Screened => "screened",
        }
    }
}

/// One evaluated design.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    /// Index in evaluation order.
    pub id: usize,
    /// The design.
    pub design: Design,
    /// Mass and size.
    pub derived: Derived,
    /// Quasi-static climbing figures.
    pub climb: ClimbCapability,
    /// How far it was raced.
    pub status: Status,
    /// The estimate on the search terrains (None if screened).
    pub estimate: Option<Estimate>,
    /// The mass budget under which it was first proposed, kg.
    pub budget: f64,
    /// The relief its wheels meet: the terrain's RMS height difference over one wheel
    /// radius, m (the climb screen's threshold).
    pub relief: f64,
}

/// A front design with its unbiased figures.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontDesign {
    /// Its evaluation.
    pub evaluated: Evaluated,
    /// The estimate on fresh terrains.
    pub fresh: Estimate,
    /// σ sweep on fresh terrains: (factor, estimate).
    pub robustness: Vec<(f64, Estimate)>,
    /// σ margin on the fresh sweep.
    pub margin: Option<f64>,
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Every evaluated design (feasible by construction), in evaluation order.
    pub designs: Vec<Evaluated>,
    /// The front, by mass ascending.
    pub front: Vec<FrontDesign>,
    /// The baseline (the study's rover under the search's mass and tyre model), if it meets
    /// the constraints.
    pub baseline: Option<FrontDesign>,
    /// Hypervolume of the front after each evaluation.
    pub hypervolume: Vec<f64>,
    /// The ε budgets, kg.
    pub budgets: Vec<f64>,
    /// The terrain's RMS height on its grid, m.
    pub rms_height: f64,
    /// Trial indices of the search terrains.
    pub search_trials: Range<u64>,
    /// The seed of the fresh bank.
    pub fresh_seed: u64,
    /// The effort used.
    pub effort: SearchEffort,
    /// Trials replayed from the journal instead of simulated.
    pub replayed: u64,
}

/// What a journal's outcomes depend on besides the design and the bank (both in every key):
/// the terrain model, the rover parameters, the protocol and the runner's physics.
fn fingerprint(
    study: &Study,
    params: &RoverParams,
    bank: &TerrainBank,
    runner: &dyn TrialRunner,
) -> String {
    let mut h = Fnv::default();
    let settings = format!(
        "{:?}|{:?}|{:?}|{:?}",
        bank.params(),
        bank.grid(),
        params,
        study.protocol
    );
    h.write(settings.as_bytes());
    h.write(&runner.physics().to_le_bytes());
    format!("{:016x}", h.0)
}

/// The search's rover parameters: the study's rover with the search's mass law and Table 2's
/// tyre interpolation (the presets' fixed Table 2 values would not follow the design).
pub fn search_params(study: &Study, spec: &SearchSpec) -> RoverParams {
    let (_, mut p) = study.rover.build();
    p.wheel.mass = MassLaw::Areal {
        kg_per_m2: spec.wheel_areal_density,
    };
    p.wheel.tyre = TyreLaw::Table2;
    p
}

fn key(d: &Design, bank: &TerrainBank, scale: f64) -> String {
    format!(
        "{}:{:016x}:{:016x}:{:016x}:{:016x}:{:016x}:{:016x}",
        d.joint.name(),
        d.wheel_diameter.to_bits(),
        d.wheel_width.to_bits(),
        d.gear_offset.to_bits(),
        d.radial_stiffness.to_bits(),
        bank.seed(),
        scale.to_bits()
    )
}

/// The search state shared by every objective call.
struct Search<'a> {
    study: &'a Study,
    spec: &'a SearchSpec,
    effort: SearchEffort,
    params: RoverParams,
    bank: &'a TerrainBank,
    runner: &'a dyn TrialRunner,
    journal: Journal,
    interval: IntervalSpec,
    designs: Vec<Evaluated>,
    by_design: HashMap<String, usize>,
    archive: Archive,
    hypervolume: Vec<f64>,
    /// Best lower bound per budget index (the racing incumbent).
    incumbent: Vec<f64>,
    joint: Joint,
    /// Objective value per evaluated design (for reuse when a design is proposed again).
    values: Vec<f64>,
}

/// The trial outcomes of `d` on `ks` of `bank`, from the journal or run and journalled.
fn trials(
    journal: &mut Journal,
    runner: &dyn TrialRunner,
    params: &RoverParams,
    d: &Design,
    bank: &TerrainBank,
    scale: f64,
    n: u64,
) -> Result<Vec<TrialOutcome>, StudyError> {
    let k = key(d, bank, scale);
    let have = journal.done.get(&k).map_or(0, |v| v.len() as u64);
    if have < n {
        let new = runner.run(d, params, bank, scale, have..n)?;
        journal.record(&k, have, &new)?;
    }
    Ok(journal.done[&k][..n as usize].to_vec())
}

/// The relief a design's wheels meet on `bank`'s terrains: the RMS height difference over one
/// wheel radius.
fn relief(bank: &TerrainBank, d: &Design) -> f64 {
    bank.params()
        .increment_rms(bank.grid(), d.wheel_diameter / 2.0)
}

/// The objective's value for an estimate (see the module docs).
fn score(outcomes: &[TrialOutcome], course: f64) -> f64 {
    let n = outcomes.len() as f64;
    let k = outcomes
        .iter()
        .filter(|o| o.outcome == Outcome::Success)
        .count() as f64;
    let failed: Vec<f64> = outcomes
        .iter()
        .filter(|o| o.outcome != Outcome::Success)
        .map(|o| (o.distance / course).clamp(0.0, 0.999))
        .collect();
    let tie = if failed.is_empty() {
        0.0
    } else {
        failed.iter().sum::<f64>() / failed.len() as f64
    };
    -(k + tie) / n
}

impl Search<'_> {
    fn course(&self) -> f64 {
        let g = self.bank.grid();
        (self.study.protocol.goal_x - self.study.protocol.start_x) * g.lx
    }

    /// The objective at normalised `u` under mass budget `budget` (index `b`); a failed trial
    /// stops the solver and comes back as the error.
    fn evaluate(&mut self, u: &[f64], budget: f64, b: usize) -> Result<f64, StudyError> {
        let spec = self.spec;
        let clamped: Vec<f64> = u.iter().map(|x| x.clamp(0.0, 1.0)).collect();
        let Ok(v) = optimize::project(&spec.space, &self.params, &spec.constraints, &clamped)
        else {
            return Ok(10.0);
        };
        let d = spec.space.design(&v, self.joint);
        let x = derived(&d, &self.params);
        let under_budget = optimize::Constraints {
            mass: budget,
            ..spec.constraints
        };
        // Outside the budget (or, by rounding, the envelope): a penalty that points back
        // inside, and no simulation.
        if !feasible(&d, &self.params, &under_budget)
            || !feasible(&d, &self.params, &spec.constraints)
        {
            return Ok(1.0 + (x.mass - budget).max(0.0) / budget + 1e-3);
        }
        let k = key(&d, self.bank, 1.0);
        if let Some(&id) = self.by_design.get(&k) {
            return Ok(self.values[id]);
        }
        let climb = climb_capability(&d, &self.params)?;
        let relief = relief(self.bank, &d);
        let id = self.designs.len();
        let (status, estimate, value) = if climb.step < relief {
            // Cannot hold itself on a step of the relief its wheels meet: worse than any
            // simulated design, better than an infeasible one, graded so the search moves away.
            (Status::Screened, None, 0.5 * (1.0 - climb.step / relief))
        } else {
            let e = self.effort;
            let mut outs = trials(
                &mut self.journal,
                self.runner,
                &self.params,
                &d,
                self.bank,
                1.0,
                e.first_trials,
            )?;
            let mut est = Estimate::from_outcomes(&outs, self.interval);
            let status = if est.ci[1] >= self.incumbent[b] {
                outs = trials(
                    &mut self.journal,
                    self.runner,
                    &self.params,
                    &d,
                    self.bank,
                    1.0,
                    e.full_trials,
                )?;
                est = Estimate::from_outcomes(&outs, self.interval);
                self.incumbent[b] = self.incumbent[b].max(est.lower_bound);
                Status::Full
            } else {
                Status::RacedOut
            };
            (status, Some(est), score(&outs, self.course()))
        };
        self.designs.push(Evaluated {
            id,
            design: d,
            derived: x,
            climb,
            status,
            estimate,
            budget,
            relief,
        });
        self.values.push(value);
        self.by_design.insert(k, id);
        if let Some(est) = estimate {
            self.archive.add(ArchivePoint {
                id,
                score: est.lower_bound,
                mass: x.mass,
            });
        }
        self.hypervolume
            .push(hypervolume(&self.archive.front(), spec.constraints.mass));
        Ok(value)
    }

    /// The best design of the current joint under `budget`, in normalised coordinates.
    fn best_under(&self, budget: f64) -> Option<[f64; DIM]> {
        self.designs
            .iter()
            .filter(|e| e.design.joint == self.joint && e.derived.mass <= budget)
            .min_by(|a, b| self.values[a.id].total_cmp(&self.values[b.id]))
            .map(|e| self.spec.space.normalise(&e.design))
    }
}

/// Runs the study's design search with `runner`, journalling to `journal` (none in tests
/// that need no resume), resuming from it when `resume`.
pub fn run_search(
    study: &Study,
    quick: bool,
    runner: &dyn TrialRunner,
    journal: Option<&Path>,
    resume: bool,
) -> Result<SearchResult, StudyError> {
    let spec = study.search.as_ref().ok_or_else(|| StudyError::Value {
        path: study.path.clone(),
        line: 1,
        key: "search".into(),
        value: "(missing)".into(),
        allowed: "a [search] table".into(),
    })?;
    let effort = if quick {
        spec.quick.unwrap_or(spec.effort)
    } else {
        spec.effort
    };
    let params = search_params(study, spec);
    let terrain = study.robustness.terrain;
    let scale = study.sigma_scale();
    let bank = study.bank(terrain, scale, 0.0);
    let fresh = TerrainBank::new(
        *bank.params(),
        *bank.grid(),
        fresh_seed(study.estimator.seed),
        study.estimator.cache_bytes,
    );
    let rms_height = bank.params().expected_variance(bank.grid()).sqrt();
    let lightest = spec.space.design(&[0.0, 0.0, 1.0, 0.5], Joint::Free);
    let m_lo = params.total_mass(&lightest);
    let m_hi = spec.constraints.mass;
    let k = effort.budgets;
    // Budgets crowd towards the light end, where the trade-off is (quadratic spacing).
    let budgets: Vec<f64> = (1..=k)
        .map(|b| m_lo + (m_hi - m_lo) * (b as f64 / k as f64).powi(2))
        .collect();
    runner.phase("design search", None);
    let mut s = Search {
        study,
        spec,
        effort,
        params: params.clone(),
        bank: &bank,
        runner,
        journal: Journal::open(journal, resume, || {
            fingerprint(study, &params, &bank, runner)
        })?,
        interval: study.estimator.interval,
        designs: Vec::new(),
        by_design: HashMap::new(),
        archive: Archive::new(),
        hypervolume: Vec::new(),
        incumbent: vec![f64::NEG_INFINITY; k],
        joint: Joint::Free,
        values: Vec::new(),
    };
    let failed = |e: optimize::SearchFailure<StudyError>| match e {
        optimize::SearchFailure::Objective(e) => e,
        optimize::SearchFailure::Solver(m) => StudyError::Search(m),
    };
    for (j, &joint) in spec.joints.iter().enumerate() {
        s.joint = joint;
        optimize::try_particle_swarm(
            |u| s.evaluate(u, m_hi, k - 1),
            DIM,
            effort.swarm_particles,
            effort.swarm_iterations,
            study.estimator.seed.wrapping_add(j as u64),
        )
        .map_err(failed)?;
        for (b, &budget) in budgets.iter().enumerate() {
            let start = s.best_under(budget).unwrap_or([0.0, 0.0, 1.0, 0.5]);
            if effort.nelder_mead_iterations > 0 {
                optimize::try_nelder_mead(
                    |u| s.evaluate(u, budget, b),
                    &start,
                    0.15,
                    effort.nelder_mead_iterations,
                    1e-6,
                )
                .map_err(failed)?;
            }
        }
    }
    let front_ids: Vec<usize> = s.archive.front().iter().map(|p| p.id).collect();
    // The rest is known: each front design and the baseline on the fresh terrains at factor 1
    // and at each rougher factor, and the baseline on the search terrains (at most: the
    // journal may already hold some).
    let rougher = study
        .robustness
        .factors
        .iter()
        .filter(|f| f.to_bits() != 1f64.to_bits());
    let per_design = effort.final_trials + rougher.count() as u64 * effort.robustness_trials;
    runner.phase(
        "front and baseline on fresh terrains",
        Some((front_ids.len() as u64 + 1) * per_design + effort.full_trials),
    );
    let finish = |s: &mut Search, ev: Evaluated| -> Result<FrontDesign, StudyError> {
        let d = ev.design;
        let outs = trials(
            &mut s.journal,
            runner,
            &params,
            &d,
            &fresh,
            1.0,
            effort.final_trials,
        )?;
        let fresh_est = Estimate::from_outcomes(&outs, s.interval);
        let mut robustness = Vec::new();
        let mut points = Vec::new();
        for &f in &study.robustness.factors {
            // Factor 1 is the fresh estimate itself, so the margin never contradicts the
            // table's lower bound beside it; rougher factors get their own trials.
            let e = if f.to_bits() == 1f64.to_bits() {
                fresh_est
            } else {
                let o = trials(
                    &mut s.journal,
                    runner,
                    &params,
                    &d,
                    &fresh,
                    f,
                    effort.robustness_trials,
                )?;
                Estimate::from_outcomes(&o, s.interval)
            };
            robustness.push((f, e));
            points.push(crate::estimate::RobustnessPoint {
                factor: f,
                hurst: fresh.params().hurst,
                estimate: e,
            });
        }
        Ok(FrontDesign {
            evaluated: ev,
            fresh: fresh_est,
            margin: crate::estimate::sigma_margin(&points, study.estimator.required),
            robustness,
        })
    };
    let mut front = Vec::new();
    for id in front_ids {
        let ev = s.designs[id].clone();
        front.push(finish(&mut s, ev)?);
    }
    // The baseline under the search's model, on the same search and fresh terrains — if it
    // meets the constraints (an infeasible design is never simulated).
    let (mut base, _) = study.rover.build();
    base.joint = study.rover.joint;
    let baseline = if feasible(&base, &params, &spec.constraints) {
        let base_outs = trials(
            &mut s.journal,
            runner,
            &params,
            &base,
            &bank,
            1.0,
            effort.full_trials,
        )?;
        let base_eval = Evaluated {
            id: usize::MAX,
            design: base,
            derived: derived(&base, &params),
            climb: climb_capability(&base, &params)?,
            status: Status::Full,
            estimate: Some(Estimate::from_outcomes(&base_outs, s.interval)),
            budget: m_hi,
            relief: relief(&bank, &base),
        };
        Some(finish(&mut s, base_eval)?)
    } else {
        None
    };
    Ok(SearchResult {
        designs: s.designs,
        front,
        baseline,
        hypervolume: s.hypervolume,
        budgets,
        rms_height,
        search_trials: 0..effort.full_trials,
        fresh_seed: fresh.seed(),
        effort,
        replayed: s.journal.replayed,
    })
}
