//! The periodogram prepared for regression, and the regression itself: the corrected
//! ordinates, the iterated fit, the automatic band, the interval covariance and the report.

use super::stats::{Line, Sums, dilog, floor_fit, t975};
use super::{EULER_GAMMA, FitReport, FitWarning, LEAKAGE_BINS, LOW_BINS, MIN_POINTS};
use crate::terrain::spectrum::{Periodogram, PsdPoint};
use crate::terrain::{Band, TerrainError};

/// The periodogram prepared for regression: log-coordinates and the taper's properties.
pub(super) struct Spectrum {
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
pub(super) struct BandChoice {
    pub(super) band: Band,
    /// White floor, m² per bin (fill and noise).
    pub(super) floor: f64,
    /// A noise floor found in the data: (RMS height m, where the band was cut cycles/m).
    pub(super) found: Option<(f64, f64)>,
}

impl BandChoice {
    pub(super) fn whole(band: Band, floor: f64) -> Self {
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
    /// The taps by offset: `tap_at[a + TAP_REACH]`, zero where there is none (so the
    /// coherence's inner loop indexes instead of searching).
    tap_at: [f64; 2 * TAP_REACH + 1],
    /// Half-widths of the table in bins along u and v.
    reach: (i64, i64),
    /// S + floor on bins (l, m), |l| ≤ reach.0, |m| ≤ reach.1; row-major in m.
    power: Vec<f64>,
    /// Each bin's tapered variance Σₐ tₐ² S(k − a) on the same bins, summed in the order the
    /// coherence would (taken once per bin, not once per neighbour pair).
    variance: Vec<f64>,
}

/// Tap offsets the coherence looks up: a taper's own (|a| ≤ 1) shifted by a lag (|d| ≤ 2).
const TAP_REACH: usize = 3;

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
        let taps = spectrum.pg.window.taps();
        let mut tap_at = [0.0; 2 * TAP_REACH + 1];
        for &(a, t) in taps {
            tap_at[(a as i64 + TAP_REACH as i64) as usize] = t;
        }
        let mut law = Self {
            taps,
            tap_at,
            reach,
            power,
            variance: Vec::new(),
        };
        law.variance = (-reach.1..=reach.1)
            .flat_map(|m| (-reach.0..=reach.0).map(move |l| (l, m)))
            .map(|k| law.tapered_variance(k))
            .collect();
        law
    }

    fn index(&self, l: i64, m: i64) -> Option<usize> {
        centred_slot(self.reach, l, m)
    }

    fn s(&self, l: i64, m: i64) -> f64 {
        self.index(l, m).map_or(0.0, |i| self.power[i])
    }

    /// Σₐ tₐ² S(k − a), in the taps' order.
    fn tapered_variance(&self, k: (i64, i64)) -> f64 {
        let mut v = 0.0;
        for &(ax, tx) in self.taps {
            for &(ay, ty) in self.taps {
                let t = tx * ty;
                v += t * t * self.s(k.0 - ax as i64, k.1 - ay as i64);
            }
        }
        v
    }

    fn variance_at(&self, k: (i64, i64)) -> f64 {
        self.index(k.0, k.1)
            .map_or_else(|| self.tapered_variance(k), |i| self.variance[i])
    }

    /// The tap at offset `a` (zero where the taper has none).
    fn tap(&self, a: i64) -> f64 {
        let i = a + TAP_REACH as i64;
        if (0..self.tap_at.len() as i64).contains(&i) {
            self.tap_at[i as usize]
        } else {
            0.0
        }
    }

    /// Squared coherence of tapered bins `k` and `k + d`.
    fn coherence(&self, k: (i64, i64), d: (i64, i64)) -> f64 {
        let mut c = 0.0;
        for &(ax, tx) in self.taps {
            for &(ay, ty) in self.taps {
                let (ax, ay) = (ax as i64, ay as i64);
                let si = self.s(k.0 - ax, k.1 - ay);
                c += tx * ty * self.tap(ax + d.0) * self.tap(ay + d.1) * si;
            }
        }
        let (vi, vj) = (
            self.variance_at(k),
            self.variance_at((k.0 + d.0, k.1 + d.1)),
        );
        if vi <= 0.0 || vj <= 0.0 {
            0.0
        } else {
            (c * c / (vi * vj)).min(1.0)
        }
    }
}

/// Bin (l, m) of a row-major table over |l| ≤ reach.0, |m| ≤ reach.1 (none outside it).
fn centred_slot((rl, rm): (i64, i64), l: i64, m: i64) -> Option<usize> {
    (l.abs() <= rl && m.abs() <= rm).then(|| ((m + rm) * (2 * rl + 1) + l + rl) as usize)
}

/// Points by their signed bin (l, m), on a dense table over the bins they span.
struct BinIndex<'a> {
    reach: (i64, i64),
    table: Vec<Option<&'a Pt>>,
}

impl<'a> BinIndex<'a> {
    fn new(pts: impl Iterator<Item = &'a Pt> + Clone) -> Self {
        let reach = pts.clone().fold((0, 0), |(rl, rm), p| {
            (rl.max(p.bin.0.abs()), rm.max(p.bin.1.abs()))
        });
        let mut index = Self {
            reach,
            table: vec![None; ((2 * reach.0 + 1) * (2 * reach.1 + 1)) as usize],
        };
        for p in pts {
            let i = index.slot(p.bin.0, p.bin.1).expect("within its own reach");
            index.table[i] = Some(p);
        }
        index
    }

    fn slot(&self, l: i64, m: i64) -> Option<usize> {
        centred_slot(self.reach, l, m)
    }

    fn get(&self, l: i64, m: i64) -> Option<&'a Pt> {
        self.slot(l, m).and_then(|i| self.table[i])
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
    pub(super) fn new(pg: Periodogram, filled: f64, fill_floor: f64) -> Self {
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
    pub(super) fn fit_line(&self, band: Band, floor: f64) -> Result<Line, TerrainError> {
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
        let near = BinIndex::new(
            pts.iter()
                .copied()
                .filter(|p| p.leaky || p.f <= (LEAKAGE_BINS + 3.0) * self.max_spacing()),
        );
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
                    let Some(q) = near.get(l, m).or_else(|| near.get(-l, -m)) else {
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
    pub(super) fn auto_band(&self) -> Result<BandChoice, TerrainError> {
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
    pub(super) fn into_report(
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
