//! What a design search produces: every evaluated design, the front with its unbiased
//! figures, the baseline and the search's own record.

use std::ops::Range;

use super::SearchEffort;
use crate::estimate::Estimate;
use crate::optimize::{ClimbCapability, Derived, Status};
use crate::rover::Design;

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
    /// Where each round of Nelder–Mead ended (designs evaluated by then) and what it added.
    pub rounds: Vec<(usize, crate::optimize::Round)>,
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
    /// The lattice check, when one was run (`study --lattice N`; [`super::lattice_check`]).
    pub lattice: Option<super::LatticeCheck>,
    /// What the front's reliability axis is, and what the recommendation requires of its
    /// one-sided lower bound (a rate, or metres).
    pub reliability: (crate::optimize::Reliability, f64),
}
