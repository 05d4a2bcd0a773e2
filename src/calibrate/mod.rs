//! Calibration against field counts: the likelihood of observed successes given the simulated
//! ones, maximised over one to three parameters, with profile intervals, a goodness-of-fit test
//! and leave-one-cell-out predictions.
//!
//! The simulated rate of a cell is itself an estimate from m trials, as uncertain as the field's
//! own. So a field count k of n is scored by its posterior predictive given the simulation's s
//! of m: binomial in p, with p ~ Beta(s + ½, m − s + ½) (Jeffreys' prior updated by the
//! simulated trials) — a beta-binomial. It is finite at 0/m and m/m, and its profile
//! intervals carry the simulation's noise as well as the field's (a plain binomial at
//! p = s/m would treat the simulated rate as exact and give intervals too narrow to cover).
//!
//! The simulator is behind [`CellSimulator`]: at given parameter values it returns each cell's
//! simulated successes on the same common random terrains, so the likelihood is a
//! deterministic (piecewise-constant) function of the parameters. Every (cell, parameters)
//! pair is simulated once ([`Memo`]); leave-one-out refits and profiles reuse what the main
//! fit ran. A cell's observation enters only fits that include it: held-back cells and the
//! left-out cell of a refit are simulated to be predicted, never fitted.

use std::collections::HashMap;

use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::brent::BrentOpt;

use crate::estimate::{chi2_sf, ln_gamma};

/// Half the 95% point of χ² with one degree of freedom: a profile log-likelihood this far below
/// its maximum bounds the 95% interval.
pub const PROFILE_DROP: f64 = 3.841_458_820_694_124 / 2.0;

/// Simulated successes of field cells at parameter values.
pub trait CellSimulator {
    /// The simulator's error.
    type Error: std::error::Error + Send + Sync + 'static;
    /// Trials simulated per cell.
    fn trials(&self) -> u64;
    /// Successes of each of `cells` (indices into the problem's cells) at `theta`.
    fn successes(&mut self, cells: &[usize], theta: &[f64]) -> Result<Vec<u64>, Self::Error>;

    /// A new phase of the calibration begins (for progress).
    fn phase(&mut self, _name: &str) {}
}

/// A simulator with every (cell, θ) it ran remembered.
pub struct Memo<S> {
    sim: S,
    done: HashMap<(Vec<u64>, usize), u64>,
}

impl<S: CellSimulator> Memo<S> {
    /// Wraps `sim`.
    pub fn new(sim: S) -> Self {
        Self {
            sim,
            done: HashMap::new(),
        }
    }

    /// The wrapped simulator.
    pub fn inner(&self) -> &S {
        &self.sim
    }

    /// Distinct (cell, θ) simulations run so far.
    pub fn simulations(&self) -> usize {
        self.done.len()
    }

    /// Every θ at which all of `cells` have been run, in ascending order of θ's bits (so that
    /// what is made of them does not depend on the map's order).
    pub fn evaluated(&self, cells: &[usize]) -> Vec<Vec<f64>> {
        let Some(&first) = cells.first() else {
            return Vec::new();
        };
        let mut thetas: Vec<&Vec<u64>> = (self.done.keys())
            .filter(|(_, c)| *c == first)
            .map(|(bits, _)| bits)
            .filter(|bits| (cells.iter()).all(|c| self.done.contains_key(&((*bits).clone(), *c))))
            .collect();
        thetas.sort();
        thetas.dedup();
        (thetas.into_iter())
            .map(|bits| bits.iter().map(|b| f64::from_bits(*b)).collect())
            .collect()
    }

    /// Successes of `cells` at `theta`, running only those not run before (in one batch).
    pub fn successes(&mut self, cells: &[usize], theta: &[f64]) -> Result<Vec<u64>, S::Error> {
        let bits: Vec<u64> = theta.iter().map(|t| t.to_bits()).collect();
        let missing: Vec<usize> = (cells.iter().copied())
            .filter(|c| !self.done.contains_key(&(bits.clone(), *c)))
            .collect();
        if !missing.is_empty() {
            let got = self.sim.successes(&missing, theta)?;
            for (c, s) in missing.into_iter().zip(got) {
                self.done.insert((bits.clone(), c), s);
            }
        }
        Ok(cells
            .iter()
            .map(|c| self.done[&(bits.clone(), *c)])
            .collect())
    }
}

/// The simulated success probability of `s` successes in `m` trials, Jeffreys-smoothed
/// ((s + ½)/(m + 1), the posterior mean under Beta(½, ½)) so that 0/m and m/m give a finite
/// likelihood.
pub fn smoothed(s: u64, m: u64) -> f64 {
    (s as f64 + 0.5) / (m as f64 + 1.0)
}

/// ln of the binomial probability of k successes in n at p.
pub fn ln_binomial(k: u64, n: u64, p: f64) -> f64 {
    let ln_choose: f64 = (1..=k).map(|i| ((n - k + i) as f64 / i as f64).ln()).sum();
    ln_choose + k as f64 * p.ln() + (n - k) as f64 * (1.0 - p).ln()
}

/// ln of the probability of k field successes in n given s simulated successes in m: the
/// beta-binomial with α = s + ½, β = m − s + ½.
pub fn ln_predictive(k: u64, n: u64, s: u64, m: u64) -> f64 {
    let ln_beta = |a: f64, b: f64| ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b);
    let (a, b) = (s as f64 + 0.5, (m - s) as f64 + 0.5);
    let ln_choose: f64 = (1..=k).map(|i| ((n - k + i) as f64 / i as f64).ln()).sum();
    ln_choose + ln_beta(k as f64 + a, (n - k) as f64 + b) - ln_beta(a, b)
}

/// The deviance of counts `[k, n]` against probabilities `p`: twice the log-likelihood ratio
/// of the saturated model (p = k/n per cell) to this one.
pub fn deviance(observed: &[[u64; 2]], p: &[f64]) -> f64 {
    let term = |k: f64, e: f64| if k > 0.0 { k * (k / e).ln() } else { 0.0 };
    2.0 * observed
        .iter()
        .zip(p)
        .map(|([k, n], p)| {
            let (k, n) = (*k as f64, *n as f64);
            term(k, n * p) + term(n - k, n * (1.0 - p))
        })
        .sum::<f64>()
}

/// What is fitted and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// `[lo, hi]` of each parameter.
    pub ranges: Vec<[f64; 2]>,
    /// Each cell's observed `[successes, trials]`, or `None` for a held-back cell.
    pub observed: Vec<Option<[u64; 2]>>,
    /// Points per parameter of the coarse grid.
    pub grid: usize,
}

/// A maximum of the likelihood over some cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// The parameters.
    pub theta: Vec<f64>,
    /// The log-likelihood there.
    pub log_likelihood: f64,
}

/// One parameter's profile: its value against the best log-likelihood with the others free.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// (value, profile log-likelihood), ascending in value.
    pub points: Vec<(f64, f64)>,
    /// The 95% profile-likelihood interval.
    pub ci: [f64; 2],
    /// Whether each end is the range's end rather than a crossing (the data do not bound it).
    pub open: [bool; 2],
}

/// The whole calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The fit over every observed cell.
    pub fit: Optimum,
    /// One profile per parameter.
    pub profiles: Vec<Profile>,
    /// The deviance at the fit, over the observed cells, of the binomial at the smoothed
    /// simulated rates (simulation noise ignored, so the test is on the strict side).
    pub deviance: f64,
    /// Its degrees of freedom: observed cells − parameters.
    pub dof: i64,
    /// P(χ²_dof > deviance), when dof > 0 (asymptotic).
    pub p_value: Option<f64>,
    /// Simulated successes of every cell at the fit.
    pub predicted: Vec<u64>,
    /// Per observed cell, its simulated successes at the fit without it; `None` when held back.
    pub loo: Vec<Option<u64>>,
    /// The fit without each observed cell, `None` when held back.
    pub loo_theta: Vec<Option<Vec<f64>>>,
    /// Trials per simulated cell.
    pub trials: u64,
}

/// The log-likelihood of `cells`' observations at `theta`.
fn log_likelihood<S: CellSimulator>(
    memo: &mut Memo<S>,
    problem: &Problem,
    cells: &[usize],
    theta: &[f64],
) -> Result<f64, S::Error> {
    let m = memo.inner().trials();
    let s = memo.successes(cells, theta)?;
    Ok(cells
        .iter()
        .zip(s)
        .map(|(c, s)| {
            let [k, n] = problem.observed[*c].expect("only observed cells are fitted");
            ln_predictive(k, n, s, m)
        })
        .sum())
}

/// The coarse grid's values of parameter `range`.
fn grid_values(range: [f64; 2], points: usize) -> Vec<f64> {
    let [lo, hi] = range;
    (0..points)
        .map(|i| lo + (hi - lo) * i as f64 / (points - 1) as f64)
        .collect()
}

/// The negated log-likelihood as an argmin cost; a failed simulation stops the solver and is
/// recovered, typed, from its error.
struct Negated<'a, F> {
    f: std::cell::RefCell<&'a mut F>,
}

impl<F, E> CostFunction for Negated<'_, F>
where
    F: FnMut(f64) -> Result<f64, E>,
    E: std::error::Error + Send + Sync + 'static,
{
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> Result<f64, ArgminError> {
        (self.f.borrow_mut())(*x)
            .map(|l| -l)
            .map_err(ArgminError::new)
    }
}

/// Maximises the log-likelihood of `cells` over the parameters with the coordinates in
/// `fixed` (index, value) held: a coarse grid over the free ones first (so the optimum is not a
/// local one), then Brent's method (one free parameter) or Nelder–Mead (more) from the grid's
/// best point.
pub fn maximise<S: CellSimulator>(
    memo: &mut Memo<S>,
    problem: &Problem,
    cells: &[usize],
    fixed: &[(usize, f64)],
) -> Result<Optimum, S::Error> {
    let dim = problem.ranges.len();
    let free: Vec<usize> = (0..dim)
        .filter(|i| fixed.iter().all(|f| f.0 != *i))
        .collect();
    let full = |u: &[f64]| -> Vec<f64> {
        let mut t = vec![0.0; dim];
        for &(i, v) in fixed {
            t[i] = v;
        }
        for (j, &i) in free.iter().enumerate() {
            t[i] = u[j];
        }
        t
    };
    let axes: Vec<Vec<f64>> = (free.iter())
        .map(|&i| grid_values(problem.ranges[i], problem.grid))
        .collect();
    // Ties go to the earlier point, so the result does not depend on float noise.
    let mut best: Option<Optimum> = None;
    let combos: usize = axes.iter().map(Vec::len).product();
    for n in 0..combos {
        let mut rest = n;
        let u: Vec<f64> = axes
            .iter()
            .map(|a| {
                let v = a[rest % a.len()];
                rest /= a.len();
                v
            })
            .collect();
        let theta = full(&u);
        let l = log_likelihood(memo, problem, cells, &theta)?;
        if best.as_ref().is_none_or(|b| l > b.log_likelihood) {
            best = Some(Optimum {
                theta,
                log_likelihood: l,
            });
        }
    }
    let mut best = best.expect("a grid has points");
    if free.is_empty() {
        return Ok(best);
    }
    let step: Vec<f64> = (free.iter())
        .map(|&i| (problem.ranges[i][1] - problem.ranges[i][0]) / (problem.grid - 1) as f64)
        .collect();
    // Every point the refinement saw, the best of which (with the grid's) is the optimum.
    let mut seen = Vec::new();
    if free.len() == 1 {
        let i = free[0];
        let [lo, hi] = problem.ranges[i];
        let x0 = best.theta[i];
        let (a, b) = ((x0 - step[0]).max(lo), (x0 + step[0]).min(hi));
        let mut f = |x: f64| -> Result<f64, S::Error> {
            let theta = full(&[x]);
            let l = log_likelihood(memo, problem, cells, &theta)?;
            seen.push((theta, l));
            Ok(l)
        };
        // The likelihood is a step function of the parameter (30 trials flip one by one), so
        // refining below a sixteenth of the grid step buys nothing.
        let solver = BrentOpt::new(a, b).set_tolerance(1e-9, step[0] / 16.0);
        let cost = Negated {
            f: std::cell::RefCell::new(&mut f),
        };
        let run = Executor::new(cost, solver)
            .configure(|s| s.max_iters(12))
            .timer(false)
            .run();
        // A failed simulation is the caller's error; a solver that gives up keeps what it saw.
        if let Err(e) = run
            && let Ok(e) = e.downcast::<S::Error>()
        {
            return Err(e);
        }
    } else {
        // Nelder–Mead in coordinates scaled to [0, 1] per parameter.
        let ranges: Vec<[f64; 2]> = free.iter().map(|&i| problem.ranges[i]).collect();
        let start: Vec<f64> = (free.iter().zip(&ranges))
            .map(|(&i, r)| (best.theta[i] - r[0]) / (r[1] - r[0]))
            .collect();
        let f = |u: &[f64]| -> Result<f64, S::Error> {
            let x: Vec<f64> = (u.iter().zip(&ranges))
                .map(|(u, r)| r[0] + u.clamp(0.0, 1.0) * (r[1] - r[0]))
                .collect();
            let theta = full(&x);
            let l = log_likelihood(memo, problem, cells, &theta)?;
            seen.push((theta, l));
            Ok(-l)
        };
        let run = crate::optimize::try_nelder_mead(
            f,
            &start,
            1.0 / (problem.grid - 1) as f64,
            15 * free.len() as u64,
            1e-3,
        );
        if let Err(crate::optimize::SearchFailure::Objective(e)) = run {
            return Err(e);
        }
    }
    for (theta, l) in seen {
        if l > best.log_likelihood {
            best = Optimum {
                theta,
                log_likelihood: l,
            };
        }
    }
    Ok(best)
}

/// The 95% profile interval of parameter `j` around `fit` over `cells`: stepping out from the
/// fit along the coarse grid until the profile drops by [`PROFILE_DROP`], then bisecting.
pub fn profile<S: CellSimulator>(
    memo: &mut Memo<S>,
    problem: &Problem,
    cells: &[usize],
    fit: &Optimum,
    j: usize,
) -> Result<Profile, S::Error> {
    let [lo, hi] = problem.ranges[j];
    let x0 = fit.theta[j];
    let threshold = fit.log_likelihood - PROFILE_DROP;
    let mut points = vec![(x0, fit.log_likelihood)];
    let mut at = |x: f64, points: &mut Vec<(f64, f64)>| -> Result<f64, S::Error> {
        let l = if problem.ranges.len() == 1 {
            log_likelihood(memo, problem, cells, &[x])?
        } else {
            maximise(memo, problem, cells, &[(j, x)])?.log_likelihood
        };
        points.push((x, l));
        Ok(l)
    };
    let grid = grid_values([lo, hi], problem.grid);
    let mut ci = [lo, hi];
    let mut open = [true, true];
    for side in 0..2 {
        let outward: Vec<f64> = if side == 0 {
            grid.iter().rev().copied().filter(|x| *x < x0).collect()
        } else {
            grid.iter().copied().filter(|x| *x > x0).collect()
        };
        let mut inside = x0;
        for x in outward {
            if at(x, &mut points)? < threshold {
                // Bisect between the last point inside and this one.
                let mut outside = x;
                for _ in 0..5 {
                    let mid = 0.5 * (inside + outside);
                    if at(mid, &mut points)? < threshold {
                        outside = mid;
                    } else {
                        inside = mid;
                    }
                }
                open[side] = false;
                break;
            }
            inside = x;
        }
        ci[side] = if open[side] { [lo, hi][side] } else { inside };
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    points.dedup_by(|a, b| a.0.to_bits() == b.0.to_bits());
    Ok(Profile { points, ci, open })
}

/// Rounds of moving the fit to a higher point run and profiling again, at most.
const MAX_REFITS: usize = 4;

/// The point run on every one of `cells` with the highest log-likelihood (ties: the first in
/// [`Memo::evaluated`]'s order), if any was.
fn best_run<S: CellSimulator>(
    memo: &mut Memo<S>,
    problem: &Problem,
    cells: &[usize],
) -> Result<Option<Optimum>, S::Error> {
    let mut best: Option<Optimum> = None;
    for theta in memo.evaluated(cells) {
        let l = log_likelihood(memo, problem, cells, &theta)?;
        if best.as_ref().is_none_or(|b| l > b.log_likelihood) {
            best = Some(Optimum {
                theta,
                log_likelihood: l,
            });
        }
    }
    Ok(best)
}

/// Fits every observed cell, profiles each parameter, tests the fit, predicts every cell
/// (held-back ones included) and refits without each observed cell to predict it.
pub fn calibrate<S: CellSimulator>(
    memo: &mut Memo<S>,
    problem: &Problem,
) -> Result<Calibration, S::Error> {
    let observed: Vec<usize> = (0..problem.observed.len())
        .filter(|c| problem.observed[*c].is_some())
        .collect();
    memo.sim.phase("calibrate: grid and refinement");
    let mut fit = maximise(memo, problem, &observed, &[])?;
    let mut loo = vec![None; problem.observed.len()];
    let mut loo_theta = vec![None; problem.observed.len()];
    if observed.len() > 1 {
        memo.sim.phase("calibrate: leave-one-out refits");
        for &c in &observed {
            let rest: Vec<usize> = observed.iter().copied().filter(|o| *o != c).collect();
            let refit = maximise(memo, problem, &rest, &[])?;
            loo[c] = Some(memo.successes(&[c], &refit.theta)?[0]);
            loo_theta[c] = Some(refit.theta);
        }
    }
    memo.sim.phase("calibrate: profile intervals");
    // The likelihood is a step function of θ with steps of simulation noise, so the search's
    // optimum depends on its path: a point the leave-one-out refits or a profile ran on every
    // observed cell may lie higher. The fit is the best point run, and the profiles are
    // taken again from it until none lies higher (each round runs only a profile's new
    // points; the rounds are bounded, as a profile that kept finding higher points would be
    // searching the grid).
    let mut profiles;
    let mut rounds = 0;
    loop {
        profiles = (0..problem.ranges.len())
            .map(|j| profile(memo, problem, &observed, &fit, j))
            .collect::<Result<Vec<_>, _>>()?;
        rounds += 1;
        match best_run(memo, problem, &observed)? {
            Some(best) if rounds < MAX_REFITS && best.log_likelihood > fit.log_likelihood => {
                fit = best;
            }
            _ => break,
        }
    }
    let every: Vec<usize> = (0..problem.observed.len()).collect();
    let predicted = memo.successes(&every, &fit.theta)?;
    let m = memo.inner().trials();
    let counts: Vec<[u64; 2]> = observed
        .iter()
        .map(|c| problem.observed[*c].unwrap())
        .collect();
    let p: Vec<f64> = observed
        .iter()
        .map(|c| smoothed(predicted[*c], m))
        .collect();
    let deviance = deviance(&counts, &p);
    let dof = observed.len() as i64 - problem.ranges.len() as i64;
    let p_value = (dof > 0).then(|| chi2_sf(deviance, dof as f64));
    Ok(Calibration {
        fit,
        profiles,
        deviance,
        dof,
        p_value,
        predicted,
        loo,
        loo_theta,
        trials: m,
    })
}
