//! rover-opt: traversability-driven design of planetary-rover wheels and bodies on fractal
//! terrain, after Yokokohji, Chaen & Yoshikawa (fBm terrain, Monte Carlo traversability).
//!
//! The library is organised as the pipeline of `docs/design.md`: [`terrain`] (height maps, fBm
//! synthesis and fitting, file formats) and [`plot`] (SVG figures); the binary's command line
//! lives in [`cli`].

#![warn(missing_docs)]
#![deny(clippy::float_cmp)]

pub mod calibrate;
pub mod cli;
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
