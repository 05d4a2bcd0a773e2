//! The robustness sweep of a study: chosen designs against σ × factor (and optionally H − δ),
//! with the σ margin of each.

use serde::Serialize;

use super::output::write_text;
use super::{Study, StudyError};
use crate::cluster::{Backend, Local, Request};
use crate::estimate::{Estimate, Progress, RobustnessPoint, sigma_margin};
use crate::plot::{Band as PlotBand, robustness_svg};
use crate::rover::{Design, RoverParams};

/// One design's sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessRow {
    /// The design's label.
    pub label: String,
    /// The design.
    pub design: Design,
    /// Points at H, by factor.
    pub points: Vec<RobustnessPoint>,
    /// Points at H − δ, if asked for.
    pub rougher_h: Vec<RobustnessPoint>,
    /// The σ margin at H (see [`sigma_margin`]).
    pub margin: Option<f64>,
}

/// A study's robustness result.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessResult {
    /// The terrain swept.
    pub terrain: String,
    /// Its σ at factor 1 (the file's σ × the argued reading's scale).
    pub sigma: f64,
    /// The required success rate the margin is judged against.
    pub required: f64,
    /// One row per design.
    pub rows: Vec<RobustnessRow>,
}

/// Sweeps each `(label, design, params)` over the study's robustness factors on this machine.
pub fn run_robustness(
    study: &Study,
    designs: &[(String, Design, RoverParams)],
    progress: &dyn Progress,
) -> Result<RobustnessResult, StudyError> {
    run_robustness_on(study, designs, &Local, progress)
}

/// Sweeps each `(label, design, params)` over the study's robustness factors on `backend`,
/// the whole sweep in one wave.
pub fn run_robustness_on(
    study: &Study,
    designs: &[(String, Design, RoverParams)],
    backend: &dyn Backend,
    progress: &dyn Progress,
) -> Result<RobustnessResult, StudyError> {
    let spec = &study.robustness;
    // Factor 1 is the ground of the reading the study argues for. The bank stays at the file's
    // σ and the reading's scale multiplies the factor, exactly as the case table scales it:
    // heights scaled after synthesis, not synthesised at another σ, so factor 1 repeats the
    // case table's trials bit for bit (a chaotic run would otherwise diverge on rounding).
    let scale = study.sigma_scale();
    let mut banks = vec![study.bank(spec.terrain, 1.0, 0.0)];
    if spec.hurst_delta > 0.0 {
        banks.push(study.bank(spec.terrain, 1.0, spec.hurst_delta));
    }
    // Design-major, then bank (H, then H − δ), then factor.
    let mut wave = Vec::new();
    for (_, design, params) in designs {
        for bank in &banks {
            for f in &spec.factors {
                wave.push(Request {
                    design: *design,
                    params: params.clone(),
                    bank: bank.clone(),
                    scale: f * scale,
                    protocol: study.protocol,
                    ks: 0..spec.trials,
                });
            }
        }
    }
    let mut ran = backend.run(&wave, progress)?.into_iter();
    let mut rows = Vec::new();
    for (label, design, _) in designs {
        let mut series = banks.iter().map(|bank| -> Vec<RobustnessPoint> {
            (spec.factors.iter())
                .map(|&factor| RobustnessPoint {
                    factor,
                    hurst: bank.params().hurst,
                    estimate: Estimate::from_outcomes(
                        &ran.next().expect("one per request"),
                        study.estimator.interval,
                    ),
                })
                .collect()
        });
        let points = series.next().expect("the bank at H");
        let rougher_h = series.next().unwrap_or_default();
        rows.push(RobustnessRow {
            label: label.clone(),
            design: *design,
            margin: sigma_margin(&points, study.estimator.required),
            points,
            rougher_h,
        });
    }
    Ok(RobustnessResult {
        terrain: study.terrains[spec.terrain].name.clone(),
        sigma: study.terrains[spec.terrain].params.sigma * scale,
        required: study.estimator.required,
        rows,
    })
}

#[derive(Serialize)]
struct PointJson {
    factor: f64,
    hurst: f64,
    sigma: f64,
    successes: u64,
    trials: u64,
    p_hat: f64,
    ci: [f64; 2],
    lower_bound: f64,
}

#[derive(Serialize)]
struct RowJson<'a> {
    design: &'a str,
    wheel_diameter_m: f64,
    wheel_width_m: f64,
    clearance_m: f64,
    radial_stiffness_n_per_m: f64,
    joint: &'static str,
    sigma_margin: Option<f64>,
    /// The margin over the fit's upper bound on σ (scan-fitted terrains only).
    #[serde(skip_serializing_if = "Option::is_none")]
    sigma_margin_over_fit_upper: Option<f64>,
    points: Vec<PointJson>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    rougher_h: Vec<PointJson>,
}

#[derive(Serialize)]
struct ResultJson<'a> {
    terrain: &'a str,
    required: f64,
    /// For a scan-fitted terrain: the factor at the fit's 95% upper bound on σ.
    #[serde(skip_serializing_if = "Option::is_none")]
    fit_upper_factor: Option<f64>,
    designs: Vec<RowJson<'a>>,
}

fn points_json(ps: &[RobustnessPoint], sigma: f64) -> Vec<PointJson> {
    ps.iter()
        .map(|p| PointJson {
            factor: p.factor,
            hurst: p.hurst,
            sigma: sigma * p.factor,
            successes: p.estimate.successes,
            trials: p.estimate.trials,
            p_hat: p.estimate.p_hat,
            ci: p.estimate.ci,
            lower_bound: p.estimate.lower_bound,
        })
        .collect()
}

/// The margin as text: "1.5", "< 1.0" when even factor 1 fails.
pub fn margin_text(m: Option<f64>, factors: &[f64]) -> String {
    match m {
        Some(f) if factors.last() == Some(&f) => format!("≥ {f}"),
        Some(f) => format!("{f}"),
        None => format!("< {}", factors.first().copied().unwrap_or(1.0)),
    }
}

/// Writes `robustness.json`, `robustness.csv` and `robustness.svg` into `dir`.
pub fn write_robustness(
    study: &Study,
    r: &RobustnessResult,
    dir: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>, StudyError> {
    let json = ResultJson {
        terrain: &r.terrain,
        required: r.required,
        fit_upper_factor: study.robustness.fit_upper,
        designs: r
            .rows
            .iter()
            .map(|row| RowJson {
                design: &row.label,
                wheel_diameter_m: row.design.wheel_diameter,
                wheel_width_m: row.design.wheel_width,
                clearance_m: row.design.clearance(),
                radial_stiffness_n_per_m: row.design.radial_stiffness,
                joint: row.design.joint.name(),
                sigma_margin: row.margin,
                sigma_margin_over_fit_upper: study
                    .robustness
                    .fit_upper
                    .and_then(|u| row.margin.map(|m| m / u)),
                points: points_json(&row.points, r.sigma),
                rougher_h: points_json(&row.rougher_h, r.sigma),
            })
            .collect(),
    };
    let mut csv =
        String::from("design,hurst,factor,sigma,successes,trials,p_hat,ci_lo,ci_hi,lower_bound\n");
    for row in &r.rows {
        for p in row.points.iter().chain(&row.rougher_h) {
            let e = &p.estimate;
            csv += &format!(
                "{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4}\n",
                row.label,
                p.hurst,
                p.factor,
                r.sigma * p.factor,
                e.successes,
                e.trials,
                e.p_hat,
                e.ci[0],
                e.ci[1],
                e.lower_bound
            );
        }
    }
    let mut written = Vec::new();
    for (name, text) in [
        (
            "robustness.json",
            serde_json::to_string_pretty(&json).expect("plain data serialises") + "\n",
        ),
        ("robustness.csv", csv),
    ] {
        written.push(write_text(dir, name, &text)?);
    }
    let bands: Vec<PlotBand> = r
        .rows
        .iter()
        .flat_map(|row| {
            let h = row.points.first().map_or(0.0, |p| p.hurst);
            let main = PlotBand {
                label: format!(
                    "{} (margin {})",
                    row.label,
                    margin_text(row.margin, &study.robustness.factors)
                ),
                points: row
                    .points
                    .iter()
                    .map(|p| (p.factor, p.estimate.p_hat, p.estimate.ci))
                    .collect(),
                dashed: false,
            };
            let rough = (!row.rougher_h.is_empty()).then(|| PlotBand {
                label: format!(
                    "{}, H = {:.2} (−{})",
                    row.label,
                    row.rougher_h[0].hurst,
                    h - row.rougher_h[0].hurst
                ),
                points: row
                    .rougher_h
                    .iter()
                    .map(|p| (p.factor, p.estimate.p_hat, p.estimate.ci))
                    .collect(),
                dashed: true,
            });
            std::iter::once(main).chain(rough)
        })
        .collect();
    let svg = dir.join("robustness.svg");
    let title = format!(
        "{}: success against roughness on {} (σ = {:.4} at × 1)",
        study.name, r.terrain, r.sigma
    );
    let t = &study.terrains[study.robustness.terrain];
    let rms = crate::terrain::FbmParams {
        sigma: r.sigma,
        ..t.params
    }
    .expected_variance(&t.grid)
    .sqrt();
    let x_desc = format!(
        "roughness: σ × factor (× 1: σ = {:.4}, RMS height {:.1} mm); {} trials a point",
        r.sigma,
        1000.0 * rms,
        study.robustness.trials
    );
    robustness_svg(&svg, &bands, r.required, &title, &x_desc)?;
    written.push(svg);
    Ok(written)
}
