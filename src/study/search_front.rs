//! The search's front and baseline, re-estimated on fresh terrains (unbiased by the
//! selection) and against rougher ground.

use super::journal::Trials;
use super::search_result::{Evaluated, FrontDesign};
use super::{SearchEffort, SearchSpec, Study, StudyError};
use crate::estimate::{Estimate, TerrainBank, sigma_margin_by, sweep_with};
use crate::optimize::{Status, climb_capability, derived, feasible};
use crate::rover::{Design, RoverParams};

/// The relief a design's wheels meet on `bank`'s terrains: the RMS height difference over one
/// wheel radius.
pub(super) fn relief(bank: &TerrainBank, d: &Design) -> f64 {
    bank.params()
        .increment_rms(bank.grid(), d.wheel_diameter / 2.0)
}

/// `ev` on the fresh terrains, at factor 1 and at each rougher factor.
pub(super) fn finish(
    study: &Study,
    spec: &SearchSpec,
    trials: &mut Trials,
    fresh: &TerrainBank,
    effort: SearchEffort,
    ev: Evaluated,
) -> Result<FrontDesign, StudyError> {
    let d = ev.design;
    let interval = study.estimator.interval;
    let (rel, required) = (spec.reliability, spec.required);
    let outs = trials.first(&d, fresh, 1.0, effort.final_trials)?;
    let fresh_est = Estimate::from_outcomes(&outs, interval);
    let points = sweep_with(
        &study.robustness.factors,
        fresh.params().hurst,
        Some(fresh_est),
        |f| {
            let o = trials.first(&d, fresh, f, effort.robustness_trials)?;
            Ok::<_, StudyError>(Estimate::from_outcomes(&o, interval))
        },
    )?;
    Ok(FrontDesign {
        evaluated: ev,
        fresh: fresh_est,
        margin: sigma_margin_by(&points, |e| rel.bound(e) >= required),
        robustness: points.iter().map(|p| (p.factor, p.estimate)).collect(),
    })
}

/// The trials [`finish`] asks for `d`, in its order.
pub(super) fn finish_asks<'a>(
    study: &Study,
    fresh: &'a TerrainBank,
    effort: SearchEffort,
    d: Design,
) -> Vec<(Design, &'a TerrainBank, f64, u64)> {
    let rougher = (study.robustness.factors.iter())
        .filter(|f| f.to_bits() != 1f64.to_bits())
        .map(|&f| (d, fresh, f, effort.robustness_trials));
    std::iter::once((d, fresh, 1.0, effort.final_trials))
        .chain(rougher)
        .collect()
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
