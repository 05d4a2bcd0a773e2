//! Figures of success estimates: the case-table bar chart and success against roughness.

use std::path::Path;

use plotters::coord::Shift;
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
    /// Successes and trials per bar, written on it (none: no text).
    pub counts: Vec<Option<[u64; 2]>>,
}

/// A legend outside the plot, one entry per line from the top of `area`: a swatch (a filled
/// box, or a line, dashed if asked) and its text. Nothing drawn over the data.
fn legend(
    area: &DrawingArea<SVGBackend, Shift>,
    entries: &[(String, RGBColor, bool, bool)],
) -> Result<(), String> {
    for (i, (text, c, line, dashed)) in entries.iter().enumerate() {
        let y = 24 + 22 * i as i32;
        if *line {
            let style = c.stroke_width(3);
            if *dashed {
                for k in 0..3 {
                    area.draw(&PathElement::new(
                        vec![(4 + 8 * k, y), (9 + 8 * k, y)],
                        style,
                    ))
                    .map_err(msg)?;
                }
            } else {
                area.draw(&PathElement::new(vec![(4, y), (26, y)], style))
                    .map_err(msg)?;
            }
        } else {
            area.draw(&Rectangle::new([(4, y - 6), (22, y + 6)], c.filled()))
                .map_err(msg)?;
        }
        area.draw(&Text::new(text.clone(), (32, y - 7), ("sans-serif", 13)))
            .map_err(msg)?;
    }
    Ok(())
}

/// Bar chart of success rates with interval whiskers and k/n on each bar: `groups` along x, one
/// coloured bar per entry of `series` in each group, the required rate as a red line.
pub fn cases_svg(
    path: &Path,
    groups: &[BarGroup],
    series: &[String],
    required: Option<f64>,
    title: &str,
) -> Result<(), PlotError> {
    render(path, (1100, 660), |root| {
        let root = root.titled(title, ("sans-serif", 20)).map_err(msg)?;
        let rows = 1 + series.len() + usize::from(required.is_some());
        let (top, plot) = root.split_vertically(12 + 22 * rows as u32);
        let mut entries: Vec<_> = (series.iter().enumerate())
            .map(|(s, n)| (n.clone(), COLOURS[s % COLOURS.len()], false, false))
            .collect();
        if let Some(r) = required {
            entries.push((format!("required success rate {r}"), RED, true, true));
        }
        legend(&top, &entries)?;
        let n = groups.len();
        let mut chart = ChartBuilder::on(&plot)
            .margin(16)
            .x_label_area_size(90)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..1.0)
            .map_err(msg)?;
        let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(WHITE)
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
            .y_labels(6)
            .draw()
            .map_err(msg)?;
        let ns = series.len().max(1);
        let width = 0.8 / ns as f64;
        for s in 0..series.len() {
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
                .map_err(msg)?;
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
            // k/n at the foot of the bar, inside it: never on a whisker.
            chart
                .draw_series(groups.iter().enumerate().filter_map(|(g, grp)| {
                    let [k, n] = (*grp.counts.get(s)?)?;
                    let text = format!("{k}/{n}");
                    let px = 7 * text.len() as i32 / 2;
                    Some(
                        EmptyElement::at((centre(g), 0.0))
                            + Text::new(text, (-px, -18), ("sans-serif", 12)),
                    )
                }))
                .map_err(msg)?;
        }
        if let Some(r) = required {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(-0.5, r), (n as f64 - 0.5, r)],
                    6,
                    4,
                    RED.stroke_width(2),
                ))
                .map_err(msg)?;
        }
        Ok(())
    })
}

/// One curve of success against σ factor, with its intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Legend text.
    pub label: String,
    /// (factor, p̂, interval), ascending in factor.
    pub points: Vec<(f64, f64, [f64; 2])>,
    /// Dashed line (e.g. a rougher-H series).
    pub dashed: bool,
}

/// Success rate against σ factor — one line per series with interval whiskers, the series
/// shifted apart a little along x so equal ones stay visible — and the required rate (the
/// paper's Figure 2, for 3-D terrains). `x_desc` says what the factor multiplies (σ, RMS
/// height) and the trials per point; the legend sits beside the plot, never over it.
pub fn robustness_svg(
    path: &Path,
    bands: &[Band],
    required: f64,
    title: &str,
    x_desc: &str,
) -> Result<(), PlotError> {
    render(path, (1160, 620), |root| {
        let root = root.titled(title, ("sans-serif", 19)).map_err(msg)?;
        let (plot, side) = root.split_horizontally(800);
        let (fmin, fmax) = bands
            .iter()
            .flat_map(|b| b.points.iter().map(|p| p.0))
            .fold((f64::MAX, f64::MIN), |(a, b), f| (a.min(f), b.max(f)));
        let (fmin, fmax) = if fmin <= fmax {
            (fmin, fmax)
        } else {
            (1.0, 2.0)
        };
        let span = (fmax - fmin).max(0.1);
        let pad = 0.06 * span;
        let mut chart = ChartBuilder::on(&plot)
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d((fmin - pad)..(fmax + pad), 0.0..1.05)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .x_desc(x_desc)
            .y_desc("success rate (95% interval)")
            .draw()
            .map_err(msg)?;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(fmin - pad, required), (fmax + pad, required)],
                6,
                4,
                RED.stroke_width(2),
            ))
            .map_err(msg)?;
        let n = bands.len().max(1) as f64;
        let shift = |i: usize| (i as f64 - (n - 1.0) / 2.0) * 0.5 * pad / n;
        for (i, b) in bands.iter().enumerate() {
            let c = COLOURS[i % COLOURS.len()];
            let dx = shift(i);
            let line: Vec<(f64, f64)> = b.points.iter().map(|p| (p.0 + dx, p.1)).collect();
            let style = c.stroke_width(2);
            if b.dashed {
                chart
                    .draw_series(DashedLineSeries::new(line.clone(), 8, 6, style))
                    .map_err(msg)?;
            } else {
                chart
                    .draw_series(LineSeries::new(line.clone(), style))
                    .map_err(msg)?;
            }
            chart
                .draw_series(b.points.iter().map(|&(f, p, ci)| {
                    ErrorBar::new_vertical(f + dx, ci[0], p, ci[1], c.stroke_width(1), 6)
                }))
                .map_err(msg)?;
            chart
                .draw_series(line.iter().map(|&p| Circle::new(p, 4, c.filled())))
                .map_err(msg)?;
        }
        let mut entries: Vec<_> = (bands.iter().enumerate())
            .map(|(i, b)| (b.label.clone(), COLOURS[i % COLOURS.len()], true, b.dashed))
            .collect();
        entries.push((format!("required success rate {required}"), RED, true, true));
        legend(&side, &entries)
    })
}
