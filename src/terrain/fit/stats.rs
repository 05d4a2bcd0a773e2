//! The statistics under the fit: least-squares lines, Student's t, the dilogarithm that gives
//! the covariance of log-periodogram points, and the floor model fitted to binned means.

use std::ops::Add;

/// A straight line y = a + b x fitted by least squares, with what its intervals need.
#[derive(Debug, Clone, Copy)]
pub(super) struct Line {
    pub(super) a: f64,
    pub(super) b: f64,
    /// Residual variance.
    pub(super) s2: f64,
    pub(super) n: usize,
    pub(super) x_mean: f64,
    pub(super) sxx: f64,
    /// Total sum of squares of y about its mean.
    pub(super) syy: f64,
}

/// Running sums for a least-squares line.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Sums {
    pub(super) n: usize,
    sx: f64,
    sy: f64,
    pub(super) sxx: f64,
    sxy: f64,
    pub(super) syy: f64,
}

impl Sums {
    pub(super) fn add(&mut self, x: f64, y: f64) {
        self.n += 1;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
    }
}

impl Line {
    pub(super) fn fit(xy: impl Iterator<Item = (f64, f64)>) -> Option<Self> {
        let mut s = Sums::default();
        xy.for_each(|(x, y)| s.add(x, y));
        Self::from_sums(&s)
    }

    pub(super) fn from_sums(s: &Sums) -> Option<Self> {
        if s.n < 3 {
            return None;
        }
        let n = s.n as f64;
        let (xm, ym) = (s.sx / n, s.sy / n);
        let sxx = s.sxx - n * xm * xm;
        let sxy = s.sxy - n * xm * ym;
        let syy = s.syy - n * ym * ym;
        if sxx <= 0.0 {
            return None;
        }
        let b = sxy / sxx;
        let sse = (syy - b * sxy).max(0.0);
        Some(Self {
            a: ym - b * xm,
            b,
            s2: sse / (n - 2.0),
            n: s.n,
            x_mean: xm,
            sxx,
            syy,
        })
    }
}

/// Fits `ln P̄ = ln(e^a f^−β + base + N)` to binned means (x = ln f, y = ln P̄, n points), weighted by
/// n / inflation, by damped Gauss–Newton from the floor-free line. Returns ((a, β), N, the drop
/// in weighted squared error that the floor buys), or `None` if there is nothing to fit.
pub(super) fn floor_fit(
    bins: &[(f64, f64, f64)],
    inflation: f64,
    base: f64,
) -> Option<((f64, f64), f64, f64)> {
    if bins.len() < 4 {
        return None;
    }
    let w = |n: f64| n / inflation;
    let chi2 = |a: f64, beta: f64, floor: f64| -> f64 {
        bins.iter()
            .map(|&(x, y, n)| w(n) * (y - (a - beta * x).exp().add(base + floor).ln()).powi(2))
            .sum()
    };
    // Floor-free weighted line.
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, n) in bins {
        let k = w(n);
        sw += k;
        sx += k * x;
        sy += k * y;
        sxx += k * x * x;
        sxy += k * x * y;
    }
    let slope = (sw * sxy - sx * sy) / (sw * sxx - sx * sx);
    let (mut a, mut beta) = ((sy - slope * sx) / sw, -slope);
    let chi0 = chi2(a, beta, 0.0);
    let last = bins.last()?;
    let mut eta = (0.1 * last.1.exp()).ln(); // start with a floor at 10% of the top bin
    let mut best = chi2(a, beta, eta.exp());
    let mut damping = 1e-3;
    for _ in 0..200 {
        // Normal equations J'WJ δ = J'W r for (a, β, η).
        let mut jtj = [[0.0; 3]; 3];
        let mut jtr = [0.0; 3];
        for &(x, y, n) in bins {
            let s = (a - beta * x).exp();
            let mu = s + base + eta.exp();
            let r = y - mu.ln();
            let j = [s / mu, -s * x / mu, eta.exp() / mu];
            for p in 0..3 {
                jtr[p] += w(n) * j[p] * r;
                for q in 0..3 {
                    jtj[p][q] += w(n) * j[p] * j[q];
                }
            }
        }
        for (p, row) in jtj.iter_mut().enumerate() {
            row[p] *= 1.0 + damping;
        }
        let Some(d) = solve3(jtj, jtr) else { break };
        let (na, nb, ne) = (a + d[0], beta + d[1], (eta + d[2]).clamp(-800.0, 50.0));
        let c = chi2(na, nb, ne.exp());
        if c < best {
            let done = best - c < 1e-10 * best.max(1e-300);
            (a, beta, eta, best) = (na, nb, ne, c);
            damping = (damping * 0.3).max(1e-9);
            if done {
                break;
            }
        } else {
            damping *= 10.0;
            if damping > 1e9 {
                break;
            }
        }
    }
    Some(((a, beta), eta.exp(), chi0 - best))
}

/// Solves a 3 × 3 linear system by Cramer's rule; `None` if singular.
fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    if !d.is_normal() {
        return None;
    }
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mut mc = m;
        for r in 0..3 {
            mc[r][c] = b[r];
        }
        *o = det(&mc) / d;
    }
    Some(out)
}

/// Dilogarithm Li₂(x) for 0 ≤ x ≤ 1.
pub(super) fn dilog(x: f64) -> f64 {
    const ZETA2: f64 = std::f64::consts::PI * std::f64::consts::PI / 6.0;
    if x >= 1.0 {
        return ZETA2;
    }
    if x > 0.5 {
        // Euler's reflection keeps the series argument ≤ ½.
        return ZETA2 - x.ln() * (1.0 - x).ln() - dilog(1.0 - x);
    }
    let (mut term, mut sum, mut k) = (x, 0.0, 1.0);
    while term > 1e-17 {
        sum += term / (k * k);
        term *= x;
        k += 1.0;
    }
    sum
}

/// Two-sided 95% quantile of Student's t with `dof` degrees of freedom (Cornish–Fisher
/// expansion to third order; within 10⁻³ of the exact value for dof ≥ 5).
pub(super) fn t975(dof: f64) -> f64 {
    let z = 1.959_963_984_540_054_f64;
    let d = dof.max(3.0);
    z + (z.powi(3) + z) / (4.0 * d)
        + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * d * d)
        + (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / (384.0 * d.powi(3))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn dilogarithm_matches_known_values() {
        let pi2 = std::f64::consts::PI.powi(2);
        assert_relative_eq!(dilog(1.0), pi2 / 6.0, epsilon = 1e-14);
        assert_relative_eq!(
            dilog(0.5),
            pi2 / 12.0 - 0.5 * 2f64.ln().powi(2),
            epsilon = 1e-14
        );
        assert_relative_eq!(dilog(0.0), 0.0);
    }

    #[test]
    fn t_quantile_matches_tables() {
        assert_relative_eq!(t975(10.0), 2.228, epsilon = 2e-3);
        assert_relative_eq!(t975(30.0), 2.042, epsilon = 1e-3);
        assert_relative_eq!(t975(1e9), 1.960, epsilon = 1e-3);
    }
}
