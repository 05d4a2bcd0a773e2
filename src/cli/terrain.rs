//! `rover-opt terrain generate` and `rover-opt terrain fit`.

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;

use super::{CliError, parse_band, parse_pair, print_json};
use crate::plot;
use crate::terrain::{self, Band, FbmParams, FitOptions, FitReport, GridSpec, Window, io};

#[derive(Debug, Subcommand)]
pub(super) enum TerrainCommand {
    /// Generate an fBm terrain by spectral synthesis and write it as an ESRI ASCII grid.
    Generate(GenerateArgs),
    /// Identify H and σ of a measured height map, with 95% intervals.
    Fit(FitArgs),
}

#[derive(Debug, Args)]
pub(super) struct GenerateArgs {
    /// Hurst exponent H, in (0, 1).
    #[arg(long, value_name = "H", allow_negative_numbers = true)]
    hurst: f64,
    /// Amplitude σ (per-bin convention, README), > 0; the paper's gravel is 0.0035.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    sigma: f64,
    /// Patch size in metres: LX or LXxLY.
    #[arg(long, value_name = "LX[xLY]", default_value = "1", value_parser = parse_pair::<f64>)]
    size: (f64, f64),
    /// Samples: NX or NXxNY (any size, powers of two are fastest).
    #[arg(long = "n", value_name = "NX[xNY]", default_value = "256", value_parser = parse_pair::<usize>)]
    n: (usize, usize),
    /// Random seed: the same seed gives the same terrain, bit for bit.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Keep only frequencies in FMIN:FMAX cycles/m.
    #[arg(long, value_name = "FMIN:FMAX", value_parser = parse_band)]
    band: Option<Band>,
    /// Add white noise of this RMS height (m), as a range scanner would.
    #[arg(
        long,
        value_name = "RMS_M",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    noise: f64,
    /// Mark this fraction of samples NODATA (0 to 1), as a scanner's dropouts would.
    #[arg(
        long,
        value_name = "FRACTION",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    nodata: f64,
    /// Output ESRI ASCII grid.
    #[arg(short, long, value_name = "FILE.asc")]
    output: PathBuf,
    /// Also draw the height map to this SVG.
    #[arg(long, value_name = "FILE.svg")]
    svg: Option<PathBuf>,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum WindowArg {
    /// Separable Hann taper (for measured, non-periodic scans).
    Hann,
    /// No taper (only for periodic data such as synthetic terrain).
    None,
}

#[derive(Debug, Args)]
pub(super) struct FitArgs {
    /// Height map: ESRI ASCII grid (.asc) or a plain whitespace/CSV grid (needs --dx, --dy).
    file: PathBuf,
    /// Fit only FMIN:FMAX cycles/m (default: automatic).
    #[arg(long, value_name = "FMIN:FMAX", value_parser = parse_band)]
    band: Option<Band>,
    /// Sample spacing along x of a plain grid, m.
    #[arg(long, requires = "dy")]
    dx: Option<f64>,
    /// Sample spacing along y of a plain grid, m.
    #[arg(long, requires = "dx")]
    dy: Option<f64>,
    /// Taper applied before the transform.
    #[arg(long, value_enum, default_value = "hann")]
    window: WindowArg,
    /// Also draw the periodogram and the fit to this SVG.
    #[arg(long, value_name = "FILE.svg")]
    svg: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub(super) fn run(cmd: TerrainCommand, out: &mut dyn Write) -> Result<(), CliError> {
    match cmd {
        TerrainCommand::Generate(args) => generate(args, out),
        TerrainCommand::Fit(args) => fit(args, out),
    }
}

fn flag(flag: &'static str) -> impl Fn(terrain::TerrainError) -> CliError {
    move |e| CliError::Flag {
        flag,
        message: e.to_string(),
    }
}

#[derive(Serialize)]
struct GenerateSummary<'a> {
    file: &'a str,
    nx: usize,
    ny: usize,
    size_m: [f64; 2],
    hurst: f64,
    sigma: f64,
    band_per_m: Option<[f64; 2]>,
    seed: u64,
    rms_m: f64,
    expected_rms_m: f64,
}

fn generate(a: GenerateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let band = a.band.unwrap_or(Band::ALL);
    let params = FbmParams::new(a.hurst, a.sigma, band).map_err(|e| match e {
        terrain::TerrainError::Hurst { .. } => flag("--hurst")(e),
        _ => flag("--sigma")(e),
    })?;
    let grid = GridSpec::new(a.n.0, a.n.1, a.size.0, a.size.1).map_err(|e| match e {
        terrain::TerrainError::GridTooSmall { .. } => flag("--n")(e),
        _ => flag("--size")(e),
    })?;
    let mut map = terrain::generate(&params, &grid, a.seed);
    let clean_rms = map.rms();
    terrain::add_scan_defects(&mut map, a.noise, a.nodata, a.seed).map_err(|e| match e {
        terrain::TerrainError::NodataFraction { .. } => flag("--nodata")(e),
        _ => flag("--noise")(e),
    })?;
    io::write_asc(&a.output, &map)?;
    if let Some(svg) = &a.svg {
        let title = format!(
            "fBm terrain H = {}, σ = {}, seed {}",
            a.hurst, a.sigma, a.seed
        );
        plot::heightmap_svg(svg, &map, &title)?;
        eprintln!("wrote {}", svg.display());
    }
    let summary = GenerateSummary {
        file: &a.output.to_string_lossy(),
        nx: grid.nx,
        ny: grid.ny,
        size_m: [grid.lx, grid.ly],
        hurst: params.hurst,
        sigma: params.sigma,
        band_per_m: a.band.map(|b| [b.min_per_m, b.max_per_m]),
        seed: a.seed,
        rms_m: clean_rms,
        expected_rms_m: params.expected_variance(&grid).sqrt(),
    };
    if a.json {
        print_json(out, &summary)?;
    } else {
        writeln!(
            out,
            "wrote {}: {} x {} samples over {} x {} m, RMS height {:.2} mm (model {:.2} mm)",
            summary.file,
            grid.nx,
            grid.ny,
            grid.lx,
            grid.ly,
            summary.rms_m * 1e3,
            summary.expected_rms_m * 1e3
        )?;
    }
    Ok(())
}

#[derive(Serialize)]
struct FitSummary {
    hurst: f64,
    sigma: f64,
    hurst_ci: [f64; 2],
    sigma_ci: [f64; 2],
    band_per_m: [f64; 2],
    points: usize,
    r2: f64,
    nodata: usize,
    sigma_x: f64,
    sigma_y: f64,
    warnings: Vec<String>,
}

impl From<&FitReport> for FitSummary {
    fn from(r: &FitReport) -> Self {
        Self {
            hurst: r.hurst,
            sigma: r.sigma,
            hurst_ci: r.hurst_ci,
            sigma_ci: r.sigma_ci,
            band_per_m: [r.band.min_per_m, r.band.max_per_m],
            points: r.points,
            r2: r.r2,
            nodata: r.nodata,
            sigma_x: r.sigma_x,
            sigma_y: r.sigma_y,
            warnings: r.warnings.iter().map(|w| w.to_string()).collect(),
        }
    }
}

fn fit(a: FitArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let spacing = match (a.dx, a.dy) {
        (Some(dx), Some(dy)) => {
            for (name, v) in [("--dx", dx), ("--dy", dy)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(CliError::Flag {
                        flag: name,
                        message: format!("must be a spacing > 0 m, got {v}"),
                    });
                }
            }
            Some((dx, dy))
        }
        _ => None,
    };
    let map = io::read(&a.file, spacing)?;
    let options = FitOptions {
        band: a.band,
        window: match a.window {
            WindowArg::Hann => Window::Hann,
            WindowArg::None => Window::None,
        },
    };
    let report = terrain::fit(&map, &options).map_err(|source| CliError::Fit {
        path: a.file.display().to_string(),
        source,
    })?;
    if let Some(svg) = &a.svg {
        plot::psd_svg(svg, &report)?;
        eprintln!("wrote {}", svg.display());
    }
    let s = FitSummary::from(&report);
    if a.json {
        print_json(out, &s)?;
        return Ok(());
    }
    writeln!(out, "{}", a.file.display())?;
    writeln!(
        out,
        "  H      {:.3}   95% [{:.3}, {:.3}]",
        s.hurst, s.hurst_ci[0], s.hurst_ci[1]
    )?;
    writeln!(
        out,
        "  sigma  {:.4e}   95% [{:.4e}, {:.4e}]",
        s.sigma, s.sigma_ci[0], s.sigma_ci[1]
    )?;
    writeln!(
        out,
        "  band   {:.2} .. {:.2} cycles/m, {} points, R² {:.3}",
        s.band_per_m[0], s.band_per_m[1], s.points, s.r2
    )?;
    writeln!(
        out,
        "  sigma along x {:.4e}, along y {:.4e}",
        s.sigma_x, s.sigma_y
    )?;
    writeln!(out, "  NODATA filled: {}", s.nodata)?;
    for w in &s.warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}
