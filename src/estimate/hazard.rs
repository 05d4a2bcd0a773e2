//! Mission-scale reliability: the rate of immobilisations per metre of travel, from trials
//! that each end in an immobilisation (an event at the distance reached) or not (censored at
//! the distance covered), under a constant-hazard (exponential) model.
//!
//! With d events over a total exposure of T metres the rate's estimate is λ̂ = d/T, and its
//! exact (Garwood) interval treats d as Poisson with mean λT:
//!
//! ```text
//! λ_lo = χ²_{α/2}(2d) / 2T,   λ_hi = χ²_{1−α/2}(2d + 2) / 2T   (λ_lo = 0 when d = 0)
//! ```
//!
//! the interval of a time-terminated reliability test. From it follow the mean distance
//! between immobilisations 1/λ and the chance of covering a traverse of L metres, e^(−λL),
//! each with the interval mapped through. [`kaplan_meier`] is the model-free check on the
//! same data.

use serde::Serialize;

use super::interval::chi2_sf;
use crate::sim::{Outcome, TrialOutcome};

/// One trial as survival data: how far it went, and whether it ended immobilised there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Traverse {
    /// Distance covered, m (≥ 0).
    pub distance: f64,
    /// Immobilised at `distance` (true), or still mobile there (false: censored).
    pub immobilised: bool,
}

impl Traverse {
    /// A trial's traverse. Stuck, tipped and timed-out trials are immobilisations where they
    /// stopped; a rover that crossed, or that drove off the side of the patch (an edge of
    /// the simulated ground, not of the mission's), was still mobile where it ended.
    pub fn of(o: &TrialOutcome) -> Self {
        Self {
            distance: o.distance.max(0.0),
            immobilised: matches!(
                o.outcome,
                Outcome::Stuck | Outcome::Tipped | Outcome::Timeout
            ),
        }
    }
}

/// The immobilisation rate per metre, with its exact interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Hazard {
    /// Immobilisations d.
    pub events: u64,
    /// Metres travelled in all, T.
    pub exposure_m: f64,
    /// d / T, per metre.
    pub rate_per_m: f64,
    /// Two-sided exact interval on the rate at `level`, per metre.
    pub rate_ci_per_m: [f64; 2],
    /// Confidence level of the interval.
    pub level: f64,
}

impl Hazard {
    /// The rate from traverses, with a two-sided interval at `level` (in (0, 1)). `None`
    /// when nothing was travelled.
    pub fn from_traverses(traverses: &[Traverse], level: f64) -> Option<Self> {
        let exposure: f64 = traverses.iter().map(|t| t.distance).sum();
        let d = traverses.iter().filter(|t| t.immobilised).count() as u64;
        Self::from_counts(d, exposure, level)
    }

    /// The rate from `d` immobilisations over `exposure` metres. `None` when nothing was
    /// travelled.
    pub fn from_counts(d: u64, exposure: f64, level: f64) -> Option<Self> {
        if exposure <= 0.0 {
            return None;
        }
        let alpha = 1.0 - level;
        let lo = if d == 0 {
            0.0
        } else {
            chi2_quantile(0.5 * alpha, 2.0 * d as f64) / (2.0 * exposure)
        };
        let hi = chi2_quantile(1.0 - 0.5 * alpha, 2.0 * d as f64 + 2.0) / (2.0 * exposure);
        Some(Self {
            events: d,
            exposure_m: exposure,
            rate_per_m: d as f64 / exposure,
            rate_ci_per_m: [lo, hi],
            level,
        })
    }

    /// The rate from trial outcomes ([`Traverse::of`]).
    pub fn from_outcomes<'a>(
        outcomes: impl IntoIterator<Item = &'a TrialOutcome>,
        level: f64,
    ) -> Option<Self> {
        let t: Vec<Traverse> = outcomes.into_iter().map(Traverse::of).collect();
        Self::from_traverses(&t, level)
    }

    /// Mean distance between immobilisations 1/λ, m, and its interval (infinite above when
    /// no immobilisation was seen).
    pub fn mean_free_path_m(&self) -> (f64, [f64; 2]) {
        let inv = |r: f64| if r > 0.0 { 1.0 / r } else { f64::INFINITY };
        (
            inv(self.rate_per_m),
            [inv(self.rate_ci_per_m[1]), inv(self.rate_ci_per_m[0])],
        )
    }

    /// The one-sided upper confidence bound on the rate at `level`, per metre:
    /// χ²_level(2d + 2) / 2T (the rule of three, −ln(1 − level)/T, when d = 0).
    pub fn rate_upper_bound_per_m(&self) -> f64 {
        chi2_quantile(self.level, 2.0 * self.events as f64 + 2.0) / (2.0 * self.exposure_m)
    }

    /// The one-sided lower confidence bound on the mean distance between immobilisations at
    /// `level`, m: 1 / [`Hazard::rate_upper_bound_per_m`]. Finite even with no immobilisation
    /// (it grows with the metres travelled), so it ranks designs that never stuck.
    pub fn mean_free_path_lower_bound_m(&self) -> f64 {
        1.0 / self.rate_upper_bound_per_m()
    }

    /// The chance of covering `length` metres without an immobilisation, e^(−λL), and its
    /// interval.
    pub fn p_traverse(&self, length: f64) -> (f64, [f64; 2]) {
        let p = |r: f64| (-r * length).exp();
        (
            p(self.rate_per_m),
            [p(self.rate_ci_per_m[1]), p(self.rate_ci_per_m[0])],
        )
    }
}

/// The χ² quantile: x with P(X ≤ x) = `p` for `df` degrees of freedom, by bisection on
/// [`chi2_sf`] (monotone; 200 halvings reach the last bit).
pub fn chi2_quantile(p: f64, df: f64) -> f64 {
    let target = 1.0 - p;
    let mut hi = df.max(1.0);
    while chi2_sf(hi, df) > target {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_sf(mid, df) > target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The Kaplan–Meier estimate of the chance of still being mobile after `length` metres: the
/// product over immobilisations at distances ≤ `length` of (1 − deaths / at risk). Ties of an
/// immobilisation and a censoring count the censored trial as at risk (the usual convention).
pub fn kaplan_meier(traverses: &[Traverse], length: f64) -> f64 {
    let mut sorted: Vec<Traverse> = traverses.to_vec();
    // Events before censorings at the same distance.
    sorted.sort_by(|a, b| {
        a.distance
            .total_cmp(&b.distance)
            .then(b.immobilised.cmp(&a.immobilised))
    });
    let mut at_risk = sorted.len() as f64;
    let mut survival = 1.0;
    let mut i = 0;
    while i < sorted.len() && sorted[i].distance <= length {
        let x = sorted[i].distance;
        let (mut deaths, mut leaving) = (0.0, 0.0);
        while i < sorted.len() && sorted[i].distance.to_bits() == x.to_bits() {
            if sorted[i].immobilised {
                deaths += 1.0;
            }
            leaving += 1.0;
            i += 1;
        }
        if deaths > 0.0 {
            survival *= 1.0 - deaths / at_risk;
        }
        at_risk -= leaving;
    }
    survival
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_quantiles_match_tables() {
        // Abramowitz & Stegun table 26.8: χ²₀.₉₇₅(2) = 7.3778, χ²₀.₀₂₅(10) = 3.2470,
        // χ²₀.₉₇₅(10) = 20.483.
        for (p, df, x) in [
            (0.975, 2.0, 7.3778),
            (0.025, 10.0, 3.2470),
            (0.975, 10.0, 20.483),
        ] {
            let q = chi2_quantile(p, df);
            assert!((q - x).abs() < 5e-4 * x, "χ²_{p}({df}) = {q}, table {x}");
        }
        // χ²(2) is exponential with mean 2: x = −2 ln(1 − p) exactly.
        assert!((chi2_quantile(0.9, 2.0) + 2.0 * 0.1_f64.ln()).abs() < 1e-10);
    }

    #[test]
    fn no_event_gives_a_zero_lower_bound_and_the_rule_of_three() {
        let t = vec![
            Traverse {
                distance: 1.0,
                immobilised: false,
            };
            100
        ];
        let h = Hazard::from_traverses(&t, 0.95).unwrap();
        assert_eq!(h.rate_ci_per_m[0].to_bits(), 0f64.to_bits());
        // χ²₀.₉₇₅(2)/2T = −ln(0.025)/T = 3.689/100.
        assert!((h.rate_ci_per_m[1] - 0.025_f64.ln().abs() / 100.0).abs() < 1e-9);
        assert!(h.mean_free_path_m().1[1].is_infinite());
    }

    #[test]
    fn kaplan_meier_on_a_hand_worked_case() {
        // Events at 1 and 3, censored at 2 and 4: S(3) = (1 − 1/4)(1 − 1/2) = 0.375.
        let t = [(1.0, true), (2.0, false), (3.0, true), (4.0, false)].map(|(d, e)| Traverse {
            distance: d,
            immobilised: e,
        });
        assert!((kaplan_meier(&t, 3.0) - 0.375).abs() < 1e-15);
        assert!((kaplan_meier(&t, 0.5) - 1.0).abs() < 1e-15);
    }
}
