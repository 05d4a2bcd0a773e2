//! The search's front and baseline, re-estimated on fresh terrains (unbiased by the
//! selection) and against rougher ground.

use super::journal::Trials;
use super::search_result::{Evaluated, FrontDesign};
use super::{SearchEffort, SearchSpec, Study, StudyError};
use crate::estimate::{Estimate, RobustnessPoint, TerrainBank, sigma_margin_by};
use crate::optimize::{Status, climb_capability, derived, feasible};
use crate::rover::{Design, RoverParams};

/// The relief a design's wheels meet on `bank`'s terrains: the RMS height difference over one
/// wheel radius.
pub(super) fn relief(bank: &TerrainBank, d: &Design) -> f64 {
    bank.params()
        .increment_rms(bank.grid(), d.wheel_diameter / 2.0)
}

/// `ev` on the fresh terrains at factor 1 and on rougher ground, factor by factor (ascending)
/// up to the first at which it fails the requirement: its σ margin is then known (the largest
/// factor with every smaller one meeting it), and rougher trials would decide nothing.
pub(super) fn finish(
    study: &Study,
    spec: &SearchSpec,
    trials: &mut Trials,
    fresh: &TerrainBank,
    effort: SearchEffort,
    ev: Evaluated,
) -> Result<FrontDesign, StudyError> {
    let d = ev.design;
    let (rel, required) = (spec.reliability, spec.required);
    let fresh_est = estimate_at(study, trials, fresh, effort, d, 1.0)?;
    let mut points = Vec::new();
    for &factor in &study.robustness.factors {
        let e = estimate_at(study, trials, fresh, effort, d, factor)?;
        points.push((factor, e));
        if rel.bound(&e) < required {
            break;
        }
    }
    let sweep: Vec<RobustnessPoint> = (points.iter())
        .map(|&(factor, estimate)| RobustnessPoint {
            factor,
            hurst: fresh.params().hurst,
            estimate,
        })
        .collect();
    Ok(FrontDesign {
        evaluated: ev,
        fresh: fresh_est,
        margin: sigma_margin_by(&sweep, |e| rel.bound(e) >= required),
        robustness: points,
    })
}

/// `d` on the fresh terrains at σ × `factor`: `final_trials` at factor 1 (the front's fresh
/// estimate), `robustness_trials` at any other.
pub(super) fn estimate_at(
    study: &Study,
    trials: &mut Trials,
    fresh: &TerrainBank,
    effort: SearchEffort,
    d: Design,
    factor: f64,
) -> Result<Estimate, StudyError> {
    let (_, _, f, n) = ask_at(fresh, effort, d, factor);
    let outs = trials.first(&d, fresh, f, n)?;
    Ok(Estimate::from_outcomes(&outs, study.estimator.interval))
}

/// The trials [`estimate_at`] asks for.
pub(super) fn ask_at(
    fresh: &TerrainBank,
    effort: SearchEffort,
    d: Design,
    factor: f64,
) -> (Design, &TerrainBank, f64, u64) {
    if factor.to_bits() == 1f64.to_bits() {
        (d, fresh, 1.0, effort.final_trials)
    } else {
        (d, fresh, factor, effort.robustness_trials)
    }
}

/// The study's rover as the search models it, if it meets the constraints.
pub(super) fn baseline_design(
    study: &Study,
    spec: &SearchSpec,
    params: &RoverParams,
) -> Option<Design> {
    let (mut base, _) = study.rover.build();
    base.joint = study.rover.joint;
    feasible(&base, params, &spec.constraints).then_some(base)
}

/// The study's rover under the search's model, on the search terrains and the fresh ones, if
/// it meets the constraints (an infeasible design is never simulated).
pub(super) fn baseline(
    study: &Study,
    spec: &SearchSpec,
    trials: &mut Trials,
    bank: &TerrainBank,
    fresh: &TerrainBank,
    effort: SearchEffort,
) -> Result<Option<FrontDesign>, StudyError> {
    let params = trials.params;
    let Some(base) = baseline_design(study, spec, params) else {
        return Ok(None);
    };
    let outs = trials.first(&base, bank, 1.0, effort.full_trials)?;
    let ev = Evaluated {
        id: usize::MAX,
        design: base,
        derived: derived(&base, params),
        climb: climb_capability(&base, params)?,
        status: Status::Full,
        estimate: Some(Estimate::from_outcomes(&outs, study.estimator.interval)),
        budget: spec.constraints.mass,
        relief: relief(bank, &base),
    };
    finish(study, spec, trials, fresh, effort, ev).map(Some)
}
