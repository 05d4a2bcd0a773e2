//! Study files: the TOML schema, its validation into typed parameters, and the runs a study
//! asks for (the case table, the robustness sweep) with their result files.
//!
//! Every value is checked before anything runs or is written; an error names the file, the line,
//! the key, the value and what is allowed. Relative paths resolve against the study file.

mod calibrate;
mod calibrate_out;
mod calibration;
mod cases;
mod cases_result;
mod error;
mod html;
mod journal;
mod lattice;
mod load;
mod load_soil;
mod load_tables;
mod output;
mod report;
mod review;
mod robustness;
mod schema;
mod search;
mod search_front;
mod search_out;
mod search_result;
mod spec;

use load::Validator;

pub use crate::estimate::{Ask, Simulator, TrialRunner};
pub use error::{LoadError, StudyError};
pub use lattice::{
    LEVELS as LATTICE_LEVELS, LatticeCheck, MASS_TOLERANCE as LATTICE_MASS_TOLERANCE,
    lattice_check, lattice_csv,
};
pub use load::{load, parse};
pub use load_soil::read_soil_file;
pub use output::write_manifest;
pub use review::{Recommendation, recommend};
pub use spec::{
    CasesSpec, EstimatorSpec, MassModel, ReadingSpec, RobustnessSpec, RoverSpec, SearchEffort,
    SearchSpec, Study, TerrainSource, TerrainSpec,
};

pub use crate::optimize::Status;
pub use calibrate::{FieldSimulator, calibrate_spec, calibrate_with, problem, run_calibration};
pub use calibrate_out::{
    CalibrationReport, CellReport, ParameterReport, calibrated_toml, calibration_markdown,
    calibration_report, write_calibration,
};
pub use calibration::{CalibrateSpec, Included, Observed, Parameter, Target, read_observed_csv};
pub use cases::summary_json;
pub use cases::{planned_trials, run_cases, run_cases_on, write_cases};
pub use cases_result::{CaseResult, CasesResult, Reading};
pub use robustness::{
    RobustnessResult, RobustnessRow, margin_text, run_robustness, run_robustness_on,
    write_robustness,
};
pub use search::{fresh_seed, run_search};
pub use search_out::{designs_csv, pareto_csv, write_search};
pub use search_result::{Evaluated, FrontDesign, SearchResult};
pub use spec::search_params;
