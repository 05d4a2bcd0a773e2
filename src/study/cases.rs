//! The case table: every terrain × preset × joint of a study, under one or two readings of σ.

use serde::Serialize;

use super::cases_result::{CaseResult, CasesResult, Reading};
use super::output::write_text;
use super::review::MissionJson;
use super::{ReadingSpec, Study, StudyError, report};
use crate::cluster::{Backend, Local, Request};
use crate::estimate::{Estimate, Failures, Progress, StopReason, TerrainBank};
use crate::rover::{Design, Joint, Preset, RoverParams};
use crate::sim::{RoverModel, TrialOutcome};

/// Trials the case table will run (for a progress bar), or `None` under sequential stopping.
pub fn planned_trials(study: &Study) -> Option<u64> {
    let c = study.cases.as_ref()?;
    if study.estimator.stopping.is_some() {
        return None;
    }
    let cells = (c.terrains.len() * c.presets.len() * c.joints.len()) as u64;
    let readings = 1 + u64::from(c.other_reading.is_some());
    Some(cells * readings * study.estimator.trials)
}

/// Runs the study's case table on this machine (rayon's current pool; results do not depend on
/// its size). Returns `None` if the study has no `[cases]`.
pub fn run_cases(
    study: &Study,
    progress: &dyn Progress,
) -> Result<Option<CasesResult>, StudyError> {
    run_cases_on(study, &Local, progress)
}

/// One cell of the table while it runs.
struct Cell {
    reading: usize,
    terrain: usize,
    preset: Preset,
    joint: Joint,
    design: Design,
    params: RoverParams,
    outcomes: Vec<TrialOutcome>,
    done: bool,
    stopped: Option<StopReason>,
}

/// Runs the study's case table on `backend`: every cell of both readings in one wave or, under
/// sequential stopping, one wave per batch of the cells still running. Returns `None` if the
/// study has no `[cases]`.
pub fn run_cases_on(
    study: &Study,
    backend: &dyn Backend,
    progress: &dyn Progress,
) -> Result<Option<CasesResult>, StudyError> {
    let Some(spec) = &study.cases else {
        return Ok(None);
    };
    let readings: Vec<&ReadingSpec> = std::iter::once(&spec.reading)
        .chain(&spec.other_reading)
        .collect();
    // One bank per terrain, scaled per reading: both readings meet the same shapes.
    let banks: Vec<TerrainBank> = (spec.terrains.iter())
        .map(|&ti| study.bank(ti, 1.0, 0.0))
        .collect();
    let mut cells = Vec::new();
    for reading in 0..readings.len() {
        for terrain in 0..spec.terrains.len() {
            for &preset in &spec.presets {
                for &joint in &spec.joints {
                    let (design, params) = study.rover.build_with(preset, joint);
                    cells.push(Cell {
                        reading,
                        terrain,
                        preset,
                        joint,
                        design,
                        params,
                        outcomes: Vec::new(),
                        done: false,
                        stopped: None,
                    });
                }
            }
        }
    }
    let interval = study.estimator.interval;
    let request = |c: &Cell, ks| Request {
        design: c.design,
        params: c.params.clone(),
        bank: banks[c.terrain].clone(),
        scale: readings[c.reading].sigma_scale,
        protocol: study.protocol,
        ks,
    };
    loop {
        // The cells still running and the trials each needs next.
        let next: Vec<(usize, std::ops::Range<u64>)> = (cells.iter().enumerate())
            .filter(|(_, c)| !c.done)
            .map(|(i, c)| {
                let n = c.outcomes.len() as u64;
                let end = match &study.estimator.stopping {
                    Some(rule) => (n + rule.batch).min(rule.max_trials),
                    None => study.estimator.trials,
                };
                (i, n..end)
            })
            .collect();
        if next.is_empty() {
            break;
        }
        let wave: Vec<Request> = (next.iter())
            .map(|(i, ks)| request(&cells[*i], ks.clone()))
            .collect();
        let ran = backend.run(&wave, progress)?;
        for ((i, _), outcomes) in next.iter().zip(ran) {
            let c = &mut cells[*i];
            c.outcomes.extend(outcomes);
            c.stopped = (study.estimator.stopping.as_ref())
                .and_then(|rule| rule.verdict(&Estimate::from_outcomes(&c.outcomes, interval)));
            c.done = study.estimator.stopping.is_none() || c.stopped.is_some();
        }
    }
    let mut tables: Vec<Vec<CaseResult>> = readings.iter().map(|_| Vec::new()).collect();
    for c in cells {
        let bank = &banks[c.terrain];
        tables[c.reading].push(CaseResult {
            terrain: study.terrains[spec.terrains[c.terrain]].name.clone(),
            hurst: bank.params().hurst,
            sigma: bank.params().sigma * readings[c.reading].sigma_scale,
            preset: c.preset,
            joint: c.joint,
            mass: RoverModel::new(&c.design, &c.params).mass(),
            estimate: Estimate::from_outcomes(&c.outcomes, interval),
            stopped: c.stopped,
            success: (c.outcomes.iter())
                .map(|o| o.outcome == crate::sim::Outcome::Success)
                .collect(),
        });
    }
    let mut tables = tables.into_iter();
    let mut reading = |r: &ReadingSpec| Reading {
        label: r.label.clone(),
        sigma_scale: r.sigma_scale,
        why: r.why.clone(),
        cases: tables.next().expect("one table per reading"),
    };
    Ok(Some(CasesResult {
        reading: reading(&spec.reading),
        other_reading: spec.other_reading.as_ref().map(&mut reading),
    }))
}

#[derive(Serialize)]
struct CaseJson<'a> {
    terrain: &'a str,
    hurst: f64,
    sigma: f64,
    preset: &'static str,
    joint: &'static str,
    mass_kg: f64,
    successes: u64,
    trials: u64,
    p_hat: f64,
    ci: [f64; 2],
    lower_bound: f64,
    failures: Failures,
    mean_progress_m: f64,
    energy_per_m_j: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    stopped: Option<StopReason>,
    /// The trials as traverses, when the study names a mission distance.
    #[serde(skip_serializing_if = "Option::is_none")]
    mission: Option<MissionJson>,
}

impl<'a> CaseJson<'a> {
    /// Cell `c`, with its mission-distance figures when `mission` is given.
    fn new(c: &'a CaseResult, mission: Option<f64>) -> Self {
        let e = &c.estimate;
        Self {
            terrain: &c.terrain,
            hurst: c.hurst,
            sigma: c.sigma,
            preset: c.preset.name(),
            joint: c.joint.name(),
            mass_kg: c.mass,
            successes: e.successes,
            trials: e.trials,
            p_hat: e.p_hat,
            ci: e.ci,
            lower_bound: e.lower_bound,
            failures: e.failures,
            mean_progress_m: e.mean_progress,
            energy_per_m_j: e.energy_per_metre,
            stopped: c.stopped,
            mission: mission
                .and(e.hazard.as_ref())
                .map(|h| MissionJson::new(h, mission)),
        }
    }
}

#[derive(Serialize)]
struct ReadingJson<'a> {
    label: &'a str,
    sigma_scale: f64,
    cases: Vec<CaseJson<'a>>,
}

#[derive(Serialize)]
struct SummaryJson<'a> {
    study: &'a str,
    seed: u64,
    interval: String,
    level: f64,
    reading: &'a str,
    sigma_scale: f64,
    cases: Vec<CaseJson<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    other_reading: Option<ReadingJson<'a>>,
}

/// The `summary.json` text of a case study.
pub fn summary_json(study: &Study, r: &CasesResult) -> String {
    let mission = study.estimator.mission_distance;
    let s = SummaryJson {
        study: &study.name,
        seed: study.estimator.seed,
        interval: format!("{:?}", study.estimator.interval.method).to_lowercase(),
        level: study.estimator.interval.level,
        reading: &r.reading.label,
        sigma_scale: r.reading.sigma_scale,
        cases: (r.reading.cases.iter())
            .map(|c| CaseJson::new(c, mission))
            .collect(),
        other_reading: r.other_reading.as_ref().map(|o| ReadingJson {
            label: &o.label,
            sigma_scale: o.sigma_scale,
            cases: o.cases.iter().map(|c| CaseJson::new(c, mission)).collect(),
        }),
    };
    serde_json::to_string_pretty(&s).expect("plain data serialises") + "\n"
}

/// The `cases.csv` text: both readings, one row per cell.
pub fn cases_csv(r: &CasesResult) -> String {
    let mut s = String::from(
        "reading,terrain,hurst,sigma,preset,joint,mass_kg,successes,trials,p_hat,ci_lo,ci_hi,lower_bound,out,stuck,timeout,tipped,high_centred,wheel_lift,traction_loss,blocked,mean_progress_m,energy_per_m_j\n",
    );
    for (tag, reading) in std::iter::once(("argued", &r.reading))
        .chain(r.other_reading.as_ref().map(|o| ("other", o)))
    {
        for c in &reading.cases {
            let e = &c.estimate;
            let f = &e.failures;
            s += &format!(
                "{tag},{},{},{},{},{},{:.4},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{},{},{},{},{},{},{:.4},{:.4}\n",
                c.terrain,
                c.hurst,
                c.sigma,
                c.preset.name(),
                c.joint.name(),
                c.mass,
                e.successes,
                e.trials,
                e.p_hat,
                e.ci[0],
                e.ci[1],
                e.lower_bound,
                f.out,
                f.stuck,
                f.timeout,
                f.tipped,
                f.causes.high_centred,
                f.causes.wheel_lift,
                f.causes.traction_loss,
                f.causes.blocked,
                e.mean_progress,
                e.energy_per_metre
            );
        }
    }
    s
}

/// Writes `cases.csv`, `summary.json`, `cases.svg`, `report.md` and `study.toml` into `dir`,
/// each to a temporary name first. Returns the paths written.
pub fn write_cases(
    study: &Study,
    r: &CasesResult,
    dir: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>, StudyError> {
    let text_file = |name: &str, text: &str| write_text(dir, name, text);
    let mut written = vec![
        text_file("cases.csv", &cases_csv(r))?,
        text_file("summary.json", &summary_json(study, r))?,
    ];
    let svg = dir.join("cases.svg");
    crate::plot::cases_svg(
        &svg,
        &report::bar_groups(r),
        &report::series(r),
        Some(study.estimator.required),
        &format!("{}: success rate per case", study.name),
    )?;
    written.push(svg);
    written.push(text_file("report.md", &report::cases_report(study, r))?);
    written.push(text_file("study.toml", &study.text)?);
    Ok(written)
}
