//! The design search of a study, wired: `optimize`'s ε-constraint sweep and racing over the
//! study's design space, trials from the runner through the journal, the Pareto archive, and
//! the front re-evaluated on fresh terrains and against rougher ground (`estimate`'s sweep).
//!
//! **Resume.** Trials are journalled (one JSON line per finished batch, flushed) in
//! `journal.jsonl`; a resumed run replays the journal and recomputes only what is missing. The
//! search is sequential and every trial deterministic, so it takes the same path and writes
//! identical results. The journal opens with a fingerprint of everything else the outcomes
//! depend on (terrain model, rover parameters, protocol, the simulator's arithmetic); a
//! journal with another fingerprint is refused, never mixed in.

use std::collections::HashMap;
use std::path::Path;

use super::LoadError;
use super::journal::{Journal, Trials, key};
use super::search_front::{ask_at, baseline, baseline_design, estimate_at, finish, relief};
use super::search_result::{Evaluated, SearchResult};
use super::{SearchEffort, Study, StudyError, search_params};
use crate::estimate::{TerrainBank, TrialRunner, terrain_seed};
use crate::fnv::Fnv;
use crate::optimize::{
    self, Archive, ArchivePoint, DIM, Problem, Racing, Round, SearchFailure, Setting, Status,
    Sweep, climb_capability, derived, hypervolume,
};
use crate::rover::{Design, Joint, RoverParams};

/// The seed of the bank of fresh terrains on which front designs are re-estimated: derived
/// from the study seed at an index the search never reaches, so its terrains are not the
/// search's.
pub fn fresh_seed(study_seed: u64) -> u64 {
    terrain_seed(study_seed, u64::MAX)
}

/// What a journal's outcomes depend on besides the design and the bank (both in every key):
/// the terrain model, the rover parameters, the protocol and the runner's physics.
pub(super) fn fingerprint(
    study: &Study,
    params: &RoverParams,
    bank: &TerrainBank,
    runner: &dyn TrialRunner,
) -> String {
    let mut h = Fnv::default();
    let settings = format!(
        "{}|{:?}|{:?}|{:?}",
        bank.model_text(),
        bank.grid(),
        params,
        study.protocol
    );
    h.write(settings.as_bytes());
    h.write(&runner.physics().to_le_bytes());
    format!("{:016x}", h.0)
}

/// The search state shared by every objective call.
struct Search<'a> {
    effort: SearchEffort,
    space: &'a optimize::DesignSpace,
    bank: &'a TerrainBank,
    course: f64,
    trials: Trials<'a>,
    racing: Racing,
    designs: Vec<Evaluated>,
    /// Objective value per evaluated design (for reuse when a design is proposed again).
    values: Vec<f64>,
    by_design: HashMap<String, usize>,
    archive: Archive,
    hypervolume: Vec<f64>,
    /// Each round's end: designs evaluated by then, and the round.
    rounds: Vec<(usize, Round)>,
    mass_budget: f64,
    /// What the archive's score is.
    reliability: optimize::Reliability,
}

impl Search<'_> {
    /// Evaluates `d` (screened or raced under budget index `b`) unless it was already, and
    /// returns its index.
    fn evaluate(&mut self, d: Design, budget: f64, b: usize) -> Result<usize, StudyError> {
        let k = key(&d, self.bank, 1.0);
        if let Some(&id) = self.by_design.get(&k) {
            return Ok(id);
        }
        let params = self.trials.params;
        let climb = climb_capability(&d, params)?;
        let relief = relief(self.bank, &d);
        let (status, estimate, value) = if climb.step < relief {
            // Cannot hold itself on a step of the relief its wheels meet: worse than any
            // simulated design, better than an infeasible one, graded so the search moves away.
            (Status::Screened, None, 0.5 * (1.0 - climb.step / relief))
        } else {
            let (e, bank, trials) = (self.effort, self.bank, &mut self.trials);
            let r = self
                .racing
                .race(b, e.first_trials, e.full_trials, self.course, |n| {
                    trials.first(&d, bank, 1.0, n)
                })?;
            (r.status, Some(r.estimate), r.score)
        };
        let id = self.designs.len();
        let x = derived(&d, params);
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
                score: self.reliability.bound(&est),
                mass: x.mass,
                energy: est.energy_per_metre,
            });
        }
        self.hypervolume
            .push(hypervolume(&self.archive.front(), self.mass_budget));
        Ok(id)
    }
}

impl Problem for Search<'_> {
    type Error = StudyError;

    fn cost(&mut self, d: Design, budget: f64, b: usize) -> Result<f64, StudyError> {
        let id = self.evaluate(d, budget, b)?;
        Ok(self.values[id])
    }

    fn energy_cost(
        &mut self,
        d: Design,
        budget: f64,
        b: usize,
        floor: f64,
    ) -> Result<f64, StudyError> {
        let id = self.evaluate(d, budget, b)?;
        let e = &self.designs[id];
        Ok(match e.estimate {
            // As reliable as the floor: −1/(1 + J/m), so less energy is lower, all below zero.
            Some(est) if self.reliability.bound(&est) >= floor => {
                let energy = est.energy_per_metre;
                if energy.is_nan() {
                    0.0
                } else {
                    -1.0 / (1.0 + energy.max(0.0))
                }
            }
            // Short of it: its shortfall, in (0, 0.5].
            Some(est) => 0.5 * (1.0 - self.reliability.bound(&est) / floor).min(1.0),
            // Screened: worse than any simulated design, in [0.5, 1), graded as in `cost`.
            None => 0.5 + self.values[id].clamp(0.0, 0.499),
        })
    }

    fn reliability_floor(&self, budget: f64, joint: Joint) -> Option<f64> {
        let floor = (self.designs.iter())
            .filter(|e| e.design.joint == joint && e.derived.mass <= budget)
            .filter_map(|e| e.estimate.map(|est| self.reliability.bound(&est)))
            .fold(f64::NEG_INFINITY, f64::max);
        (floor > 0.0).then_some(floor)
    }

    fn least_energy(
        &self,
        budget: f64,
        joint: Option<Joint>,
        floor: f64,
    ) -> Option<([f64; DIM], f64)> {
        // Energy not measured ranks after any measured, as in the archive.
        let energy = |est: &crate::estimate::Estimate| optimize::energy_key(est.energy_per_metre);
        (self.designs.iter())
            .filter(|e| joint.is_none_or(|j| e.design.joint == j) && e.derived.mass <= budget)
            .filter_map(|e| e.estimate.map(|est| (e, est)))
            .filter(|(_, est)| self.reliability.bound(est) >= floor)
            .min_by(|(_, a), (_, b)| energy(a).total_cmp(&energy(b)))
            .map(|(e, est)| (self.space.normalise(&e.design), energy(&est)))
    }

    fn prepare(&mut self, designs: &[Design], _budget: f64, _b: usize) -> Result<(), StudyError> {
        // The first racing stage of every new, unscreened design, as one wave; `cost` then
        // finds those trials journalled and races exactly as without this.
        let params = self.trials.params;
        let mut asks = Vec::new();
        for d in designs {
            if self.by_design.contains_key(&key(d, self.bank, 1.0)) {
                continue;
            }
            if climb_capability(d, params)?.step < relief(self.bank, d) {
                continue;
            }
            asks.push((*d, self.bank, 1.0, self.effort.first_trials));
        }
        self.trials.prefetch(&asks)
    }

    fn hypervolume(&self) -> f64 {
        hypervolume(&self.archive.front(), self.mass_budget)
    }

    fn round_ended(&mut self, round: Round) {
        self.rounds.push((self.designs.len(), round));
    }

    fn best_under(&self, budget: f64, joint: Joint) -> Option<[f64; DIM]> {
        self.designs
            .iter()
            .filter(|e| e.design.joint == joint && e.derived.mass <= budget)
            .min_by(|a, b| self.values[a.id].total_cmp(&self.values[b.id]))
            .map(|e| self.space.normalise(&e.design))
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
    let spec = study.search.as_ref().ok_or_else(|| LoadError::Value {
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
    let bank = study.bank(study.robustness.terrain, study.sigma_scale(), 0.0);
    // The fresh terrains are the search's kind, the seed alone differing (so the soil too).
    let fresh = bank.reseeded(fresh_seed(study.estimator.seed));
    let m_hi = spec.constraints.mass;
    let budgets = optimize::budgets(
        optimize::lightest_mass(&spec.space, &params),
        m_hi,
        effort.budgets,
    );
    runner.phase("design search", None);
    let journal = Journal::open(journal, resume, || {
        fingerprint(study, &params, &bank, runner)
    })?;
    let mut s = Search {
        effort,
        space: &spec.space,
        bank: &bank,
        course: (study.protocol.goal_x - study.protocol.start_x) * bank.grid().lx,
        trials: Trials {
            journal,
            runner,
            params: &params,
        },
        racing: Racing::new(budgets.len(), study.estimator.interval, spec.reliability),
        reliability: spec.reliability,
        designs: Vec::new(),
        values: Vec::new(),
        by_design: HashMap::new(),
        archive: Archive::new(),
        hypervolume: Vec::new(),
        rounds: Vec::new(),
        mass_budget: m_hi,
    };
    let sweep = Sweep {
        particles: effort.swarm_particles,
        swarm_iterations: effort.swarm_iterations,
        nelder_mead_iterations: effort.nelder_mead_iterations,
        max_rounds: effort.max_rounds,
        plateau: effort.plateau,
        seed: study.estimator.seed,
        energy: spec.objectives.energy(),
    };
    let at = Setting {
        space: &spec.space,
        params: &params,
        constraints: &spec.constraints,
    };
    optimize::epsilon_constraint(&mut s, at, &spec.joints, &budgets, sweep).map_err(
        |e| match e {
            SearchFailure::Objective(e) => e,
            SearchFailure::Solver(m) => StudyError::Search(m),
        },
    )?;
    // The rest is known: each front design and the baseline on the fresh terrains at factor 1
    // and at each rougher factor, and the baseline on the search terrains (at most: the
    // journal may already hold some).
    // On three objectives the front also holds the designs that spend less energy per metre
    // (the search itself steers on success under each mass budget; see docs/design.md).
    let front_ids: Vec<usize> = (s.archive.front_on(spec.objectives).iter())
        .map(|p| p.id)
        .collect();
    // In waves (a cluster runs each at once), journalled as the calls below ask: the fresh
    // trials at factor 1, then each rougher factor, ascending, for the designs that have met
    // the requirement at every factor so far.
    let base = baseline_design(study, spec, &params);
    let ids: Vec<Design> = (front_ids.iter().map(|&id| s.designs[id].design))
        .chain(base)
        .collect();
    let mut asks: Vec<_> = (ids.iter())
        .map(|&d| ask_at(&fresh, effort, d, 1.0))
        .collect();
    if let Some(base) = base {
        asks.push((base, &bank, 1.0, effort.full_trials));
    }
    let count = |asks: &[(Design, &TerrainBank, f64, u64)]| asks.iter().map(|a| a.3).sum();
    runner.phase("front and baseline on fresh terrains", Some(count(&asks)));
    s.trials.prefetch(&asks)?;
    let mut meeting = ids;
    for &factor in &study.robustness.factors {
        let asks: Vec<_> = (meeting.iter())
            .map(|&d| ask_at(&fresh, effort, d, factor))
            .collect();
        if factor.to_bits() != 1f64.to_bits() {
            runner.phase(
                &format!(
                    "σ × {factor}, the designs that meet the requirement at every factor below it"
                ),
                Some(count(&asks)),
            );
            s.trials.prefetch(&asks)?;
        }
        let mut next = Vec::new();
        for d in meeting {
            let e = estimate_at(study, &mut s.trials, &fresh, effort, d, factor)?;
            if spec.reliability.bound(&e) >= spec.required {
                next.push(d);
            }
        }
        meeting = next;
    }
    let mut front = Vec::new();
    for id in front_ids {
        let ev = s.designs[id].clone();
        front.push(finish(study, spec, &mut s.trials, &fresh, effort, ev)?);
    }
    let baseline = baseline(study, spec, &mut s.trials, &bank, &fresh, effort)?;
    Ok(SearchResult {
        designs: s.designs,
        front,
        baseline,
        hypervolume: s.hypervolume,
        rounds: s.rounds,
        budgets,
        rms_height: bank.params().expected_variance(bank.grid()).sqrt(),
        search_trials: 0..effort.full_trials,
        fresh_seed: fresh.seed(),
        effort,
        replayed: s.trials.journal.replayed,
        lattice: None,
        reliability: (spec.reliability, spec.required),
    })
}
