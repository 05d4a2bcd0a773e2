//! Design-search figures: the Pareto front and the hypervolume's convergence.

use std::path::Path;

use plotters::prelude::*;

use super::{PlotError, msg, render};

/// One design in the Pareto figure.
#[derive(Debug, Clone, PartialEq)]
pub struct ParetoDot {
    /// Mass, kg.
    pub mass: f64,
    /// Success estimate and interval.
    pub p: f64,
    /// Interval.
    pub ci: [f64; 2],
    /// One-sided lower bound (the front's objective).
    pub lower: f64,
    /// FREE (true) or FIXED joint.
    pub free: bool,
    /// Label, for front designs and the baseline.
    pub label: Option<String>,
}

/// Every evaluated design (p̂ with its interval, grey; FREE ● / FIXED ▲), the front on the lower
/// bound (red steps), the front designs re-estimated on fresh terrains (labelled, bold) and the
/// baseline (black ◆).
pub fn pareto_svg(
    path: &Path,
    all: &[ParetoDot],
    front_fresh: &[ParetoDot],
    baseline: Option<&ParetoDot>,
    title: &str,
) -> Result<(), PlotError> {
    render(path, (1000, 680), |root| {
        let masses = all
            .iter()
            .chain(front_fresh)
            .chain(baseline)
            .map(|d| d.mass);
        let (lo, hi) = masses.fold((f64::MAX, f64::MIN), |(a, b), m| (a.min(m), b.max(m)));
        let (lo, hi) = if lo < hi {
            (lo, hi)
        } else {
            (lo - 0.1, lo + 0.1)
        };
        let pad = 0.05 * (hi - lo);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 19))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d((lo - pad)..(hi + pad), 0.0..1.05)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_desc("rover mass [kg]")
            .y_desc("success rate (95% interval)")
            .draw()
            .map_err(msg)?;
        let grey = RGBColor(150, 150, 150);
        chart
            .draw_series(
                all.iter().map(|d| {
                    ErrorBar::new_vertical(d.mass, d.ci[0], d.p, d.ci[1], grey.mix(0.35), 4)
                }),
            )
            .map_err(msg)?;
        let blue = RGBColor(31, 119, 180);
        let orange = RGBColor(255, 127, 14);
        chart
            .draw_series(
                all.iter()
                    .filter(|d| d.free)
                    .map(|d| Circle::new((d.mass, d.p), 4, blue.mix(0.6).filled())),
            )
            .map_err(msg)?
            .label("evaluated, FREE joint (p̂ on search terrains)")
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, blue.filled()));
        chart
            .draw_series(
                all.iter()
                    .filter(|d| !d.free)
                    .map(|d| TriangleMarker::new((d.mass, d.p), 6, orange.mix(0.7).filled())),
            )
            .map_err(msg)?
            .label("evaluated, FIXED joint")
            .legend(move |(x, y)| TriangleMarker::new((x + 8, y), 6, orange.filled()));
        // The front on its objective: a staircase through the lower bounds.
        let mut stairs = Vec::new();
        let mut sorted: Vec<&ParetoDot> = all.iter().filter(|d| d.label.is_some()).collect();
        sorted.sort_by(|a, b| a.mass.total_cmp(&b.mass));
        for (i, d) in sorted.iter().enumerate() {
            if i > 0 {
                stairs.push((d.mass, sorted[i - 1].lower));
            }
            stairs.push((d.mass, d.lower));
        }
        if let Some(last) = sorted.last() {
            stairs.push((hi + pad, last.lower));
        }
        chart
            .draw_series(LineSeries::new(stairs, RED.stroke_width(2)))
            .map_err(msg)?
            .label("Pareto front: lower bound on search terrains")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED.stroke_width(2)));
        chart
            .draw_series(front_fresh.iter().map(|d| {
                ErrorBar::new_vertical(d.mass, d.ci[0], d.p, d.ci[1], BLACK.stroke_width(2), 8)
            }))
            .map_err(msg)?
            .label("front designs on fresh terrains (p̂, interval)")
            .legend(|(x, y)| {
                PathElement::new(vec![(x + 8, y - 6), (x + 8, y + 6)], BLACK.stroke_width(2))
            });
        chart
            .draw_series(front_fresh.iter().map(|d| {
                let label = d.label.clone().unwrap_or_default();
                EmptyElement::at((d.mass, d.p))
                    + Circle::new((0, 0), 5, BLACK.filled())
                    + Text::new(label, (6, -16), ("sans-serif", 14))
            }))
            .map_err(msg)?;
        if let Some(b) = baseline {
            chart
                .draw_series(std::iter::once(ErrorBar::new_vertical(
                    b.mass,
                    b.ci[0],
                    b.p,
                    b.ci[1],
                    RGBColor(120, 0, 120).stroke_width(2),
                    8,
                )))
                .map_err(msg)?;
            let label = b.label.clone().unwrap_or_else(|| "baseline".into());
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((b.mass, b.p))
                        + Cross::new((0, 0), 8, RGBColor(120, 0, 120).stroke_width(3))
                        + Text::new(label.clone(), (8, 6), ("sans-serif", 14)),
                ))
                .map_err(msg)?
                .label(format!("{label} (fresh terrains)"))
                .legend(|(x, y)| Cross::new((x + 8, y), 6, RGBColor(120, 0, 120).stroke_width(3)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(msg)
    })
}

/// Hypervolume of the front after each evaluation.
pub fn convergence_svg(path: &Path, hv: &[f64], title: &str) -> Result<(), PlotError> {
    render(path, (900, 520), |root| {
        let top = hv.iter().copied().fold(0.0f64, f64::max).max(1e-9) * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 19))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..(hv.len().max(1) as f64), 0.0..top)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_desc("designs evaluated")
            .y_desc("hypervolume [success × kg]")
            .draw()
            .map_err(msg)?;
        chart
            .draw_series(LineSeries::new(
                hv.iter().enumerate().map(|(i, &v)| ((i + 1) as f64, v)),
                RGBColor(31, 119, 180).stroke_width(3),
            ))
            .map_err(msg)?;
        Ok(())
    })
}
