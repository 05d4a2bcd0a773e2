//! Confidence intervals for a success probability from k successes in n trials.
//!
//! Wilson's score interval is the default (good coverage at the sample sizes a study affords,
//! never outside [0, 1]); Clopper–Pearson inverts the binomial tests exactly and always covers
//! at least the nominal level; Jeffreys takes the equal-tailed quantiles of the Beta(k + ½,
//! n − k + ½) posterior. The Wald interval p̂ ± z√(p̂(1−p̂)/n) is not offered: it collapses to a
//! point at k = 0 or n, exactly where a design review looks.

/// An interval method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Wilson score interval.
    Wilson,
    /// Clopper–Pearson ("exact") interval.
    ClopperPearson,
    /// Jeffreys (Bayesian, equal-tailed) interval.
    Jeffreys,
}

/// Two-sided interval for the success probability at confidence `level` in (0, 1).
/// Panics if `k > n` or `n == 0` (the caller's estimator never asks that).
pub fn interval(k: u64, n: u64, level: f64, method: Method) -> [f64; 2] {
    assert!(n > 0 && k <= n, "interval of {k} successes in {n} trials");
    let alpha = 1.0 - level;
    match method {
        Method::Wilson => wilson(k, n, normal_quantile(1.0 - alpha / 2.0)),
        Method::ClopperPearson => [
            if k == 0 {
                0.0
            } else {
                beta_quantile(alpha / 2.0, k as f64, (n - k + 1) as f64)
            },
            if k == n {
                1.0
            } else {
                beta_quantile(1.0 - alpha / 2.0, (k + 1) as f64, (n - k) as f64)
            },
        ],
        Method::Jeffreys => {
            let (a, b) = (k as f64 + 0.5, (n - k) as f64 + 0.5);
            [
                if k == 0 {
                    0.0
                } else {
                    beta_quantile(alpha / 2.0, a, b)
                },
                if k == n {
                    1.0
                } else {
                    beta_quantile(1.0 - alpha / 2.0, a, b)
                },
            ]
        }
    }
}

/// One-sided lower confidence bound at `level`: the lower end of the two-sided interval at
/// level 2·level − 1.
pub fn lower_bound(k: u64, n: u64, level: f64, method: Method) -> f64 {
    interval(k, n, 2.0 * level - 1.0, method)[0]
}

fn wilson(k: u64, n: u64, z: f64) -> [f64; 2] {
    let (n, p) = (n as f64, k as f64 / n as f64);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At k = 0 and k = n the ends are exactly 0 and 1 (rounding would leave 1e-17).
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if p >= 1.0 {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    [lo, hi]
}

/// Standard normal quantile (Acklam's rational approximation; relative error < 1.2e-9).
#[allow(clippy::excessive_precision)] // the published coefficients, as printed
pub fn normal_quantile(p: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0, "normal quantile of {p}");
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// P(X > x) for X ~ χ² with `df` degrees of freedom: the regularised upper incomplete gamma
/// Q(df/2, x/2), by its series below a + 1 and Lentz's continued fraction above.
pub fn chi2_sf(x: f64, df: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let (a, x) = (df / 2.0, x / 2.0);
    let front = (a * x.ln() - x - ln_gamma(a)).exp();
    if x < a + 1.0 {
        // P(a, x) = front/a · Σ xⁿ / ((a+1)…(a+n))
        let (mut term, mut sum) = (1.0 / a, 1.0 / a);
        for n in 1..500 {
            term *= x / (a + n as f64);
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (1.0 - front * sum).max(0.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..500 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        front * h
    }
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; ~1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised incomplete beta I_x(a, b) by Lentz's continued fraction.
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    // The fraction converges fast for x < (a + 1)/(a + b + 2); use the symmetry otherwise.
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    const TINY: f64 = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut f = d;
    for m in 1..500 {
        let m = m as f64;
        for num in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + num * d;
            d = if d.abs() < TINY { 1.0 / TINY } else { 1.0 / d };
            c = 1.0 + num / c;
            if c.abs() < TINY {
                c = TINY;
            }
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-15 {
            break;
        }
    }
    front * f / a
}

/// The `q` quantile of Beta(a, b), by bisection on I_x(a, b) (monotone, so always converges).
fn beta_quantile(q: f64, a: f64, b: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if incomplete_beta(mid, a, b) < q {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn known_values() {
        assert_relative_eq!(
            normal_quantile(0.975),
            1.959_963_984_540_054,
            epsilon = 1e-8
        );
        assert_relative_eq!(
            normal_quantile(0.001),
            -3.090_232_306_167_813,
            epsilon = 1e-8
        );
        assert_relative_eq!(normal_quantile(0.5), 0.0, epsilon = 1e-12);
        // Clopper–Pearson for 0 of 10: upper = 1 − 0.025^(1/10).
        let cp = interval(0, 10, 0.95, Method::ClopperPearson);
        assert_relative_eq!(cp[1], 1.0 - 0.025f64.powf(0.1), epsilon = 1e-10);
        assert_relative_eq!(cp[0], 0.0);
        // Clopper–Pearson for 10 of 10 mirrors it.
        let cp = interval(10, 10, 0.95, Method::ClopperPearson);
        assert_relative_eq!(cp[0], 0.025f64.powf(0.1), epsilon = 1e-10);
        // Wilson for 5 of 10 (hand computed): 0.5 ± 0.2634.
        let w = interval(5, 10, 0.95, Method::Wilson);
        assert_relative_eq!(w[0], 0.236_593, epsilon = 1e-5);
        assert_relative_eq!(w[1], 0.763_407, epsilon = 1e-5);
        // I_x(1, 1) = x; I_x(2, 1) = x².
        assert_relative_eq!(incomplete_beta(0.3, 1.0, 1.0), 0.3, epsilon = 1e-14);
        // χ²: two degrees of freedom is exp(−x/2) exactly; 3.841459 is the 95% point of one
        // (1.959964²), 11.070498 that of five (tables, e.g. Abramowitz & Stegun 26.8).
        for x in [0.1, 1.0, 2.9, 3.1, 10.0, 40.0] {
            assert_relative_eq!(chi2_sf(x, 2.0), (-x / 2.0).exp(), max_relative = 1e-12);
        }
        assert_relative_eq!(chi2_sf(3.841_459, 1.0), 0.05, epsilon = 1e-6);
        assert_relative_eq!(chi2_sf(11.070_498, 5.0), 0.05, epsilon = 1e-6);
        assert_relative_eq!(chi2_sf(0.0, 3.0), 1.0);
        assert_relative_eq!(incomplete_beta(0.3, 2.0, 1.0), 0.09, epsilon = 1e-14);
    }
}
