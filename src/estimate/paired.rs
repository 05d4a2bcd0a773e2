//! Paired comparison of two designs on the same terrains.
//!
//! With common random numbers, trial k of design A and trial k of design B meet the same ground,
//! so their outcomes are correlated and the difference in success rate is known far better than
//! two independent estimates would allow. The interval is Newcombe's hybrid score interval for
//! paired proportions (Newcombe 1998, method 10), built from the two Wilson intervals and the
//! correlation φ of the 2 × 2 table; with φ = 0 it is his interval for independent samples
//! (method 10 of the companion paper), which [`Paired::unpaired_ci`] reports for contrast. The
//! test of "no difference" is McNemar's, exact: under H₀ the discordant trials split as
//! Binomial(b + c, ½).

use serde::Serialize;

use super::interval::{Method, interval};

/// The 2 × 2 table of two designs' outcomes on the same trials, and what it says.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Paired {
    /// Trials.
    pub n: u64,
    /// Both succeeded.
    pub both: u64,
    /// Only A succeeded.
    pub only_a: u64,
    /// Only B succeeded.
    pub only_b: u64,
    /// Neither succeeded.
    pub neither: u64,
    /// p̂_A − p̂_B.
    pub difference: f64,
    /// Interval of p_A − p_B from the paired table.
    pub ci: [f64; 2],
    /// Interval of p_A − p_B had the samples been independent (φ = 0): what common random
    /// numbers save.
    pub unpaired_ci: [f64; 2],
    /// Two-sided exact McNemar p-value of p_A = p_B.
    pub mcnemar_p: f64,
}

/// Compares success flags of designs A and B on the same trials, at two-sided `level`.
/// Panics if the slices differ in length or are empty.
pub fn paired(a: &[bool], b: &[bool], level: f64) -> Paired {
    assert!(
        a.len() == b.len() && !a.is_empty(),
        "paired comparison needs equal, non-empty samples"
    );
    let (mut both, mut only_a, mut only_b, mut neither) = (0u64, 0u64, 0u64, 0u64);
    for (&x, &y) in a.iter().zip(b) {
        match (x, y) {
            (true, true) => both += 1,
            (true, false) => only_a += 1,
            (false, true) => only_b += 1,
            (false, false) => neither += 1,
        }
    }
    let n = a.len() as u64;
    let (ka, kb) = (both + only_a, both + only_b);
    let (pa, pb) = (ka as f64 / n as f64, kb as f64 / n as f64);
    let ia = interval(ka, n, level, Method::Wilson);
    let ib = interval(kb, n, level, Method::Wilson);
    // φ of the table; zero when a margin is empty (the formula is then 0/0).
    let margins = [
        both + only_a,
        only_b + neither,
        both + only_b,
        only_a + neither,
    ];
    let phi = if margins.contains(&0) {
        0.0
    } else {
        let det = both as f64 * neither as f64 - only_a as f64 * only_b as f64;
        det / margins.iter().map(|&m| m as f64).product::<f64>().sqrt()
    };
    let newcombe = |phi: f64| {
        let (la, ua) = (pa - ia[0], ia[1] - pa);
        let (lb, ub) = (pb - ib[0], ib[1] - pb);
        let d = pa - pb;
        let lo = (la * la - 2.0 * phi * la * ub + ub * ub).max(0.0).sqrt();
        let hi = (ua * ua - 2.0 * phi * ua * lb + lb * lb).max(0.0).sqrt();
        [(d - lo).max(-1.0), (d + hi).min(1.0)]
    };
    Paired {
        n,
        both,
        only_a,
        only_b,
        neither,
        difference: pa - pb,
        ci: newcombe(phi),
        unpaired_ci: newcombe(0.0),
        mcnemar_p: mcnemar_exact(only_a, only_b),
    }
}

/// Two-sided exact McNemar p-value: twice the smaller binomial tail of the discordant split,
/// capped at 1.
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let m = b + c;
    if m == 0 {
        return 1.0;
    }
    let lo = b.min(c);
    // P(X ≤ lo) for X ~ Binomial(m, ½), term by term in log space (m can be thousands).
    let ln_half_m = m as f64 * 0.5f64.ln();
    let mut ln_choose = 0.0;
    let mut tail = 0.0;
    for i in 0..=lo {
        if i > 0 {
            ln_choose += ((m - i + 1) as f64).ln() - (i as f64).ln();
        }
        tail += (ln_choose + ln_half_m).exp();
    }
    (2.0 * tail).min(1.0)
}
