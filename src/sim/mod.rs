//! Time stepping of the rover on a terrain (paper §4.3, eq 23; §5.3).

mod dynamics;
mod model;

pub use dynamics::{Diverged, Scratch, State, StepReport, step};
pub use model::{GRAVITY, RoverModel};
