//! The rover: design variables, parameters and presets (paper §5.2, Table 2), the tyre–terrain
//! force law (§4.1, eqs 12–19) and the wheel–terrain normal contact (eqs 9–11). The multibody
//! dynamics (eq 23), the body contact (eqs 20–22) and the trial protocol are in [`crate::sim`].

mod contact;
mod cull;
mod ground_law;
mod mass;
mod params;
mod soil_law;
mod soil_tyre;
mod surface;
mod tyre;

pub use contact::{ContactCache, Section, WheelContactModel, WheelPose};
pub use ground_law::NormalLaw;
pub use mass::{MassBreakdown, Sizing, SizingError, mass_defaults};
pub use params::{
    DEFAULT_DISK_PITCH, Design, Joint, MAX_DISKS, MassLaw, Preset, RoverError, RoverParams,
    TABLE2_D60, TABLE2_D90, TyreLaw, WheelModel, keys, set,
};
pub use soil_law::{SoilForces, SoilSection, pressure};
pub use soil_tyre::{Carried, DiskTyre, TyreElement, TyreForce};
pub use tyre::{Rates, SectionLaw, Slip, TyreParams};
