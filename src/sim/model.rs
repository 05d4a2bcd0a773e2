//! The assembled rover: mass properties of the two body halves, wheel and body contact points.
//!
//! Frames: the base is the rear half, its origin J on the roll axis (x forward, y left, z up)
//! at the body's mid-height, midway along it. The front half turns about the base x axis
//! through J by the joint angle φ (FREE) or not at all (FIXED).

use nalgebra::{Matrix3, Vector3};

use crate::rover::{Design, Joint, RoverParams, TyreParams, WheelContactModel};

/// Standard gravity, m/s² (the crate's one value, [`crate::STANDARD_GRAVITY`]).
pub const GRAVITY: f64 = crate::STANDARD_GRAVITY;

/// Mass properties of one rigid part: mass, CoM and inertia about the CoM (part frame).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Inertia {
    pub(crate) mass: f64,
    pub(crate) com: Vector3<f64>,
    pub(crate) inertia: Matrix3<f64>,
}

impl Inertia {
    fn box_(mass: f64, centre: Vector3<f64>, size: Vector3<f64>) -> Self {
        let (a, b, c) = (size.x * size.x, size.y * size.y, size.z * size.z);
        Self {
            mass,
            com: centre,
            inertia: Matrix3::from_diagonal(&Vector3::new(b + c, a + c, a + b)) * (mass / 12.0),
        }
    }

    fn point(mass: f64, at: Vector3<f64>) -> Self {
        Self {
            mass,
            com: at,
            inertia: Matrix3::zeros(),
        }
    }

    /// The combination of two parts (parallel-axis theorem).
    fn plus(self, o: Inertia) -> Self {
        let mass = self.mass + o.mass;
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let shift = |p: &Inertia| {
            let d = p.com - com;
            p.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass
        };
        Self {
            mass,
            com,
            inertia: shift(&self) + shift(&o),
        }
    }
}

/// Which half a part rides on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Half {
    Rear = 0,
    Front = 1,
}

/// A wheel: its half, its centre in that half's frame, and its order (RL, RR, FL, FR).
#[derive(Debug, Clone, Copy)]
pub(crate) struct WheelMount {
    pub(crate) half: Half,
    /// The wheel centre in its half's frame, m.
    pub(crate) centre_in_half: Vector3<f64>,
}

/// A body-contact sample point: vertical columns on the underside, longitudinal ones on the
/// end faces (eqs 20–21).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Column {
    pub(crate) half: Half,
    /// Where the column is in its half's frame, m.
    pub(crate) at_in_half: Vector3<f64>,
    /// `None` for a vertical column; for a longitudinal one, the outward face direction (±x).
    pub(crate) face: Option<f64>,
}

/// Everything the integrator needs, derived once from the design and parameters.
#[derive(Debug, Clone)]
pub struct RoverModel {
    pub(crate) joint: Joint,
    pub(crate) halves: [Inertia; 2],
    pub(crate) wheels: [WheelMount; 4],
    pub(crate) wheel: WheelContactModel,
    pub(crate) tyre: TyreParams,
    pub(crate) radius: f64,
    /// Spin inertia at the wheel including the motor's reflected rotor inertia, kg·m².
    pub(crate) spin_inertia: f64,
    pub(crate) columns: Vec<Column>,
    /// Per half, the box (centre, half-size; half frame) holding its columns.
    pub(crate) column_box: [(Vector3<f64>, Vector3<f64>); 2],
    /// Per half, the largest coordinate of its columns in the half's frame, m.
    pub(crate) column_reach: [f64; 2],
    /// Stiffness (N/m) and damping (N·s/m) of each vertical / longitudinal column.
    pub(crate) column_vertical: (f64, f64),
    pub(crate) column_longitudinal: (f64, f64),
    /// On soil: the underside area each vertical column stands for (m²), the width across
    /// its travel each column ploughs with (m), and the body's plate width (m, Bekker's b).
    pub(crate) column_area: f64,
    pub(crate) column_width: f64,
    pub(crate) plate_width: f64,
    /// The end-face area each longitudinal column stands for, m².
    pub(crate) face_area: f64,
    pub(crate) params: RoverParams,
    pub(crate) total_mass: f64,
}

/// Vertical columns per half: a grid this many along x and across y.
const COLUMNS_X: usize = 5;
const COLUMNS_Y: usize = 5;
/// Longitudinal columns per end face: across y and up z.
const FACE_Y: usize = 5;
const FACE_Z: usize = 3;

impl RoverModel {
    /// Assembles the model (design and parameters must already be validated).
    pub fn new(design: &Design, params: &RoverParams) -> Self {
        // A sized rover's halves and motors follow the design.
        let p = &params.for_design(design);
        let (l, w, h) = (p.body_length, p.body_width, p.body_height);
        // The underside, and the gear units' bottom, lie gear_offset above the wheel axes.
        let axle_z = -(design.gear_offset + h / 2.0);
        let wheel_mass = p.wheel.mass(design);
        let mount = |half, sx: f64, sy: f64| WheelMount {
            half,
            centre_in_half: Vector3::new(sx * p.wheelbase / 2.0, sy * p.track / 2.0, axle_z),
        };
        let wheels = [
            mount(Half::Rear, -1.0, 1.0),
            mount(Half::Rear, -1.0, -1.0),
            mount(Half::Front, 1.0, 1.0),
            mount(Half::Front, 1.0, -1.0),
        ];
        let half_body = |sx: f64| {
            Inertia::box_(
                p.half_mass,
                Vector3::new(sx * l / 4.0, 0.0, 0.0),
                Vector3::new(l / 2.0, w, h),
            )
        };
        let with_wheels = |body: Inertia, half| {
            wheels
                .iter()
                .filter(|m| m.half == half)
                .fold(body, |acc, m| {
                    acc.plus(Inertia::point(wheel_mass, m.centre_in_half))
                })
        };
        let rear = with_wheels(half_body(-1.0), Half::Rear)
            .plus(Inertia::point(p.link_mass, Vector3::zeros()));
        let front = with_wheels(half_body(1.0), Half::Front);
        let total_mass = p.total_mass(design);
        let nominal = total_mass * GRAVITY / 4.0;
        let wheel = WheelContactModel::new(
            design.wheel_diameter,
            design.wheel_width,
            p.disks_for(design.wheel_width),
            p.sectors,
            design.radial_stiffness,
            p.radial_damping,
            nominal,
        );
        let columns = Self::columns(p, -h / 2.0);
        let column_box = [Half::Rear, Half::Front].map(|half| {
            let (mut lo, mut hi) = (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(-f64::INFINITY),
            );
            for c in columns.iter().filter(|c| c.half == half) {
                lo = lo.inf(&c.at_in_half);
                hi = hi.sup(&c.at_in_half);
            }
            ((lo + hi) / 2.0, (hi - lo) / 2.0)
        });
        Self {
            joint: design.joint,
            halves: [rear, front],
            wheels,
            wheel,
            tyre: p.wheel.tyre(design),
            radius: design.wheel_diameter / 2.0,
            spin_inertia: p.wheel.spin_inertia(design) + p.gear_ratio.powi(2) * p.rotor_inertia,
            column_reach: [Half::Rear, Half::Front].map(|half| {
                (columns.iter().filter(|c| c.half == half))
                    .fold(0.0, |m: f64, c| m.max(c.at_in_half.amax()))
            }),
            columns,
            column_box,
            // Eq 20–21 as printed: every column that touches is a K_bv (K_bl) spring. Dividing
            // Table 2's value over the columns instead would make a body resting on one rock
            // top a 24 N/m spring that sinks through the rock under a tenth of the weight.
            column_vertical: (p.body_vertical_stiffness, p.body_vertical_damping),
            column_longitudinal: (p.body_longitudinal_stiffness, p.body_longitudinal_damping),
            column_area: (p.body_length / 2.0 / COLUMNS_X as f64)
                * (p.body_width / COLUMNS_Y as f64),
            column_width: p.body_width / COLUMNS_Y as f64,
            plate_width: p.body_width.min(p.body_length),
            face_area: (p.body_width / FACE_Y as f64) * (p.body_height / FACE_Z as f64),
            params: p.clone(),
            total_mass,
        }
    }

    fn columns(p: &RoverParams, under: f64) -> Vec<Column> {
        let (l, w, h) = (p.body_length, p.body_width, p.body_height);
        let mut out = Vec::new();
        let frac = |k: usize, n: usize| (k as f64 + 0.5) / n as f64 - 0.5;
        for (half, sx) in [(Half::Rear, -1.0), (Half::Front, 1.0)] {
            for i in 0..COLUMNS_X {
                for j in 0..COLUMNS_Y {
                    let x = sx * l / 4.0 + frac(i, COLUMNS_X) * l / 2.0;
                    out.push(Column {
                        half,
                        at_in_half: Vector3::new(x, frac(j, COLUMNS_Y) * w, under),
                        face: None,
                    });
                }
            }
            for j in 0..FACE_Y {
                for k in 0..FACE_Z {
                    out.push(Column {
                        half,
                        at_in_half: Vector3::new(
                            sx * l / 2.0,
                            frac(j, FACE_Y) * w,
                            under + (k as f64 + 0.5) / FACE_Z as f64 * h,
                        ),
                        face: Some(sx),
                    });
                }
            }
        }
        out
    }

    /// Total mass, kg.
    pub fn mass(&self) -> f64 {
        self.total_mass
    }

    /// Wheel radius, m.
    pub fn wheel_radius(&self) -> f64 {
        self.radius
    }
}
