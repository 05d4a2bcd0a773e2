//! Design search: the design space and its constraints, projection onto the envelope (a QP),
//! quasi-static climbing capability (SOCPs), argmin adapters, racing, the ε-constraint sweep
//! and the Pareto archive.
//!
//! This module knows designs, constraints and objectives; it never runs physics itself — the
//! study hands it an objective that does.

mod archive;
mod climb;
mod conic;
mod limits;
mod racing;
mod search;
mod sweep;

pub(crate) use archive::energy_key;
pub use archive::{Archive, ArchivePoint, Objectives, dominates, dominates_on, hypervolume};
pub use climb::{ClimbCapability, ClimbError, climb_capability, slope_limit, step_limit};
pub use limits::{Limit, limits};
pub use racing::{Raced, Racing, Reliability, Status, score};
pub use search::{SearchFailure, nelder_mead, particle_swarm, try_nelder_mead, try_particle_swarm};
pub use sweep::{
    LIGHT_START, Problem, Round, Setting, Stop, Sweep, budgets, epsilon_constraint, lightest_mass,
};

use clarabel::algebra::CscMatrix;
use conic::{NonnegativeConeT, Verdict};

use crate::rover::{Design, Joint, RoverParams};

/// Bounds of the continuous design variables, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignSpace {
    /// Wheel diameter D, m.
    pub diameter: [f64; 2],
    /// Wheel width w, m.
    pub width: [f64; 2],
    /// Road clearance c = D/2 + gear-unit offset, m.
    pub clearance: [f64; 2],
    /// Radial wheel stiffness K_v, N/m.
    pub stiffness: [f64; 2],
}

/// Size and mass limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constraints {
    /// Mass budget, kg.
    pub mass: f64,
    /// Stowage envelope: length (x), width (y), height (z), m.
    pub envelope: [f64; 3],
}

/// A design's derived figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// Total mass, kg.
    pub mass: f64,
    /// The mass part by part, and the drives' torque limit.
    pub breakdown: crate::rover::MassBreakdown,
    /// Length, width, height, m: max(body, wheelbase + D), max(body, track + w),
    /// max(D, c + body height).
    pub size: [f64; 3],
}

/// Number of continuous variables.
pub const DIM: usize = 4;

/// What a design is built to, in [`DesignSpace`]'s order: wheel diameter, width and
/// clearance to 0.1 mm, radial stiffness to 1 N/m (the report's own figures).
pub const RESOLUTION: [f64; DIM] = [1e-4, 1e-4, 1e-4, 1.0];

/// Smallest gear-unit offset above the axle, m: the gear unit must not hang below the hub.
pub const MIN_GEAR_OFFSET: f64 = 0.0;

impl DesignSpace {
    fn bounds(&self) -> [[f64; 2]; DIM] {
        [self.diameter, self.width, self.clearance, self.stiffness]
    }

    /// The design at normalised coordinates `u` ∈ [0, 1]⁴ (clamped), with `joint`, built to
    /// [`RESOLUTION`]: each value rounded down onto its grid (or left at its bound), so
    /// that a design inside the envelope and the budget stays inside (each limit grows with
    /// D, w and c), and two points of the search closer than a drawing states a wheel are one
    /// design, simulated once. (Unrounded, `mars_gravel`'s front held one design twice, its
    /// values 10⁻¹⁶ apart, each with its own trials: 2026-12-24.)
    pub fn design(&self, u: &[f64], joint: Joint) -> Design {
        let b = self.bounds();
        let v: Vec<f64> = (0..DIM)
            .map(|i| {
                let x = b[i][0] + u[i].clamp(0.0, 1.0) * (b[i][1] - b[i][0]);
                // A ten-thousandth of a step up first (10 nm, 10⁻⁴ N/m): a value on the grid but
                // for rounding stays there, a design normalised again as well as one the
                // envelope's projection left a nanometre inside its limit (the interior-point
                // solver's margin), which lies on the grid where the limit does.
                let steps = (x / RESOLUTION[i] + 1e-4).floor();
                (steps * RESOLUTION[i]).clamp(b[i][0], b[i][1])
            })
            .collect();
        Design {
            wheel_diameter: v[0],
            wheel_width: v[1],
            gear_offset: (v[2] - v[0] / 2.0).max(MIN_GEAR_OFFSET),
            radial_stiffness: v[3],
            joint,
        }
    }

    /// Normalised coordinates of `d`.
    pub fn normalise(&self, d: &Design) -> [f64; DIM] {
        let v = [
            d.wheel_diameter,
            d.wheel_width,
            d.clearance(),
            d.radial_stiffness,
        ];
        let b = self.bounds();
        std::array::from_fn(|i| (v[i] - b[i][0]) / (b[i][1] - b[i][0]))
    }

    /// True if `d` lies in the bounds (to rounding).
    pub fn contains(&self, d: &Design) -> bool {
        self.normalise(d)
            .iter()
            .all(|&u| (-1e-9..=1.0 + 1e-9).contains(&u))
    }
}

/// Mass and size of `d` with `params`.
pub fn derived(d: &Design, params: &RoverParams) -> Derived {
    let breakdown = params.mass_breakdown(d);
    Derived {
        mass: breakdown.total_kg,
        breakdown,
        size: [
            params.body_length.max(params.wheelbase + d.wheel_diameter),
            params.body_width.max(params.track + d.wheel_width),
            d.wheel_diameter.max(d.clearance() + params.body_height),
        ],
    }
}

/// True if `d` meets the mass budget and the envelope (to 1e-9 relative).
pub fn feasible(d: &Design, params: &RoverParams, c: &Constraints) -> bool {
    let x = derived(d, params);
    let tol = 1.0 + 1e-9;
    x.mass <= c.mass * tol && (0..3).all(|i| x.size[i] <= c.envelope[i] * tol)
}

/// Why a projection failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProjectError {
    /// No design in the bounds fits the envelope.
    #[error("no design within the bounds fits the envelope {envelope:?} m")]
    Empty {
        /// The envelope.
        envelope: [f64; 3],
    },
}

/// The linear constraints of the envelope and the bounds in normalised coordinates, as rows
/// `a · u ≤ b`.
fn envelope_rows(
    space: &DesignSpace,
    params: &RoverParams,
    c: &Constraints,
) -> Vec<([f64; 4], f64)> {
    let b = space.bounds();
    let span: [f64; 4] = std::array::from_fn(|i| b[i][1] - b[i][0]);
    let lo: [f64; 4] = std::array::from_fn(|i| b[i][0]);
    // A physical row a·v ≤ r becomes (a ⊙ span)·u ≤ r − a·lo.
    let row = |a: [f64; 4], r: f64| {
        let au: [f64; 4] = std::array::from_fn(|i| a[i] * span[i]);
        let offset: f64 = (0..4).map(|i| a[i] * lo[i]).sum();
        (au, r - offset)
    };
    let [l, w, h] = c.envelope;
    let mut rows = vec![
        row([1.0, 0.0, 0.0, 0.0], l - params.wheelbase), // wheelbase + D ≤ L
        row([0.0, 1.0, 0.0, 0.0], w - params.track),     // track + w ≤ W
        row([1.0, 0.0, 0.0, 0.0], h),                    // D ≤ H
        row([0.0, 0.0, 1.0, 0.0], h - params.body_height), // c + body height ≤ H
        row([0.5, 0.0, -1.0, 0.0], -MIN_GEAR_OFFSET),    // D/2 + offset_min ≤ c
    ];
    for i in 0..4 {
        let mut a = [0.0; 4];
        a[i] = 1.0;
        rows.push((a, 1.0));
        a[i] = -1.0;
        rows.push((a, 0.0));
    }
    rows
}

/// Projects normalised `u` onto the designs that fit the envelope within the bounds: the
/// nearest point (Euclidean, normalised coordinates) of that polytope, by a small QP (clarabel).
/// The mass budget is not part of it (mass is bilinear in D and w); the caller checks it.
pub fn project(
    space: &DesignSpace,
    params: &RoverParams,
    c: &Constraints,
    u: &[f64],
) -> Result<[f64; DIM], ProjectError> {
    if params.body_length > c.envelope[0] || params.body_width > c.envelope[1] {
        return Err(ProjectError::Empty {
            envelope: c.envelope,
        });
    }
    let rows = envelope_rows(space, params, c);
    // Already inside: no solve, and the point is returned bit for bit.
    if rows
        .iter()
        .all(|(a, b)| (0..4).map(|i| a[i] * u[i]).sum::<f64>() <= *b)
    {
        return Ok(std::array::from_fn(|i| u[i]));
    }
    // min ½‖v − u‖²  s.t.  A v + s = b, s ≥ 0.
    let p = CscMatrix::identity(DIM);
    let q: Vec<f64> = u.iter().map(|x| -x).collect();
    let dense: Vec<Vec<f64>> = rows.iter().map(|(a, _)| a.to_vec()).collect();
    let b: Vec<f64> = rows.iter().map(|(_, b)| *b).collect();
    match conic::solve(Some(&p), &q, &dense, &b, &[NonnegativeConeT(rows.len())]) {
        // Clip the interior-point solution's rounding onto the bounds.
        Verdict::Solved(x) => Ok(std::array::from_fn(|i| x[i].clamp(0.0, 1.0))),
        Verdict::Infeasible | Verdict::Stopped(_) => Err(ProjectError::Empty {
            envelope: c.envelope,
        }),
    }
}
