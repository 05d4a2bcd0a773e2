//! `rover-opt simulate`: one trial, with its path and time histories, to see why a design
//! gets stuck.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::{CliError, parse_pair, print_json};
use crate::fsutil::write_atomic;
use crate::plot;
use crate::rover::{self, Joint, Preset};
use crate::sim::{Protocol, RoverModel, TracePoint, run_trial_with_ruts};
use crate::terrain::{self, Band, FbmParams, GridSpec, Ground, io};

/// A name parsed by its `FromStr` (one spelling for files and flags alike).
fn parse_name<T: std::str::FromStr<Err = crate::names::UnknownName>>(s: &str) -> Result<T, String> {
    s.parse()
        .map_err(|e: crate::names::UnknownName| e.to_string())
}

/// The `--set` help, listing the keys.
fn set_help() -> String {
    let keys: Vec<&str> = crate::rover::keys().collect();
    format!(
        "Override a parameter, SI units (e.g. wheel_diameter=0.1); repeatable. Keys: {}",
        keys.join(", ")
    )
}

/// `key=value`, the value a number in SI units.
fn parse_setting(s: &str) -> Result<(String, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not key=value"))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("`{v}` in `{s}` is not a number"))?;
    Ok((k.trim().to_owned(), v))
}

#[derive(Debug, Args)]
pub(super) struct SimulateArgs {
    /// The rover: paper-d90 or paper-d60 (the paper's rover with D = 90 or 60 mm wheels,
    /// Table 2).
    #[arg(long, value_parser = parse_name::<Preset>)]
    preset: Preset,
    /// Body joint: free (the halves roll about the centre link) or fixed (one rigid body).
    #[arg(long, value_parser = parse_name::<Joint>, default_value = "free")]
    joint: Joint,
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_setting, help = set_help())]
    settings: Vec<(String, f64)>,
    /// Terrain file (ESRI .asc); otherwise an fBm terrain from --hurst, --sigma and --seed.
    #[arg(long, value_name = "FILE.asc", conflicts_with_all = ["hurst", "sigma"])]
    terrain: Option<PathBuf>,
    /// Hurst exponent of a generated terrain, in (0, 1).
    #[arg(long, requires = "sigma", allow_negative_numbers = true)]
    hurst: Option<f64>,
    /// σ of a generated terrain (README's convention), > 0.
    #[arg(long, requires = "hurst", allow_negative_numbers = true)]
    sigma: Option<f64>,
    /// Seed: of the generated terrain and of the start pose.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Patch of a generated terrain, m: LX or LXxLY.
    #[arg(long, value_name = "LX[xLY]", default_value = "1", value_parser = parse_pair::<f64>)]
    size: (f64, f64),
    /// Samples of a generated terrain: NX or NXxNY.
    #[arg(long = "n", value_name = "NX[xNY]", default_value = "256", value_parser = parse_pair::<usize>)]
    n: (usize, usize),
    /// Write the time history as CSV.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
    /// Draw the path and time histories to this SVG.
    #[arg(long, value_name = "FILE.svg")]
    svg: Option<PathBuf>,
    #[command(flatten)]
    soil: super::rig::SoilArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Summary {
    /// The soil's name (`null`: rigid ground).
    soil: Option<String>,
    sinkage_m: f64,
    max_sinkage_m: f64,
    mean_slip: f64,
    outcome: &'static str,
    /// Why a stuck or timed-out run stopped (`null` otherwise).
    cause: Option<&'static str>,
    /// The last stuck window: mean body load (N), loaded wheels, slip of the loaded wheels.
    last_window: LastWindow,
    distance_m: f64,
    time_s: f64,
    energy_j: f64,
    energy_per_m_j: f64,
    peak_pitch_deg: f64,
    peak_roll_deg: f64,
    wheel_lift: f64,
    body_contact_s: f64,
    mass_kg: f64,
    clearance_m: f64,
    /// Disks across each wheel (no wider than the pitch, which a finer grid narrows).
    disks: usize,
}

#[derive(Serialize)]
struct LastWindow {
    body_load_n: f64,
    body_share_of_weight: f64,
    loaded_wheels: f64,
    slip: f64,
}

pub(super) fn run(a: SimulateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (preset, joint) = (a.preset, a.joint);
    let (mut design, mut params) = preset.build(joint);
    for (key, value) in &a.settings {
        rover::set(&mut design, &mut params, key, *value).map_err(|e| CliError::Flag {
            flag: "--set",
            message: e.to_string(),
        })?;
    }
    let map = terrain_map(&a)?;
    if !a.settings.iter().any(|(k, _)| k == "disk_pitch") {
        params.fit_disks_to_grid(map.dx().min(map.dy()));
    }
    let model = RoverModel::new(&design, &params);
    let soil = a.soil.soil()?;
    let ground = Ground::new(&map).with_soil(soil.as_ref().map(|s| s.1));
    let protocol = Protocol::default();
    let start = protocol.start_pose(&ground, a.seed, 0);
    let mut trace: Vec<TracePoint> = Vec::new();
    let (r, ruts) = run_trial_with_ruts(
        &model,
        &ground,
        start,
        &protocol,
        params.omega_desired,
        Some(&mut trace),
    )
    .map_err(CliError::Diverged)?;
    if let Some(path) = &a.trace {
        write_atomic(path, |w| write_trace(w, &trace)).map_err(|source| {
            CliError::Format(io::FormatError::Io {
                path: path.clone(),
                source,
            })
        })?;
    }
    if let Some(svg) = &a.svg {
        // The title says, for a stop, why (the reader's first question); the figure adds what
        // happened, when and where.
        let title = match r.cause {
            Some(c) => format!(
                "{} {} joint, stopped by {}",
                preset.name(),
                joint.name(),
                c.name()
            ),
            None => format!("{} {} joint", preset.name(), joint.name()),
        };
        plot::run_svg(
            svg,
            &map,
            ruts.as_ref().map(|r| r.map()),
            &trace,
            &r,
            protocol.goal_line(&map),
            &title,
        )?;
        eprintln!("wrote {}", svg.display());
    }
    let weight = model.mass() * crate::sim::GRAVITY;
    let s = Summary {
        soil: soil.map(|s| s.0),
        sinkage_m: r.mean_sinkage,
        max_sinkage_m: r.max_sinkage,
        mean_slip: r.mean_slip,
        outcome: r.outcome.name(),
        cause: r.cause.map(|c| c.name()),
        last_window: LastWindow {
            body_load_n: r.last_window.body_load,
            body_share_of_weight: r.last_window.body_load / weight,
            loaded_wheels: r.last_window.loaded_wheels,
            slip: r.last_window.slip,
        },
        distance_m: r.distance,
        time_s: r.time,
        energy_j: r.energy,
        energy_per_m_j: r.energy / r.distance.max(1e-9),
        peak_pitch_deg: r.peak_pitch.to_degrees(),
        peak_roll_deg: r.peak_roll.to_degrees(),
        wheel_lift: r.wheel_lift,
        body_contact_s: r.body_contact_time,
        mass_kg: model.mass(),
        clearance_m: design.clearance(),
        disks: model.wheel.disks(),
    };
    if a.json {
        print_json(out, &s)?;
    } else {
        writeln!(
            out,
            "{}: {:.3} m in {:.2} s, {:.2} J ({:.2} J/m); peak pitch {:.1}°, roll {:.1}°; wheels off the ground {:.1}% of the time; body contact {:.2} s",
            s.outcome,
            s.distance_m,
            s.time_s,
            s.energy_j,
            s.energy_per_m_j,
            s.peak_pitch_deg,
            s.peak_roll_deg,
            100.0 * s.wheel_lift,
            s.body_contact_s
        )?;
        if let Some(name) = &s.soil {
            writeln!(
                out,
                "on {name}: wheel sinkage {:.1} mm mean, {:.1} mm at most; slip {:.2} mean",
                1e3 * s.sinkage_m,
                1e3 * s.max_sinkage_m,
                s.mean_slip
            )?;
        }
        let w = &s.last_window;
        let why = match s.cause {
            Some(c) => format!("stopped by {c}: "),
            None => String::new(),
        };
        writeln!(
            out,
            "{why}over the last {:.1} s the body carried {:.0}% of the weight, {:.1} wheels were loaded, their slip {:.2}",
            protocol.stuck_window,
            100.0 * w.body_share_of_weight,
            w.loaded_wheels,
            w.slip
        )?;
    }
    Ok(())
}

/// The terrain to drive on: read (NODATA filled) or generated.
fn terrain_map(a: &SimulateArgs) -> Result<terrain::Heightmap, CliError> {
    if let Some(path) = &a.terrain {
        let mut map = io::read(path, None)?;
        terrain::fill_nodata(&mut map).map_err(|source| CliError::Fit {
            path: path.display().to_string(),
            source,
        })?;
        return Ok(map);
    }
    let (Some(h), Some(s)) = (a.hurst, a.sigma) else {
        return Err(CliError::Flag {
            flag: "--terrain",
            message: "give a terrain file, or --hurst and --sigma to generate one".into(),
        });
    };
    let params = FbmParams::new(h, s, Band::ALL).map_err(|e| CliError::Flag {
        flag: if matches!(e, terrain::TerrainError::Hurst { .. }) {
            "--hurst"
        } else {
            "--sigma"
        },
        message: e.to_string(),
    })?;
    let grid = GridSpec::new(a.n.0, a.n.1, a.size.0, a.size.1).map_err(|e| CliError::Flag {
        flag: "--n/--size",
        message: e.to_string(),
    })?;
    Ok(terrain::generate(&params, &grid, a.seed))
}

fn write_trace(w: &mut dyn Write, trace: &[TracePoint]) -> std::io::Result<()> {
    writeln!(
        w,
        "time_s,x_m,y_m,z_m,roll_deg,pitch_deg,speed_m_per_s,load_rl_n,load_rr_n,load_fl_n,load_fr_n,body_load_n"
    )?;
    for p in trace {
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            p.time,
            p.position[0],
            p.position[1],
            p.position[2],
            p.roll.to_degrees(),
            p.pitch.to_degrees(),
            p.speed,
            p.wheel_load[0],
            p.wheel_load[1],
            p.wheel_load[2],
            p.wheel_load[3],
            p.body_load
        )?;
    }
    Ok(())
}
