//! What a design review reads first: the recommendation and the front in mission distances.

use std::fmt::Write;

use serde::Serialize;

use super::search_result::FrontDesign;
use super::spec::MassModel;
use crate::estimate::{Estimate, Hazard};
use crate::optimize::Reliability;
use crate::rover::{MassBreakdown, MassLaw, mass_defaults};

/// The review's pick among the front designs (indices into the front, by mass ascending).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recommendation {
    /// The lightest design whose one-sided lower bound on fresh terrains meets the required
    /// rate.
    pub chosen: Option<usize>,
    /// The next lightest that meets it.
    pub runner_up: Option<usize>,
}

/// The rule: of the front designs, lightest first, the first two whose fresh one-sided
/// lower bound on `rel` (the success rate, or the mean free path in metres) is at least
/// `required`. Fresh terrains, so the pick carries no winner's curse;
/// the lower bound, so a design is not picked on a lucky estimate.
pub fn recommend(front: &[FrontDesign], rel: Reliability, required: f64) -> Recommendation {
    // The front is by mass ascending (`SearchResult::front`).
    let mut meeting = (0..front.len()).filter(|&i| rel.bound(&front[i].fresh) >= required);
    Recommendation {
        chosen: meeting.next(),
        runner_up: meeting.next(),
    }
}

/// A front design's fresh trials in mission distances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MissionJson {
    /// Immobilisations (stuck, tipped, timed out) over the fresh trials.
    pub immobilisations: u64,
    /// Metres travelled over them.
    pub exposure_m: f64,
    /// Immobilisations per metre, and its exact two-sided interval.
    pub rate_per_m: f64,
    /// See `rate_per_m`.
    pub rate_ci_per_m: [f64; 2],
    /// Mean distance between immobilisations, m (null: none seen, unbounded above).
    pub mean_free_path_m: Option<f64>,
    /// Its interval (null above when no immobilisation was seen).
    pub mean_free_path_ci_m: [Option<f64>; 2],
    /// The study's mission distance, m, and the chance of covering it, with its interval.
    pub mission_distance_m: Option<f64>,
    /// See `mission_distance_m`.
    pub p_traverse: Option<f64>,
    /// See `mission_distance_m`.
    pub p_traverse_ci: Option<[f64; 2]>,
}

impl MissionJson {
    /// From a hazard, with the chance of covering `mission` metres if given.
    pub fn new(h: &Hazard, mission: Option<f64>) -> Self {
        let finite = |x: f64| x.is_finite().then_some(x);
        let (mfp, [lo, hi]) = h.mean_free_path_m();
        let traverse = mission.map(|l| h.p_traverse(l));
        Self {
            immobilisations: h.events,
            exposure_m: h.exposure_m,
            rate_per_m: h.rate_per_m,
            rate_ci_per_m: h.rate_ci_per_m,
            mean_free_path_m: finite(mfp),
            mean_free_path_ci_m: [finite(lo), finite(hi)],
            mission_distance_m: mission,
            p_traverse: traverse.map(|t| t.0),
            p_traverse_ci: traverse.map(|t| t.1),
        }
    }
}

/// Metres as text, "∞" for an unbounded figure.
fn metres(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.1}")
    } else {
        "∞".to_owned()
    }
}

/// The report's opening: the recommendation and the runner-up, with their evidence.
pub fn recommendation_md(
    labelled: &[(String, &FrontDesign)],
    pick: Recommendation,
    (rel, required): (Reliability, f64),
    level: f64,
    mission: Option<f64>,
) -> String {
    let mut s = String::from("## Recommendation\n\n");
    let pct = 100.0 * level;
    let (what, less) = match rel {
        Reliability::Success => (format!("success rate {required}"), "a lower rate"),
        Reliability::MeanFreePath => (format!("mean free path {required} m"), "a shorter one"),
    };
    let Some(i) = pick.chosen else {
        let _ = writeln!(
            s,
            "**No front design meets the required {what}** with its one-sided \
             {pct:.0}% lower bound on fresh terrains. Relax the constraints, widen the design \
             space, or accept {less}; the front below shows how close each design comes.\n"
        );
        return s;
    };
    let line = |tag: &str, (label, f): &(String, &FrontDesign)| -> String {
        let d = &f.evaluated.design;
        let x = &f.fresh;
        let [dm, wm, cm, k] = d.in_report_units();
        let mut t = format!(
            "{tag} **{label}**: {} joint, D {dm:.1} mm, w {wm:.1} mm, clearance {cm:.1} mm, \
             K_v {k:.0} N/m, {:.3} kg. On fresh terrains {}/{} crossed ",
            d.joint.name(),
            f.evaluated.derived.mass,
            x.successes,
            x.trials,
        );
        let _ = match (rel, &x.hazard) {
            (Reliability::MeanFreePath, Some(h)) => write!(
                t,
                "with {} immobilisation{} in {:.1} m (mean free path: one-sided {pct:.0}% lower \
                 bound {:.1} m ≥ {required} m)",
                h.events,
                if h.events == 1 { "" } else { "s" },
                h.exposure_m,
                h.mean_free_path_lower_bound_m()
            ),
            _ => write!(
                t,
                "(p̂ {:.2}, one-sided {pct:.0}% lower bound {:.3} ≥ {required})",
                x.p_hat, x.lower_bound
            ),
        };
        let b = &f.evaluated.derived.breakdown;
        let _ = write!(
            t,
            "; mass {} (drives sized for {:.2} N·m)",
            breakdown_text(b),
            b.stall_torque_nm
        );
        if let Some(m) = f.margin {
            let _ = write!(t, "; σ margin × {m}");
        }
        if let Some(h) = &x.hazard {
            let (mfp, [lo, hi]) = h.mean_free_path_m();
            let _ = write!(
                t,
                "; mean distance between immobilisations {} m [{}, {}]",
                metres(mfp),
                metres(lo),
                metres(hi)
            );
            if let Some(l) = mission {
                let (p, [a, b]) = h.p_traverse(l);
                let _ = write!(t, "; P(traverse {l} m) {p:.2} [{a:.2}, {b:.2}]");
            }
        }
        t + ".\n"
    };
    s.push_str(&line("Build", &labelled[i]));
    s.push_str(&format!(
        "\nIt is the lightest front design whose one-sided lower bound on fresh terrains \
             meets the required {}: the estimate it rests on was not used to find it.\n",
        match rel {
            Reliability::Success => "rate",
            Reliability::MeanFreePath => "mean free path",
        }
    ));
    if let Some(j) = pick.runner_up {
        s.push('\n');
        s.push_str(&line("Runner-up", &labelled[j]));
    }
    s.push('\n');
    s
}

/// Rows in mission distances: immobilisation rate, mean free path and P(traverse L), one per
/// labelled estimate (`trials` says which trials were read: "fresh trial", "trial").
pub fn mission_md(
    labelled: &[(String, &Estimate)],
    level: f64,
    mission: Option<f64>,
    trials: &str,
) -> String {
    let pct = 100.0 * level;
    let mut s = format!(
        "## Mission-scale reliability\n\nEach {trials} is a traverse: immobilised where it \
         stuck, tipped or timed out, still mobile where it crossed or left the patch's side. \
         With a constant immobilisation rate λ per metre (exponential distances), λ̂ = \
         immobilisations / metres travelled, with the exact (Garwood, χ²) {pct:.0}% interval; \
         the mean distance between immobilisations is 1/λ{}.\n\n",
        match mission {
            Some(l) => format!(" and the chance of covering the mission's {l} m is e^(−λ·{l})"),
            None => String::new(),
        }
    );
    s.push_str("| design | immobilisations | metres | λ [1/m] | mean free path [m] |");
    if let Some(l) = mission {
        let _ = write!(s, " P(traverse {l} m) |");
    }
    s.push_str("\n| --- | --- | --- | --- | --- |");
    if mission.is_some() {
        s.push_str(" --- |");
    }
    s.push('\n');
    for (label, e) in labelled {
        let Some(h) = &e.hazard else { continue };
        let (mfp, [lo, hi]) = h.mean_free_path_m();
        let _ = write!(
            s,
            "| {label} | {} | {:.1} | {:.3} [{:.3}, {:.3}] | {} [{}, {}] |",
            h.events,
            h.exposure_m,
            h.rate_per_m,
            h.rate_ci_per_m[0],
            h.rate_ci_per_m[1],
            metres(mfp),
            metres(lo),
            metres(hi)
        );
        if let Some(l) = mission {
            let (p, [a, b]) = h.p_traverse(l);
            let _ = write!(s, " {p:.3} [{a:.3}, {b:.3}] |");
        }
        s.push('\n');
    }
    s
}

/// "body 3.312 + link 0.230 + drives 0.283 + struts 0.006 + wheels 0.400 kg".
fn breakdown_text(b: &MassBreakdown) -> String {
    format!(
        "body {:.3} + link {:.3} + drives {:.3} + struts {:.3} + wheels {:.3} kg",
        b.body_kg, b.link_kg, b.drives_kg, b.struts_kg, b.wheels_kg
    )
}

/// The mass model in one paragraph, for the report's header.
pub fn mass_model_text(m: &MassModel) -> String {
    let s = &m.sizing;
    let wheel = match m.wheel {
        MassLaw::Tread { kg_per_m2, hub_kg } => format!(
            "four wheels of {kg_per_m2:.2} kg/m² of tread area π·D·w plus a {:.1} g hub",
            1000.0 * hub_kg
        ),
        MassLaw::Fixed { kg } => format!("four wheels of {kg} kg"),
    };
    // The source is named only for the default figure (to the 5 digits a study file writes
    // it with): a study's own is its own.
    let source = if (s.torque_density / mass_defaults::TORQUE_DENSITY_N_M_PER_KG - 1.0).abs() < 1e-4
    {
        " (Pololu 25D gearmotors' permissible torque per kg)"
    } else {
        " (the study's)"
    };
    format!(
        "Mass model (docs/design.md): a fixed body of {:.3} kg (the baseline's halves less its \
         drives and struts) and the centre link; four drive units sized for a torque limit of \
         {}·μ_x·r·m g/4 (the wheel spun at the tyre's friction limit, with margin) at {:.2} \
         N·m/kg{source}; four struts of {:.4} kg/m times the gear offset; {wheel}. Tyre \
         parameters are interpolated in D between Table 2's two wheels.",
        s.body_kg, s.traction_margin, s.torque_density, s.strut_kg_per_m
    )
}

/// The mass breakdown of every labelled design.
pub fn mass_md(labelled: &[(String, &FrontDesign)]) -> String {
    let mut s = String::from(
        "## Mass breakdown\n\n| design | body [kg] | link [kg] | drives [kg] | struts [kg] | \
         wheels [kg] | total [kg] | torque limit [N·m] |\n| --- | --- | --- | --- | --- | --- | \
         --- | --- |\n",
    );
    for (label, f) in labelled {
        let b = &f.evaluated.derived.breakdown;
        let _ = writeln!(
            s,
            "| {label} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            b.body_kg,
            b.link_kg,
            b.drives_kg,
            b.struts_kg,
            b.wheels_kg,
            b.total_kg,
            b.stall_torque_nm
        );
    }
    s
}
