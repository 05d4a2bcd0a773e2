//! The fit figure: the log-log periodogram with the fitted law (the paper's Figure 4).

use std::path::Path;

use plotters::prelude::*;

use super::{PlotError, msg, render};
use crate::terrain::FitReport;

/// Most raw periodogram points drawn; beyond it every k-th is drawn (the fit uses all).
const MAX_DOTS: usize = 6000;

/// Draws the periodogram of `report` — raw points, binned means, the band and the fitted law,
/// with H and σ and their 95% intervals in the legend — to `path`.
pub fn psd_svg(path: &Path, report: &FitReport) -> Result<(), PlotError> {
    render(path, (900, 640), |root| draw(root, report))
}

fn draw(
    root: DrawingArea<SVGBackend, plotters::coord::Shift>,
    r: &FitReport,
) -> Result<(), String> {
    let pg = &r.periodogram;
    let pts: Vec<(f64, f64)> = pg
        .points
        .iter()
        .filter(|p| p.power > 0.0)
        .map(|p| (p.f, p.power))
        .collect();
    let binned = pg.binned(20);
    let (fmin, fmax) = pts
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (pmin, pmax) = pts
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let pmin = pmin.max(pmax * 1e-14);
    let mut chart = ChartBuilder::on(&root)
        .caption("Height periodogram and fBm fit", ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (fmin * 0.8..fmax * 1.25).log_scale(),
            (pmin * 0.5..pmax * 2.0).log_scale(),
        )
        .map_err(msg)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .x_desc("spatial frequency |f| [cycles/m]")
        .y_desc("power per DFT bin [m²]")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(msg)?;
    let band = r.band;
    let shade = RGBColor(255, 214, 120).mix(0.25);
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(band.min_per_m, pmin * 0.5), (band.max_per_m, pmax * 2.0)],
            shade.filled(),
        )))
        .map_err(msg)?
        .label(format!(
            "fit band {:.1}–{:.1} cycles/m ({} points)",
            band.min_per_m, band.max_per_m, r.points
        ))
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], shade.filled()));
    let stride = pts.len().div_ceil(MAX_DOTS).max(1);
    chart
        .draw_series(
            pts.iter()
                .step_by(stride)
                .map(|&p| Circle::new(p, 1, RGBColor(150, 150, 150).mix(0.5).filled())),
        )
        .map_err(msg)?
        .label(if stride > 1 {
            format!("periodogram bins (every {stride}th)")
        } else {
            "periodogram bins".to_owned()
        })
        .legend(|(x, y)| Circle::new((x + 8, y), 3, RGBColor(150, 150, 150).filled()));
    chart
        .draw_series(
            binned
                .iter()
                .map(|&(f, p, _)| Circle::new((f, p), 4, BLUE.filled())),
        )
        .map_err(msg)?
        .label("mean power, log bins (for the eye)")
        .legend(|(x, y)| Circle::new((x + 8, y), 4, BLUE.filled()));
    let line: Vec<(f64, f64)> = (0..=50)
        .map(|k| {
            let f = band.min_per_m * (band.max_per_m / band.min_per_m).powf(k as f64 / 50.0);
            (f, r.model_power(f))
        })
        .collect();
    chart
        .draw_series(LineSeries::new(line, RED.stroke_width(3)))
        .map_err(msg)?
        .label(format!(
            "H = {:.3} [{:.3}, {:.3}],  σ = {:.3e} [{:.3e}, {:.3e}]  (95%)",
            r.hurst, r.hurst_ci[0], r.hurst_ci[1], r.sigma, r.sigma_ci[0], r.sigma_ci[1]
        ))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED.stroke_width(3)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(msg)
}
