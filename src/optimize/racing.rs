//! Racing candidates on common terrains, and the objective a search minimises.
//!
//! **Objective.** Under common random terrains the objective is a deterministic function of
//! the design. On the success rate it is −(k + t)/n for k successes in n trials, where the
//! tie-break t ∈ [0, 1) is the mean progress (fraction of the course) of the failed trials:
//! one more success always outweighs any progress, and among designs with equal k the one that
//! gets further climbs the staircase. On the mean free path it is minus the one-sided lower
//! bound on the mean distance between immobilisations, m ([`Hazard`]): it falls with each
//! immobilisation and rises with every metre travelled, so it needs no tie-break, and designs
//! that never stuck are still ranked by how far they went.
//!
//! **Racing.** Every candidate first gets `first` trials; only if its interval's upper end
//! reaches the best lower bound found so far under the same budget does it get `full`.

use crate::estimate::{Estimate, Hazard, IntervalSpec};
use crate::sim::{Outcome, TrialOutcome};

/// Why a design got no (or few) trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Raced to the full number of trials.
    Full,
    /// Stopped after the first trials: its interval could not reach the incumbent.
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

/// What a design's reliability is judged by: the search's first objective, the front's axis,
/// and what the recommendation and the σ margin require.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reliability {
    /// The success rate on the course: its one-sided lower bound.
    #[default]
    Success,
    /// The mean distance between immobilisations, m: its one-sided lower bound under the
    /// exponential model ([`Hazard::mean_free_path_lower_bound_m`]).
    MeanFreePath,
}

impl Reliability {
    /// The name in study and result files.
    pub fn name(self) -> &'static str {
        match self {
            Reliability::Success => "success",
            Reliability::MeanFreePath => "mean_free_path",
        }
    }

    /// The one-sided lower bound the front ranks by: a rate, or metres.
    pub fn bound(self, e: &Estimate) -> f64 {
        match self {
            Reliability::Success => e.lower_bound,
            Reliability::MeanFreePath => e
                .hazard
                .as_ref()
                .map_or(0.0, Hazard::mean_free_path_lower_bound_m),
        }
    }

    /// The best bound `n` trials can show, each crossing a course of `course` m: below the
    /// requirement, no design can meet it on `n` trials.
    pub fn best_bound(self, n: u64, course: f64, interval: IntervalSpec) -> f64 {
        let crossed = TrialOutcome::ended(Outcome::Success, course, 0.0, 0.0);
        let outs = vec![crossed; n as usize];
        self.bound(&Estimate::from_outcomes(&outs, interval))
    }

    /// The two-sided interval's upper end (infinite for a mean free path with no
    /// immobilisation): racing goes on while it reaches the incumbent's bound.
    pub fn upper(self, e: &Estimate) -> f64 {
        match self {
            Reliability::Success => e.ci[1],
            Reliability::MeanFreePath => e
                .hazard
                .as_ref()
                .map_or(f64::INFINITY, |h| h.mean_free_path_m().1[1]),
        }
    }

    /// The objective's value (minimised) for `outcomes` on a course of `course` m, whose
    /// summary is `estimate` (module docs).
    pub fn score(self, outcomes: &[TrialOutcome], course: f64, estimate: &Estimate) -> f64 {
        match self {
            Reliability::Success => score(outcomes, course),
            Reliability::MeanFreePath => -self.bound(estimate),
        }
    }
}

/// The racing incumbents: the best lower bound found so far under each budget.
#[derive(Debug, Clone)]
pub struct Racing {
    incumbent: Vec<f64>,
    interval: IntervalSpec,
    reliability: Reliability,
}

/// A raced candidate.
#[derive(Debug, Clone)]
pub struct Raced {
    /// How far it was raced.
    pub status: Status,
    /// Its estimate over the trials it got.
    pub estimate: Estimate,
    /// Its objective value.
    pub score: f64,
}

impl Racing {
    /// Incumbents for `budgets` budgets, none yet; estimates under `interval`, judged by
    /// `reliability`.
    pub fn new(budgets: usize, interval: IntervalSpec, reliability: Reliability) -> Self {
        Self {
            incumbent: vec![f64::NEG_INFINITY; budgets],
            interval,
            reliability,
        }
    }

    /// Races a candidate under budget `b`: `trials(n)` gives its first n outcomes (n is
    /// `first`, then `full` if it is still in the race); progress is scored over `course`.
    pub fn race<E>(
        &mut self,
        b: usize,
        first: u64,
        full: u64,
        course: f64,
        mut trials: impl FnMut(u64) -> Result<Vec<TrialOutcome>, E>,
    ) -> Result<Raced, E> {
        let mut outs = trials(first)?;
        let mut estimate = Estimate::from_outcomes(&outs, self.interval);
        let rel = self.reliability;
        let status = if rel.upper(&estimate) >= self.incumbent[b] {
            outs = trials(full)?;
            estimate = Estimate::from_outcomes(&outs, self.interval);
            self.incumbent[b] = self.incumbent[b].max(rel.bound(&estimate));
            Status::Full
        } else {
            Status::RacedOut
        };
        Ok(Raced {
            status,
            estimate,
            score: rel.score(&outs, course, &estimate),
        })
    }
}

/// The objective's value for `outcomes` on a course of length `course`, m (module docs).
pub fn score(outcomes: &[TrialOutcome], course: f64) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A trial that went `distance` m, immobilised there or crossing.
    fn trial(distance: f64, stuck: bool) -> TrialOutcome {
        let outcome = if stuck {
            Outcome::Stuck
        } else {
            Outcome::Success
        };
        TrialOutcome::ended(outcome, distance, 1.0, 1.0)
    }

    /// On the mean free path, racing compares the candidate's two-sided upper end with the
    /// incumbent's one-sided bound. An incumbent with no immobilisation in 10 × 3 m has the
    /// bound 30/−ln 0.05 = 10.0 m. A candidate immobilised in each of its first 4 trials
    /// within 0.2 m has the upper end 2·0.8/χ²₀.₀₂₅(8) = 1.6/2.1797 = 0.734 m: raced out, its score minus
    /// its own bound. One that crossed its first trials (upper end unbounded) is raced in full
    /// however short they were, and so is one that stuck once in 4 × 3 m.
    #[test]
    fn racing_on_the_mean_free_path_stops_only_what_cannot_reach_the_incumbent() {
        let mut racing = Racing::new(1, IntervalSpec::default(), Reliability::MeanFreePath);
        let clean = |n: u64| Ok::<_, ()>(vec![trial(3.0, false); n as usize]);
        let first = racing.race(0, 4, 10, 3.0, clean).unwrap();
        assert_eq!(first.status, Status::Full);
        let incumbent = Reliability::MeanFreePath.bound(&first.estimate);
        assert!(
            (incumbent - 30.0 / -(0.05_f64).ln()).abs() < 1e-6,
            "{incumbent}"
        );
        assert_eq!(first.score.to_bits(), (-incumbent).to_bits());

        let stuck = |n: u64| Ok::<_, ()>(vec![trial(0.2, true); n as usize]);
        let poor = racing.race(0, 4, 10, 3.0, stuck).unwrap();
        assert_eq!(poor.status, Status::RacedOut);
        assert_eq!(poor.estimate.trials, 4);
        let upper = Reliability::MeanFreePath.upper(&poor.estimate);
        assert!((upper - 0.7341).abs() < 1e-3, "{upper}");
        let own = Reliability::MeanFreePath.bound(&poor.estimate);
        assert_eq!(poor.score.to_bits(), (-own).to_bits());

        let short = |n: u64| Ok::<_, ()>(vec![trial(0.1, false); n as usize]);
        assert_eq!(
            racing.race(0, 4, 10, 3.0, short).unwrap().status,
            Status::Full
        );
        let once = |n: u64| {
            let mut v = vec![trial(3.0, false); n as usize];
            v[0] = trial(2.0, true);
            Ok::<_, ()>(v)
        };
        assert_eq!(
            racing.race(0, 4, 10, 3.0, once).unwrap().status,
            Status::Full
        );
    }

    /// On the success rate nothing changed: the Wilson upper end of 0/4 (0.49) cannot reach
    /// the lower bound of 10/10 (0.79, one-sided), and its score is −(0 + ½)/4 (each failure
    /// halfway); 2/4 (upper end 0.85) can.
    #[test]
    fn racing_on_success_compares_the_wilson_upper_end_with_the_incumbent_bound() {
        let mut racing = Racing::new(1, IntervalSpec::default(), Reliability::Success);
        let clean = |n: u64| Ok::<_, ()>(vec![trial(0.6, false); n as usize]);
        assert_eq!(
            racing.race(0, 4, 10, 0.6, clean).unwrap().status,
            Status::Full
        );
        let stuck = |n: u64| Ok::<_, ()>(vec![trial(0.3, true); n as usize]);
        let poor = racing.race(0, 4, 10, 0.6, stuck).unwrap();
        assert_eq!(poor.status, Status::RacedOut);
        assert_eq!(poor.score.to_bits(), (-0.125f64).to_bits());
        let half = |n: u64| {
            let v = (0..n).map(|i| trial(0.6, i % 2 == 1)).collect();
            Ok::<_, ()>(v)
        };
        assert_eq!(
            racing.race(0, 4, 10, 0.6, half).unwrap().status,
            Status::Full
        );
    }
}
