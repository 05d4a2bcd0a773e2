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
    factors
        .iter()
        .map(|&factor| {
            let ev = Evaluator {
                bank,
                scale: factor,
                protocol: *protocol,
            };
            let (estimate, _) = ev.estimate(model, n, spec, progress)?;
            Ok(RobustnessPoint {
                factor,
                hurst: bank.params().hurst,
                estimate,
            })
        })
        .collect()
}

/// The σ margin: the largest factor at which the one-sided lower bound still meets `required`,
/// with every smaller factor meeting it too (a margin above a failing factor would not be a
/// margin). `None` if even the smallest factor fails.
pub fn sigma_margin(points: &[RobustnessPoint], required: f64) -> Option<f64> {
    let mut sorted: Vec<_> = points.iter().collect();
    sorted.sort_by(|a, b| a.factor.total_cmp(&b.factor));
    let mut margin = None;
    for p in sorted {
        if p.estimate.lower_bound >= required {
            margin = Some(p.factor);
        } else {
            break;
        }
    }
    margin
}
