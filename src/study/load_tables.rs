//! Validation of the study file's tables: terrain, rover, protocol, estimator and search.

use std::ops::Range;

use super::load::ProtocolField;
use super::schema::{self, RawTerrain, S};
use super::*;
use crate::estimate::{DEFAULT_CACHE_BYTES, IntervalSpec, Method, Stopping};
use crate::rover::{self, Joint, Preset};
use crate::sim::Protocol;
use crate::terrain::{self, Band, FbmParams, FitOptions, GridSpec};

/// Rounds of Nelder–Mead under every budget at most, unless `max_rounds` says otherwise.
const DEFAULT_MAX_ROUNDS: u64 = 4;

/// The hypervolume gain (fraction) below which a round ends the search, unless `plateau` says.
const DEFAULT_PLATEAU: f64 = 0.01;

impl Validator<'_> {
    /// Refuses `n` trials (the count at `at`) of a design search if even `n` crossings of the
    /// `course` m could not meet the requirement: no front design could be recommended on
    /// them (final trials), or no σ margin above 1 shown (robustness trials).
    pub(super) fn trials_can_meet(
        &self,
        s: &SearchSpec,
        n: u64,
        at: (&str, Range<usize>),
        course: f64,
        interval: IntervalSpec,
    ) -> Result<(), StudyError> {
        const MOST: u64 = 100_000;
        let meets = |n: u64| s.reliability.best_bound(n, course, interval) >= s.required;
        if meets(n) {
            return Ok(());
        }
        let unit = match s.reliability {
            crate::optimize::Reliability::Success => "",
            crate::optimize::Reliability::MeanFreePath => " m",
        };
        let why = format!(
            "{n} of {n} crossing give a one-sided bound of {:.3}{unit}, below the required {}{unit}",
            s.reliability.best_bound(n, course, interval),
            s.required
        );
        // The bound grows with n: the fewest that can meet it, by bisection.
        let allowed = if meets(MOST) {
            let (mut lo, mut hi) = (n, MOST);
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if meets(mid) { hi = mid } else { lo = mid }
            }
            format!("at least {hi} ({why})")
        } else {
            format!("a requirement trials can meet ({why})")
        };
        Err(self.bad(at.1, at.0, n, allowed))
    }

    pub(super) fn search(
        &self,
        r: &schema::RawSearch,
        robustness: &RobustnessSpec,
        rover: &RoverSpec,
        required_success: f64,
    ) -> Result<SearchSpec, StudyError> {
        use crate::optimize::{Constraints, DesignSpace, Objectives, Reliability};
        if r.joints.is_empty() {
            return Err(self.bad(0..0, "search.joints", "[]", "a non-empty list"));
        }
        let space = DesignSpace {
            diameter: self.range(&r.diameter_m, "search.diameter_m", 0.02, 0.5)?,
            width: self.range(&r.width_m, "search.width_m", 0.005, 0.3)?,
            clearance: self.range(&r.clearance_m, "search.clearance_m", 0.01, 0.7)?,
            stiffness: self.range(&r.stiffness_n_per_m, "search.stiffness_n_per_m", 100.0, 1e6)?,
        };
        if space.clearance[1] < space.diameter[0] / 2.0 {
            return Err(self.bad(
                r.clearance_m.span(),
                "search.clearance_m",
                format!("{:?}", space.clearance),
                "a range reaching at least half the smallest diameter (gear units above the hub)",
            ));
        }
        let env = *r.envelope_m.get_ref();
        if !env.iter().all(|v| v.is_finite() && *v > 0.0 && *v <= 10.0) {
            return Err(self.bad(
                r.envelope_m.span(),
                "search.envelope_m",
                format!("{env:?}"),
                "[length, width, height] in (0, 10] m",
            ));
        }
        let plateau = match &r.plateau {
            Some(v) => self.real(v, "search.plateau", 0.0, 1.0, false)?,
            None => DEFAULT_PLATEAU,
        };
        let effort = |b: &S<i64>,
                      p: &S<i64>,
                      si: &S<i64>,
                      nm: &S<i64>,
                      f: &S<i64>,
                      full: &S<i64>,
                      fin: &S<i64>,
                      rob: u64,
                      rounds: &Option<S<i64>>,
                      prefix: &str|
         -> Result<SearchEffort, StudyError> {
            let k = |name: &str| format!("{prefix}.{name}");
            let first_trials = self.count(f, &k("first_trials"), 1, 100_000)?;
            Ok(SearchEffort {
                budgets: self.count(b, &k("budgets"), 1, 50)? as usize,
                swarm_particles: self.count(p, &k("swarm_particles"), 2, 200)? as usize,
                swarm_iterations: self.count(si, &k("swarm_iterations"), 0, 1000)?,
                nelder_mead_iterations: self.count(nm, &k("nelder_mead_iterations"), 0, 10_000)?,
                first_trials,
                full_trials: self.count(full, &k("full_trials"), first_trials as i64, 100_000)?,
                final_trials: self.count(fin, &k("final_trials"), 1, 100_000)?,
                robustness_trials: rob,
                max_rounds: match rounds {
                    Some(v) => self.count(v, &k("max_rounds"), 1, 100)?,
                    None => DEFAULT_MAX_ROUNDS,
                },
                plateau,
            })
        };
        let main = effort(
            &r.budgets,
            &r.swarm_particles,
            &r.swarm_iterations,
            &r.nelder_mead_iterations,
            &r.first_trials,
            &r.full_trials,
            &r.final_trials,
            robustness.trials,
            &r.max_rounds,
            "search",
        )?;
        let quick = match &r.quick {
            None => None,
            Some(q) => Some(effort(
                &q.budgets,
                &q.swarm_particles,
                &q.swarm_iterations,
                &q.nelder_mead_iterations,
                &q.first_trials,
                &q.full_trials,
                &q.final_trials,
                self.count(
                    &q.robustness_trials,
                    "search.quick.robustness_trials",
                    1,
                    100_000,
                )?,
                &q.max_rounds,
                "search.quick",
            )?),
        };
        let budget = self.real(&r.mass_budget_kg, "search.mass_budget_kg", 0.0, 1e4, true)?;
        let mass = self.mass_model(r.mass.as_ref(), rover, &space, r.mass_budget_kg.span())?;
        let (_, p) = rover.build();
        let p = super::spec::sized(p, &mass);
        // Something must be feasible: the smallest design must fit the budget and envelope.
        let lightest = p.total_mass(&space.design(&[0.0; 4], Joint::Free));
        if budget <= lightest {
            return Err(self.bad(
                r.mass_budget_kg.span(),
                "search.mass_budget_kg",
                budget,
                format!("more than the lightest design in the space, {lightest:.3} kg"),
            ));
        }
        let smallest = [
            p.body_length.max(p.wheelbase + space.diameter[0]),
            p.body_width.max(p.track + space.width[0]),
            space.diameter[0].max(space.clearance[0].max(space.diameter[0] / 2.0) + p.body_height),
        ];
        if (0..3).any(|i| smallest[i] > env[i]) {
            return Err(self.bad(
                r.envelope_m.span(),
                "search.envelope_m",
                format!("{env:?}"),
                format!(
                    "at least the smallest design's size, [{:.3}, {:.3}, {:.3}] m",
                    smallest[0], smallest[1], smallest[2]
                ),
            ));
        }
        let (reliability, objectives) = match &r.objectives {
            None => (Reliability::Success, Objectives::SuccessMass),
            Some(list) => {
                let names: Vec<&str> = list.get_ref().iter().map(String::as_str).collect();
                let mut sorted = names.clone();
                sorted.sort_unstable();
                match sorted.as_slice() {
                    ["mass", "success"] => (Reliability::Success, Objectives::SuccessMass),
                    ["energy", "mass", "success"] => {
                        (Reliability::Success, Objectives::SuccessMassEnergy)
                    }
                    ["mass", "mean_free_path"] => {
                        (Reliability::MeanFreePath, Objectives::SuccessMass)
                    }
                    ["energy", "mass", "mean_free_path"] => {
                        (Reliability::MeanFreePath, Objectives::SuccessMassEnergy)
                    }
                    _ => {
                        return Err(self.bad(
                            list.span(),
                            "search.objectives",
                            format!("{names:?}"),
                            r#""mass", one of "success" or "mean_free_path", and optionally "energy", in any order"#,
                        ));
                    }
                }
            }
        };
        // What the recommendation and the σ margin require, in the reliability's own units.
        let required = match (reliability, &r.required_mean_free_path_m) {
            (Reliability::Success, None) => required_success,
            (Reliability::MeanFreePath, Some(m)) => {
                self.real(m, "search.required_mean_free_path_m", 0.0, 1e7, true)?
            }
            (Reliability::MeanFreePath, None) => {
                let at = r.objectives.as_ref().map_or(0..0, |o| o.span());
                return Err(self.bad(
                    at,
                    "search.required_mean_free_path_m",
                    "missing",
                    "a distance in metres > 0 when search.objectives holds \"mean_free_path\"",
                ));
            }
            (Reliability::Success, Some(m)) => {
                return Err(self.bad(
                    m.span(),
                    "search.required_mean_free_path_m",
                    m.get_ref(),
                    "only with \"mean_free_path\" in search.objectives (the success objective \
                     requires estimator.required)",
                ));
            }
        };
        Ok(SearchSpec {
            objectives,
            reliability,
            required,
            joints: r.joints.iter().map(|j| j.get_ref().0).collect(),
            space,
            mass,
            constraints: Constraints {
                mass: budget,
                envelope: env,
            },
            effort: main,
            quick,
        })
    }

    /// `[search.mass]`: each coefficient validated (defaults from `rover::mass_defaults`), the
    /// fixed body anchored on the baseline rover, and the sizing checked at the space's largest
    /// wheel.
    fn mass_model(
        &self,
        raw: Option<&schema::RawMass>,
        rover: &RoverSpec,
        space: &crate::optimize::DesignSpace,
        table_span: std::ops::Range<usize>,
    ) -> Result<MassModel, StudyError> {
        use crate::rover::{MassLaw, Sizing, mass_defaults as def};
        let get = |v: Option<&S<f64>>, key: &str, default: f64, lo: f64, open: bool| match v {
            Some(v) => self.real(v, &format!("search.mass.{key}"), lo, 1e4, open),
            None => Ok(default),
        };
        let raw_or = |f: fn(&schema::RawMass) -> Option<&S<f64>>| raw.and_then(f);
        let hub = get(
            raw_or(|m| m.hub_kg.as_ref()),
            "hub_kg",
            def::HUB_KG,
            0.0,
            false,
        )?;
        // Without its own tread density, the hub must leave the Table 2 wheel some tread.
        if let Some(h) = raw_or(|m| m.hub_kg.as_ref())
            && raw_or(|m| m.tread_kg_per_m2.as_ref()).is_none()
            && hub >= 0.10
        {
            return Err(self.bad(
                h.span(),
                "search.mass.hub_kg",
                hub,
                "under 0.10 kg (Table 2's 90 mm wheel, which the default tread density is fitted \
                 to), or give tread_kg_per_m2 too",
            ));
        }
        let tread = get(
            raw_or(|m| m.tread_kg_per_m2.as_ref()),
            "tread_kg_per_m2",
            def::tread_kg_per_m2(hub),
            0.0,
            true,
        )?;
        let density = get(
            raw_or(|m| m.torque_density_n_m_per_kg.as_ref()),
            "torque_density_n_m_per_kg",
            def::TORQUE_DENSITY_N_M_PER_KG,
            0.0,
            true,
        )?;
        let margin = get(
            raw_or(|m| m.traction_margin.as_ref()),
            "traction_margin",
            def::TRACTION_MARGIN,
            0.0,
            true,
        )?;
        let strut = get(
            raw_or(|m| m.strut_kg_per_m.as_ref()),
            "strut_kg_per_m",
            def::STRUT_KG_PER_M,
            0.0,
            false,
        )?;
        let wheel = MassLaw::Tread {
            kg_per_m2: tread,
            hub_kg: hub,
        };
        let (baseline, p) = rover.build();
        let fail = |e: crate::rover::SizingError| {
            let span = raw
                .and_then(|m| m.torque_density_n_m_per_kg.as_ref())
                .map_or(table_span.clone(), |v| v.span());
            self.bad(
                span,
                "search.mass.torque_density_n_m_per_kg",
                density,
                e.to_string(),
            )
        };
        let sizing = Sizing::anchored(density, margin, strut, &baseline, &p).map_err(fail)?;
        let model = MassModel { wheel, sizing };
        let p = super::spec::sized(p, &model);
        sizing
            .check(&space.design(&[1.0; 4], Joint::Free), &p)
            .map_err(fail)?;
        Ok(model)
    }

    pub(super) fn terrain(&self, i: usize, t: &RawTerrain) -> Result<TerrainSpec, StudyError> {
        let key = |k: &str| format!("terrain[{i}].{k}");
        let size = match &t.size_m {
            Some(s) => {
                let (lx, ly) = match *s.get_ref() {
                    schema::Size::Square(l) => (l, l),
                    schema::Size::Sides([lx, ly]) => (lx, ly),
                };
                if !(lx > 0.0 && lx <= 1e4 && ly > 0.0 && ly <= 1e4) {
                    let shown = match *s.get_ref() {
                        schema::Size::Square(l) => format!("{l}"),
                        schema::Size::Sides(v) => format!("{v:?}"),
                    };
                    return Err(self.bad(
                        s.span(),
                        &key("size_m"),
                        shown,
                        "a side in (0, 1e4] m, or [along, across] in (0, 1e4] m",
                    ));
                }
                Some((lx, ly))
            }
            None => None,
        };
        // The grid for a patch of `size` with `n` samples along the course, the spacing the
        // same across it.
        let grid_of = |(lx, ly): (f64, f64), n: usize| {
            let ny = ((n as f64 * ly / lx).round() as usize).max(16);
            GridSpec::new(n, ny, lx, ly).expect("size and samples checked above")
        };
        let samples = match &t.samples {
            Some(n) => Some(self.count(n, &key("samples"), 16, 4096)? as usize),
            None => None,
        };
        let band = match &t.band_per_m {
            None => None,
            Some(b) => {
                let [lo, hi] = *b.get_ref();
                Some(Band::new(lo, hi).map_err(|_| {
                    self.bad(
                        b.span(),
                        &key("band_per_m"),
                        format!("[{lo}, {hi}]"),
                        "[fmin, fmax] cycles/m with 0 ≤ fmin < fmax",
                    )
                })?)
            }
        };
        let (params, grid, source) = match (&t.hurst, &t.sigma, &t.scan) {
            (Some(h), Some(s), None) => {
                let hurst = self.real(h, &key("hurst"), 0.0, 1.0, true)?;
                let sigma = self.real(s, &key("sigma"), 0.0, 1.0, true)?;
                let l = size.unwrap_or((1.0, 1.0));
                // 256 samples a metre along the course unless given.
                let n = samples.unwrap_or(((256.0 * l.0).round() as usize).clamp(16, 4096));
                let params = FbmParams::new(hurst, sigma, band.unwrap_or(Band::ALL))
                    .expect("H and σ checked above");
                let grid = grid_of(l, n);
                (params, grid, TerrainSource::Given)
            }
            (None, None, Some(scan)) => {
                let file = self.resolve(scan.get_ref());
                let scan_error = |msg: String| {
                    self.bad(
                        scan.span(),
                        &key("scan"),
                        format!("{:?}", scan.get_ref()),
                        msg,
                    )
                };
                let map = terrain::io::read(&file, None)
                    .map_err(|e| scan_error(format!("a readable height map ({e})")))?;
                let options = FitOptions {
                    band,
                    ..FitOptions::default()
                };
                let fit = terrain::fit(&map, &options)
                    .map_err(|e| scan_error(format!("a scan that can be fitted ({e})")))?;
                if !(fit.hurst > 0.0 && fit.hurst < 1.0) {
                    return Err(scan_error(format!(
                        "a scan whose fitted H lies in (0, 1) (got {:.3})",
                        fit.hurst
                    )));
                }
                let ((x0, x1), (y0, y1)) = map.extent();
                let (lx, ly) = (x1 - x0, y1 - y0);
                let l = size.unwrap_or((lx.min(ly), lx.min(ly)));
                let n = samples.unwrap_or(((l.0 / map.dx()).round() as usize).max(16));
                let params =
                    FbmParams::new(fit.hurst, fit.sigma, fit.band).expect("fitted in range");
                let grid = grid_of(l, n);
                let source = TerrainSource::Fitted {
                    scan: file,
                    hurst_ci: fit.hurst_ci,
                    sigma_ci: fit.sigma_ci,
                };
                (params, grid, source)
            }
            _ => {
                return Err(self.bad(
                    t.name.span(),
                    &format!("terrain[{i}]"),
                    format!("{:?}", t.name.get_ref()),
                    "either `hurst` and `sigma`, or `scan` (a file to fit), not both",
                ));
            }
        };
        let soil = match &t.soil {
            None => None,
            Some(v) => Some(self.soil(v, &key("soil"), t.name.span())?),
        };
        Ok(TerrainSpec {
            name: t.name.get_ref().clone(),
            params,
            grid,
            source,
            soil,
        })
    }

    pub(super) fn rover(
        &self,
        raw: Option<&schema::RawRover>,
        cases: Option<&schema::RawCases>,
    ) -> Result<RoverSpec, StudyError> {
        let preset = raw
            .and_then(|r| r.preset.as_ref())
            .map(|p| p.get_ref().0)
            .unwrap_or(Preset::PaperD90);
        let joint = raw
            .and_then(|r| r.joint.as_ref())
            .map(|j| j.get_ref().0)
            .unwrap_or(Joint::Free);
        let mut overrides = Vec::new();
        // Overrides must hold for every preset and joint the study will build.
        let mut presets = vec![preset];
        let mut joints = vec![joint];
        if let Some(c) = cases {
            presets.extend(c.presets.iter().map(|p| p.get_ref().0));
            joints.extend(c.joints.iter().map(|j| j.get_ref().0));
        }
        let set = raw.map(|r| &r.set);
        let mut builds: Vec<_> = presets
            .iter()
            .flat_map(|&p| joints.iter().map(move |&j| p.build(j)))
            .collect();
        for (k, v) in set.into_iter().flatten() {
            let key = format!("rover.set.{}", k.get_ref());
            for (d, p) in &mut builds {
                rover::set(d, p, k.get_ref(), *v.get_ref()).map_err(|e| {
                    let allowed = match &e {
                        rover::RoverError::UnknownKey { known, .. } => {
                            format!("a rover parameter key ({known})")
                        }
                        other => other.to_string(),
                    };
                    self.bad(v.span(), &key, v.get_ref(), allowed)
                })?;
            }
            overrides.push((k.get_ref().clone(), *v.get_ref()));
        }
        Ok(RoverSpec {
            preset,
            joint,
            overrides,
        })
    }

    pub(super) fn protocol(&self, raw: schema::RawProtocol) -> Result<Protocol, StudyError> {
        let mut p = Protocol::default();
        // (value, key, field, lowest, highest, unit factor to SI)
        let fields: [ProtocolField; 9] = [
            (&raw.start_x, "start_x", &mut p.start_x, 0.0, 1.0, 1.0),
            (
                &raw.start_half_width,
                "start_half_width",
                &mut p.start_half_width,
                0.0,
                0.45,
                1.0,
            ),
            (
                &raw.start_yaw_deg,
                "start_yaw_deg",
                &mut p.start_yaw,
                0.0,
                90.0,
                1f64.to_radians(),
            ),
            (&raw.goal_x, "goal_x", &mut p.goal_x, 0.0, 1.0, 1.0),
            (
                &raw.stuck_window_s,
                "stuck_window_s",
                &mut p.stuck_window,
                0.05,
                60.0,
                1.0,
            ),
            (
                &raw.stuck_progress_m,
                "stuck_progress_m",
                &mut p.stuck_progress,
                0.0,
                1.0,
                1.0,
            ),
            (
                &raw.time_limit_s,
                "time_limit_s",
                &mut p.time_limit,
                0.1,
                3600.0,
                1.0,
            ),
            (
                &raw.tip_angle_deg,
                "tip_angle_deg",
                &mut p.tip_angle,
                1.0,
                180.0,
                1f64.to_radians(),
            ),
            (&raw.settle_s, "settle_s", &mut p.settle, 0.0, 10.0, 1.0),
        ];
        for (v, key, field, lo, hi, unit) in fields {
            if let Some(v) = v {
                *field = self.real(v, &format!("protocol.{key}"), lo, hi, false)? * unit;
            }
        }
        if p.goal_x <= p.start_x {
            let span = raw.goal_x.as_ref().map(|g| g.span()).unwrap_or(0..0);
            return Err(self.bad(
                span,
                "protocol.goal_x",
                p.goal_x,
                format!("beyond start_x = {}", p.start_x),
            ));
        }
        Ok(p)
    }

    pub(super) fn estimator(
        &self,
        raw: &schema::RawEstimator,
    ) -> Result<EstimatorSpec, StudyError> {
        let seed = self.count(&raw.seed, "estimator.seed", 0, i64::MAX)?;
        let trials = self.count(&raw.trials, "estimator.trials", 1, 1_000_000)?;
        let method: Method = raw
            .interval
            .as_ref()
            .map_or(Method::Wilson, |m| (*m.get_ref()).into());
        let level = match &raw.level {
            Some(l) => self.real(l, "estimator.level", 0.5, 1.0, true)?,
            None => 0.95,
        };
        let required = match &raw.required {
            Some(r) => self.real(r, "estimator.required", 0.0, 1.0, false)?,
            None => 0.8,
        };
        let mission_distance = raw
            .mission_distance_m
            .as_ref()
            .map(|m| self.real(m, "estimator.mission_distance_m", 0.0, 1e7, true))
            .transpose()?;
        let cache_bytes = match &raw.cache_mb {
            Some(c) => (self.real(c, "estimator.cache_mb", 0.0, 1e6, false)? * 1e6) as usize,
            None => DEFAULT_CACHE_BYTES,
        };
        let stopping = match &raw.stopping {
            None => None,
            Some(s) => {
                let batch = self.count(&s.batch, "estimator.stopping.batch", 1, 1_000_000)?;
                let half_width = self.real(
                    &s.half_width,
                    "estimator.stopping.half_width",
                    0.0,
                    0.5,
                    true,
                )?;
                let max_trials = self.count(
                    &s.max_trials,
                    "estimator.stopping.max_trials",
                    batch as i64,
                    1_000_000,
                )?;
                Some(Stopping {
                    batch,
                    half_width,
                    required: raw.required.as_ref().map(|_| required),
                    max_trials,
                })
            }
        };
        Ok(EstimatorSpec {
            seed,
            trials,
            interval: IntervalSpec { method, level },
            required,
            mission_distance,
            cache_bytes,
            stopping,
        })
    }
}
