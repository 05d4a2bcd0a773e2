//! `study --lattice N`: the search's front checked against an exhaustive lattice of the design
//! space on the same terrains. Every lattice design (N levels of each normalised variable × each
//! joint, the feasible ones, each distinct design once) gets the search's full trials on the
//! search's bank, screened as the search screens; the lattice's own front on (lower bound ↑,
//! mass ↓) is then matched against the designs the search simulated in full. A lattice design
//! is matched by a search design with a lower bound at least as high at a mass at most
//! [`MASS_TOLERANCE`] above its own: the search is continuous and the lattice coarse, so the
//! search may do better, and where it does worse, the lattice has found what it missed.

use std::fmt::Write as _;
use std::path::Path;

use super::journal::{Journal, Trials, key};
use super::search::{fingerprint, fresh_seed};
use super::search_front::relief;
use super::search_out::{DESIGN_HEADER, design_columns};
use super::search_result::{Evaluated, SearchResult};
use super::{Study, StudyError, search_params};
use crate::estimate::{Estimate, TerrainBank, TrialRunner};
use crate::optimize::{DIM, Reliability, Status, climb_capability, derived, feasible};
use crate::rover::Design;

/// How much heavier than a lattice design a search design may be and still match it: 1%,
/// about what one lattice step of the lightest variable (width, at 5 levels) changes the mass.
pub const MASS_TOLERANCE: f64 = 0.01;

/// Lattice designs run as one wave: enough trials to keep a machine's cores (or a cluster's
/// tasks) busy, few enough that an interruption loses minutes, not the whole check.
const WAVE_DESIGNS: usize = 32;

/// Levels per variable a lattice may have: 2 (the corners) to 9 (9⁴ × 2 = 13,122 designs).
pub const LEVELS: std::ops::RangeInclusive<usize> = 2..=9;

/// The lattice and what it says of the search's front.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeCheck {
    /// Levels of each normalised variable.
    pub levels: usize,
    /// Trials each simulated lattice design got (the search's full trials).
    pub trials: u64,
    /// Every feasible lattice design, in lattice order (`id` its index), screened or simulated.
    pub points: Vec<Evaluated>,
    /// The lattice's own front: indices into `points`, by mass ascending, each with the id of
    /// the lightest search design that matches it (none: the search missed it).
    pub front: Vec<(usize, Option<usize>)>,
    /// Each missed lattice-front design (index into `points`) on the front's fresh terrains,
    /// with the front's `final_trials`.
    pub fresh: Vec<(usize, Estimate)>,
    /// The axis the fronts are taken and matched on (the search's).
    pub reliability: Reliability,
}

impl LatticeCheck {
    /// The lattice-front designs no search design matches.
    pub fn unmatched(&self) -> impl Iterator<Item = &Evaluated> {
        self.front
            .iter()
            .filter(|(_, m)| m.is_none())
            .map(|&(i, _)| &self.points[i])
    }
}

/// Runs the lattice of `levels` levels for `r`, a search of `study` (at the effort `r` ran at),
/// with `runner`, journalling to `journal` (the search's own: a resumed run replays it).
pub fn lattice_check(
    study: &Study,
    r: &SearchResult,
    runner: &dyn TrialRunner,
    journal: Option<&Path>,
    levels: usize,
) -> Result<LatticeCheck, StudyError> {
    let spec = study
        .search
        .as_ref()
        .ok_or_else(|| StudyError::Search("the lattice check needs a [search] table".into()))?;
    if !LEVELS.contains(&levels) {
        return Err(StudyError::Search(format!(
            "--lattice {levels}: levels per variable must be in {}..={}",
            LEVELS.start(),
            LEVELS.end()
        )));
    }
    let params = search_params(study, spec);
    let bank = study.bank(study.robustness.terrain, study.sigma_scale(), 0.0);
    let n = r.effort.full_trials;
    let grid: Vec<f64> = (0..levels)
        .map(|i| i as f64 / (levels - 1) as f64)
        .collect();
    let mut designs: Vec<Design> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for &joint in &spec.joints {
        for index in 0..levels.pow(DIM as u32) {
            let mut u = [0.0; DIM];
            let mut rest = index;
            for v in u.iter_mut() {
                *v = grid[rest % levels];
                rest /= levels;
            }
            let d = spec.space.design(&u, joint);
            // Lattice points the clearance's floor (the hub) maps onto one design count once.
            if feasible(&d, &params, &spec.constraints) && seen.insert(key(&d, &bank, 1.0)) {
                designs.push(d);
            }
        }
    }
    let journal = Journal::open(journal, true, || fingerprint(study, &params, &bank, runner))?;
    let mut trials = Trials {
        journal,
        runner,
        params: &params,
    };
    let mut points = Vec::with_capacity(designs.len());
    let mut asks = Vec::new();
    for d in designs {
        let climb = climb_capability(&d, &params)?;
        let relief = relief(&bank, &d);
        // Screened as the search screens: a design that cannot hold itself on a step of the
        // relief its wheels meet is not simulated.
        let status = if climb.step < relief {
            Status::Screened
        } else {
            asks.push((d, &bank, 1.0, n));
            Status::Full
        };
        points.push(Evaluated {
            id: points.len(),
            design: d,
            derived: derived(&d, &params),
            climb,
            status,
            estimate: None,
            budget: spec.constraints.mass,
            relief,
        });
    }
    let missing: u64 = (asks.iter())
        .map(|(d, bank, scale, n)| {
            let have = trials.journal.done.get(&key(d, bank, *scale));
            n.saturating_sub(have.map_or(0, |v| v.len() as u64))
        })
        .sum();
    runner.phase("lattice check", Some(missing));
    // In waves, each journalled as it finishes: an interrupted check loses one wave at most.
    for wave in asks.chunks(WAVE_DESIGNS) {
        trials.prefetch(wave)?;
    }
    for p in points.iter_mut().filter(|p| p.status == Status::Full) {
        let outs = trials.first(&p.design, &bank, 1.0, n)?;
        p.estimate = Some(Estimate::from_outcomes(&outs, study.estimator.interval));
    }
    // On the search's own reliability axis: the success rate, or the mean free path.
    let rel = r.reliability.0;
    let scored = |e: &Evaluated| e.estimate.map(|x| (rel.bound(&x), e.derived.mass));
    let simulated: Vec<(usize, f64, f64)> = (points.iter())
        .filter_map(|e| scored(e).map(|(lb, m)| (e.id, lb, m)))
        .collect();
    let mut front: Vec<usize> = (simulated.iter())
        .filter(|&&(_, lb, m)| {
            !(simulated.iter()).any(|&(_, lb2, m2)| lb2 >= lb && m2 <= m && (lb2 > lb || m2 < m))
        })
        .map(|&(i, _, _)| i)
        .collect();
    front.sort_by(|&a, &b| points[a].derived.mass.total_cmp(&points[b].derived.mass));
    // The search's designs simulated in full, lightest first.
    let mut found: Vec<&Evaluated> = (r.designs.iter())
        .filter(|e| e.estimate.is_some_and(|x| x.trials >= n))
        .collect();
    found.sort_by(|a, b| a.derived.mass.total_cmp(&b.derived.mass));
    let front = front
        .into_iter()
        .map(|i| {
            let (lb, m) = scored(&points[i]).expect("front points were simulated");
            let by = found.iter().find(|e| {
                let (lb2, m2) = scored(e).expect("simulated");
                lb2 >= lb && m2 <= m * (1.0 + MASS_TOLERANCE)
            });
            (i, by.map(|e| e.id))
        })
        .collect::<Vec<_>>();
    // A miss on the search terrains is a place the search did not look; whether the design
    // there is better is a question for fresh terrains, as for the front.
    let fresh_bank = bank.reseeded(fresh_seed(study.estimator.seed));
    let missed: Vec<(Design, &TerrainBank, f64, u64)> = (front.iter())
        .filter(|(_, by)| by.is_none())
        .map(|&(i, _)| (points[i].design, &fresh_bank, 1.0, r.effort.final_trials))
        .collect();
    trials.prefetch(&missed)?;
    let mut fresh = Vec::new();
    for &(i, by) in &front {
        if by.is_none() {
            let outs = trials.first(&points[i].design, &fresh_bank, 1.0, r.effort.final_trials)?;
            fresh.push((i, Estimate::from_outcomes(&outs, study.estimator.interval)));
        }
    }
    Ok(LatticeCheck {
        levels,
        trials: n,
        fresh,
        points,
        front,
        reliability: rel,
    })
}

/// `lattice.csv`: every lattice design with its estimate, whether it is on the lattice's front,
/// and the search design that matches it there.
pub fn lattice_csv(check: &LatticeCheck) -> String {
    let mut s = format!(
        "id,{DESIGN_HEADER},status,successes,trials,lower_bound,energy_per_m_j,lattice_front,matched_by,fresh_successes,fresh_trials,fresh_lower_bound{}\n",
        match check.reliability {
            Reliability::Success => "",
            Reliability::MeanFreePath =>
                ",mean_free_path_lower_bound_m,fresh_mean_free_path_lower_bound_m",
        }
    );
    // The mean free path's bound of an estimate, as a column (none on success).
    let mfp = |x: Option<&Estimate>| match (check.reliability, x) {
        (Reliability::Success, _) => String::new(),
        (Reliability::MeanFreePath, Some(x)) => format!(",{:.4}", check.reliability.bound(x)),
        (Reliability::MeanFreePath, None) => ",".to_owned(),
    };
    for e in &check.points {
        let stats = match &e.estimate {
            Some(x) => format!(
                "{},{},{:.4},{:.4}",
                x.successes, x.trials, x.lower_bound, x.energy_per_metre
            ),
            None => ",,,".to_owned(),
        };
        let on_front = check.front.iter().find(|(i, _)| *i == e.id);
        let fresh_estimate = check.fresh.iter().find(|(i, _)| *i == e.id).map(|(_, x)| x);
        let fresh = match fresh_estimate {
            Some(x) => format!("{},{},{:.4}", x.successes, x.trials, x.lower_bound),
            None => ",,".to_owned(),
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}{}{}",
            e.id,
            design_columns(e),
            Status::name(e.status),
            stats,
            on_front.is_some(),
            on_front
                .and_then(|(_, m)| *m)
                .map_or(String::new(), |m| m.to_string()),
            fresh,
            mfp(e.estimate.as_ref()),
            mfp(fresh_estimate)
        );
    }
    s
}

/// The report's section on the lattice check: what was run, and the lattice's front with the
/// search design matching each of its designs.
pub(super) fn lattice_md(check: &LatticeCheck, r: &SearchResult) -> String {
    let simulated = check.points.iter().filter(|p| p.estimate.is_some()).count();
    let missed = check.unmatched().count();
    let label = |id: usize| match r.front.iter().position(|f| f.evaluated.id == id) {
        Some(i) => format!("{id} (F{})", i + 1),
        None => id.to_string(),
    };
    let mut s = format!(
        "## Lattice check\n\nThe front was checked against an exhaustive lattice of the space: \
         {} levels of each variable × each joint, {} feasible designs, {simulated} simulated \
         (the rest screened as the search screens) with the search's {} trials on its \
         terrains (`lattice.csv`). Of the {} designs on the lattice's own front (lower bound ↑, \
         mass ↓), {} {} matched by a design the search simulated in full: a lower bound at \
         least as high at a mass at most {:.0}% above.{}\n\n",
        check.levels,
        check.points.len(),
        check.trials,
        check.front.len(),
        check.front.len() - missed,
        if check.front.len() - missed == 1 {
            "is"
        } else {
            "are"
        },
        100.0 * MASS_TOLERANCE,
        match missed {
            0 => String::new(),
            1 => " The search missed the other: the lattice found a lighter design at that \
                  reliability."
                .to_owned(),
            m => format!(
                " The search missed the other {m}: the lattice found lighter designs at \
                 those reliabilities."
            ),
        }
    );
    s.push_str("| lattice design | joint | D [mm] | w [mm] | clearance [mm] | K_v [N/m] | mass [kg] | k/n | lower bound | matched by search design |\n");
    s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for &(i, by) in &check.front {
        let e = &check.points[i];
        let d = &e.design;
        let x = e.estimate.expect("front points were simulated");
        let [dm, wm, cm, k] = d.in_report_units();
        let _ = writeln!(
            s,
            "| {i} | {} | {dm:.1} | {wm:.1} | {cm:.1} | {k:.0} | {:.3} | {}/{} | {:.3} | {} |",
            d.joint.name(),
            e.derived.mass,
            x.successes,
            x.trials,
            check.reliability.bound(&x),
            by.map_or("**none**".to_owned(), label)
        );
    }
    s.push('\n');
    for (i, x) in &check.fresh {
        let bound = match check.reliability {
            Reliability::Success => format!("one-sided lower bound {:.3}", x.lower_bound),
            Reliability::MeanFreePath => format!(
                "mean free path one-sided lower bound {:.2} m",
                check.reliability.bound(x)
            ),
        };
        let _ = writeln!(
            s,
            "On the front's {} fresh terrains, missed lattice design {i} gets {}/{} (p̂ {:.2}, \
             {bound}).\n",
            x.trials, x.successes, x.trials, x.p_hat
        );
    }
    s
}
