//! The calibration's result files: `summary.json`, `report.md`, `calibrated.toml` (the fragment
//! other studies include), `calibration.svg` and `profile.svg`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::output::write_text;
use super::{Study, StudyError};
use crate::calibrate::{Calibration, PROFILE_DROP};
use crate::estimate::{Method, interval};
use crate::plot::{BarGroup, ProfileCurve};

/// One cell of the calibration, as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellReport {
    /// Terrain name.
    pub terrain: String,
    /// Preset name.
    pub preset: &'static str,
    /// Joint name.
    pub joint: &'static str,
    /// The field counts, or `None` when held back.
    pub observed: Option<[u64; 2]>,
    /// The field's 95% interval (the study's method), when observed.
    pub observed_ci: Option<[f64; 2]>,
    /// Simulated successes at the fit, of `trials`.
    pub predicted: [u64; 2],
    /// Their 95% interval.
    pub predicted_ci: [f64; 2],
    /// Simulated at the fit without this cell, when observed.
    pub loo_predicted: Option<[u64; 2]>,
    /// Whether the predicted rate lies inside the field's interval.
    pub inside: Option<bool>,
    /// Whether the leave-one-out prediction does.
    pub loo_inside: Option<bool>,
    /// A peer simulator's rate, %, when the field file gives one.
    pub peer_pct: Option<f64>,
}

/// A fitted parameter, as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterReport {
    /// Its name.
    pub name: String,
    /// The fitted value.
    pub value: f64,
    /// The 95% profile-likelihood interval.
    pub ci: [f64; 2],
    /// Whether each interval end is only the searched range's end.
    pub ci_open: [bool; 2],
    /// The range searched.
    pub range: [f64; 2],
}

/// The calibration, as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// The study name.
    pub study: String,
    /// Trials per simulated cell.
    pub trials: u64,
    /// The fitted parameters.
    pub parameters: Vec<ParameterReport>,
    /// Every cell.
    pub cells: Vec<CellReport>,
    /// The log-likelihood at the fit (beta-binomial predictive of each field count given the
    /// simulated one).
    pub log_likelihood: f64,
    /// The deviance against the saturated model.
    pub deviance: f64,
    /// Its degrees of freedom.
    pub dof: i64,
    /// P(χ²_dof > deviance), asymptotic.
    pub p_value: Option<f64>,
    /// How the p-value was computed.
    pub p_value_method: &'static str,
    /// Observed cells whose prediction lies inside the field interval, "K/M".
    pub inside: String,
    /// The same for the leave-one-out predictions.
    pub loo_inside: String,
    /// The same for the peer simulator, where it is given.
    pub peer_inside: String,
}

/// Whether rate `p` lies in `ci`.
fn within(p: f64, ci: [f64; 2]) -> bool {
    p >= ci[0] - 1e-12 && p <= ci[1] + 1e-12
}

/// Puts a calibration into reportable form.
pub fn calibration_report(study: &Study, c: &Calibration) -> CalibrationReport {
    let spec = study.calibrate.as_ref().expect("a calibration study");
    let level = study.estimator.interval.level;
    let method = study.estimator.interval.method;
    let m = c.trials;
    let cells: Vec<CellReport> = (study.observed.iter().enumerate())
        .map(|(i, o)| {
            let observed_ci = o.counts.map(|[k, n]| interval(k, n, level, method));
            let rate = |s: u64| s as f64 / m as f64;
            CellReport {
                terrain: study.terrains[o.terrain].name.clone(),
                preset: o.preset.name(),
                joint: o.joint.name(),
                observed: o.counts,
                observed_ci,
                predicted: [c.predicted[i], m],
                predicted_ci: interval(c.predicted[i], m, level, method),
                loo_predicted: c.loo[i].map(|s| [s, m]),
                inside: observed_ci.map(|ci| within(rate(c.predicted[i]), ci)),
                loo_inside: observed_ci.zip(c.loo[i]).map(|(ci, s)| within(rate(s), ci)),
                peer_pct: o.peer_pct,
            }
        })
        .collect();
    let count = |f: &dyn Fn(&CellReport) -> Option<bool>| {
        let v: Vec<bool> = cells.iter().filter_map(f).collect();
        format!("{}/{}", v.iter().filter(|b| **b).count(), v.len())
    };
    let peer = |c: &CellReport| Some(within(c.peer_pct? / 100.0, c.observed_ci?));
    CalibrationReport {
        study: study.name.clone(),
        trials: m,
        parameters: (spec.parameters.iter().zip(&c.profiles))
            .enumerate()
            .map(|(j, (p, pr))| ParameterReport {
                name: p.name.clone(),
                value: c.fit.theta[j],
                ci: pr.ci,
                ci_open: pr.open,
                range: p.range,
            })
            .collect(),
        log_likelihood: c.fit.log_likelihood,
        deviance: c.deviance,
        dof: c.dof,
        p_value: c.p_value,
        p_value_method: "chi-square on the deviance (asymptotic; simulation noise ignored)",
        inside: count(&|c| c.inside),
        loo_inside: count(&|c| c.loo_inside),
        peer_inside: count(&peer),
        cells,
    }
}

/// The `calibrated.toml` text.
pub fn calibrated_toml(study: &Study, r: &CalibrationReport) -> String {
    let mut s = format!(
        "# Fitted by `rover-opt calibrate` from {} ({} trials a cell, seed {}).\n\
         # A study uses these values with `calibration = \"<path to this file>\"` at its top\n\
         # level: rover parameters join its [rover] overrides, `sigma_scale.<terrain>` scales\n\
         # that terrain's σ, and `sigma_scale` is the σ scale of a reading with\n\
         # `calibrated = true`.\n",
        study.path.display(),
        r.trials,
        study.estimator.seed
    );
    s += &format!(
        "source = {:?}\n\n[values]\n",
        study.path.display().to_string()
    );
    for p in &r.parameters {
        let name = if p.name.contains('.') {
            format!("{:?}", p.name)
        } else {
            p.name.clone()
        };
        s += &format!(
            "{name} = {}  # 95% interval [{}, {}]\n",
            p.value, p.ci[0], p.ci[1]
        );
    }
    s
}

fn counts(c: Option<[u64; 2]>) -> String {
    c.map_or("—".into(), |[k, n]| format!("{k}/{n}"))
}

/// The `report.md` text.
pub fn calibration_markdown(study: &Study, r: &CalibrationReport) -> String {
    let mut s = format!("# {}: calibration against field trials\n\n", study.name);
    if !study.description.is_empty() {
        s += &format!("{}\n\n", study.description.trim());
    }
    s += &format!(
        "Every candidate was simulated on the same {} terrains a cell (seed {}); the objective \
         is the log-likelihood of the field counts given the simulated ones: each field count \
         is binomial in a rate that is Beta(s + ½, n − s + ½) after s simulated successes in \
         n (Jeffreys' prior), so the simulation's own noise widens the intervals. Intervals \
         are 95% profile-likelihood intervals; the deviance is the binomial one at the rates \
         (s + ½)/(n + 1).\n\n",
        r.trials, study.estimator.seed
    );
    s += "| parameter | fitted | 95% interval | range searched |\n|---|---|---|---|\n";
    for p in &r.parameters {
        let end = |i: usize| {
            if p.ci_open[i] {
                format!("{} (range end)", p.ci[i])
            } else {
                format!("{:.3}", p.ci[i])
            }
        };
        s += &format!(
            "| `{}` | {:.3} | [{}, {}] | [{}, {}] |\n",
            p.name,
            p.value,
            end(0),
            end(1),
            p.range[0],
            p.range[1]
        );
    }
    s += &format!(
        "\nLog-likelihood {:.3}; deviance {:.3} on {} degrees of freedom; goodness of fit \
         p = {} ({}).\n\n",
        r.log_likelihood,
        r.deviance,
        r.dof,
        r.p_value
            .map_or("— (no degrees of freedom)".into(), |p| format!("{p:.3}")),
        r.p_value_method
    );
    s += "| terrain | rover | joint | field | field 95% | rover-opt | rover-opt 95% | inside | \
          left out: rover-opt | inside | peer simulator |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    let yes = |b: Option<bool>| match b {
        Some(true) => "yes",
        Some(false) => "**no**",
        None => "—",
    };
    for c in &r.cells {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | [{:.2}, {:.2}] | {} | {} | {} | {} |\n",
            c.terrain,
            c.preset,
            c.joint,
            if c.observed.is_some() {
                counts(c.observed)
            } else {
                "held back".into()
            },
            c.observed_ci
                .map_or("—".into(), |ci| format!("[{:.2}, {:.2}]", ci[0], ci[1])),
            counts(Some(c.predicted)),
            c.predicted_ci[0],
            c.predicted_ci[1],
            yes(c.inside),
            counts(c.loo_predicted),
            yes(c.loo_inside),
            c.peer_pct.map_or("—".into(), |p| format!("{p}%")),
        );
    }
    s += &format!(
        "\nInside the field's 95% interval: rover-opt {} (fitted on all observed cells), {} \
         (each cell predicted by a fit without it); the peer simulator {}.\n",
        r.inside, r.loo_inside, r.peer_inside
    );
    s
}

/// Writes the calibration's files into `dir`, each atomically; returns their paths.
pub fn write_calibration(
    study: &Study,
    c: &Calibration,
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let r = calibration_report(study, c);
    let text_file = |name: &str, text: &str| write_text(dir, name, text);
    let json = serde_json::to_string_pretty(&r).expect("plain data") + "\n";
    let mut written = vec![
        text_file("summary.json", &json)?,
        text_file("calibrated.toml", &calibrated_toml(study, &r))?,
    ];
    let rate = |k: u64, n: u64| k as f64 / n as f64;
    let groups: Vec<BarGroup> = r
        .cells
        .iter()
        .map(|c| {
            let mut bars = vec![(rate(c.predicted[0], c.predicted[1]), c.predicted_ci)];
            let mut counts = vec![Some(c.predicted)];
            if let (Some([k, n]), Some(ci), Some([s, m])) =
                (c.observed, c.observed_ci, c.loo_predicted)
            {
                let loo_ci = interval(s, m, study.estimator.interval.level, Method::Wilson);
                bars.push((rate(s, m), loo_ci));
                bars.push((rate(k, n), ci));
                counts.extend([Some([s, m]), Some([k, n])]);
            }
            let short = c.preset.trim_start_matches("paper-");
            BarGroup {
                label: if c.observed.is_some() {
                    format!("{} {short} {}", c.terrain, c.joint)
                } else {
                    format!("{} {short} {} (held back)", c.terrain, c.joint)
                },
                bars,
                counts,
            }
        })
        .collect();
    let svg = dir.join("calibration.svg");
    crate::plot::cases_svg(
        &svg,
        &groups,
        &[
            "rover-opt, calibrated".into(),
            "rover-opt, fitted without the cell".into(),
            "field trials".into(),
        ],
        None,
        &format!("{}: predicted and observed success rates", study.name),
    )?;
    written.push(svg);
    let spec = study.calibrate.as_ref().expect("a calibration study");
    let curves: Vec<ProfileCurve> = (spec.parameters.iter().zip(&c.profiles))
        .enumerate()
        .map(|(j, (p, pr))| ProfileCurve {
            name: p.name.clone(),
            points: pr.points.clone(),
            fitted: c.fit.theta[j],
            ci: pr.ci,
            threshold: c.fit.log_likelihood - PROFILE_DROP,
        })
        .collect();
    let svg = dir.join("profile.svg");
    crate::plot::profile_svg(
        &svg,
        &curves,
        &format!("{}: profile likelihood", study.name),
    )?;
    written.push(svg);
    written.push(text_file("report.md", &calibration_markdown(study, &r))?);
    written.push(text_file("study.toml", &study.text)?);
    Ok(written)
}
