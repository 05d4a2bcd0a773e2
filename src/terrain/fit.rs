//! Identification of (H, σ) from a height map: paper §3.3, eq 7, done as a metrologist would.
//!
//! 1. NODATA is filled harmonically ([`fill_nodata`]) and a least-squares plane removed.
//! 2. The periodogram of the tapered heights is taken per bin (one bin of each conjugate pair).
//! 3. Within a band — automatic, or given — `ln Ŝ + γ` is regressed on `ln |f|` over the raw
//!    periodogram points. Each point is exponentially distributed about its mean, so
//!    `E ln Ŝ = ln S − γ` (Euler's γ) and the regression is unbiased after adding γ; equal-weight
//!    log bins would instead let the few points of a flat roll-off steer the slope.
//! 4. The taper's leakage (exact for a periodic field: a 3 × 3 convolution of the spectrum), the
//!    smoothing of filled samples and any white floor are divided out of each point's expected
//!    power with the current fit, iterated to convergence.
//! 5. Intervals use the residual variance, inflated by the correlation that the taper induces
//!    between neighbouring bins: for bins of squared coherence r, cov(ln Ŝ₁, ln Ŝ₂) = Li₂(r).
//!
//! The automatic band starts three bins above DC (the plane removal and taper disturb the
//! lowest ones) and ends at the inscribed Nyquist circle, or, when the spectrum flattens into a
//! white noise or quantisation floor, where the fitted law falls to ten times that floor.

use std::fmt;
use std::ops::Add;

use super::spectrum::{Periodogram, PsdPoint, Window};
use super::{Band, Heightmap, TerrainError, fill_nodata};

/// Euler–Mascheroni constant: the mean of −ln of a unit exponential variable.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;
/// Fewest periodogram points a fit accepts.
const MIN_POINTS: usize = 20;
/// The automatic band starts this many bins above DC.
const LOW_BINS: f64 = 3.0;
/// Leakage is corrected below this many bins from DC; above it, it is under 10⁻⁴ of the power.
const LEAKAGE_BINS: f64 = 60.0;

/// How to fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Frequency band, cycles/m; `None` selects it automatically (default).
    pub band: Option<Band>,
    /// Taper (default [`Window::Hann`]).
    pub window: Window,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            band: None,
            window: Window::Hann,
        }
    }
}

/// Something the user should know about a fit.
#[derive(Debug, Clone, PartialEq)]
pub enum FitWarning {
    /// The fitted H is outside (0, 1): the scan is not fBm in this band.
    NotFbm {
        /// The fitted H.
        hurst: f64,
    },
    /// The log-log spectrum curves: one power law does not describe it.
    Curvature {
        /// Change of the local H from the low to the high end of the band.
        delta_hurst: f64,
        /// The curvature's t statistic.
        t: f64,
    },
    /// σ differs between x and y by more than sampling error.
    Anisotropic {
        /// σ from bins within 30° of the x axis.
        sigma_x: f64,
        /// σ from bins within 30° of the y axis.
        sigma_y: f64,
    },
    /// A white floor (sensor noise, quantisation) was found and the band ends below it.
    NoiseFloor {
        /// RMS height of the white floor, m.
        rms: f64,
        /// Where the band was cut, cycles/m.
        cut_per_m: f64,
    },
}

impl fmt::Display for FitWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FitWarning::NotFbm { hurst } => write!(
                f,
                "fitted H = {hurst:.3} is outside (0, 1): this scan is not fBm in the fitted band"
            ),
            FitWarning::Curvature { delta_hurst, t } => write!(
                f,
                "the spectrum curves (local H changes by {delta_hurst:+.2} across the band, t = {t:.1}): \
                 one power law does not describe it; consider --band"
            ),
            FitWarning::Anisotropic { sigma_x, sigma_y } => write!(
                f,
                "the scan is anisotropic: sigma along x = {sigma_x:.3e}, along y = {sigma_y:.3e}"
            ),
            FitWarning::NoiseFloor { rms, cut_per_m } => write!(
                f,
                "a white noise floor of {:.2} mm RMS was found; the band stops at {cut_per_m:.1} cycles/m",
                rms * 1e3
            ),
        }
    }
}

/// The result of a fit.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// Hurst exponent H (reported even when outside (0, 1); see `warnings`).
    pub hurst: f64,
    /// σ in the convention of `DESIGN.md`.
    pub sigma: f64,
    /// 95% confidence interval of H.
    pub hurst_ci: [f64; 2],
    /// 95% confidence interval of σ.
    pub sigma_ci: [f64; 2],
    /// The band fitted, cycles/m.
    pub band: Band,
    /// Periodogram points in the band.
    pub points: usize,
    /// Coefficient of determination of the log-log regression.
    pub r2: f64,
    /// NODATA samples filled before the fit.
    pub nodata: usize,
    /// σ from bins near the x axis (with the global H).
    pub sigma_x: f64,
    /// σ from bins near the y axis (with the global H).
    pub sigma_y: f64,
    /// Warnings, empty when the scan looks like isotropic fBm.
    pub warnings: Vec<FitWarning>,
    /// The periodogram the fit used (for figures).
    pub periodogram: Periodogram,
}

impl FitReport {
    /// The fitted power law: expected power per bin at `f` cycles/m, m².
    pub fn model_power(&self, f: f64) -> f64 {
        let (lx, ly) = self.periodogram.size;
        self.sigma * self.sigma / (lx * ly * f.powf(2.0 * self.hurst + 2.0))
    }
}

/// Fits H and σ to `map`; NaN samples are NODATA.
pub fn fit(map: &Heightmap, options: &FitOptions) -> Result<FitReport, TerrainError> {
    let fill_floor = fill_floor(map);
    let mut map = map.clone();
    let nodata = fill_nodata(&mut map)?;
    if let Some(k) = map.samples().iter().position(|z| !z.is_finite()) {
        return Err(TerrainError::NonFinite {
            i: k % map.nx(),
            j: k / map.nx(),
            value: map.samples()[k],
        });
    }
    remove_plane(&mut map);
    let pg = Periodogram::new(&map, options.window);
    let nyquist = pg.nyquist();
    let spectrum = Spectrum::new(pg, nodata as f64 / map.samples().len() as f64, fill_floor);
    let BandChoice { band, floor, found } = match options.band {
        Some(b) => BandChoice::whole(
            Band::new(b.min_per_m, b.max_per_m.min(nyquist))?,
            fill_floor,
        ),
        None => spectrum.auto_band()?,
    };
    let line = spectrum.fit_line(band, floor)?;
    Ok(spectrum.into_report(line, band, floor, found, nodata))
}

/// The white floor that harmonic filling adds, m² per bin: with a fraction q of samples filled,
/// the error (1_M − q)·Lz of the fill is a white mask times Lz (see `fill_transfer`), whose
/// power per bin is q(1 − q)·E[(Lz)²]/(nx·ny); E[(Lz)²] is measured where a sample and its four
/// neighbours are all present.
fn fill_floor(map: &Heightmap) -> f64 {
    let (nx, ny) = (map.nx(), map.ny());
    let z = map.samples();
    let missing = z.iter().filter(|v| v.is_nan()).count();
    if missing == 0 {
        return 0.0;
    }
    let (mut sum, mut n) = (0.0, 0usize);
    for j in 1..ny.saturating_sub(1) {
        for i in 1..nx - 1 {
            let k = j * nx + i;
            let lz = z[k] - 0.25 * (z[k - 1] + z[k + 1] + z[k - nx] + z[k + nx]);
            if lz.is_finite() {
                sum += lz * lz;
                n += 1;
            }
        }
    }
    let q = missing as f64 / z.len() as f64;
    if n == 0 {
        0.0
    } else {
        q * (1.0 - q) * sum / n as f64 / z.len() as f64
    }
}

/// Subtracts the least-squares plane z = c₀ + c₁x + c₂y.
fn remove_plane(map: &mut Heightmap) {
    let (nx, ny) = (map.nx(), map.ny());
    // On a regular grid the centred coordinates are orthogonal, so the normal equations decouple.
    let (xc, yc) = ((nx as f64 - 1.0) / 2.0, (ny as f64 - 1.0) / 2.0);
    let (mut s0, mut sx, mut sy, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, &z) in map.samples().iter().enumerate() {
        let (x, y) = ((k % nx) as f64 - xc, (k / nx) as f64 - yc);
        s0 += z;
        sx += z * x;
        sy += z * y;
        sxx += x * x;
        syy += y * y;
    }
    let (c0, c1, c2) = (s0 / (nx * ny) as f64, sx / sxx, sy / syy);
    for (k, z) in map.samples_mut().iter_mut().enumerate() {
        let (x, y) = ((k % nx) as f64 - xc, (k / nx) as f64 - yc);
        *z -= c0 + c1 * x + c2 * y;
    }
}

/// A straight line y = a + b x fitted by least squares, with what its intervals need.
#[derive(Debug, Clone, Copy)]
struct Line {
    a: f64,
    b: f64,
    /// Residual variance.
    s2: f64,
    n: usize,
    x_mean: f64,
    sxx: f64,
    /// Total sum of squares of y about its mean.
    syy: f64,
}

/// Running sums for a least-squares line.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: usize,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
}

impl Sums {
    fn add(&mut self, x: f64, y: f64) {
        self.n += 1;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
    }
}

impl Line {
    fn fit(xy: impl Iterator<Item = (f64, f64)>) -> Option<Self> {
        let mut s = Sums::default();
        xy.for_each(|(x, y)| s.add(x, y));
        Self::from_sums(&s)
    }

    fn from_sums(s: &Sums) -> Option<Self> {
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
fn floor_fit(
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
fn dilog(x: f64) -> f64 {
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
fn t975(dof: f64) -> f64 {
    let z = 1.959_963_984_540_054_f64;
    let d = dof.max(3.0);
    z + (z.powi(3) + z) / (4.0 * d)
        + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * d * d)
        + (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / (384.0 * d.powi(3))
}

/// The periodogram prepared for regression: log-coordinates and the taper's properties.
struct Spectrum {
    pg: Periodogram,
    /// 2-D leakage kernel: (Δu, Δv, weight), weights summing to one.
    kernel: Vec<(f64, f64, f64)>,
    /// Variance inflation of the regression from correlated neighbouring bins.
    inflation: f64,
    /// Fraction of samples filled by harmonic interpolation.
    filled: f64,
    /// The white floor the filling adds, m² per bin.
    fill_floor: f64,
    /// The points with power, prepared for regression.
    pts: Vec<Pt>,
}

/// The band to fit and the white floor to correct for.
struct BandChoice {
    band: Band,
    /// White floor, m² per bin (fill and noise).
    floor: f64,
    /// A noise floor found in the data: (RMS height m, where the band was cut cycles/m).
    found: Option<(f64, f64)>,
}

impl BandChoice {
    fn whole(band: Band, floor: f64) -> Self {
        Self {
            band,
            floor,
            found: None,
        }
    }
}

/// Residual sums for the anisotropy and curvature checks.
#[derive(Debug, Default)]
struct Moments {
    /// (Σ e, count) over bins within 30° of the x axis.
    along_x: (f64, f64),
    /// (Σ e, count) over bins within 30° of the y axis.
    along_y: (f64, f64),
    n: f64,
    sd: f64,
    sdd: f64,
    se: f64,
    sde: f64,
}

impl Moments {
    /// A curvature warning if a quadratic term in ln f is both significant (|t| > 4) and
    /// material (the local H changes by more than 0.05 across the band).
    fn curvature(&self, band: Band, var: f64) -> Option<FitWarning> {
        let sqq = self.sdd - self.sd * self.sd / self.n;
        let c = (self.sde - self.sd * self.se / self.n) / sqq;
        let t = c / (var / sqq).sqrt();
        let delta_hurst = -c * (band.max_per_m / band.min_per_m).ln();
        (t.abs() > 4.0 && delta_hurst.abs() > 0.05)
            .then_some(FitWarning::Curvature { delta_hurst, t })
    }
}

/// The fitted law tabulated on the bins near DC, for the coherence of neighbouring bins.
struct LocalLaw {
    taps: &'static [(i32, f64)],
    /// Half-widths of the table in bins along u and v.
    reach: (i64, i64),
    /// S + floor on bins (l, m), |l| ≤ reach.0, |m| ≤ reach.1; row-major in m.
    power: Vec<f64>,
}

impl LocalLaw {
    fn new(spectrum: &Spectrum, line: &Line, floor: f64) -> Self {
        let (du, dv) = spectrum.pg.spacing();
        let radius = (LEAKAGE_BINS + 6.0) * du.max(dv);
        let reach = ((radius / du).ceil() as i64, (radius / dv).ceil() as i64);
        let mut power = Vec::with_capacity(((2 * reach.0 + 1) * (2 * reach.1 + 1)) as usize);
        for m in -reach.1..=reach.1 {
            for l in -reach.0..=reach.0 {
                let f = ((l as f64 * du).powi(2) + (m as f64 * dv).powi(2)).sqrt();
                // DC carries no power after the plane removal.
                power.push(if f == 0.0 {
                    0.0
                } else {
                    (line.a + line.b * f.ln()).exp() + floor
                });
            }
        }
        Self {
            taps: spectrum.pg.window.taps(),
            reach,
            power,
        }
    }

    fn s(&self, l: i64, m: i64) -> f64 {
        let (rl, rm) = self.reach;
        if l.abs() > rl || m.abs() > rm {
            return 0.0;
        }
        self.power[((m + rm) * (2 * rl + 1) + l + rl) as usize]
    }

    /// Squared coherence of tapered bins `k` and `k + d`.
    fn coherence(&self, k: (i64, i64), d: (i64, i64)) -> f64 {
        let tap = |a: i64| {
            self.taps
                .iter()
                .find(|t| t.0 as i64 == a)
                .map_or(0.0, |t| t.1)
        };
        let (mut c, mut vi, mut vj) = (0.0, 0.0, 0.0);
        for &(ax, tx) in self.taps {
            for &(ay, ty) in self.taps {
                let (ax, ay) = (ax as i64, ay as i64);
                let t = tx * ty;
                let si = self.s(k.0 - ax, k.1 - ay);
                c += t * tap(ax + d.0) * tap(ay + d.1) * si;
                vi += t * t * si;
                vj += t * t * self.s(k.0 + d.0 - ax, k.1 + d.1 - ay);
            }
        }
        if vi <= 0.0 || vj <= 0.0 {
            0.0
        } else {
            (c * c / (vi * vj)).min(1.0)
        }
    }
}

/// A periodogram point prepared for regression.
#[derive(Debug, Clone, Copy)]
struct Pt {
    /// |f|, cycles/m.
    f: f64,
    /// ln |f|.
    x: f64,
    /// ln Ŝ + γ − ln(fill transfer): the part of the corrected ordinate no model changes.
    y: f64,
    /// Fill transfer (1 − qL)².
    fill: f64,
    /// Index into the periodogram's points.
    index: usize,
    /// Whether the taper's leakage is corrected at this point.
    leaky: bool,
    /// Signed bin indices (l, m).
    bin: (i64, i64),
}

impl Spectrum {
    fn new(pg: Periodogram, filled: f64, fill_floor: f64) -> Self {
        let taps = pg.window.taps();
        let (du, dv) = pg.spacing();
        let mut kernel = Vec::new();
        for &(a, ta) in taps {
            for &(b, tb) in taps {
                kernel.push((a as f64 * du, b as f64 * dv, (ta * tb).powi(2)));
            }
        }
        let mut spectrum = Self {
            pg,
            kernel,
            inflation: Self::inflation(taps),
            filled,
            fill_floor,
            pts: Vec::new(),
        };
        let leaky_below = if spectrum.kernel.len() == 1 {
            0.0
        } else {
            LEAKAGE_BINS * du.max(dv)
        };
        // No band reaches past the inscribed Nyquist circle: the corners need no preparing.
        let nyquist = spectrum.pg.nyquist();
        let pts: Vec<Pt> = spectrum
            .pg
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.power > 0.0 && p.f <= nyquist)
            .map(|(index, p)| {
                let fill = spectrum.fill_transfer(p);
                let y = p.power.ln() + EULER_GAMMA;
                Pt {
                    f: p.f,
                    x: p.f.ln(),
                    y: if spectrum.filled > 0.0 {
                        y - fill.ln()
                    } else {
                        y
                    },
                    fill,
                    index,
                    leaky: p.f <= leaky_below,
                    bin: (
                        (p.u * spectrum.pg.size.0).round() as i64,
                        (p.v * spectrum.pg.size.1).round() as i64,
                    ),
                }
            })
            .collect();
        spectrum.pts = pts;
        spectrum
    }

    /// Expected power transfer of the harmonic fill at `p`. A filled sample is the mean of its
    /// four neighbours, i.e. z − (Lz) with L(f) = 1 − (cos 2πu·dx + cos 2πv·dy)/2, so with a
    /// fraction q of isolated holes the field becomes (1 − qL) z plus a white term (which the
    /// floor absorbs): the spectrum is multiplied by (1 − qL)². Clustered holes smooth more;
    /// at the fractions accepted the isolated-hole term dominates.
    fn fill_transfer(&self, p: &PsdPoint) -> f64 {
        if self.filled == 0.0 {
            return 1.0;
        }
        let (lx, ly) = self.pg.size;
        let (nx, ny) = self.pg.shape;
        let tau = 2.0 * std::f64::consts::PI;
        let l =
            1.0 - 0.5 * ((tau * p.u * lx / nx as f64).cos() + (tau * p.v * ly / ny as f64).cos());
        (1.0 - self.filled * l).powi(2)
    }

    /// Σ over lags of corr(ln Ŝ_k, ln Ŝ_(k+lag)) for the separable taper with these taps.
    fn inflation(taps: &[(i32, f64)]) -> f64 {
        // Coherence between bins `lag` apart: |Σ_a t_a t_(a+lag)|², taps already unit-energy.
        let rho = |lag: i32| -> f64 {
            taps.iter()
                .filter_map(|&(a, ta)| taps.iter().find(|t| t.0 == a + lag).map(|t| ta * t.1))
                .sum()
        };
        let span = 2 * taps.len() as i32;
        let zeta2 = dilog(1.0);
        let mut total = 0.0;
        for a in -span..=span {
            for b in -span..=span {
                let r = (rho(a) * rho(b)).powi(2);
                total += dilog(r.min(1.0)) / zeta2;
            }
        }
        total
    }

    /// Mean of the tapered periodogram over the true one at `p`, for a spectrum ∝ |f|^−β.
    fn leakage(&self, p: &Pt, beta: f64) -> f64 {
        if !p.leaky {
            return 1.0;
        }
        let q = &self.pg.points[p.index];
        self.kernel
            .iter()
            .map(|&(a, b, w)| {
                let f = ((q.u - a).powi(2) + (q.v - b).powi(2)).sqrt();
                // The plane removal leaves DC with no power.
                if f < 1e-9 * q.f {
                    0.0
                } else {
                    w * (f / q.f).powf(-beta)
                }
            })
            .sum()
    }

    /// ln Ŝ + γ with the expected log-offset of fill, leakage and floor under `model` removed.
    fn corrected(&self, p: &Pt, model: &Line, floor: f64) -> f64 {
        if floor == 0.0 {
            return if p.leaky {
                p.y - self.leakage(p, -model.b).ln()
            } else {
                p.y
            };
        }
        let leak = self.leakage(p, -model.b);
        let s = (model.a + model.b * p.x).exp();
        p.y + p.fill.ln() - (p.fill * leak + floor / s).ln()
    }

    fn in_band(&self, band: Band) -> impl Iterator<Item = &Pt> + Clone {
        self.pts.iter().filter(move |p| band.contains(p.f))
    }

    /// The regression of ln Ŝ + γ on ln f within `band`, corrected for the fill, the taper's
    /// leakage and a white floor of `floor` m² per bin: E Ŝ = fill·leakage·S + floor, so each
    /// point's log-offset is divided out with the current fit, iterated to convergence. Points
    /// that need no model-dependent correction enter once, as fixed sums.
    fn fit_line(&self, band: Band, floor: f64) -> Result<Line, TerrainError> {
        let pts: Vec<&Pt> = self.in_band(band).collect();
        if pts.len() < MIN_POINTS {
            return Err(TerrainError::TooFewPoints {
                points: pts.len(),
                needed: MIN_POINTS,
                min: band.min_per_m,
                max: band.max_per_m,
            });
        }
        let fixed = |p: &&Pt| floor == 0.0 && !p.leaky;
        let mut base = Sums::default();
        pts.iter()
            .filter(|p| fixed(p))
            .for_each(|p| base.add(p.x, p.y));
        let varying: Vec<&Pt> = pts.iter().copied().filter(|p| !fixed(p)).collect();
        let mut model = Line::fit(pts.iter().map(|p| (p.x, p.y))).ok_or(TerrainError::Flat)?;
        for _ in 0..50 {
            if varying.is_empty() {
                break;
            }
            let mut sums = base;
            varying
                .iter()
                .for_each(|p| sums.add(p.x, self.corrected(p, &model, floor)));
            let line = Line::from_sums(&sums).ok_or(TerrainError::Flat)?;
            let converged = (model.b - line.b).abs() < 1e-9 && (model.a - line.a).abs() < 1e-9;
            model = line;
            if converged {
                break;
            }
        }
        Ok(model)
    }

    /// Variances of the fitted slope and intercept, Σᵢⱼ wᵢwⱼ cov(yᵢ, yⱼ) for their weights.
    ///
    /// Tapered bins `δ` apart have complex covariance Σₐ tₐ t₍ₐ₊δ₎ S(k − a), hence squared
    /// coherence r and cov(ln Ŝ) = Li₂(r). Where the spectrum changes across the taper's kernel
    /// — the lowest bins, which also carry the most leverage on the slope — r is far larger
    /// than for a flat spectrum, so it is computed there from the fitted law; elsewhere the
    /// flat-spectrum sum over lags (`inflation`) is used. Scaled by the residual variance over
    /// its theoretical π²/6, so misfit widens the intervals too.
    fn sandwich(&self, band: Band, line: &Line, floor: f64) -> (f64, f64) {
        let pts: Vec<&Pt> = self.in_band(band).collect();
        let n = pts.len() as f64;
        let wb = |p: &Pt| (p.x - line.x_mean) / line.sxx;
        let wa = |p: &Pt| 1.0 / n - line.x_mean * wb(p);
        let near: std::collections::HashMap<(i64, i64), &Pt> = pts
            .iter()
            .filter(|p| p.leaky || p.f <= (LEAKAGE_BINS + 3.0) * self.max_spacing())
            .map(|p| (p.bin, *p))
            .collect();
        let law = LocalLaw::new(self, line, floor);
        let scale = line.s2 / dilog(1.0);
        let (mut vb, mut va) = (0.0, 0.0);
        for p in &pts {
            if !p.leaky {
                vb += wb(p).powi(2) * line.s2 * self.inflation;
                va += wa(p).powi(2) * line.s2 * self.inflation;
                continue;
            }
            for dl in -2..=2 {
                for dm in -2..=2 {
                    let (l, m) = (p.bin.0 + dl, p.bin.1 + dm);
                    // The neighbour is stored once per conjugate pair; both have its power.
                    let Some(q) = near.get(&(l, m)).or_else(|| near.get(&(-l, -m))) else {
                        continue;
                    };
                    let c = scale * dilog(law.coherence(p.bin, (dl, dm)));
                    vb += wb(p) * wb(q) * c;
                    va += wa(p) * wa(q) * c;
                }
            }
        }
        (vb, va)
    }

    fn max_spacing(&self) -> f64 {
        let (du, dv) = self.pg.spacing();
        du.max(dv)
    }

    /// Chooses the band and the white floor. The band runs from three bins above DC to the
    /// inscribed Nyquist circle; if the binned spectrum is described significantly better by
    /// `C f^−β + N` than by `C f^−β` (a likelihood-ratio test at p = 0.001 on the binned means),
    /// the band stops where the law falls to ten times the floor `N`, and `N` is returned so
    /// the fit can correct the bins just below the cut.
    fn auto_band(&self) -> Result<BandChoice, TerrainError> {
        let (du, dv) = self.pg.spacing();
        let nyq = self.pg.nyquist();
        let fmin = LOW_BINS * du.max(dv);
        let full = Band::new(fmin, nyq)?;
        let bins = self.log_bins(full);
        let base = self.fill_floor;
        let Some((line, noise, chi2_gain)) = floor_fit(&bins, self.inflation, base) else {
            return Ok(BandChoice::whole(full, base));
        };
        // χ²₁ > 10.83 (p = 0.001): a laxer gate "corrects" spurious floors in one clean scan in
        // twenty, and those corrections of the top octave, where most points are, widen the
        // spread of H well beyond its interval.
        if noise <= 0.0 || chi2_gain < 10.83 {
            return Ok(BandChoice::whole(full, base));
        }
        let cut = ((line.0 - (10.0 * (base + noise)).ln()) / line.1).exp();
        let band = Band::new(fmin, cut.clamp(2.0 * fmin, nyq))?;
        let rms = (noise * (self.pg.shape.0 * self.pg.shape.1) as f64).sqrt();
        Ok(BandChoice {
            band,
            floor: base + noise,
            found: Some((rms, band.max_per_m)),
        })
    }

    /// Mean power in 16 logarithmic bins per decade across `band`: (mean ln f, ln mean power,
    /// count).
    fn log_bins(&self, band: Band) -> Vec<(f64, f64, f64)> {
        let per = 16.0 / std::f64::consts::LN_10;
        let x0 = band.min_per_m.ln();
        let count = ((band.max_per_m.ln() - x0) * per) as usize + 1;
        let mut acc = vec![(0.0, 0.0, 0.0); count];
        for p in self.in_band(band) {
            let e = &mut acc[(((p.x - x0) * per) as usize).min(count - 1)];
            e.0 += p.x;
            e.1 += self.pg.points[p.index].power / p.fill;
            e.2 += 1.0;
        }
        acc.into_iter()
            .filter(|e| e.2 > 0.0)
            .map(|(sx, sp, n)| (sx / n, (sp / n).ln(), n))
            .collect()
    }

    /// Converts the regression into the user's figures, intervals and warnings.
    fn into_report(
        self,
        line: Line,
        band: Band,
        floor: f64,
        found: Option<(f64, f64)>,
        nodata: usize,
    ) -> FitReport {
        let (lx, ly) = self.pg.size;
        let area = lx * ly;
        let var = self.inflation * line.s2;
        let n = line.n as f64;
        let q = t975(n / self.inflation - 2.0);
        let (var_b, var_a) = self.sandwich(band, &line, floor);
        let (se_b, se_a) = (var_b.sqrt(), var_a.sqrt());
        let hurst = -line.b / 2.0 - 1.0;
        let ln_sigma = 0.5 * (line.a + area.ln());
        let sigma_of = |a: f64| (area * a.exp()).sqrt();
        let m = self.residual_moments(&line, band, floor);
        // Intercepts of bins near each axis with the global slope, and their standard errors.
        let sector = |(sum, count): (f64, f64)| {
            let count = count.max(1.0);
            (line.a + sum / count, (var / count).sqrt())
        };
        let ((ax, se_x), (ay, se_y)) = (sector(m.along_x), sector(m.along_y));
        let mut warnings = Vec::new();
        if let Some((rms, cut_per_m)) = found {
            warnings.push(FitWarning::NoiseFloor { rms, cut_per_m });
        }
        if !(hurst > 0.0 && hurst < 1.0) {
            warnings.push(FitWarning::NotFbm { hurst });
        }
        if let Some(w) = m.curvature(band, var) {
            warnings.push(w);
        }
        let d_ln_sigma = 0.5 * (ax - ay);
        let se_d = 0.5 * (se_x * se_x + se_y * se_y).sqrt();
        if d_ln_sigma.abs() > 3.0 * se_d && d_ln_sigma.abs() > 1.15f64.ln() {
            warnings.push(FitWarning::Anisotropic {
                sigma_x: sigma_of(ax),
                sigma_y: sigma_of(ay),
            });
        }
        FitReport {
            hurst,
            sigma: ln_sigma.exp(),
            hurst_ci: [hurst - q * se_b / 2.0, hurst + q * se_b / 2.0],
            sigma_ci: [
                (ln_sigma - q * se_a / 2.0).exp(),
                (ln_sigma + q * se_a / 2.0).exp(),
            ],
            band,
            points: line.n,
            r2: 1.0 - line.s2 * (n - 2.0) / line.syy,
            nodata,
            sigma_x: sigma_of(ax),
            sigma_y: sigma_of(ay),
            warnings,
            periodogram: self.pg,
        }
    }

    /// One pass over the residuals e = ŷ − a − b·x: their sums in the sectors within 30° of
    /// each axis, and the moments of the regression of e on (x − x̄)².
    fn residual_moments(&self, line: &Line, band: Band, floor: f64) -> Moments {
        let tan30 = 30f64.to_radians().tan();
        let mut m = Moments::default();
        for p in self.in_band(band) {
            let e = self.corrected(p, line, floor) - line.a - line.b * p.x;
            let q = &self.pg.points[p.index];
            if q.v.abs() <= tan30 * q.u.abs() {
                m.along_x.0 += e;
                m.along_x.1 += 1.0;
            }
            if q.u.abs() <= tan30 * q.v.abs() {
                m.along_y.0 += e;
                m.along_y.1 += 1.0;
            }
            let d = (p.x - line.x_mean).powi(2);
            m.n += 1.0;
            m.sd += d;
            m.sdd += d * d;
            m.se += e;
            m.sde += d * e;
        }
        m
    }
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

    #[test]
    fn plane_removal_leaves_nothing_of_a_plane() {
        let z: Vec<f64> = (0..35)
            .map(|k| 1.0 + 0.2 * (k % 7) as f64 - 0.1 * (k / 7) as f64)
            .collect();
        let mut m = Heightmap::new(7, 5, (0.1, 0.1), (0.0, 0.0), z).unwrap();
        remove_plane(&mut m);
        assert!(m.samples().iter().all(|z| z.abs() < 1e-12));
    }
}
