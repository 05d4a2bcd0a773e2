//! Statistics of traversability: confidence intervals for success probabilities. (The Monte
//! Carlo estimator over a terrain bank, sequential stopping, paired comparisons and the
//! robustness sweep are not built yet.)

mod interval;

pub use interval::{Method, interval, lower_bound, normal_quantile};
