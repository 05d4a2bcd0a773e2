//! Result files of a design search.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::output::write_text;
use super::review::{
    MissionJson, mass_md, mass_model_text, mission_md, recommend, recommendation_md,
};
use super::robustness::margin_text;
use super::search_result::{Evaluated, FrontDesign, SearchResult};
use super::{Study, StudyError};
use crate::estimate::Estimate;
use crate::optimize::{Limit, Reliability, Status, Stop, limits};
use crate::plot::{
    Band, ObjectiveDot, ParetoDot, ReliabilityAxis, SensitivityDot, convergence_svg, pareto_svg,
    projections_svg, robustness_svg, sensitivity_svg,
};
use crate::rover::Joint;

pub(super) fn design_columns(e: &Evaluated) -> String {
    let d = &e.design;
    let x = &e.derived;
    format!(
        "{},{:.6},{:.6},{:.6},{:.6},{:.1},{:.4},{:.4},{:.4},{:.4},{:.3},{:.5}",
        d.joint.name(),
        d.wheel_diameter,
        d.wheel_width,
        d.clearance(),
        d.gear_offset,
        d.radial_stiffness,
        x.mass,
        x.size[0],
        x.size[1],
        x.size[2],
        e.climb.slope.to_degrees(),
        e.climb.step
    )
}

pub(super) const DESIGN_HEADER: &str = "joint,wheel_diameter_m,wheel_width_m,clearance_m,gear_offset_m,radial_stiffness_n_per_m,mass_kg,length_m,width_m,height_m,slope_limit_deg,step_limit_m";

/// `designs.csv`: every evaluated design.
pub fn designs_csv(r: &SearchResult) -> String {
    let mut s = format!(
        "id,{DESIGN_HEADER},status,budget_kg,successes,trials,p_hat,ci_lo,ci_hi,lower_bound,mean_progress_m,energy_per_m_j{}\n",
        mfp_header(r, "")
    );
    for e in &r.designs {
        let stats = match &e.estimate {
            Some(x) => format!(
                "{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
                x.successes,
                x.trials,
                x.p_hat,
                x.ci[0],
                x.ci[1],
                x.lower_bound,
                x.mean_progress,
                x.energy_per_metre
            ),
            None => ",,,,,,,".to_owned(),
        };
        let _ = writeln!(
            s,
            "{},{},{},{:.4},{}{}",
            e.id,
            design_columns(e),
            Status::name(e.status),
            e.budget,
            stats,
            mfp_columns(r, e.estimate.as_ref())
        );
    }
    s
}

/// The mean-free-path columns a search on that objective adds (immobilisations, metres, the
/// one-sided lower bound), headed with `prefix`; none for a search on success, whose files
/// stay as they were.
fn mfp_header(r: &SearchResult, prefix: &str) -> String {
    match r.reliability.0 {
        Reliability::Success => String::new(),
        Reliability::MeanFreePath => format!(
            ",{prefix}immobilisations,{prefix}exposure_m,{prefix}mean_free_path_lower_bound_m"
        ),
    }
}

/// The row's values for [`mfp_header`].
fn mfp_columns(r: &SearchResult, e: Option<&Estimate>) -> String {
    match (r.reliability.0, e.and_then(|e| e.hazard)) {
        (Reliability::Success, _) => String::new(),
        (Reliability::MeanFreePath, Some(h)) => format!(
            ",{},{:.4},{:.4}",
            h.events,
            h.exposure_m,
            h.mean_free_path_lower_bound_m()
        ),
        (Reliability::MeanFreePath, None) => ",,,".to_owned(),
    }
}

/// `pareto.csv`: the front with search and fresh estimates and the σ margin.
pub fn pareto_csv(r: &SearchResult, factors: &[f64]) -> String {
    let mut s = format!(
        "label,id,{DESIGN_HEADER},search_successes,search_trials,search_lower_bound,fresh_successes,fresh_trials,fresh_p_hat,fresh_ci_lo,fresh_ci_hi,fresh_lower_bound,energy_per_m_j,sigma_margin{}{}\n",
        mfp_header(r, "search_"),
        mfp_header(r, "fresh_")
    );
    for (label, f) in labelled(r) {
        let e = &f.evaluated;
        let se = e.estimate.expect("front designs were simulated");
        let x = &f.fresh;
        let _ = writeln!(
            s,
            "{label},{},{},{},{},{:.4},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{}{}{}",
            if e.id == usize::MAX {
                "baseline".to_owned()
            } else {
                e.id.to_string()
            },
            design_columns(e),
            se.successes,
            se.trials,
            se.lower_bound,
            x.successes,
            x.trials,
            x.p_hat,
            x.ci[0],
            x.ci[1],
            x.lower_bound,
            x.energy_per_metre,
            margin_text(f.margin, factors),
            mfp_columns(r, Some(&se)),
            mfp_columns(r, Some(x))
        );
    }
    s
}

/// The limits design `e` sits at ([`limits`]), named.
fn limit_names(spec: &super::SearchSpec, r: &SearchResult, e: &Evaluated) -> Vec<String> {
    (limits(
        &e.design,
        &e.derived,
        &spec.space,
        &spec.constraints,
        &r.budgets,
    )
    .iter())
    .map(Limit::name)
    .collect()
}

/// The same as the report's column ("—": none).
fn limits_text(spec: &super::SearchSpec, r: &SearchResult, e: &Evaluated) -> String {
    let names = limit_names(spec, r, e);
    if names.is_empty() {
        "—".to_owned()
    } else {
        names.join(", ")
    }
}

/// Front designs labelled F1… by mass, then the baseline.
fn labelled(r: &SearchResult) -> Vec<(String, &FrontDesign)> {
    r.front
        .iter()
        .enumerate()
        .map(|(i, f)| (format!("F{}", i + 1), f))
        .chain(r.baseline.iter().map(|b| ("baseline".to_owned(), b)))
        .collect()
}

#[derive(Serialize)]
struct DesignJson {
    label: String,
    joint: &'static str,
    wheel_diameter_m: f64,
    wheel_width_m: f64,
    clearance_m: f64,
    radial_stiffness_n_per_m: f64,
    mass_kg: f64,
    mass_breakdown_kg: crate::rover::MassBreakdown,
    size_m: [f64; 3],
    slope_limit_deg: f64,
    step_limit_m: f64,
    search: EstimateJson,
    fresh: EstimateJson,
    sigma_margin: Option<f64>,
    robustness: Vec<(f64, EstimateJson)>,
    /// The fresh trials in mission distances.
    mission: Option<MissionJson>,
    /// The constraints and bounds it sits at, as the report names them.
    limited_by: Vec<String>,
}

#[derive(Serialize)]
struct EstimateJson {
    successes: u64,
    trials: u64,
    p_hat: f64,
    ci: [f64; 2],
    lower_bound: f64,
    energy_per_m_j: f64,
    /// The one-sided lower bound on the mean free path, m, when that is the objective.
    #[serde(skip_serializing_if = "Option::is_none")]
    mean_free_path_lower_bound_m: Option<f64>,
}

impl EstimateJson {
    fn new(e: &Estimate, rel: Reliability) -> Self {
        Self {
            successes: e.successes,
            trials: e.trials,
            p_hat: e.p_hat,
            ci: e.ci,
            lower_bound: e.lower_bound,
            energy_per_m_j: e.energy_per_metre,
            mean_free_path_lower_bound_m: (rel == Reliability::MeanFreePath).then(|| rel.bound(e)),
        }
    }
}

#[derive(Serialize)]
struct SummaryJson {
    study: String,
    seed: u64,
    fresh_seed: u64,
    evaluated: usize,
    simulated: usize,
    budgets_kg: Vec<f64>,
    rms_height_m: f64,
    /// The front's objectives: "success" (lower bound ↑) or "mean_free_path" (lower bound,
    /// m ↑), "mass" (↓), and "energy" (J/m ↓) when the study asks for it.
    objectives: Vec<&'static str>,
    /// What the recommendation requires of the first objective's fresh lower bound (a rate,
    /// or metres).
    required: f64,
    /// The lightest front design whose fresh one-sided lower bound meets `required`, and the
    /// next lightest (null: none meets it).
    recommended: Option<DesignJson>,
    /// See `recommended`.
    runner_up: Option<DesignJson>,
    front: Vec<DesignJson>,
    baseline: Option<DesignJson>,
    hypervolume: Vec<f64>,
    /// Each round of Nelder–Mead: joint, round, designs evaluated by its end, hypervolume
    /// after it, its gain, and why the rounds stopped after it (if they did).
    rounds: Vec<RoundJson>,
}

#[derive(Serialize)]
struct RoundJson {
    joint: &'static str,
    round: u64,
    evaluated: usize,
    hypervolume: f64,
    gain: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    energy_saving: Option<f64>,
    stopped: Option<&'static str>,
}

fn design_json(
    label: String,
    f: &FrontDesign,
    mission: Option<f64>,
    (rel, limited_by): (Reliability, Vec<String>),
) -> DesignJson {
    let e = &f.evaluated;
    let d = &e.design;
    DesignJson {
        limited_by,
        label,
        joint: d.joint.name(),
        wheel_diameter_m: d.wheel_diameter,
        wheel_width_m: d.wheel_width,
        clearance_m: d.clearance(),
        radial_stiffness_n_per_m: d.radial_stiffness,
        mass_kg: e.derived.mass,
        mass_breakdown_kg: e.derived.breakdown,
        size_m: e.derived.size,
        slope_limit_deg: e.climb.slope.to_degrees(),
        step_limit_m: e.climb.step,
        search: EstimateJson::new(e.estimate.as_ref().expect("simulated"), rel),
        fresh: EstimateJson::new(&f.fresh, rel),
        sigma_margin: f.margin,
        robustness: (f.robustness.iter())
            .map(|(k, e)| (*k, EstimateJson::new(e, rel)))
            .collect(),
        mission: f
            .fresh
            .hazard
            .as_ref()
            .map(|h| MissionJson::new(h, mission)),
    }
}

/// The objectives' names in result files: the reliability's, then the rest.
fn objective_names(o: crate::optimize::Objectives, rel: Reliability) -> Vec<&'static str> {
    let mut names = o.names().to_vec();
    names[0] = rel.name();
    names
}

/// `summary.json`.
pub fn summary_json(study: &Study, r: &SearchResult) -> String {
    let spec = study.search.as_ref().expect("a search study");
    let mission = study.estimator.mission_distance;
    let mut front = labelled(r);
    let (rel, required) = r.reliability;
    let at = |f: &FrontDesign| limit_names(spec, r, &f.evaluated);
    let baseline = r.baseline.as_ref().map(|_| {
        let (bl, b) = front.pop().expect("baseline is last");
        design_json(bl, b, mission, (rel, at(b)))
    });
    let pick = recommend(&r.front, rel, required);
    let picked = |i: Option<usize>| {
        i.map(|i| {
            design_json(
                front[i].0.clone(),
                front[i].1,
                mission,
                (rel, at(front[i].1)),
            )
        })
    };
    let (recommended, runner_up) = (picked(pick.chosen), picked(pick.runner_up));
    let s = SummaryJson {
        study: study.name.clone(),
        seed: study.estimator.seed,
        fresh_seed: r.fresh_seed,
        evaluated: r.designs.len(),
        simulated: r.designs.iter().filter(|d| d.estimate.is_some()).count(),
        budgets_kg: r.budgets.clone(),
        rms_height_m: r.rms_height,
        objectives: objective_names(spec.objectives, rel),
        required,
        recommended,
        runner_up,
        front: front
            .into_iter()
            .map(|(l, f)| design_json(l, f, mission, (rel, at(f))))
            .collect(),
        baseline,
        hypervolume: r.hypervolume.clone(),
        rounds: (r.rounds.iter())
            .map(|(at, rd)| RoundJson {
                joint: rd.joint.name(),
                round: rd.round,
                evaluated: *at,
                hypervolume: rd.hypervolume,
                gain: rd.gain,
                energy_saving: rd.energy_saving,
                stopped: rd.stopped.map(|s| match s {
                    Stop::Plateau => "plateau",
                    Stop::MaxRounds => "max_rounds",
                }),
            })
            .collect(),
    };
    serde_json::to_string_pretty(&s).expect("plain data") + "\n"
}

/// How the rounds went, per joint: "FREE: 2 rounds, plateau (+0.4%); FIXED: …".
fn rounds_text(r: &SearchResult) -> String {
    let mut parts = Vec::new();
    for (_, rd) in &r.rounds {
        if let Some(stop) = rd.stopped {
            let saving = rd.energy_saving.map_or(String::new(), |e| {
                format!(
                    " and saving {:.1}% of the least energy per metre",
                    100.0 * e
                )
            });
            let why = match stop {
                Stop::Plateau => format!(
                    "stopped on the plateau, the last adding {:.1}%{saving}",
                    100.0 * rd.gain
                ),
                Stop::MaxRounds => format!(
                    "stopped at the round limit, the last adding {:.1}%{saving}",
                    100.0 * rd.gain
                ),
            };
            let n = rd.round;
            parts.push(format!(
                "{}: {n} round{}, {why}",
                rd.joint.name().to_uppercase(),
                if n == 1 { "" } else { "s" }
            ));
        }
    }
    parts.join("; ")
}

fn report(study: &Study, r: &SearchResult, quick: bool) -> String {
    let mut s = String::new();
    let spec = study.search.as_ref().expect("a search study");
    let e = &r.effort;
    let energy = spec.objectives.energy();
    let _ = writeln!(s, "# {}\n", study.name);
    if !study.description.is_empty() {
        let _ = writeln!(s, "{}\n", study.description.trim());
    }
    let t = &study.terrains[study.robustness.terrain];
    let _ = writeln!(
        s,
        "Generated by `rover-opt study {}{}`. Terrain **{}**: H = {}, σ = {:.5} (file σ × {}), \
         {} × {} samples over {} × {} m. {} Budget {} kg, envelope {:?} m (length, width, \
         height).\n",
        study.path.display(),
        if quick { " --quick" } else { "" },
        t.name,
        t.params.hurst,
        t.params.sigma * study.sigma_scale(),
        study.sigma_scale(),
        t.grid.nx,
        t.grid.ny,
        t.grid.lx,
        t.grid.ly,
        mass_model_text(&spec.mass),
        spec.constraints.mass,
        spec.constraints.envelope
    );
    let _ = writeln!(
        s,
        "Search: for each joint mode a seeded particle swarm ({} particles, {} iterations) at the \
         full budget, then rounds of Nelder–Mead ({} iterations) at each of {} mass budgets \
         (ε-constraint: best traversability under each budget), each round restarted from the \
         best design so far under its budget{}, until a round adds less than {:.0}% to the front's \
         hypervolume{} or after {} rounds ({}). Objective: {}. Racing: {} trials first, {} if the interval can reach the \
         budget's incumbent. Designs that cannot hold themselves, by the quasi-static SOCP, on a \
         step of the relief their wheels meet (the terrain's RMS height difference over one wheel \
         radius; the terrain's RMS height is {:.1} mm) are screened out unsimulated. {} designs evaluated, {} simulated. Front designs are re-estimated on {} \
         fresh terrains (seed {}, none used in the search) — the rates below carry no winner's \
         curse.\n",
        e.swarm_particles,
        e.swarm_iterations,
        e.nelder_mead_iterations,
        e.budgets,
        if energy {
            " and ended by an energy leg (Nelder–Mead minimising energy per metre under the full \
             budget among the designs as reliable as the best found)"
        } else {
            ""
        },
        100.0 * e.plateau,
        if energy {
            " and saves less than it of the least energy per metre"
        } else {
            ""
        },
        e.max_rounds,
        rounds_text(r),
        match r.reliability.0 {
            Reliability::Success => "−(k + t)/n with t the mean progress of failed trials",
            Reliability::MeanFreePath =>
                "minus the one-sided lower bound on the mean distance between immobilisations \
                 (exponential model: immobilisations over metres travelled, exact χ² bound)",
        },
        e.first_trials,
        e.full_trials,
        1000.0 * r.rms_height,
        r.designs.len(),
        r.designs.iter().filter(|d| d.estimate.is_some()).count(),
        e.final_trials,
        r.fresh_seed
    );
    // What racing saved: the search trials it ran against every simulated design at the full
    // count (the same designs; whether full counts would have made the same decisions is not
    // checked here).
    let raced: Vec<u64> = (r.designs.iter())
        .filter_map(|d| d.estimate.map(|x| x.trials))
        .collect();
    let (ran, full) = (
        raced.iter().sum::<u64>(),
        raced.len() as u64 * e.full_trials,
    );
    if ran > 0 {
        let _ = writeln!(
            s,
            "Racing ran {ran} search trials; the {} simulated designs at the full {} each would \
             have taken {full}, {:.2} times as many ({} of them were raced to the full count).\n",
            raced.len(),
            e.full_trials,
            full as f64 / ran as f64,
            raced.iter().filter(|&&t| t >= e.full_trials).count(),
        );
    }
    let front = labelled(r);
    let level = study.estimator.interval.level;
    let mission = study.estimator.mission_distance;
    let (rel, required) = r.reliability;
    s.push_str(&recommendation_md(
        &front[..r.front.len()],
        recommend(&r.front, rel, required),
        (rel, required),
        level,
        mission,
    ));
    let axis = match rel {
        Reliability::Success => "success lower bound",
        Reliability::MeanFreePath => "mean free path lower bound",
    };
    if spec.objectives.energy() {
        let _ = write!(
            s,
            "## Pareto front ({axis} ↑, mass ↓, energy per metre ↓)\n\n\
             Energy per metre on the search terrains is the third objective: the front holds \
             every simulated design that no other beats on all three (projections.svg shows it \
             two objectives at a time). The search steers on {} under each mass budget, and \
             each round's energy leg looks for the designs that spend least per metre among \
             those as reliable as the best found, under the full budget.\n\n",
            rel.name().replace('_', " ")
        );
    } else {
        let _ = write!(s, "## Pareto front ({axis} ↑, mass ↓)\n\n");
    }
    // On the mean free path the front's axis gets columns of its own: the one-sided bound on
    // the search terrains (what the front ranks by) and on the fresh ones.
    let mfp = rel == Reliability::MeanFreePath;
    let mfp_bound = |e: &Estimate| format!("{:.2}", rel.bound(e));
    s.push_str("| design | joint | D [mm] | w [mm] | clearance [mm] | K_v [N/m] | mass [kg] | size L×W×H [mm] | slope limit [°] | step limit [mm] | search k/n |");
    if mfp {
        s.push_str(" search MFP ≥ [m] | fresh MFP ≥ [m] |");
    }
    s.push_str(" fresh k/n | fresh p̂ [95%] | σ margin | energy [J/m] | limited by |\n");
    s.push_str(&"| --- ".repeat(if mfp { 18 } else { 16 }));
    s.push_str("|\n");
    for (label, f) in labelled(r) {
        let ev = &f.evaluated;
        let d = &ev.design;
        let se = ev.estimate.expect("simulated");
        let x = &f.fresh;
        let [dm, wm, cm, k] = d.in_report_units();
        let _ = writeln!(
            s,
            "| {label} | {} | {dm:.1} | {wm:.1} | {cm:.1} | {k:.0} | {:.3} | {:.0}×{:.0}×{:.0} | {:.1} | {:.1} | {}/{} |{} {}/{} | {:.2} [{:.2}, {:.2}] | {} | {:.2} | {} |",
            d.joint.name(),
            ev.derived.mass,
            1000.0 * ev.derived.size[0],
            1000.0 * ev.derived.size[1],
            1000.0 * ev.derived.size[2],
            ev.climb.slope.to_degrees(),
            1000.0 * ev.climb.step,
            se.successes,
            se.trials,
            if mfp {
                format!(" {} | {} |", mfp_bound(&se), mfp_bound(x))
            } else {
                String::new()
            },
            x.successes,
            x.trials,
            x.p_hat,
            x.ci[0],
            x.ci[1],
            margin_text(f.margin, &study.robustness.factors),
            x.energy_per_metre,
            limits_text(spec, r, ev)
        );
    }
    s.push_str(
        "\n*Limited by*: the constraints and bounds a design sits at (mass within 0.5% below a \
         budget, the study's or an ε budget of the search; size within 1 mm of the envelope; a \
         variable within 0.5% of its range from a bound of the design space; the body as low as \
         the hubs allow), the directions the search could not go further in.\n",
    );
    s.push('\n');
    s.push_str(&mass_md(&front));
    s.push('\n');
    let fresh: Vec<(String, &Estimate)> = (front.iter())
        .map(|(label, f)| (label.clone(), &f.fresh))
        .collect();
    s.push_str(&mission_md(&fresh, level, mission, "fresh trial"));
    let (needed, on, unit) = match rel {
        Reliability::Success => ("success rate", "", ""),
        Reliability::MeanFreePath => ("mean free path", " on the mean free path", " m"),
    };
    let _ = writeln!(
        s,
        "\nRequired {needed} {required}{unit}. **σ margin**: the largest factor on σ at which the \
         one-sided {pct}% lower bound{on} still meets {required}{unit}, every smaller factor \
         meeting it too (\"< {lo}\": not even at {lo}). Factor 1 is the fresh estimate of the \
         table ({} trials); each rougher factor is {} fresh trials of its own.\n",
        e.final_trials,
        e.robustness_trials,
        pct = 100.0 * study.estimator.interval.level,
        lo = study.robustness.factors.first().copied().unwrap_or(1.0),
    );
    if let Some(u) = study.robustness.fit_upper {
        let _ = writeln!(
            s,
            "The terrain was fitted to a scan, so the sweep is anchored on the fit: × {u:.3} is \
             the fit's 95% upper bound on σ, and a margin m over the estimate is m/{u:.3} over \
             that bound (a margin below × {u:.3} lies inside the fit's own uncertainty).{}\n",
            match &study.terrains[study.robustness.terrain].source {
                super::TerrainSource::Fitted { hurst_ci, .. }
                    if study.robustness.hurst_delta > 0.0
                        && (study.terrains[study.robustness.terrain].params.hurst
                            - hurst_ci[0]
                            - study.robustness.hurst_delta)
                            .abs()
                            < 1e-12 =>
                {
                    format!(
                        " The rougher-H series is at H = {:.3}, the fit's lower bound on H.",
                        hurst_ci[0]
                    )
                }
                _ => String::new(),
            }
        );
    }
    s.push_str(
        "## Robustness: successes on rougher ground (σ × factor, fresh terrains)\n\nEach design is run on rougher ground factor by factor, ascending, until it fails the requirement: its σ margin (the largest factor with every smaller one meeting it) is then known, and the factors after it are not run (—).\n\n| design |",
    );
    for f in &study.robustness.factors {
        let _ = write!(s, " × {f} |");
    }
    s.push_str(" σ margin |\n| --- |");
    s.push_str(&" --- |".repeat(study.robustness.factors.len() + 1));
    s.push('\n');
    for (label, f) in labelled(r) {
        let _ = write!(s, "| {label} |");
        for factor in &study.robustness.factors {
            let Some((_, e)) = (f.robustness.iter()).find(|(k, _)| k.to_bits() == factor.to_bits())
            else {
                // Failed at × 1: not run rougher.
                s.push_str(" — |");
                continue;
            };
            let _ = match rel {
                Reliability::Success => write!(
                    s,
                    " {}/{} (≥ {:.2}) |",
                    e.successes, e.trials, e.lower_bound
                ),
                Reliability::MeanFreePath => {
                    write!(
                        s,
                        " {}/{} (MFP ≥ {} m) |",
                        e.successes,
                        e.trials,
                        mfp_bound(e)
                    )
                }
            };
        }
        let _ = writeln!(s, " {} |", margin_text(f.margin, &study.robustness.factors));
    }
    s.push_str(
        "\n## How the fresh trials failed\n\n| design | failed | out | stuck | timeout | tipped | high-centred | wheel lift | traction loss | blocked |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (label, f) in labelled(r) {
        let x = &f.fresh;
        let k = &x.failures;
        let [hc, wl, tl, bl] = k.causes.counts();
        let _ = writeln!(
            s,
            "| {label} | {}/{} | {} | {} | {} | {} | {hc} | {wl} | {tl} | {bl} |",
            x.trials - x.successes,
            x.trials,
            k.out,
            k.stuck,
            k.timeout,
            k.tipped
        );
    }
    // A check of the search, after what the review acts on.
    if let Some(check) = &r.lattice {
        s.push('\n');
        s.push_str(&super::lattice::lattice_md(check, r));
    }
    s.push_str("\n![Pareto front](pareto.svg)\n\n");
    if spec.objectives.energy() {
        s.push_str("![the front two objectives at a time](projections.svg)\n\n");
    }
    s.push_str(
        "![success against each design variable](sensitivity.svg)\n\n![robustness](robustness.svg)\n\n![convergence](convergence.svg)\n",
    );
    s
}

/// Writes every result file of a search into `dir`. Returns the paths.
pub fn write_search(
    study: &Study,
    r: &SearchResult,
    dir: &Path,
    quick: bool,
) -> Result<Vec<PathBuf>, StudyError> {
    let factors = &study.robustness.factors;
    let mut written = Vec::new();
    let text = |name: &str, body: String, written: &mut Vec<PathBuf>| -> Result<(), StudyError> {
        written.push(write_text(dir, name, &body)?);
        Ok(())
    };
    text("designs.csv", designs_csv(r), &mut written)?;
    text("pareto.csv", pareto_csv(r, factors), &mut written)?;
    text("summary.json", summary_json(study, r), &mut written)?;
    if let Some(check) = &r.lattice {
        text("lattice.csv", super::lattice_csv(check), &mut written)?;
    }
    let front_ids: Vec<usize> = r.front.iter().map(|f| f.evaluated.id).collect();
    let label_of = |id: usize| {
        front_ids
            .iter()
            .position(|&f| f == id)
            .map(|i| format!("F{}", i + 1))
    };
    let rel = r.reliability.0;
    // The estimate, its interval and its one-sided bound on the front's axis (a mean free
    // path with no immobilisation is unbounded: drawn at the axis's top).
    let on_axis = |x: &Estimate| -> (f64, [f64; 2], f64) {
        match (rel, &x.hazard) {
            (Reliability::MeanFreePath, Some(h)) => {
                let (m, ci) = h.mean_free_path_m();
                (m, ci, h.mean_free_path_lower_bound_m())
            }
            (Reliability::MeanFreePath, None) => (0.0, [0.0, f64::INFINITY], 0.0),
            (Reliability::Success, _) => (x.p_hat, x.ci, x.lower_bound),
        }
    };
    let estimates = (r.designs.iter().filter_map(|e| e.estimate.as_ref()))
        .chain(labelled(r).into_iter().map(|(_, f)| &f.fresh));
    // The success rate on its own [0, 1.05]; the mean free path on a log axis from below the
    // shortest figure to above the longest finite one (unbounded ones are drawn at the top,
    // bounds of 0 at the foot), so bounds of centimetres and tens of metres both read.
    let range = match rel {
        Reliability::Success => ReliabilityAxis::SUCCESS.range,
        Reliability::MeanFreePath => {
            let finite: Vec<f64> = estimates
                .map(&on_axis)
                .flat_map(|(m, ci, b)| [m, ci[0], ci[1], b])
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            let lo = finite.iter().copied().fold(1.0_f64, f64::min);
            let hi = finite.iter().copied().fold(1.0_f64, f64::max);
            ((0.7 * lo).log10(), (2.0 * hi).log10())
        }
    };
    let place = |v: f64| match rel {
        Reliability::Success => v,
        Reliability::MeanFreePath if v > 0.0 => v.log10().clamp(range.0, range.1),
        Reliability::MeanFreePath => range.0,
    };
    let pareto_dot = |x: &Estimate, mass: f64, free: bool, label: Option<String>| {
        let (p, ci, lower) = on_axis(x);
        ParetoDot {
            mass,
            p: place(p),
            ci: [place(ci[0]), place(ci[1])],
            lower: place(lower),
            free,
            label,
        }
    };
    let all: Vec<ParetoDot> = r
        .designs
        .iter()
        .filter_map(|e| {
            let x = e.estimate?;
            Some(pareto_dot(
                &x,
                e.derived.mass,
                e.design.joint == Joint::Free,
                label_of(e.id),
            ))
        })
        .collect();
    let dot = |label: String, f: &FrontDesign| {
        pareto_dot(
            &f.fresh,
            f.evaluated.derived.mass,
            f.evaluated.design.joint == Joint::Free,
            Some(label),
        )
    };
    let axis = match rel {
        Reliability::Success => ReliabilityAxis::SUCCESS,
        Reliability::MeanFreePath => ReliabilityAxis {
            desc: "mean distance between immobilisations [m, log scale] (95% interval)",
            bound_desc: "mean free path lower bound [m] (one-sided 95%)",
            range,
            log: true,
            estimate: "MFP",
            area: "m × kg",
        },
    };
    let fresh: Vec<ParetoDot> = r
        .front
        .iter()
        .enumerate()
        .map(|(i, f)| dot(format!("F{}", i + 1), f))
        .collect();
    let base = r.baseline.as_ref().map(|b| dot("baseline".into(), b));
    let svg = dir.join("pareto.svg");
    pareto_svg(
        &svg,
        &all,
        &fresh,
        base.as_ref(),
        &axis,
        &format!("{}: traversability against mass", study.name),
    )?;
    written.push(svg);
    let spec = study.search.as_ref().expect("a search study");
    if spec.objectives.energy() {
        let dots: Vec<ObjectiveDot> = (r.designs.iter())
            .filter_map(|e| {
                let x = e.estimate?;
                Some(ObjectiveDot {
                    mass: e.derived.mass,
                    lower: place(rel.bound(&x)),
                    energy: x.energy_per_metre,
                    free: e.design.joint == Joint::Free,
                    label: label_of(e.id),
                })
            })
            .collect();
        let svg = dir.join("projections.svg");
        projections_svg(
            &svg,
            &dots,
            &axis,
            &format!(
                "{}: the front on {}, mass and energy, two at a time (search terrains)",
                study.name,
                rel.name().replace('_', " ")
            ),
        )?;
        written.push(svg);
    }
    // The designs run on rougher ground: those that meet the requirement at × 1, each up to
    // the first factor it fails.
    let bands: Vec<Band> = labelled(r)
        .into_iter()
        .filter(|(_, f)| f.robustness.len() > 1)
        .map(|(label, f)| Band {
            label: format!(
                "{label} ({}margin {})",
                if rel == Reliability::MeanFreePath {
                    "mean-free-path "
                } else {
                    ""
                },
                margin_text(f.margin, factors)
            ),
            points: f
                .robustness
                .iter()
                .map(|(k, e)| (*k, e.p_hat, e.ci))
                .collect(),
            dashed: label == "baseline",
        })
        .collect();
    let svg = dir.join("robustness.svg");
    robustness_svg(
        &svg,
        &bands,
        study.estimator.required,
        &format!(
            "{}: the front designs that meet the requirement, on rougher ground up to their first failing factor (fresh terrains)",
            study.name
        ),
        &format!(
            "roughness: σ × factor (× 1: RMS height {:.1} mm); {} trials at × 1 (the table's), {} at each rougher factor",
            1000.0 * r.rms_height,
            r.effort.final_trials,
            r.effort.robustness_trials
        ),
    )?;
    written.push(svg);
    let svg = dir.join("convergence.svg");
    let marks: Vec<(usize, String)> = (r.rounds.iter())
        .map(|(at, rd)| {
            let end = match rd.stopped {
                Some(Stop::Plateau) => ", plateau",
                Some(Stop::MaxRounds) => ", last",
                None => "",
            };
            (
                *at,
                format!(
                    "{} round {} +{:.1}%{}{end}",
                    rd.joint.name(),
                    rd.round,
                    100.0 * rd.gain,
                    rd.energy_saving
                        .map_or(String::new(), |e| format!(", −{:.1}% J/m", 100.0 * e))
                ),
            )
        })
        .collect();
    convergence_svg(
        &svg,
        &r.hypervolume,
        &marks,
        axis.area,
        &format!(
            "{}: hypervolume of the front (rounds end below +{:.0}%)",
            study.name,
            100.0 * r.effort.plateau
        ),
    )?;
    written.push(svg);
    let front_set: std::collections::BTreeSet<usize> = front_ids.iter().copied().collect();
    let sensitivity: Vec<SensitivityDot> = (r.designs.iter())
        .filter_map(|e| {
            let x = e.estimate?;
            let d = &e.design;
            Some(SensitivityDot {
                x: d.in_report_units(),
                p: x.p_hat,
                ci: x.ci,
                free: d.joint == Joint::Free,
                front: front_set.contains(&e.id),
            })
        })
        .collect();
    let svg = dir.join("sensitivity.svg");
    sensitivity_svg(
        &svg,
        &sensitivity,
        study.estimator.required,
        &format!(
            "{}: success against each design variable (search terrains)",
            study.name
        ),
    )?;
    written.push(svg);
    let markdown = report(study, r, quick);
    text("report.md", markdown.clone(), &mut written)?;
    let figures: &[&str] = if spec.objectives.energy() {
        &[
            "pareto.svg",
            "projections.svg",
            "sensitivity.svg",
            "robustness.svg",
            "convergence.svg",
        ]
    } else {
        &[
            "pareto.svg",
            "sensitivity.svg",
            "robustness.svg",
            "convergence.svg",
        ]
    };
    written.push(super::html::write_report_html(
        dir,
        &study.name,
        &markdown,
        figures,
    )?);
    text("study.toml", study.text.clone(), &mut written)?;
    Ok(written)
}
