//! The ε-constraint sweep: reliability maximised under a ladder of mass budgets. Each joint
//! mode gets a seeded particle swarm at the full budget, then Nelder–Mead from the best design
//! so far under each budget; the Pareto archive collects what the problem evaluates. When
//! energy per metre is an objective, each round ends with an energy leg: Nelder–Mead
//! minimising energy under the full budget among the designs as reliable as the best found
//! (ε-constraints on mass and on reliability), so the front's low-energy end is searched for,
//! not only met on the way.

use super::search::{Objective, SearchFailure, swarm, try_nelder_mead};
use super::{Constraints, DIM, DesignSpace, derived, feasible, project};
use crate::rover::{Design, Joint, RoverParams};

/// The search's point of view of one problem.
pub trait Problem {
    /// Why an evaluation failed.
    type Error;

    /// The objective of `design` (feasible) under budget `budget` (index `b` of the ladder).
    fn cost(&mut self, design: Design, budget: f64, b: usize) -> Result<f64, Self::Error>;

    /// The designs whose costs will be asked next, in order (a swarm's generation), so that
    /// their trials can be run at once.
    fn prepare(&mut self, _designs: &[Design], _budget: f64, _b: usize) -> Result<(), Self::Error> {
        Ok(())
    }

    /// The hypervolume of the front so far (the plateau rule's measure).
    fn hypervolume(&self) -> f64;

    /// A round of Nelder–Mead under every budget has ended for `joint`.
    fn round_ended(&mut self, _round: Round) {}

    /// The best design so far with `joint` under `budget`, normalised.
    fn best_under(&self, budget: f64, joint: Joint) -> Option<[f64; DIM]>;

    /// The energy leg's objective of `design` (feasible) under `budget` (index `b`): below
    /// zero and rising with its energy per metre if its reliability bound reaches `floor`,
    /// above zero (and below any budget penalty) if it does not.
    fn energy_cost(
        &mut self,
        design: Design,
        budget: f64,
        b: usize,
        floor: f64,
    ) -> Result<f64, Self::Error>;

    /// The energy leg's reliability floor for `joint` under `budget`: the best bound of the
    /// simulated designs with `joint` under `budget`, if positive.
    fn reliability_floor(&self, budget: f64, joint: Joint) -> Option<f64>;

    /// Of the simulated designs under `budget` whose bound reaches `floor` (with `joint`, or
    /// with any joint mode when `None`), the one that spends least per metre, normalised, and
    /// its energy per metre.
    fn least_energy(
        &self,
        budget: f64,
        joint: Option<Joint>,
        floor: f64,
    ) -> Option<([f64; DIM], f64)>;
}

/// How hard the sweep searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sweep {
    /// Particles of the swarm.
    pub particles: usize,
    /// Iterations of the swarm.
    pub swarm_iterations: u64,
    /// Nelder–Mead iterations per budget and round.
    pub nelder_mead_iterations: u64,
    /// Rounds of Nelder–Mead under every budget at most, each restarted from the best design
    /// so far under its budget.
    pub max_rounds: u64,
    /// The plateau: rounds stop once one adds less than this fraction to the hypervolume.
    pub plateau: f64,
    /// The swarm's seed (joint j uses seed + j).
    pub seed: u64,
    /// Whether each round ends with the energy leg (energy per metre is an objective).
    pub energy: bool,
}

/// One round of the sweep for one joint mode: how much it added, and whether it was the last.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Round {
    /// The joint mode.
    pub joint: Joint,
    /// 1, 2, …
    pub round: u64,
    /// The hypervolume after it.
    pub hypervolume: f64,
    /// What it added, as a fraction of the hypervolume after it.
    pub gain: f64,
    /// With the energy leg: what the round saved of the front's least energy per metre (any
    /// joint mode, under the full budget, at this joint's reliability floor as it started), as
    /// a fraction of the least before it.
    pub energy_saving: Option<f64>,
    /// Why the rounds stopped after it, if they did.
    pub stopped: Option<Stop>,
}

/// Why the rounds of a joint mode stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// A round added less than the plateau fraction (and, with the energy leg, saved less
    /// than it of the least energy per metre).
    Plateau,
    /// `max_rounds` were run.
    MaxRounds,
}

/// Where a search starts when no design is known under a budget: the lightest corner (smallest
/// wheels, highest clearance, mid stiffness), normalised.
pub const LIGHT_START: [f64; DIM] = [0.0, 0.0, 1.0, 0.5];

/// The ε budgets between the lightest design's mass `m_lo` and the budget `m_hi`, kg: `k`
/// of them, crowded towards the light end where the trade-off is (quadratic spacing).
pub fn budgets(m_lo: f64, m_hi: f64, k: usize) -> Vec<f64> {
    (1..=k)
        .map(|b| m_lo + (m_hi - m_lo) * (b as f64 / k as f64).powi(2))
        .collect()
}

/// The mass of the lightest design of `space` under `params`, kg.
pub fn lightest_mass(space: &DesignSpace, params: &RoverParams) -> f64 {
    params.total_mass(&space.design(&LIGHT_START, Joint::Free))
}

/// The penalty for normalised `u` that is no design under `budget`, or the design: `u` is
/// clamped and projected onto the envelope; a design over budget gets a penalty that points
/// back inside (above any simulated design's value, which is ≤ 0.5).
fn candidate(
    space: &DesignSpace,
    params: &RoverParams,
    c: &Constraints,
    u: &[f64],
    joint: Joint,
    budget: f64,
) -> Result<Design, f64> {
    let clamped: Vec<f64> = u.iter().map(|x| x.clamp(0.0, 1.0)).collect();
    let Ok(v) = project(space, params, c, &clamped) else {
        return Err(10.0);
    };
    let d = space.design(&v, joint);
    let under_budget = Constraints { mass: budget, ..*c };
    // Outside the budget (or, by rounding, the envelope): no simulation.
    if !feasible(&d, params, &under_budget) || !feasible(&d, params, c) {
        let mass = derived(&d, params).mass;
        return Err(1.0 + (mass - budget).max(0.0) / budget + 1e-3);
    }
    Ok(d)
}

/// The objective at normalised `u`: the problem's cost of its design, or the penalty.
fn cost_at<P: Problem>(
    problem: &mut P,
    at: &Setting,
    u: &[f64],
    joint: Joint,
    budget: f64,
    b: usize,
) -> Result<f64, P::Error> {
    match candidate(at.space, at.params, at.constraints, u, joint, budget) {
        Ok(d) => problem.cost(d, budget, b),
        Err(penalty) => Ok(penalty),
    }
}

/// The energy leg's objective at normalised `u`: the problem's energy cost of its design, or
/// the penalty.
#[allow(clippy::too_many_arguments)]
fn energy_cost_at<P: Problem>(
    problem: &mut P,
    at: &Setting,
    u: &[f64],
    joint: Joint,
    budget: f64,
    b: usize,
    floor: f64,
) -> Result<f64, P::Error> {
    match candidate(at.space, at.params, at.constraints, u, joint, budget) {
        Ok(d) => problem.energy_cost(d, budget, b, floor),
        Err(penalty) => Ok(penalty),
    }
}

/// The swarm's objective: [`cost_at`], each generation's designs shown to the problem first.
struct SwarmCost<'a, 'b, P> {
    problem: &'a mut P,
    at: &'a Setting<'b>,
    joint: Joint,
    budget: f64,
    b: usize,
}

impl<P: Problem> Objective for SwarmCost<'_, '_, P> {
    type Error = P::Error;

    fn cost(&mut self, u: &[f64]) -> Result<f64, P::Error> {
        cost_at(self.problem, self.at, u, self.joint, self.budget, self.b)
    }

    fn prepare(&mut self, us: &[Vec<f64>]) -> Result<(), P::Error> {
        let at = self.at;
        let designs: Vec<Design> = (us.iter())
            .filter_map(|u| {
                candidate(
                    at.space,
                    at.params,
                    at.constraints,
                    u,
                    self.joint,
                    self.budget,
                )
                .ok()
            })
            .collect();
        self.problem.prepare(&designs, self.budget, self.b)
    }
}

/// What a sweep searches over.
#[derive(Debug, Clone, Copy)]
pub struct Setting<'a> {
    /// The design space.
    pub space: &'a DesignSpace,
    /// The rover parameters (masses and sizes).
    pub params: &'a RoverParams,
    /// The mass budget and envelope; the mass caps the ladder.
    pub constraints: &'a Constraints,
}

/// Runs the sweep over `joints` and `budgets` (the swarm at the full budget).
pub fn epsilon_constraint<P: Problem>(
    problem: &mut P,
    at: Setting,
    joints: &[Joint],
    budgets: &[f64],
    sweep: Sweep,
) -> Result<(), SearchFailure<P::Error>> {
    let k = budgets.len();
    let full = at.constraints.mass;
    for (j, &joint) in joints.iter().enumerate() {
        swarm(
            SwarmCost {
                problem,
                at: &at,
                joint,
                budget: full,
                b: k - 1,
            },
            DIM,
            sweep.particles,
            sweep.swarm_iterations,
            sweep.seed.wrapping_add(j as u64),
        )?;
        for round in 1..=sweep.max_rounds.max(1) {
            let before = problem.hypervolume();
            // The energy leg's measure: the front's least energy per metre (any joint mode) at
            // this joint's floor as the round starts, so a leg that saves only on designs the
            // other mode already beats has converged.
            let floor = problem.reliability_floor(full, joint);
            let least = |p: &P| {
                floor
                    .and_then(|f| p.least_energy(full, None, f))
                    .map(|x| x.1)
            };
            let least_before = least(problem);
            for (b, &budget) in budgets.iter().enumerate() {
                let start = problem.best_under(budget, joint).unwrap_or(LIGHT_START);
                if sweep.nelder_mead_iterations > 0 {
                    try_nelder_mead(
                        |u| cost_at(problem, &at, u, joint, budget, b),
                        &start,
                        0.15,
                        sweep.nelder_mead_iterations,
                        1e-6,
                    )?;
                }
            }
            // The energy leg, under the full budget (the last of the ladder).
            let (b, budget) = (k - 1, full);
            let leg = sweep.energy && sweep.nelder_mead_iterations > 0;
            let floor = leg
                .then(|| problem.reliability_floor(budget, joint))
                .flatten();
            if let Some((floor, (start, _))) =
                floor.and_then(|f| Some((f, problem.least_energy(budget, Some(joint), f)?)))
            {
                try_nelder_mead(
                    |u| energy_cost_at(problem, &at, u, joint, budget, b, floor),
                    &start,
                    0.15,
                    sweep.nelder_mead_iterations,
                    1e-6,
                )?;
            }
            let after = problem.hypervolume();
            let gain = if after > 0.0 {
                (after - before) / after
            } else {
                0.0
            };
            // The energy leg converges when it stops saving on the front.
            let energy_saving = sweep.energy.then(|| match (least_before, least(problem)) {
                (Some(b), Some(a)) if a < b && b > 0.0 => (b - a) / b,
                _ => 0.0,
            });
            let stopped = if gain < sweep.plateau && energy_saving.unwrap_or(0.0) < sweep.plateau {
                Some(Stop::Plateau)
            } else if round >= sweep.max_rounds {
                Some(Stop::MaxRounds)
            } else {
                None
            };
            problem.round_ended(Round {
                joint,
                round,
                hypervolume: after,
                gain,
                energy_saving,
                stopped,
            });
            if stopped.is_some() {
                break;
            }
        }
    }
    Ok(())
}
