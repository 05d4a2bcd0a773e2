//! argmin adapters: an objective `FnMut(&[f64]) -> Result<f64, E>` (or one that cannot fail)
//! minimised by Nelder–Mead or a seeded particle swarm, its error returned typed. The design
//! study, the calibration and the tests go through the same path.

use std::cell::RefCell;

use argmin::core::{CostFunction, Error, Executor, SendAlias, State, SyncAlias};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// An objective the solvers minimise: a cost per point, and a look at each whole generation
/// of a swarm before its costs are asked one by one, so that the work behind them can be done
/// at once (on a cluster, as one wave). Costs are still asked in the solver's order.
pub trait Objective {
    /// Why a cost could not be had.
    type Error;

    /// The cost at `u`.
    fn cost(&mut self, u: &[f64]) -> Result<f64, Self::Error>;

    /// The points whose costs will be asked next (a swarm's generation).
    fn prepare(&mut self, _us: &[Vec<f64>]) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// A closure as an [`Objective`] with nothing to prepare.
pub struct Plain<F>(pub F);

impl<F, E> Objective for Plain<F>
where
    F: FnMut(&[f64]) -> Result<f64, E>,
{
    type Error = E;

    fn cost(&mut self, u: &[f64]) -> Result<f64, E> {
        (self.0)(u)
    }
}

/// An objective that can fail, for argmin: its first error is kept and comes back typed from
/// `try_*`; the objective is not called again, and the solver sees +∞ until it stops. (argmin's
/// Nelder–Mead unwraps the costs of its first simplex, so an `Err` from `cost` would panic.)
struct TryCost<O: Objective> {
    o: RefCell<O>,
    error: RefCell<Option<O::Error>>,
}

impl<O: Objective> TryCost<O> {
    fn new(o: O) -> Self {
        Self {
            o: RefCell::new(o),
            error: RefCell::new(None),
        }
    }

    fn fail(&self, e: O::Error) {
        *self.error.borrow_mut() = Some(e);
    }
}

impl<O: Objective> CostFunction for TryCost<O> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Self::Param) -> Result<f64, Error> {
        if self.error.borrow().is_some() {
            return Ok(f64::INFINITY);
        }
        let r = self.o.borrow_mut().cost(p);
        match r {
            Ok(v) => Ok(v),
            Err(e) => {
                self.fail(e);
                Ok(f64::INFINITY)
            }
        }
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + SyncAlias,
        f64: SendAlias,
        Self: SyncAlias,
    {
        if self.error.borrow().is_none() {
            let us: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
            let r = self.o.borrow_mut().prepare(&us);
            if let Err(e) = r {
                self.fail(e);
            }
        }
        params.iter().map(|p| self.cost(p.borrow())).collect()
    }
}

/// A cost the caller keeps a handle on while argmin owns the executor's copy.
struct Shared<C>(std::rc::Rc<C>);

impl<C: CostFunction> CostFunction for Shared<C> {
    type Param = C::Param;
    type Output = C::Output;

    fn cost(&self, p: &Self::Param) -> Result<Self::Output, Error> {
        self.0.cost(p)
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<Self::Output>, Error>
    where
        P: std::borrow::Borrow<Self::Param> + SyncAlias,
        Self::Output: SendAlias,
        Self: SyncAlias,
    {
        self.0.bulk_cost(params)
    }
}

/// Why a fallible search stopped early.
#[derive(Debug)]
pub enum SearchFailure<E> {
    /// The objective failed.
    Objective(E),
    /// The solver itself failed (its message).
    Solver(String),
}

/// The objective's error if it failed, else the solver's, else the solver's result.
fn outcome<O: Objective, T>(
    cost: &TryCost<O>,
    run: Result<T, Error>,
) -> Result<T, SearchFailure<O::Error>> {
    if let Some(e) = cost.error.borrow_mut().take() {
        return Err(SearchFailure::Objective(e));
    }
    run.map_err(|e| SearchFailure::Solver(e.to_string()))
}

/// [`nelder_mead`] for an objective that can fail.
pub fn try_nelder_mead<F, E>(
    f: F,
    start: &[f64],
    step: f64,
    max_iters: u64,
    tolerance: f64,
) -> Result<(Vec<f64>, f64), SearchFailure<E>>
where
    F: FnMut(&[f64]) -> Result<f64, E>,
{
    let mut simplex = vec![start.to_vec()];
    for i in 0..start.len() {
        let mut v = start.to_vec();
        v[i] += if v[i] + step <= 1.0 { step } else { -step };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(tolerance)
        .map_err(|e| SearchFailure::Solver(e.to_string()))?;
    let cost = std::rc::Rc::new(TryCost::new(Plain(f)));
    let run = Executor::new(Shared(cost.clone()), solver)
        .configure(|s| s.max_iters(max_iters))
        .timer(false)
        .run();
    let res = outcome(&cost, run)?;
    let state = res.state();
    let best = state
        .get_best_param()
        .cloned()
        .unwrap_or_else(|| start.to_vec());
    Ok((best, state.get_best_cost()))
}

/// [`particle_swarm`] for an objective that can fail.
pub fn try_particle_swarm<F, E>(
    f: F,
    dim: usize,
    particles: usize,
    iters: u64,
    seed: u64,
) -> Result<(Vec<f64>, f64), SearchFailure<E>>
where
    F: FnMut(&[f64]) -> Result<f64, E>,
{
    swarm(Plain(f), dim, particles, iters, seed)
}

/// [`try_particle_swarm`] of an [`Objective`] that is shown each generation before its costs.
pub fn swarm<O: Objective>(
    o: O,
    dim: usize,
    particles: usize,
    iters: u64,
    seed: u64,
) -> Result<(Vec<f64>, f64), SearchFailure<O::Error>> {
    let solver = ParticleSwarm::new((vec![0.0; dim], vec![1.0; dim]), particles)
        .with_rng_generator(ChaCha8Rng::seed_from_u64(seed));
    let cost = std::rc::Rc::new(TryCost::new(o));
    let run = Executor::new(Shared(cost.clone()), solver)
        .configure(|s| s.max_iters(iters))
        .timer(false)
        .run();
    let res = outcome(&cost, run)?;
    let state = res.state();
    let best = state
        .get_best_param()
        .map(|p| p.position.clone())
        .unwrap_or_else(|| vec![0.5; dim]);
    Ok((best, state.get_best_cost()))
}

/// Minimises `f` by Nelder–Mead from `start` with an initial simplex of edge `step` (each
/// vertex steps one coordinate, inwards if it would leave [0, 1]), for at most `max_iters`
/// iterations or until the simplex's cost spread falls below `tolerance`. Returns the best
/// point and cost.
pub fn nelder_mead<F: FnMut(&[f64]) -> f64>(
    mut f: F,
    start: &[f64],
    step: f64,
    max_iters: u64,
    tolerance: f64,
) -> Result<(Vec<f64>, f64), Error> {
    try_nelder_mead(
        |u| Ok::<_, std::convert::Infallible>(f(u)),
        start,
        step,
        max_iters,
        tolerance,
    )
    .map_err(solver_error)
}

/// The solver's failure of an objective that cannot fail.
fn solver_error(e: SearchFailure<std::convert::Infallible>) -> Error {
    match e {
        SearchFailure::Solver(m) => Error::msg(m),
        SearchFailure::Objective(never) => match never {},
    }
}

/// Minimises `f` over [0, 1]^dim with a particle swarm of `particles` for `iters` iterations,
/// its random draws from ChaCha8 seeded by `seed` (never OS entropy). Returns the best point
/// and cost.
pub fn particle_swarm<F: FnMut(&[f64]) -> f64>(
    mut f: F,
    dim: usize,
    particles: usize,
    iters: u64,
    seed: u64,
) -> Result<(Vec<f64>, f64), Error> {
    try_particle_swarm(
        |u| Ok::<_, std::convert::Infallible>(f(u)),
        dim,
        particles,
        iters,
        seed,
    )
    .map_err(solver_error)
}
