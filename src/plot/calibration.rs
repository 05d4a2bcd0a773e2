//! The calibration's profile-likelihood figure.

use std::path::Path;

use plotters::prelude::*;

use super::{PlotError, msg, render};

/// One parameter's profile for [`profile_svg`].
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileCurve {
    /// The parameter's name.
    pub name: String,
    /// (value, profile log-likelihood), ascending in value.
    pub points: Vec<(f64, f64)>,
    /// The fitted value.
    pub fitted: f64,
    /// The 95% interval.
    pub ci: [f64; 2],
    /// The log-likelihood below which a value is outside the interval.
    pub threshold: f64,
}

/// Profile log-likelihood against each parameter, side by side, with the fitted value and the
/// 95% interval's threshold.
pub fn profile_svg(path: &Path, curves: &[ProfileCurve], title: &str) -> Result<(), PlotError> {
    let n = curves.len().max(1) as u32;
    render(path, (520 * n, 480), |root| {
        let root = root.titled(title, ("sans-serif", 19)).map_err(msg)?;
        let panels = root.split_evenly((1, n as usize));
        for (panel, c) in panels.iter().zip(curves) {
            let (x0, x1) = c
                .points
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
            let (y0, y1) = c.points.iter().fold((c.threshold, f64::MIN), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
            let (x0, x1) = if x1 > x0 {
                (x0, x1)
            } else {
                (x0 - 1.0, x0 + 1.0)
            };
            let pad = 0.08 * (y1 - y0).max(1.0);
            let mut chart = ChartBuilder::on(panel)
                .margin(14)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
                .map_err(msg)?;
            chart
                .configure_mesh()
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 15))
                .x_desc(c.name.as_str())
                .y_desc("profile log-likelihood")
                .draw()
                .map_err(msg)?;
            let blue = RGBColor(31, 119, 180);
            chart
                .draw_series(LineSeries::new(c.points.clone(), blue.stroke_width(2)))
                .map_err(msg)?;
            chart
                .draw_series(c.points.iter().map(|&p| Circle::new(p, 3, blue.filled())))
                .map_err(msg)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x0, c.threshold), (x1, c.threshold)],
                    RED.stroke_width(1),
                )))
                .map_err(msg)?
                .label("95% threshold (max − χ²₁(0.95)/2)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED));
            for (x, style) in [
                (c.fitted, BLACK.stroke_width(2)),
                (c.ci[0], BLACK.mix(0.5).stroke_width(1)),
                (c.ci[1], BLACK.mix(0.5).stroke_width(1)),
            ] {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x, y0 - pad), (x, y1 + pad)],
                        style,
                    )))
                    .map_err(msg)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerMiddle)
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(msg)?;
        }
        Ok(())
    })
}
