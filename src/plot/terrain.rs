//! The terrain figure: a top view of the height map with a colour bar in millimetres.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{PlotError, msg, render};
use crate::terrain::Heightmap;

/// Most cells drawn along an axis; larger maps are shown by block means (an SVG of a million
/// rectangles would not open in a browser).
const MAX_CELLS: usize = 128;

/// Draws `map` seen from above, heights coloured, axes in metres, to `path`.
pub fn heightmap_svg(path: &Path, map: &Heightmap, title: &str) -> Result<(), PlotError> {
    render(path, (900, 760), |root| draw(root, map, title))
}

/// Block means of `map` on at most `MAX_CELLS` per axis: (x0, y0, x1, y1, z) per block.
fn blocks(map: &Heightmap) -> Vec<(f64, f64, f64, f64, f64)> {
    let (bx, by) = (map.nx().div_ceil(MAX_CELLS), map.ny().div_ceil(MAX_CELLS));
    let (dx, dy) = (map.dx(), map.dy());
    let mut out = Vec::new();
    for j0 in (0..map.ny()).step_by(by) {
        for i0 in (0..map.nx()).step_by(bx) {
            let (i1, j1) = ((i0 + bx).min(map.nx()), (j0 + by).min(map.ny()));
            let (mut sum, mut n) = (0.0, 0usize);
            for j in j0..j1 {
                for i in i0..i1 {
                    let z = map.at(i, j);
                    if z.is_finite() {
                        sum += z;
                        n += 1;
                    }
                }
            }
            let z = if n > 0 { sum / n as f64 } else { f64::NAN };
            out.push((
                map.x_of(i0) - dx / 2.0,
                map.y_of(j0) - dy / 2.0,
                map.x_of(i1 - 1) + dx / 2.0,
                map.y_of(j1 - 1) + dy / 2.0,
                z,
            ));
        }
    }
    out
}

fn colour(t: f64) -> RGBColor {
    ViridisRGB::get_color(t.clamp(0.0, 1.0))
}

/// The map's chart, on which other figures draw paths.
pub(super) type MapChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw(
    root: DrawingArea<SVGBackend, plotters::coord::Shift>,
    map: &Heightmap,
    title: &str,
) -> Result<(), String> {
    let root = root.titled(title, ("sans-serif", 22)).map_err(msg)?;
    let (left, right) = root.split_horizontally(760);
    let (_, range) = map_chart(&left, map)?;
    colour_bar(&right, range)
}

/// Draws `map` as a colour map with axes in metres on `area`; returns the chart and the
/// height range (m) its colours span.
pub(super) fn map_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    map: &Heightmap,
) -> Result<(MapChart<'a, 'b>, (f64, f64)), String> {
    let cells = blocks(map);
    let (lo, hi) = cells
        .iter()
        .filter(|c| c.4.is_finite())
        .fold((f64::MAX, f64::MIN), |(a, b), c| (a.min(c.4), b.max(c.4)));
    let span = (hi - lo).max(1e-12);
    let ((x0, x1), (y0, y1)) = map.extent();
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(msg)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .x_desc("x [m]")
        .y_desc("y [m]")
        .draw()
        .map_err(msg)?;
    chart
        .draw_series(cells.iter().map(|&(a, b, c, d, z)| {
            let fill = if z.is_finite() {
                colour((z - lo) / span)
            } else {
                RGBColor(255, 0, 255)
            };
            Rectangle::new([(a, b), (c, d)], fill.filled())
        }))
        .map_err(msg)?;
    Ok((chart, (lo, hi)))
}

/// A vertical colour bar for heights `lo..hi` (m), labelled in millimetres.
pub(super) fn colour_bar(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    (lo, hi): (f64, f64),
) -> Result<(), String> {
    let (lo_mm, hi_mm) = (lo * 1e3, hi * 1e3);
    let mut bar = ChartBuilder::on(area)
        .margin_top(12)
        .margin_bottom(56)
        .margin_left(4)
        .margin_right(40)
        .y_label_area_size(96)
        .build_cartesian_2d(0.0..1.0, lo_mm..hi_mm)
        .map_err(msg)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .set_tick_mark_size(LabelAreaPosition::Left, 6)
        .y_label_formatter(&|v| format!("{v:.0}  "))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .y_desc("height [mm]")
        .draw()
        .map_err(msg)?;
    let steps = 100;
    bar.draw_series((0..steps).map(|k| {
        let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
        Rectangle::new(
            [
                (0.0, lo_mm + a * (hi_mm - lo_mm)),
                (1.0, lo_mm + b * (hi_mm - lo_mm)),
            ],
            colour(a).filled(),
        )
    }))
    .map_err(msg)?;
    Ok(())
}
