//! What holds a design back: the constraints and bounds it sits at. A front design at the mass
//! budget or the envelope is limited by it; one at a bound of the design space says the search
//! wanted to go beyond it (widen the space, or accept that it cannot).

use super::{Constraints, Derived, DesignSpace};
use crate::rover::Design;

/// How near a mass budget counts as at it: 0.5% of the budget.
const MASS_TOLERANCE: f64 = 0.005;

/// How near the envelope counts as at it, m.
const ENVELOPE_TOLERANCE_M: f64 = 1e-3;

/// How near a bound of the design space counts as at it: 0.5% of the variable's range.
const BOUND_TOLERANCE: f64 = 0.005;

/// One constraint or bound a design sits at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Limit {
    /// Within 0.5% below a mass budget, kg: the study's (`true`) or an ε-constraint budget of
    /// the search below it.
    Mass(f64, bool),
    /// Within 1 mm of the envelope's length (0), width (1) or height (2).
    Envelope(usize),
    /// Within 0.5% of its range from the lower (`false`) or upper (`true`) bound of variable
    /// 0–3 of the design space: D, w, clearance, K_v.
    Bound(usize, bool),
    /// The body as low as the hubs allow: clearance D/2 (no gear-unit offset).
    Hub,
}

impl Limit {
    /// As the report writes it: "mass budget 4.40 kg", "envelope length", "D max", ….
    pub fn name(&self) -> String {
        const VARIABLES: [&str; 4] = ["D", "w", "clearance", "K_v"];
        const AXES: [&str; 3] = ["length", "width", "height"];
        match *self {
            Limit::Mass(kg, true) => format!("mass budget {kg:.2} kg"),
            Limit::Mass(kg, false) => format!("ε budget {kg:.2} kg"),
            Limit::Envelope(i) => format!("envelope {}", AXES[i]),
            Limit::Bound(i, upper) => {
                format!("{} {}", VARIABLES[i], if upper { "max" } else { "min" })
            }
            Limit::Hub => "clearance at the hub".to_owned(),
        }
    }
}

/// The limits design `d` (derived figures `x`) sits at, in the order of [`Limit`]'s variants:
/// the study's constraints `c` and the search's ε budgets `budgets` (the study's among them
/// or not), the envelope, and the bounds of `space`.
pub fn limits(
    d: &Design,
    x: &Derived,
    space: &DesignSpace,
    c: &Constraints,
    budgets: &[f64],
) -> Vec<Limit> {
    let mut out = Vec::new();
    let near = |m: f64, b: f64| m <= b * (1.0 + 1e-9) && m >= b * (1.0 - MASS_TOLERANCE);
    if near(x.mass, c.mass) {
        out.push(Limit::Mass(c.mass, true));
    }
    let mut eps: Vec<f64> = (budgets.iter().copied())
        .filter(|&b| b < c.mass * (1.0 - MASS_TOLERANCE) && near(x.mass, b))
        .collect();
    eps.sort_by(f64::total_cmp);
    out.extend(eps.into_iter().map(|b| Limit::Mass(b, false)));
    for i in 0..3 {
        if x.size[i] >= c.envelope[i] - ENVELOPE_TOLERANCE_M {
            out.push(Limit::Envelope(i));
        }
    }
    let u = space.normalise(d);
    for (i, &v) in u.iter().enumerate() {
        if v <= BOUND_TOLERANCE {
            out.push(Limit::Bound(i, false));
        } else if v >= 1.0 - BOUND_TOLERANCE {
            out.push(Limit::Bound(i, true));
        }
    }
    if d.gear_offset <= super::MIN_GEAR_OFFSET + 1e-9 {
        out.push(Limit::Hub);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rover::{Joint, MassBreakdown};

    fn space() -> DesignSpace {
        DesignSpace {
            diameter: [0.03, 0.12],
            width: [0.01, 0.08],
            clearance: [0.02, 0.09],
            stiffness: [1500.0, 8000.0],
        }
    }

    fn derived(mass: f64, size: [f64; 3]) -> Derived {
        Derived {
            mass,
            breakdown: MassBreakdown::default(),
            size,
        }
    }

    /// A 120 mm wheel on a 200 mm wheelbase fills a 320 mm envelope and the space's top
    /// diameter; 10 mm wheels sit at the width's floor; 4.39 kg is within 0.5% of 4.40 kg;
    /// a 60 mm clearance over a 120 mm wheel leaves no gear offset.
    #[test]
    fn a_design_at_its_constraints_names_each() {
        let d = Design {
            wheel_diameter: 0.12,
            wheel_width: 0.01,
            gear_offset: 0.0,
            radial_stiffness: 5000.0,
            joint: Joint::Free,
        };
        let c = Constraints {
            mass: 4.40,
            envelope: [0.32, 0.32, 0.15],
        };
        let at = limits(
            &d,
            &derived(4.39, [0.32, 0.26, 0.12]),
            &space(),
            &c,
            &[3.9, 4.4],
        );
        assert_eq!(
            at,
            vec![
                Limit::Mass(4.40, true),
                Limit::Envelope(0),
                Limit::Bound(0, true),
                Limit::Bound(1, false),
                Limit::Hub
            ]
        );
        let names: Vec<String> = at.iter().map(Limit::name).collect();
        assert_eq!(
            names,
            [
                "mass budget 4.40 kg",
                "envelope length",
                "D max",
                "w min",
                "clearance at the hub"
            ]
        );
        // 2% under the budget and 3 mm inside the envelope: neither binds. At an ε budget of
        // the search, that one does.
        let free = Design {
            wheel_diameter: 0.1,
            wheel_width: 0.03,
            gear_offset: 0.01,
            ..d
        };
        assert!(
            limits(
                &free,
                &derived(4.31, [0.317, 0.28, 0.12]),
                &space(),
                &c,
                &[4.4]
            )
            .is_empty()
        );
        assert_eq!(
            limits(
                &free,
                &derived(3.89, [0.30, 0.28, 0.12]),
                &space(),
                &c,
                &[3.9, 4.4]
            ),
            vec![Limit::Mass(3.9, false)]
        );
    }
}
