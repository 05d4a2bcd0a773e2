//! SVG figures (plotters). Plotting reads results and lays them out; it computes nothing else.
//!
//! Each figure renders to a string and is written atomically, so a failed plot leaves no file.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::fsutil::write_atomic;

mod calibration;
mod estimate;
mod psd;
mod rig;
mod run;
mod search;
mod terrain;

pub use calibration::{ProfileCurve, profile_svg};
pub use estimate::{Band, BarGroup, cases_svg, robustness_svg};
pub use psd::psd_svg;
pub use rig::rig_svg;
pub use run::run_svg;
pub use search::{
    ObjectiveDot, ParetoDot, ReliabilityAxis, SensitivityDot, convergence_svg, pareto_svg,
    projections_svg, sensitivity_svg,
};
pub use terrain::heightmap_svg;

/// A figure that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed (a layout problem inside plotters).
    #[error("{}: drawing failed: {message}", path.display())]
    Draw {
        /// The figure file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// The file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The figure file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Renders `draw` onto an SVG of `size` pixels and writes it to `path` atomically.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| e.to_string())
            .and_then(|_| draw(root.clone()))
            .and_then(|_| root.present().map_err(|e| e.to_string()))
            .map_err(|message| PlotError::Draw {
                path: path.to_owned(),
                message,
            })?;
    }
    write_atomic(path, |w| w.write_all(svg.as_bytes())).map_err(|source| PlotError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Maps any displayable drawing error to a message.
fn msg<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}
