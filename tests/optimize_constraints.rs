//! Constraint handling with clarabel: the envelope projection (QP) and the quasi-static climb
//! figures (SOCP) against hand-derived answers; the argmin path on known optima.

use proptest::prelude::*;
use rover_opt::optimize::{
    Archive, ArchivePoint, Constraints, DesignSpace, Objectives, RESOLUTION, derived, dominates,
    dominates_on, feasible, hypervolume, nelder_mead, particle_swarm, project, slope_limit,
    step_limit,
};
use rover_opt::rover::{Joint, Preset, RoverParams, TyreLaw, TyreParams};
use rover_opt::sim::GRAVITY;

fn space() -> DesignSpace {
    DesignSpace {
        diameter: [0.04, 0.14],
        width: [0.02, 0.08],
        clearance: [0.03, 0.10],
        stiffness: [1000.0, 8000.0],
    }
}

fn params_with(mu: f64, torque: f64) -> (rover_opt::rover::Design, RoverParams) {
    let (d, mut p) = Preset::PaperD90.build(Joint::Free);
    p.wheel.tyre = TyreLaw::Fixed(TyreParams {
        longitudinal_stiffness: 50.0,
        lateral_stiffness: 500.0,
        mu_x: mu,
        mu_y: mu,
    });
    p.stall_torque = torque;
    (d, p)
}

fn com_height(d: &rover_opt::rover::Design, p: &RoverParams) -> f64 {
    let m = p.total_mass(d);
    let w = 4.0 * p.wheel.mass(d);
    ((m - w) * (d.clearance() + 0.5 * p.body_height) + w * d.wheel_diameter / 2.0) / m
}

#[test]
fn the_slope_limit_is_atan_mu_when_friction_binds() {
    for mu in [0.3, 0.6, 0.9] {
        let (d, p) = params_with(mu, 100.0);
        let theta = slope_limit(&d, &p).unwrap();
        assert!(
            (theta - f64::atan(mu)).abs() < 2e-4,
            "μ {mu}: {}° vs {}°",
            theta.to_degrees(),
            mu.atan().to_degrees()
        );
    }
}

#[test]
fn the_slope_limit_follows_the_stall_torque_and_the_tipping_line() {
    // Torque-bound: four wheels of radius R hold m g sin θ = 4 τ / R.
    let (d, p) = params_with(2.0, 0.1);
    let m = p.total_mass(&d);
    let expect = (4.0 * 0.1 / (0.045 * m * GRAVITY)).asin();
    let theta = slope_limit(&d, &p).unwrap();
    assert!((theta - expect).abs() < 2e-4, "{theta} vs {expect}");
    // Tipping-bound: with ample friction and torque the rover holds until the weight's line
    // passes the rear contacts, tan θ = (wheelbase/2) / h_com.
    let (d, p) = params_with(20.0, 100.0);
    let expect = (0.5 * p.wheelbase / com_height(&d, &p)).atan();
    let theta = slope_limit(&d, &p).unwrap();
    assert!((theta - expect).abs() < 2e-4, "{theta} vs {expect}");
}

#[test]
fn the_step_limit_needs_friction_and_grows_with_it() {
    let (d, p) = params_with(1e-6, 100.0);
    assert!(step_limit(&d, &p).unwrap() < 1e-3, "no friction, no step");
    let mut last = 0.0;
    for mu in [0.1, 0.2, 0.4, 0.6] {
        let (d, p) = params_with(mu, 100.0);
        let h = step_limit(&d, &p).unwrap();
        assert!(h > last, "μ {mu}: {h} after {last}");
        assert!(h < 0.045, "a step is below the axle");
        last = h;
    }
    // Ample friction and torque: almost the full radius.
    let (d, p) = params_with(50.0, 100.0);
    assert!(step_limit(&d, &p).unwrap() > 0.9 * 0.045);
    // A weak motor limits the step below what friction alone would allow.
    let (d, p) = params_with(0.6, 0.05);
    assert!(step_limit(&d, &p).unwrap() < last);
}

#[test]
fn projection_keeps_feasible_points_and_clips_one_violated_limit_exactly() {
    let (d, p) = Preset::PaperD90.build(Joint::Free);
    let s = space();
    let c = Constraints {
        mass: 10.0,
        envelope: [0.32, 0.32, 0.30],
    };
    let inside = s.normalise(&d);
    assert_eq!(project(&s, &p, &c, &inside).unwrap(), inside);
    // Only the length limit violated: wheelbase + D ≤ 0.30 clips D to 0.10 and nothing else.
    let c = Constraints {
        envelope: [0.30, 0.32, 0.30],
        ..c
    };
    let u = [0.9, 0.5, 0.9, 0.5];
    let v = project(&s, &p, &c, &u).unwrap();
    let expect_d = (0.10 - 0.04) / 0.10;
    assert!((v[0] - expect_d).abs() < 1e-6, "{v:?}");
    for i in 1..4 {
        assert!((v[i] - u[i]).abs() < 1e-6, "{v:?}");
    }
    let design = s.design(&v, Joint::Free);
    assert!(feasible(&design, &p, &c));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Projection lands in the envelope and bounds, and is no farther than any feasible point
    /// tried (nearest point of the polytope).
    #[test]
    fn projection_is_feasible_and_nearest(
        u in prop::array::uniform4(-0.5f64..1.5),
        l in 0.25f64..0.40, w in 0.27f64..0.40, h in 0.10f64..0.30,
        probe in prop::array::uniform4(0.0f64..1.0),
    ) {
        let (_, p) = Preset::PaperD90.build(Joint::Free);
        let s = space();
        let c = Constraints { mass: 100.0, envelope: [l, w, h] };
        let v = project(&s, &p, &c, &u).unwrap();
        let d = s.design(&v, Joint::Free);
        prop_assert!(s.contains(&d));
        prop_assert!(feasible(&d, &p, &c), "{:?} {:?}", derived(&d, &p), c);
        let probe_design = s.design(&probe, Joint::Free);
        if feasible(&probe_design, &p, &c) && probe_design.gear_offset > 0.0 {
            let dist = |a: &[f64]| a.iter().zip(&u).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
            prop_assert!(dist(&v) <= dist(&probe) + 1e-6);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// A design is built to the resolution: each value on its grid (or at a bound), no more
    /// than a step below the point it was asked at, and the same design again from its own
    /// normalised coordinates, so the search meets a design it has simulated as that design.
    #[test]
    fn designs_are_built_to_the_resolution_and_found_again_from_their_coordinates(
        u in prop::array::uniform4(0.0f64..1.0),
    ) {
        let s = space();
        let d = s.design(&u, Joint::Free);
        let values = [d.wheel_diameter, d.wheel_width, d.clearance(), d.radial_stiffness];
        let bounds = [s.diameter, s.width, s.clearance, s.stiffness];
        for i in 0..4 {
            if i == 2 && d.gear_offset == 0.0 {
                // No gear-unit offset: the clearance is the wheel's radius, D/2.
                prop_assert_eq!(d.clearance(), d.wheel_diameter / 2.0);
                continue;
            }
            let [lo, hi] = bounds[i];
            let asked = lo + u[i] * (hi - lo);
            let (v, step) = (values[i], RESOLUTION[i]);
            let on_grid = ((v / step).round() * step - v).abs() <= 1e-9 * step;
            prop_assert!(on_grid || v == lo || v == hi, "{i}: {v}");
            // The clearance is D/2 plus the offset, to rounding.
            // Up by at most the ten-thousandth of a step that keeps a value on the grid there.
            let up = 1e-4 * step + 1e-12;
            prop_assert!(v <= asked + up && v > asked - step, "{i}: {v} for {asked}");
        }
        let again = s.design(&s.normalise(&d), Joint::Free);
        prop_assert_eq!(again, d);
    }
}

#[test]
fn nelder_mead_and_the_swarm_find_a_known_optimum_through_the_cost_function_path() {
    // A shifted, scaled quadratic with its minimum inside the box, and Rosenbrock's valley.
    let target = [0.3, 0.7, 0.55, 0.2];
    let quad = |x: &[f64]| -> f64 {
        x.iter()
            .zip(&target)
            .enumerate()
            .map(|(i, (a, b))| (i + 1) as f64 * (a - b).powi(2))
            .sum()
    };
    let (x, fx) = nelder_mead(quad, &[0.5; 4], 0.2, 500, 1e-12).unwrap();
    for (a, b) in x.iter().zip(&target) {
        assert!((a - b).abs() < 1e-3, "{x:?}");
    }
    assert!(fx < 1e-6);
    let (x, _) = particle_swarm(quad, 4, 30, 200, 7).unwrap();
    for (a, b) in x.iter().zip(&target) {
        assert!((a - b).abs() < 0.02, "{x:?}");
    }
    // Seeded: the same seed gives the same answer.
    let again = particle_swarm(quad, 4, 30, 200, 7).unwrap().0;
    assert_eq!(x, again);
    let rosen = |x: &[f64]| {
        (1.0 - 2.0 * x[0]).powi(2) + 100.0 * (2.0 * x[1] - (2.0 * x[0]).powi(2)).powi(2)
    };
    let (x, _) = nelder_mead(rosen, &[0.1, 0.1], 0.1, 2000, 1e-14).unwrap();
    assert!(
        (x[0] - 0.5).abs() < 1e-3 && (x[1] - 0.5).abs() < 1e-3,
        "{x:?}"
    );
}

#[test]
fn the_epsilon_constraint_archive_recovers_a_known_front() {
    // Bi-objective test problem: maximise s(x) = x₀ and minimise m(x) = 1 + x₀² + x₁ (the
    // second variable only hurts). True front: x₁ = 0, m = 1 + s². ε-constraint sweep: the
    // best s under each mass budget.
    let mut archive = Archive::new();
    for (id, k) in (1..=8).enumerate() {
        let budget = 1.0 + (k as f64 / 8.0).powi(2);
        let f = |x: &[f64]| {
            let (a, b) = (x[0].clamp(0.0, 1.0), x[1].clamp(0.0, 1.0));
            let m = 1.0 + a * a + b;
            if m > budget { 1.0 + (m - budget) } else { -a }
        };
        let (x, _) = nelder_mead(f, &[0.2, 0.2], 0.2, 400, 1e-12).unwrap();
        let (a, b) = (x[0].clamp(0.0, 1.0), x[1].clamp(0.0, 1.0));
        archive.add(ArchivePoint {
            id,
            score: a,
            mass: 1.0 + a * a + b,
            energy: f64::NAN,
        });
    }
    let front = archive.front();
    assert!(front.len() >= 6, "{front:?}");
    for p in &front {
        assert!(
            (p.mass - (1.0 + p.score * p.score)).abs() < 2e-3,
            "{p:?} off the true front"
        );
    }
    // Hypervolume of the true front against (0, 2): ∫₀¹ (2 − 1 − s²) ds = 2/3, approached from below.
    let hv = hypervolume(&front, 2.0);
    assert!(hv > 0.5 && hv <= 2.0 / 3.0 + 1e-9, "{hv}");
}

proptest! {
    /// Fronts on two and three objectives over random points (coarse values, so ties occur):
    /// no front point is dominated, every other point is dominated or ties a front point, the
    /// three-objective front has every (score, mass) of the two-objective one and the same
    /// hypervolume, and an unmeasured energy (NaN) ranks after every measured one.
    #[test]
    fn fronts_on_two_and_three_objectives_are_the_non_dominated_sets(
        raw in prop::collection::vec((0u8..6, 0u8..8, prop::option::of(0u8..8)), 1..40)
    ) {
        let mut archive = Archive::new();
        for (id, &(s, m, e)) in raw.iter().enumerate() {
            archive.add(ArchivePoint {
                id,
                score: f64::from(s) / 5.0,
                mass: 3.0 + f64::from(m) / 10.0,
                energy: e.map_or(f64::NAN, |e| 5.0 + f64::from(e)),
            });
        }
        let all = archive.points();
        for objectives in [Objectives::SuccessMass, Objectives::SuccessMassEnergy] {
            let front = archive.front_on(objectives);
            let same = |p: &ArchivePoint, q: &ArchivePoint| {
                p.score == q.score
                    && p.mass == q.mass
                    && (!objectives.energy() || p.energy.total_cmp(&q.energy).is_eq())
            };
            for p in &front {
                prop_assert!(!all.iter().any(|q| dominates_on(q, p, objectives)), "{p:?}");
            }
            for q in all {
                prop_assert!(
                    front.iter().any(|p| p.id == q.id || same(p, q))
                        || all.iter().any(|p| dominates_on(p, q, objectives)),
                    "{q:?} neither on the front nor dominated"
                );
            }
            prop_assert!(front.windows(2).all(|w| w[0].mass <= w[1].mass));
        }
        let (two, three) = (archive.front(), archive.front_on(Objectives::SuccessMassEnergy));
        for p in &two {
            prop_assert!(three.iter().any(|q| q.score == p.score && q.mass == p.mass), "{p:?}");
            prop_assert!(!all.iter().any(|q| dominates(q, p)));
        }
        prop_assert_eq!(hypervolume(&two, 4.0).to_bits(), hypervolume(&three, 4.0).to_bits());
        // An unmeasured energy loses to any measured one at equal score and mass.
        let measured = ArchivePoint { id: 0, score: 0.5, mass: 3.0, energy: 50.0 };
        let unmeasured = ArchivePoint { energy: f64::NAN, id: 1, ..measured };
        prop_assert!(dominates_on(&measured, &unmeasured, Objectives::SuccessMassEnergy));
        prop_assert!(!dominates_on(&unmeasured, &measured, Objectives::SuccessMassEnergy));
    }
}
