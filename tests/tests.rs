//! rover-opt's integration tests: one binary, one module per behaviour.

mod util;

mod calibrate;
mod cli_errors;
mod cluster;
mod estimate_hazard;
mod estimate_intervals;
mod estimate_trials;
mod figures;
mod optimize_constraints;

mod readers_fuzz;
mod sim_cli;
mod sim_convergence;
mod sim_failure_modes;
mod sim_flat_ground;
mod sim_golden;
mod sim_mobility;
mod sim_protocol;
mod soil_rig;
mod study_cases;
mod study_search;
mod terrain_cli;
mod terrain_fit;
mod terrain_io;
mod terrain_synthesis;
