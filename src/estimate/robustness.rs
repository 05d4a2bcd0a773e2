//! Robustness to rougher ground: success against σ × factor, and the σ margin.
//!
//! Each factor scales the heights of the same bank terrains (common random numbers across the
//! sweep as well as across designs), so the curve shows what roughness alone does. An optional
//! Hurst offset δ uses a second bank of H − δ terrains (rougher at short wavelengths).

use super::bank::TerrainBank;
use super::estimator::{Estimate, EstimateError, Evaluator, IntervalSpec, Progress};
use crate::sim::{Protocol, RoverModel};

/// One point of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustnessPoint {
    /// σ factor.
    pub factor: f64,
    /// The Hurst exponent of the terrains.
    pub hurst: f64,
    /// Success over the bank's first n terrains at this roughness.
    pub estimate: Estimate,
}

/// Runs `n` trials of `model` at each σ factor (any order; reported as given).
pub fn sweep(
    model: &RoverModel,
    bank: &TerrainBank,
    protocol: &Protocol,
    factors: &[f64],
    n: u64,
    spec: IntervalSpec,
    progress: &dyn Progress,
) -> Result<Vec<RobustnessPoint>, EstimateError> {
    sweep_with(factors, bank.params().hurst, None, |factor| {
        let ev = Evaluator {
            bank,
            scale: factor,
            protocol: *protocol,
        };
        Ok(ev.estimate(model, n, spec, progress)?.0)
    })
}

/// The sweep over `factors` on terrains of Hurst exponent `hurst`, each point estimated by
/// `estimate(factor)` — except factor 1 when `at_one` is given: that estimate is used as it
/// is (a design's fresh estimate, so the margin never contradicts the lower bound beside it).
pub fn sweep_with<E>(
    factors: &[f64],
    hurst: f64,
    at_one: Option<Estimate>,
    mut estimate: impl FnMut(f64) -> Result<Estimate, E>,
) -> Result<Vec<RobustnessPoint>, E> {
    factors
        .iter()
        .map(|&factor| {
            let estimate = match at_one {
                Some(e) if factor.to_bits() == 1f64.to_bits() => e,
                _ => estimate(factor)?,
            };
            Ok(RobustnessPoint {
                factor,
                hurst,
                estimate,
            })
        })
        .collect()
}

/// The σ margin: the largest factor at which the one-sided lower bound still meets `required`,
/// with every smaller factor meeting it too (a margin above a failing factor would not be a
/// margin). `None` if even the smallest factor fails.
pub fn sigma_margin(points: &[RobustnessPoint], required: f64) -> Option<f64> {
    sigma_margin_by(points, |e| e.lower_bound >= required)
}

/// The σ margin by another criterion: the largest factor whose estimate `meets` it, every
/// smaller factor's meeting it too.
pub fn sigma_margin_by(
    points: &[RobustnessPoint],
    meets: impl Fn(&Estimate) -> bool,
) -> Option<f64> {
    let mut sorted: Vec<_> = points.iter().collect();
    sorted.sort_by(|a, b| a.factor.total_cmp(&b.factor));
    let mut margin = None;
    for p in sorted {
        if meets(&p.estimate) {
            margin = Some(p.factor);
        } else {
            break;
        }
    }
    margin
}
