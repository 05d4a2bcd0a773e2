//! rover-opt: traversability-driven design of planetary-rover wheels and bodies on fractal
//! terrain, after Yokokohji, Chaen & Yoshikawa (fBm terrain, Monte Carlo traversability).
//!
//! The library is the pipeline of `docs/design.md`, one module a stage. Where each of the
//! paper's equations lives:
//!
//! | paper | module |
//! | --- | --- |
//! | fBm spectrum and synthesis (§3.2, eqs 4–6) | [`terrain`] (`terrain/fbm.rs`) |
//! | periodogram of a scan (eq 8) and the (H, σ) regression (eq 7) | [`terrain`] (`terrain/spectrum.rs`, `terrain/fit/`) |
//! | wheel elements: deformation and normal force (§4.1, eqs 9–11) | [`rover`] (`rover/contact.rs`; the culls in `rover/cull.rs`, the element law in `rover/ground_law.rs`, the ray–surface search in `rover/surface.rs`) |
//! | tyre tangential forces, Gim–Nikravesh (eqs 12–19) | [`rover`] (`rover/tyre.rs`) |
//! | wheel on soil: Bekker–Wong, Janosi–Hanamoto, Wong–Reece (not in the paper; `docs/soil.md`) | [`rover`] (`rover/soil_law.rs`; the wheel's step `sim/soil_wheel.rs`, ruts `terrain/ruts.rs`, soils `terrain/soil.rs`, the rig `sim/rig.rs`) |
//! | body columns (eqs 20–22) | [`sim`] (`sim/body.rs`) |
//! | equations of motion, the two-half rover (eq 23) | [`sim`] (`sim/dynamics.rs`) |
//! | motor control (eq 24) | [`sim`] (`sim/dynamics.rs`, `control`) |
//! | the trial protocol (§5.3, Figure 17) and why a trial stopped | [`sim`] (`sim/trial.rs`) |
//! | Table 2's rover and its two wheels | [`rover`] (`rover/params.rs`) |
//! | success rates over many terrains (§5), intervals, σ sweeps | [`estimate`] |
//! | fitting the model to field trials (Table 4) | [`calibrate`], run by [`study`] |
//! | the design search and its Pareto archive | [`optimize`], run by [`study`] |
//! | study files, result files, journals | [`study`] |
//! | figures | [`plot`] |
//!
//! The command line is [`cli`]; names shared by files and flags are in [`names`].

#![warn(missing_docs)]
#![deny(clippy::float_cmp)]

/// Standard gravity, m/s²: at the crate root so that `rover` (soil's unit weight) and `sim`
/// (the rover's weight) share it without depending on each other.
pub const STANDARD_GRAVITY: f64 = 9.80665;

pub mod calibrate;
pub mod cli;
pub mod cluster;
pub mod estimate;
mod fnv;
mod fsutil;
pub mod names;
pub mod optimize;
pub mod plot;
pub mod rover;
pub mod sim;
pub mod study;
pub mod terrain;
