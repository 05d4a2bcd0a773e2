//! Statistics of traversability: Monte Carlo over a bank of common random terrains, confidence
//! intervals, sequential stopping, paired comparisons and the σ-robustness sweep.
//!
//! This module runs trials and counts; it knows nothing about how designs are searched.

mod bank;
mod estimator;
mod hazard;
mod interval;
mod paired;
mod robustness;
mod runner;

pub use bank::{DEFAULT_CACHE_BYTES, TerrainBank, terrain_seed};
pub use estimator::{
    Causes, Estimate, EstimateError, Evaluator, Failures, IntervalSpec, Progress, Sequential,
    Silent, StopReason, Stopping, TrialRecord,
};
pub use hazard::{Hazard, Traverse, chi2_quantile, kaplan_meier};
pub use interval::{Method, chi2_sf, interval, ln_gamma, lower_bound, normal_quantile};
pub use paired::{Paired, mcnemar_exact, paired};
pub use robustness::{RobustnessPoint, sigma_margin, sigma_margin_by, sweep, sweep_with};
pub use runner::{Ask, Simulator, TrialRunner};
