//! Figures of success estimates: the case-table bar chart and success against roughness.

use std::path::Path;

use plotters::prelude::*;

use super::{PlotError, msg, render};

/// Series colours, in order.
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
];

/// One group of bars (one case), one bar per series (e.g. per σ reading).
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// The case's label (drawn under the group).
    pub label: String,
    /// (p̂, interval) per series.
    pub bars: Vec<(f64, [f64; 2])>,
}

/// Bar chart of success rates with interval whiskers: `groups` along x, one coloured bar per
/// entry of `series` in each group.
pub fn cases_svg(
    path: &Path,
    groups: &[BarGroup],
    series: &[String],
    title: &str,
) -> Result<(), PlotError> {
    render(path, (1100, 620), |root| {
        let n = groups.len();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(90)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..1.3)
            .map_err(msg)?;
        let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n.max(1))
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 16))
            .y_desc("success rate (95% interval)")
            .y_labels(7)
            .y_label_formatter(&|y| {
                if *y <= 1.0 + 1e-9 {
                    format!("{y:.1}")
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(msg)?;
        let ns = series.len().max(1);
        let width = 0.8 / ns as f64;
        for (s, name) in series.iter().enumerate() {
            let c = COLOURS[s % COLOURS.len()];
            let centre = |g: usize| g as f64 - 0.4 + width * (s as f64 + 0.5);
            chart
                .draw_series(groups.iter().enumerate().filter_map(|(g, grp)| {
                    let (p, _) = *grp.bars.get(s)?;
                    let x = centre(g);
                    Some(Rectangle::new(
                        [(x - 0.45 * width, 0.0), (x + 0.45 * width, p)],
                        c.mix(0.75).filled(),
                    ))
                }))
                .map_err(msg)?
                .label(name.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], c.filled()));
            chart
                .draw_series(groups.iter().enumerate().filter_map(|(g, grp)| {
                    let (p, ci) = *grp.bars.get(s)?;
                    Some(ErrorBar::new_vertical(
                        centre(g),
                        ci[0],
                        p,
                        ci[1],
                        BLACK.stroke_width(2),
                        8,
                    ))
                }))
                .map_err(msg)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperMiddle)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(msg)
    })
}

/// One curve of success against σ factor, with its interval band.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Legend text.
    pub label: String,
    /// (factor, p̂, interval), ascending in factor.
    pub points: Vec<(f64, f64, [f64; 2])>,
    /// Dashed line (e.g. a rougher-H series).
    pub dashed: bool,
}

/// Success rate against σ factor with interval bands and the required rate (the paper's
/// Figure 2, for 3-D terrains).
pub fn robustness_svg(
    path: &Path,
    bands: &[Band],
    required: f64,
    title: &str,
) -> Result<(), PlotError> {
    render(path, (960, 620), |root| {
        let (fmin, fmax) = bands
            .iter()
            .flat_map(|b| b.points.iter().map(|p| p.0))
            .fold((f64::MAX, f64::MIN), |(a, b), f| (a.min(f), b.max(f)));
        let (fmin, fmax) = if fmin <= fmax {
            (fmin, fmax)
        } else {
            (1.0, 2.0)
        };
        let pad = 0.05 * (fmax - fmin).max(0.1);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 19))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d((fmin - pad)..(fmax + pad), 0.0..1.05)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_desc("roughness: σ / the study's σ")
            .y_desc("success rate (95% interval)")
            .draw()
            .map_err(msg)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(fmin - pad, required), (fmax + pad, required)],
                RED.stroke_width(2),
            )))
            .map_err(msg)?
            .label(format!("required success rate {required}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED.stroke_width(2)));
        for (i, b) in bands.iter().enumerate() {
            let c = COLOURS[i % COLOURS.len()];
            let mut poly: Vec<(f64, f64)> = b.points.iter().map(|p| (p.0, p.2[1])).collect();
            poly.extend(b.points.iter().rev().map(|p| (p.0, p.2[0])));
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.15).filled())))
                .map_err(msg)?;
            let line: Vec<(f64, f64)> = b.points.iter().map(|p| (p.0, p.1)).collect();
            let style = c.stroke_width(3);
            if b.dashed {
                chart
                    .draw_series(DashedLineSeries::new(line.clone(), 8, 6, style))
                    .map_err(msg)?
                    .label(b.label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(3))
                    });
            } else {
                chart
                    .draw_series(LineSeries::new(line.clone(), style))
                    .map_err(msg)?
                    .label(b.label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(3))
                    });
            }
            chart
                .draw_series(line.iter().map(|&p| Circle::new(p, 4, c.filled())))
                .map_err(msg)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(msg)
    })
}
