//! Monte Carlo over a terrain bank: trials in parallel, kept in index order, summarised with an
//! interval; and sequential stopping.

use rayon::prelude::*;
use serde::Serialize;

use super::bank::{TerrainBank, terrain_seed};
use super::hazard::{Hazard, Traverse};
use super::interval::{Method, interval, lower_bound};
use crate::sim::{
    Cause, Diverged, Outcome, Protocol, RoverModel, StartPose, TrialOutcome, run_trial,
};
use crate::terrain::Ground;

/// A failure of an estimate.
#[derive(Debug, thiserror::Error)]
pub enum EstimateError {
    /// A trial's state went non-finite: a bug or parameters far outside the model.
    #[error("trial {k}: {source}")]
    Diverged {
        /// The trial (terrain index).
        k: u64,
        /// What diverged.
        source: Diverged,
    },
}

/// Reports finished trials, e.g. to a progress bar. Called from worker threads.
pub trait Progress: Sync {
    /// `n` more trials finished.
    fn advance(&self, n: u64);

    /// A new phase of the run begins, of `total` trials if known; the count restarts.
    fn phase(&self, _name: &str, _total: Option<u64>) {}

    /// A line for the user about how the run goes (e.g. a cluster submission); the command
    /// line prints it on standard error above its progress bar, a silent run drops it.
    fn note(&self, _line: &str) {}
}

/// A [`Progress`] that shows nothing.
pub struct Silent;

impl Progress for Silent {
    fn advance(&self, _: u64) {}
}

/// Interval settings of an estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalSpec {
    /// The method (Wilson by default).
    pub method: Method,
    /// Two-sided confidence level, e.g. 0.95; the lower bound is one-sided at this level.
    pub level: f64,
}

impl Default for IntervalSpec {
    fn default() -> Self {
        Self {
            method: Method::Wilson,
            level: 0.95,
        }
    }
}

/// One trial: which terrain and start it used, and how it went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialRecord {
    /// The trial (terrain) index.
    pub k: u64,
    /// The seed terrain k was generated from.
    pub terrain_seed: u64,
    /// The start pose.
    pub start: StartPose,
    /// The result.
    pub outcome: TrialOutcome,
}

/// Failures by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Failures {
    /// A wheel left the terrain.
    pub out: u64,
    /// No progress over the stuck window.
    pub stuck: u64,
    /// Time limit.
    pub timeout: u64,
    /// Rolled or pitched over.
    pub tipped: u64,
    /// Why the stuck and timed-out trials stopped (they sum to `stuck + timeout`).
    pub causes: Causes,
}

/// Stuck and timed-out trials by cause ([`crate::sim::Cause`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Causes {
    /// The body bore weight.
    pub high_centred: u64,
    /// Fewer than three wheels loaded.
    pub wheel_lift: u64,
    /// Loaded wheels spinning.
    pub traction_loss: u64,
    /// None of these: held back by the ground ahead.
    pub blocked: u64,
}

impl std::fmt::Display for Causes {
    /// `high-centred/wheel lift/traction loss/blocked` counts, e.g. `3/0/1/0`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [a, b, c, d] = self.counts();
        write!(f, "{a}/{b}/{c}/{d}")
    }
}

impl Causes {
    /// Counts one more trial stopped by `cause`.
    pub fn add(&mut self, cause: Cause) {
        *match cause {
            Cause::HighCentred => &mut self.high_centred,
            Cause::WheelLift => &mut self.wheel_lift,
            Cause::TractionLoss => &mut self.traction_loss,
            Cause::Blocked => &mut self.blocked,
        } += 1;
    }

    /// The counts in [`Cause::ALL`]'s order.
    pub fn counts(&self) -> [u64; 4] {
        [
            self.high_centred,
            self.wheel_lift,
            self.traction_loss,
            self.blocked,
        ]
    }
}

/// A success-probability estimate from n trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Successes k.
    pub successes: u64,
    /// Trials n.
    pub trials: u64,
    /// k / n.
    pub p_hat: f64,
    /// Two-sided interval at `spec.level`.
    pub ci: [f64; 2],
    /// One-sided lower confidence bound at `spec.level`.
    pub lower_bound: f64,
    /// How the interval was computed.
    pub spec: IntervalSpec,
    /// Failures by kind (they sum to n − k).
    pub failures: Failures,
    /// Mean progress along the course, m.
    pub mean_progress: f64,
    /// Energy drawn per metre of progress, J/m: total energy over total progress (a ratio of
    /// sums, so a short failed run does not dominate).
    pub energy_per_metre: f64,
    /// Immobilisations per metre travelled, with its exact interval at `spec.level` (None
    /// when nothing was travelled): the mission-scale reading of the same trials.
    pub hazard: Option<Hazard>,
}

impl Estimate {
    /// Summarises trial outcomes. Panics on an empty slice.
    pub fn from_outcomes<'a>(
        outcomes: impl IntoIterator<Item = &'a TrialOutcome>,
        spec: IntervalSpec,
    ) -> Self {
        let (mut n, mut k) = (0u64, 0u64);
        let mut failures = Failures::default();
        let (mut distance, mut energy) = (0.0, 0.0);
        let (mut immobilised, mut travelled) = (0u64, 0.0);
        for o in outcomes {
            n += 1;
            let t = Traverse::of(o);
            immobilised += u64::from(t.immobilised);
            travelled += t.distance;
            distance += o.distance;
            energy += o.energy;
            match o.outcome {
                Outcome::Success => k += 1,
                Outcome::Out => failures.out += 1,
                Outcome::Stuck => failures.stuck += 1,
                Outcome::Timeout => failures.timeout += 1,
                Outcome::Tipped => failures.tipped += 1,
            }
            if let Some(c) = o.cause {
                failures.causes.add(c);
            }
        }
        Self {
            successes: k,
            trials: n,
            p_hat: k as f64 / n as f64,
            ci: interval(k, n, spec.level, spec.method),
            lower_bound: lower_bound(k, n, spec.level, spec.method),
            spec,
            failures,
            mean_progress: distance / n as f64,
            energy_per_metre: energy / distance.max(1e-9),
            hazard: Hazard::from_counts(immobilised, travelled, spec.level),
        }
    }

    /// Summarises trial records.
    pub fn from_records(records: &[TrialRecord], spec: IntervalSpec) -> Self {
        Self::from_outcomes(records.iter().map(|r| &r.outcome), spec)
    }

    /// Half the interval's width.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.ci[1] - self.ci[0])
    }
}

/// Runs trials of one rover over a bank's terrains.
#[derive(Debug, Clone, Copy)]
pub struct Evaluator<'a> {
    /// The terrains.
    pub bank: &'a TerrainBank,
    /// Heights are the bank's × this (1 for the terrain as fitted).
    pub scale: f64,
    /// The protocol.
    pub protocol: Protocol,
}

impl Evaluator<'_> {
    /// Runs trial `k` of `model`.
    pub fn trial(&self, model: &RoverModel, k: u64) -> Result<TrialRecord, EstimateError> {
        let map = self.bank.heightmap(k, self.scale);
        let ground = Ground::new(&map).with_soil(self.bank.soil());
        let start = self.bank.start(k, &self.protocol, &ground);
        let outcome = run_trial(
            model,
            &ground,
            start,
            &self.protocol,
            model.params.omega_desired,
            None,
        )
        .map_err(|source| EstimateError::Diverged { k, source })?;
        Ok(TrialRecord {
            k,
            terrain_seed: terrain_seed(self.bank.seed(), k),
            start,
            outcome,
        })
    }

    /// Runs trials `ks` in parallel (rayon's current pool). Records come back in index order
    /// and, if several trials fail, the error is that of the lowest index, so the result does
    /// not depend on the thread count.
    pub fn trials(
        &self,
        model: &RoverModel,
        ks: std::ops::Range<u64>,
        progress: &dyn Progress,
    ) -> Result<Vec<TrialRecord>, EstimateError> {
        let results: Vec<_> = ks
            .into_par_iter()
            .map(|k| {
                let r = self.trial(model, k);
                progress.advance(1);
                r
            })
            .collect();
        results.into_iter().collect()
    }

    /// Runs `n` trials from terrain 0 and summarises them.
    pub fn estimate(
        &self,
        model: &RoverModel,
        n: u64,
        spec: IntervalSpec,
        progress: &dyn Progress,
    ) -> Result<(Estimate, Vec<TrialRecord>), EstimateError> {
        let records = self.trials(model, 0..n, progress)?;
        Ok((Estimate::from_records(&records, spec), records))
    }

    /// Adds terrains in batches until `rule` says stop.
    pub fn sequential(
        &self,
        model: &RoverModel,
        rule: &Stopping,
        spec: IntervalSpec,
        progress: &dyn Progress,
    ) -> Result<Sequential, EstimateError> {
        let mut records = Vec::new();
        loop {
            let n = records.len() as u64;
            let next = (n + rule.batch).min(rule.max_trials);
            records.extend(self.trials(model, n..next, progress)?);
            let estimate = Estimate::from_records(&records, spec);
            if let Some(reason) = rule.verdict(&estimate) {
                return Ok(Sequential {
                    estimate,
                    records,
                    reason,
                });
            }
        }
    }
}

/// When a sequential estimate stops. The rule looks after every batch; the repeated looks make
/// the final interval's coverage somewhat below nominal, the usual price of stopping early.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stopping {
    /// Trials per batch (≥ 1).
    pub batch: u64,
    /// Stop once the interval's half-width is at most this.
    pub half_width: f64,
    /// Stop once the interval lies wholly above or below this success rate, if given.
    pub required: Option<f64>,
    /// Never run more trials than this (≥ `batch`).
    pub max_trials: u64,
}

/// Why a sequential estimate stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The interval became as narrow as asked.
    HalfWidth,
    /// The whole interval lies above the required rate.
    MeetsRequired,
    /// The whole interval lies below the required rate.
    FailsRequired,
    /// The trial budget ran out.
    MaxTrials,
}

impl Stopping {
    /// The reason to stop after `e`, or `None` to go on.
    pub fn verdict(&self, e: &Estimate) -> Option<StopReason> {
        if let Some(r) = self.required {
            if e.ci[0] > r {
                return Some(StopReason::MeetsRequired);
            }
            if e.ci[1] < r {
                return Some(StopReason::FailsRequired);
            }
        }
        if e.half_width() <= self.half_width {
            Some(StopReason::HalfWidth)
        } else if e.trials >= self.max_trials {
            Some(StopReason::MaxTrials)
        } else {
            None
        }
    }
}

/// The result of a sequential estimate.
#[derive(Debug, Clone)]
pub struct Sequential {
    /// The final estimate.
    pub estimate: Estimate,
    /// Every trial, in index order.
    pub records: Vec<TrialRecord>,
    /// Why it stopped.
    pub reason: StopReason,
}
