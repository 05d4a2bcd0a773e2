//! Reading a study file: TOML into the raw schema, then every value checked into a [`Study`],
//! each error naming the file, the line and the key.

use std::ops::Range;
use std::path::{Path, PathBuf};

use super::schema::{self, RawBackend, RawStudy, S};
use super::*;
use crate::cluster::SlurmSpec;
use crate::rover::DEFAULT_DISK_PITCH;

/// Reads and validates a study file.
pub fn load(path: &Path) -> Result<Study, StudyError> {
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse(path, &text)
}

/// Validates study `text` as if read from `path`.
pub fn parse(path: &Path, text: &str) -> Result<Study, StudyError> {
    let v = Validator { path, text };
    let raw: RawStudy = toml::from_str(text).map_err(|e| v.syntax(&e))?;
    v.study(raw)
}

/// A protocol key: its value, name, target field, allowed range and unit factor to SI.
pub(super) type ProtocolField<'a> = (&'a Option<S<f64>>, &'a str, &'a mut f64, f64, f64, f64);

/// Validation context: the file and its text, to turn spans into lines.
pub(super) struct Validator<'a> {
    pub(super) path: &'a Path,
    pub(super) text: &'a str,
}

impl Validator<'_> {
    pub(super) fn line(&self, span: Range<usize>) -> usize {
        let at = span.start.min(self.text.len());
        self.text[..at].matches('\n').count() + 1
    }

    pub(super) fn syntax(&self, e: &toml::de::Error) -> StudyError {
        let span = e.span().unwrap_or(0..0);
        let line = self.line(span.clone());
        // The key is on the error's line, left of `=`, under the nearest table header above.
        let line_text = self.text.lines().nth(line - 1).unwrap_or("");
        let key = line_text
            .split_once('=')
            .map(|(k, _)| k.trim())
            .filter(|k| !k.is_empty() && !k.starts_with('['))
            .map(|k| {
                let table = self
                    .text
                    .lines()
                    .take(line - 1)
                    .filter_map(|l| {
                        let l = l.trim();
                        l.starts_with('[')
                            .then(|| l.trim_matches(['[', ']']).to_owned())
                    })
                    .last();
                match table {
                    Some(t) => format!("`{t}.{k}`: "),
                    None => format!("`{k}`: "),
                }
            })
            .unwrap_or_default();
        LoadError::Syntax {
            path: self.path.to_owned(),
            line,
            key,
            message: e
                .message()
                .trim()
                .replace('\n', " ")
                .replace("expected i64", "expected an integer")
                .replace("expected f64", "expected a number"),
        }
        .into()
    }

    pub(super) fn bad(
        &self,
        span: Range<usize>,
        key: &str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> StudyError {
        LoadError::Value {
            path: self.path.to_owned(),
            line: self.line(span),
            key: key.to_owned(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
        .into()
    }

    /// A finite float in `[lo, hi]` (bounds may be infinite); `open` excludes the ends.
    pub(super) fn real(
        &self,
        v: &S<f64>,
        key: &str,
        lo: f64,
        hi: f64,
        open: bool,
    ) -> Result<f64, StudyError> {
        let x = *v.get_ref();
        let inside = if open {
            x > lo && x < hi
        } else {
            x >= lo && x <= hi
        };
        if x.is_finite() && inside {
            Ok(x)
        } else {
            let (l, r) = if open { ('(', ')') } else { ('[', ']') };
            Err(self.bad(
                v.span(),
                key,
                x,
                format!("a finite number in {l}{lo}, {hi}{r}"),
            ))
        }
    }

    pub(super) fn count(&self, v: &S<i64>, key: &str, lo: i64, hi: i64) -> Result<u64, StudyError> {
        let x = *v.get_ref();
        if (lo..=hi).contains(&x) {
            Ok(x as u64)
        } else {
            Err(self.bad(v.span(), key, x, format!("an integer in [{lo}, {hi}]")))
        }
    }

    pub(super) fn resolve(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            return p.to_owned();
        }
        // Lexically: `studies/../results` → `results` (no file-system access, no symlinks).
        let mut out = PathBuf::new();
        for c in self
            .path
            .parent()
            .unwrap_or(Path::new(""))
            .join(p)
            .components()
        {
            match c {
                std::path::Component::ParentDir
                    if matches!(
                        out.components().next_back(),
                        Some(std::path::Component::Normal(_))
                    ) =>
                {
                    out.pop();
                }
                std::path::Component::CurDir => {}
                other => out.push(other),
            }
        }
        if out.as_os_str().is_empty() {
            out.push(".");
        }
        out
    }

    pub(super) fn study(&self, raw: RawStudy) -> Result<Study, StudyError> {
        let name = match &raw.name {
            Some(n) => {
                let s = n.get_ref();
                let ok = !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if !ok {
                    return Err(self.bad(
                        n.span(),
                        "name",
                        format!("{s:?}"),
                        "letters, digits, `_` or `-` (it names the results folder)",
                    ));
                }
                s.clone()
            }
            None => self
                .path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "study".into()),
        };
        if raw.terrain.is_empty() {
            return Err(self.bad(0..0, "terrain", "[]", "at least one [[terrain]] table"));
        }
        let mut terrains: Vec<TerrainSpec> = Vec::new();
        for (i, t) in raw.terrain.iter().enumerate() {
            let spec = self.terrain(i, t)?;
            if terrains.iter().any(|o| o.name == spec.name) {
                return Err(self.bad(
                    t.name.span(),
                    &format!("terrain[{i}].name"),
                    format!("{:?}", spec.name),
                    "a name not used by another terrain",
                ));
            }
            terrains.push(spec);
        }
        if let (Some(c), Some(_)) = (&raw.calibration, &raw.calibrate) {
            return Err(self.bad(
                c.span(),
                "calibration",
                format!("{:?}", c.get_ref()),
                "no included calibration in a file that has [calibrate] (it fits its own values)",
            ));
        }
        let included = match &raw.calibration {
            Some(f) => Some(self.included(f, &terrains)?),
            None => None,
        };
        for (name, v) in included.iter().flat_map(|i| &i.values) {
            if let Some(t) = name.strip_prefix("sigma_scale.") {
                let i = terrains.iter().position(|x| x.name == t).expect("checked");
                terrains[i].params.sigma *= v;
            }
            if let Some(rest) = name.strip_prefix("soil.") {
                let (key, only) = rest
                    .split_once('.')
                    .map_or((rest, None), |(k, t)| (k, Some(t)));
                for t in terrains
                    .iter_mut()
                    .filter(|t| only.is_none_or(|n| t.name == n))
                {
                    if let Some(s) = t.soil.as_mut() {
                        s.set(key, *v);
                    }
                }
            }
        }
        let mut rover = self.rover(raw.rover.as_ref(), raw.cases.as_ref())?;
        if let Some(inc) = &included {
            // Checked against every preset and joint when the file was read.
            let set: Vec<_> = (inc.values.iter())
                .filter(|(n, _)| !n.starts_with("sigma_scale") && !n.starts_with("soil."))
                .cloned()
                .collect();
            // The file's own overrides come after, so they win.
            rover.overrides.splice(0..0, set);
        }
        // A disk reads the ground along its mid-plane only: on a terrain finer than the default
        // pitch the disks narrow to its grid step, unless the study sets the pitch itself.
        let finest = (terrains.iter().map(|t| t.grid.step())).fold(DEFAULT_DISK_PITCH, f64::min);
        if finest < DEFAULT_DISK_PITCH && !rover.overrides.iter().any(|(k, _)| k == "disk_pitch") {
            rover
                .overrides
                .insert(0, ("disk_pitch".to_string(), finest));
        }
        let protocol = self.protocol(raw.protocol.unwrap_or_default())?;
        let estimator = self.estimator(&raw.estimator)?;
        let find_terrain = |n: &S<String>, key: &str| self.terrain_index(n, key, &terrains);
        let cases = match &raw.cases {
            None => None,
            Some(c) => {
                let terrains = c
                    .terrains
                    .iter()
                    .map(|n| find_terrain(n, "cases.terrains"))
                    .collect::<Result<Vec<_>, _>>()?;
                for (key, empty) in [
                    ("cases.terrains", c.terrains.is_empty()),
                    ("cases.presets", c.presets.is_empty()),
                    ("cases.joints", c.joints.is_empty()),
                ] {
                    if empty {
                        return Err(self.bad(0..0, key, "[]", "a non-empty list"));
                    }
                }
                let reading = |r: &schema::RawReading,
                               key: &str|
                 -> Result<ReadingSpec, StudyError> {
                    let calibrated = r.calibrated.as_ref().filter(|c| *c.get_ref());
                    let sigma_scale = match (&r.sigma_scale, calibrated) {
                            (Some(s), None) => {
                                self.real(s, &format!("{key}.sigma_scale"), 0.0, 100.0, true)?
                            }
                            (None, Some(c)) => included
                                .as_ref()
                                .and_then(|i| i.get("sigma_scale"))
                                .ok_or_else(|| {
                                    self.bad(
                                        c.span(),
                                        &format!("{key}.calibrated"),
                                        true,
                                        "a study with `calibration = FILE` whose values include sigma_scale",
                                    )
                                })?,
                            (Some(s), Some(_)) => {
                                return Err(self.bad(
                                    s.span(),
                                    &format!("{key}.sigma_scale"),
                                    s.get_ref(),
                                    "either sigma_scale or calibrated = true, not both",
                                ));
                            }
                            (None, None) => {
                                return Err(self.bad(
                                    0..0,
                                    &format!("{key}.sigma_scale"),
                                    "missing",
                                    "sigma_scale = x, or calibrated = true",
                                ));
                            }
                        };
                    Ok(ReadingSpec {
                        label: r.label.clone(),
                        sigma_scale,
                        why: r.why.clone(),
                    })
                };
                Some(CasesSpec {
                    terrains,
                    presets: c.presets.iter().map(|p| p.get_ref().0).collect(),
                    joints: c.joints.iter().map(|j| j.get_ref().0).collect(),
                    reading: match &c.reading {
                        Some(r) => reading(r, "cases.reading")?,
                        None => ReadingSpec {
                            label: "σ as given".into(),
                            sigma_scale: 1.0,
                            why: String::new(),
                        },
                    },
                    other_reading: c
                        .other_reading
                        .as_ref()
                        .map(|r| reading(r, "cases.other_reading"))
                        .transpose()?,
                })
            }
        };
        let robustness = match &raw.robustness {
            None => RobustnessSpec {
                factors: vec![1.0, 1.25, 1.5, 2.0],
                hurst_delta: 0.0,
                trials: estimator.trials,
                terrain: 0,
                fit_upper: None,
            },
            Some(r) => {
                let factors = match &r.factors {
                    None => vec![1.0, 1.25, 1.5, 2.0],
                    Some(f) => {
                        let list = f.get_ref();
                        let ok = !list.is_empty()
                            && list.iter().all(|x| x.is_finite() && *x > 0.0 && *x <= 10.0)
                            && list.windows(2).all(|w| w[0] < w[1]);
                        if !ok {
                            return Err(self.bad(
                                f.span(),
                                "robustness.factors",
                                format!("{list:?}"),
                                "a non-empty, strictly ascending list of factors in (0, 10]",
                            ));
                        }
                        list.clone()
                    }
                };
                let hurst_delta = match &r.hurst_delta {
                    None => 0.0,
                    Some(d) => self.real(d, "robustness.hurst_delta", 0.0, 0.5, false)?,
                };
                let terrain = match &r.terrain {
                    None => 0,
                    Some(n) => find_terrain(n, "robustness.terrain")?,
                };
                if let Some(d) = &r.hurst_delta {
                    let h = terrains[terrain].params.hurst;
                    if h - hurst_delta <= 0.0 {
                        return Err(self.bad(
                            d.span(),
                            "robustness.hurst_delta",
                            hurst_delta,
                            format!("less than the swept terrain's H = {h}"),
                        ));
                    }
                }
                RobustnessSpec {
                    factors,
                    hurst_delta,
                    trials: match &r.trials {
                        None => estimator.trials,
                        Some(n) => self.count(n, "robustness.trials", 1, 1_000_000)?,
                    },
                    terrain,
                    fit_upper: None,
                }
            }
        };
        let robustness = anchored_on_fit(robustness, &terrains);
        let out_dir = match raw.output.as_ref().and_then(|o| o.dir.as_ref()) {
            Some(d) => self.resolve(d.get_ref()),
            None => PathBuf::from("results").join(&name),
        };
        let backend = match &raw.backend {
            Some(b) => self.backend(b)?,
            None => SlurmSpec::default(),
        };
        let search = match &raw.search {
            Some(r) => Some(self.search(r, &robustness, &rover, estimator.required)?),
            None => None,
        };
        if let (Some(s), Some(r)) = (&search, &raw.search) {
            // Where robustness.trials came from: its own key, else estimator.trials.
            let rob_at = (raw.robustness.as_ref().and_then(|r| r.trials.as_ref()))
                .map_or(("estimator.trials", raw.estimator.trials.span()), |t| {
                    ("robustness.trials", t.span())
                });
            let t = &terrains[robustness.terrain];
            let course = (protocol.goal_x - protocol.start_x) * t.grid.lx;
            let (interval, fin) = (estimator.interval, s.effort.final_trials);
            self.trials_can_meet(
                s,
                fin,
                ("search.final_trials", r.final_trials.span()),
                course,
                interval,
            )?;
            self.trials_can_meet(s, robustness.trials, rob_at, course, interval)?;
        }
        let observed = self.observed(&raw.observed, raw.observed_csv.as_ref(), &terrains)?;
        let calibrate = match &raw.calibrate {
            Some(c) => {
                let builds: Vec<_> = observed
                    .iter()
                    .map(|o| rover.build_with(o.preset, o.joint))
                    .collect();
                Some(self.calibrate(c, &terrains, &observed, &builds)?)
            }
            None => None,
        };
        Ok(Study {
            path: self.path.to_owned(),
            text: self.text.to_owned(),
            name,
            description: raw.description.unwrap_or_default(),
            terrains,
            rover,
            protocol,
            estimator,
            search,
            cases,
            robustness,
            out_dir,
            observed,
            calibrate,
            calibration: included,
            backend,
        })
    }

    /// The `[backend]` table: every count at least 1, names without spaces.
    fn backend(&self, b: &RawBackend) -> Result<SlurmSpec, StudyError> {
        let d = SlurmSpec::default();
        let word = |v: &Option<S<String>>, key: &str| -> Result<Option<String>, StudyError> {
            match v {
                None => Ok(None),
                Some(s)
                    if !s.get_ref().is_empty() && !s.get_ref().contains(char::is_whitespace) =>
                {
                    Ok(Some(s.get_ref().clone()))
                }
                Some(s) => Err(self.bad(
                    s.span(),
                    &format!("backend.{key}"),
                    format!("\"{}\"", s.get_ref()),
                    "a non-empty Slurm name without spaces",
                )),
            }
        };
        let count = |v: &Option<S<i64>>, key: &str, default: u64, hi: i64| match v {
            None => Ok(default),
            Some(n) => self.count(n, &format!("backend.{key}"), 1, hi),
        };
        Ok(SlurmSpec {
            partition: word(&b.partition, "partition")?,
            account: word(&b.account, "account")?,
            time_limit: word(&b.time_limit, "time_limit")?,
            tasks_per_array: match &b.tasks_per_array {
                None => None,
                Some(n) => Some(self.count(n, "backend.tasks_per_array", 1, 100_000)? as u32),
            },
            trials_per_task: count(
                &b.trials_per_task,
                "trials_per_task",
                d.trials_per_task,
                1_000_000,
            )?,
            cpus_per_task: count(
                &b.cpus_per_task,
                "cpus_per_task",
                u64::from(d.cpus_per_task),
                1024,
            )? as u32,
            max_attempts: count(
                &b.max_attempts,
                "max_attempts",
                u64::from(d.max_attempts),
                100,
            )? as u32,
            extra_args: b.extra_args.iter().map(|a| a.get_ref().clone()).collect(),
        })
    }

    pub(super) fn range(
        &self,
        v: &S<[f64; 2]>,
        key: &str,
        lo: f64,
        hi: f64,
    ) -> Result<[f64; 2], StudyError> {
        let [a, b] = *v.get_ref();
        if a.is_finite() && b.is_finite() && lo <= a && a < b && b <= hi {
            Ok([a, b])
        } else {
            Err(self.bad(
                v.span(),
                key,
                format!("[{a}, {b}]"),
                format!("[min, max] with {lo} ≤ min < max ≤ {hi}"),
            ))
        }
    }
}

/// "Rougher than fitted", from the fit: for a terrain fitted to a scan, the sweep also runs at
/// the fit's 95% upper bound on σ, and (unless the study sets `hurst_delta`) its rougher-H
/// series is at the fit's lower bound on H. A parametric terrain's sweep is left as given.
fn anchored_on_fit(mut spec: RobustnessSpec, terrains: &[TerrainSpec]) -> RobustnessSpec {
    let t = &terrains[spec.terrain];
    let TerrainSource::Fitted {
        hurst_ci, sigma_ci, ..
    } = &t.source
    else {
        return spec;
    };
    let upper = sigma_ci[1] / t.params.sigma;
    if upper.is_finite() && upper > 1.0 && upper <= 10.0 {
        if !spec
            .factors
            .iter()
            .any(|f| (f - upper).abs() <= 1e-9 * upper)
        {
            spec.factors.push(upper);
            spec.factors.sort_by(f64::total_cmp);
        }
        spec.fit_upper = Some(upper);
    }
    let below = t.params.hurst - hurst_ci[0];
    if spec.hurst_delta == 0.0 && below > 0.0 && hurst_ci[0] > 0.0 {
        spec.hurst_delta = below;
    }
    spec
}
