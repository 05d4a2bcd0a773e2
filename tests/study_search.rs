//! The design search: constraints never violated, resume after a crash gives identical
//! results, fresh terrains for the front, thread-count invariance.

use std::ops::Range;
use std::path::Path;
use std::sync::Mutex;

use proptest::prelude::*;
use rover_opt::cluster::BackendError;
use rover_opt::estimate::{EstimateError, TerrainBank, terrain_seed};
use rover_opt::optimize::{Reliability, feasible};
use rover_opt::rover::{Design, RoverParams};
use rover_opt::sim::{Cause, Outcome, TrialOutcome};
use rover_opt::study::{self, Simulator, Study, TrialRunner};

use crate::util::{Dir, stderr};

fn study_text(d: [f64; 2], w: [f64; 2], mass: f64, env: [f64; 3], samples: usize) -> String {
    format!(
        r#"
name = "tiny"
[[terrain]]
name = "gravel"
hurst = 0.33
sigma = 0.007
samples = {samples}
[rover]
preset = "paper-d90"
[estimator]
seed = 9
trials = 4
required = 0.5
[search]
joints = ["free", "fixed"]
diameter_m = [{}, {}]
width_m = [{}, {}]
clearance_m = [0.02, 0.09]
stiffness_n_per_m = [1500.0, 8000.0]
mass_budget_kg = {mass}
envelope_m = [{}, {}, {}]
budgets = 3
swarm_particles = 3
swarm_iterations = 1
nelder_mead_iterations = 3
first_trials = 3
full_trials = 5
final_trials = 4
[search.quick]
budgets = 2
swarm_particles = 2
swarm_iterations = 0
nelder_mead_iterations = 2
first_trials = 2
full_trials = 3
final_trials = 3
robustness_trials = 2
[robustness]
factors = [1.0, 2.0]
trials = 3
"#,
        d[0], d[1], w[0], w[1], env[0], env[1], env[2]
    )
}

fn parse(text: &str) -> Study {
    study::parse(Path::new("tiny.toml"), text).unwrap()
}

/// A stand-in for the simulator: success with a probability that grows with the wheel
/// diameter, drawn from (bank seed, k) alone; it records every request.
/// One request: the design, the bank seed, the σ scale's bits and the trials.
type Call = (Design, u64, u64, Range<u64>);

struct Surrogate {
    calls: Mutex<Vec<Call>>,
    /// Fail (as a crash would) once this many trials have been run.
    crash_after: Option<u64>,
    /// The stand-in's physics fingerprint.
    physics: u64,
    /// Whether each request's terrains were on soil.
    on_soil: Mutex<Vec<bool>>,
    /// Immobilised after an exponential distance instead (see [`Surrogate::rate`]).
    traverses: bool,
    /// Energy per trial 0.01 J·m / D (bigger wheels spend less), not 1 + w.
    energy_falls_with_d: bool,
}

impl Surrogate {
    /// Trials run so far.
    fn trials_run(&self) -> u64 {
        let calls = self.calls.lock().unwrap();
        calls.iter().map(|c| c.3.end - c.3.start).sum()
    }

    fn new(crash_after: Option<u64>) -> Self {
        Self {
            calls: Mutex::new(Vec::new()),
            crash_after,
            physics: 1,
            on_soil: Mutex::new(Vec::new()),
            traverses: false,
            energy_falls_with_d: false,
        }
    }

    /// The traverse stand-in: a rover immobilised after an exponential distance whose rate
    /// per metre falls with the wheel diameter, λ = 2 (0.05 m / D)² (5.6 /m at D = 30 mm,
    /// 0.41 /m at 110 mm); a trial that gets 0.6 m crosses.
    fn traverses() -> Self {
        Self {
            traverses: true,
            ..Self::new(None)
        }
    }

    fn rate(d: &Design, scale: f64) -> f64 {
        2.0 * (0.05 / d.wheel_diameter).powi(2) * scale
    }
}

impl TrialRunner for Surrogate {
    fn run(
        &self,
        design: &Design,
        _params: &RoverParams,
        bank: &TerrainBank,
        scale: f64,
        ks: Range<u64>,
    ) -> Result<Vec<TrialOutcome>, BackendError> {
        let mut calls = self.calls.lock().unwrap();
        let done: u64 = calls.iter().map(|c| c.3.end - c.3.start).sum();
        if let Some(limit) = self.crash_after
            && done + (ks.end - ks.start) > limit
        {
            return Err(BackendError::Estimate(EstimateError::Diverged {
                k: ks.start,
                source: rover_opt::sim::Diverged { time: 0.0 },
            }));
        }
        calls.push((*design, bank.seed(), scale.to_bits(), ks.clone()));
        self.on_soil.lock().unwrap().push(bank.soil().is_some());
        let p = ((design.wheel_diameter - 0.03) / 0.07 / scale).clamp(0.0, 1.0);
        let rate = Self::rate(design, scale);
        let energy = if self.energy_falls_with_d {
            0.01 / design.wheel_diameter
        } else {
            1.0 + design.wheel_width
        };
        Ok(ks
            .map(|k| {
                let u = (terrain_seed(bank.seed(), k) >> 11) as f64 / (1u64 << 53) as f64;
                if self.traverses {
                    let x = -(1.0 - u).ln() / rate;
                    let ok = x >= 0.6;
                    return TrialOutcome {
                        outcome: if ok { Outcome::Success } else { Outcome::Stuck },
                        cause: (!ok).then_some(Cause::Blocked),
                        distance: x.min(0.6),
                        ..outcome(energy)
                    };
                }
                let ok = u < p;
                TrialOutcome {
                    outcome: if ok { Outcome::Success } else { Outcome::Stuck },
                    cause: (!ok).then_some(Cause::Blocked),
                    distance: if ok { 0.6 } else { 0.6 * p * u },
                    ..outcome(energy)
                }
            })
            .collect())
    }

    fn physics(&self) -> u64 {
        self.physics
    }
}

/// A crossing with nothing else set, spending `energy`.
fn outcome(energy: f64) -> TrialOutcome {
    TrialOutcome::ended(Outcome::Success, 0.6, 1.0, energy)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Random spaces, budgets and envelopes: every design the search asks to simulate, and
    /// every design it reports, meets the bounds, the mass budget and the envelope.
    #[test]
    fn no_evaluated_or_reported_design_violates_a_constraint(
        d_lo in 0.03f64..0.06, d_span in 0.02f64..0.08,
        w_lo in 0.01f64..0.03, w_span in 0.01f64..0.05,
        mass in 3.90f64..4.6,
        l in 0.27f64..0.36, w in 0.27f64..0.34, h in 0.09f64..0.2,
    ) {
        let text = study_text([d_lo, d_lo + d_span], [w_lo, w_lo + w_span], mass, [l, w, h], 32);
        // A study in which no design could be feasible is refused at load, naming the key.
        let s = match study::parse(Path::new("tiny.toml"), &text) {
            Ok(s) => s,
            Err(study::StudyError::Load(study::LoadError::Value { key, .. }))
                if key == "search.mass_budget_kg" || key == "search.envelope_m" =>
            {
                return Ok(());
            }
            Err(e) => panic!("{e}"),
        };
        let spec = s.search.clone().unwrap();
        let runner = Surrogate::new(None);
        let r = study::run_search(&s, false, &runner, None, false).unwrap();
        let params = study::search_params(&s, &spec);
        for e in &r.designs {
            prop_assert!(spec.space.contains(&e.design), "{:?}", e.design);
            prop_assert!(feasible(&e.design, &params, &spec.constraints), "{:?} {:?}", e.derived, spec.constraints);
        }
        for (d, seed, _, _) in runner.calls.lock().unwrap().iter() {
            // The baseline is a reference, simulated only when it is itself feasible.
            prop_assert!(feasible(d, &params, &spec.constraints), "simulated an infeasible design {d:?}");
            let _ = seed;
        }
        for f in &r.front {
            prop_assert!(feasible(&f.evaluated.design, &params, &spec.constraints));
        }
    }
}

fn feasible_text() -> String {
    study_text([0.03, 0.11], [0.01, 0.07], 4.40, [0.34, 0.33, 0.16], 32)
}

#[test]
fn the_sigma_margin_agrees_with_the_fresh_lower_bound_beside_it() {
    let s = parse(&feasible_text());
    let r = study::run_search(&s, false, &Surrogate::new(None), None, false).unwrap();
    let required = s.estimator.required;
    assert_eq!(s.robustness.factors[0].to_bits(), 1f64.to_bits());
    assert!(!r.front.is_empty());
    for f in r.front.iter().chain(&r.baseline) {
        let (factor, e) = f.robustness[0];
        assert_eq!(factor.to_bits(), 1f64.to_bits());
        assert_eq!(e, f.fresh, "factor 1 is the table's fresh estimate");
        let meets = f.fresh.lower_bound >= required;
        assert_eq!(
            f.margin.is_some(),
            meets,
            "lower bound {} against {required}, margin {:?}",
            f.fresh.lower_bound,
            f.margin
        );
        // Run factor by factor, ascending, up to the first that fails the requirement.
        let (last, before) = f.robustness.split_last().unwrap();
        assert!(before.iter().all(|(_, e)| e.lower_bound >= required));
        assert!(
            last.1.lower_bound < required || f.robustness.len() == s.robustness.factors.len(),
            "{:?}",
            f.robustness
        );
        for (i, (factor, _)) in f.robustness.iter().enumerate() {
            assert_eq!(factor.to_bits(), s.robustness.factors[i].to_bits());
        }
    }
}

#[test]
fn the_front_is_judged_on_fresh_terrains_never_used_in_the_search() {
    let s = parse(&feasible_text());
    let runner = Surrogate::new(None);
    let r = study::run_search(&s, false, &runner, None, false).unwrap();
    assert!(!r.front.is_empty());
    let calls = runner.calls.lock().unwrap();
    let search_seed = s.estimator.seed;
    assert_ne!(r.fresh_seed, search_seed);
    let search_terrains: std::collections::HashSet<u64> = calls
        .iter()
        .filter(|c| c.1 == search_seed)
        .flat_map(|c| c.3.clone().map(|k| terrain_seed(search_seed, k)))
        .collect();
    let fresh_terrains: std::collections::HashSet<u64> = calls
        .iter()
        .filter(|c| c.1 == r.fresh_seed)
        .flat_map(|c| c.3.clone().map(|k| terrain_seed(r.fresh_seed, k)))
        .collect();
    assert!(!fresh_terrains.is_empty());
    assert!(search_terrains.is_disjoint(&fresh_terrains));
    // Every front design's fresh estimate has exactly the final trials, from fresh calls only.
    for f in &r.front {
        assert_eq!(f.fresh.trials, r.effort.final_trials);
        let fresh_calls: u64 = calls
            .iter()
            .filter(|c| c.0 == f.evaluated.design && c.1 == r.fresh_seed && c.2 == 1f64.to_bits())
            .map(|c| c.3.end - c.3.start)
            .sum();
        // Factor 1 of the robustness sweep is the fresh estimate itself: no more trials.
        assert_eq!(fresh_calls, r.effort.final_trials);
    }
    // No design was simulated twice on the same trial (the journal/cache reuses results).
    let mut seen = std::collections::HashSet::new();
    for c in calls.iter() {
        for k in c.3.clone() {
            let key = (format!("{:?}", c.0), c.1, c.2, k);
            assert!(seen.insert(key), "trial simulated twice: {c:?}");
        }
    }
}

#[test]
fn a_search_interrupted_anywhere_resumes_to_identical_results() {
    let s = parse(&feasible_text());
    let d = Dir::new();
    let reference = {
        let journal = d.path("ref.jsonl");
        let r = study::run_search(&s, false, &Surrogate::new(None), Some(&journal), false).unwrap();
        (
            study::designs_csv(&r),
            study::pareto_csv(&r, &s.robustness.factors),
        )
    };
    let total: u64 = {
        let runner = Surrogate::new(None);
        study::run_search(&s, false, &runner, None, false).unwrap();
        runner.trials_run()
    };
    // A wave's trials are journalled when the wave ends (the swarm's first generation, 3
    // particles × 3 first trials, is one): a crash inside a wave redoes that wave.
    for (i, cut) in [10, total / 5, total / 2, total - 2]
        .into_iter()
        .enumerate()
    {
        let journal = d.path(&format!("j{i}.jsonl"));
        let crashed =
            study::run_search(&s, false, &Surrogate::new(Some(cut)), Some(&journal), false);
        assert!(
            crashed.is_err(),
            "the stand-in crash at {cut} did not happen"
        );
        if i % 2 == 1 {
            // A kill -9 in the middle of a write leaves a torn last line.
            let mut text = std::fs::read_to_string(&journal).unwrap();
            if text.len() > 10 {
                text.truncate(text.len() - 7);
                std::fs::write(&journal, text).unwrap();
            }
        }
        let runner = Surrogate::new(None);
        let r = study::run_search(&s, false, &runner, Some(&journal), true).unwrap();
        assert_eq!(study::designs_csv(&r), reference.0, "cut at {cut}");
        assert_eq!(
            study::pareto_csv(&r, &s.robustness.factors),
            reference.1,
            "cut at {cut}"
        );
        let redone: u64 = runner.trials_run();
        assert!(
            redone < total,
            "resume redid everything ({redone} of {total})"
        );
    }
}

#[test]
fn a_journal_of_other_settings_or_other_physics_is_not_resumed() {
    let d = Dir::new();
    let s = parse(&feasible_text());
    let journal = d.path("j.jsonl");
    let crashed = study::run_search(&s, false, &Surrogate::new(Some(20)), Some(&journal), false);
    assert!(crashed.is_err());
    let refused = |s: &Study, runner: &Surrogate| match study::run_search(
        s,
        false,
        runner,
        Some(&journal),
        true,
    ) {
        Err(e @ study::StudyError::JournalMismatch { .. }) => e.to_string(),
        other => panic!("resumed: {:?}", other.map(|r| r.designs.len())),
    };
    // Rougher ground in the study file: the journal's outcomes no longer apply.
    let rougher = parse(&feasible_text().replace("sigma = 0.007", "sigma = 0.008"));
    let msg = refused(&rougher, &Surrogate::new(None));
    assert!(msg.contains("j.jsonl") && msg.contains("--resume"), "{msg}");
    // The same study under a simulator whose arithmetic changed.
    let mut other = Surrogate::new(None);
    other.physics = 2;
    refused(&s, &other);
    // A journal without a header (an older format) is refused, not read.
    let text = std::fs::read_to_string(&journal).unwrap();
    let body: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
    assert!(!body.is_empty(), "the journal held no trials");
    std::fs::write(&journal, body).unwrap();
    assert!(refused(&s, &Surrogate::new(None)).contains("fingerprint none"));
    // Unchanged settings and physics resume, and redo less than a fresh run.
    std::fs::write(&journal, text).unwrap();
    let runner = Surrogate::new(None);
    study::run_search(&s, false, &runner, Some(&journal), true).unwrap();
    let redone: u64 = runner.trials_run();
    let fresh = Surrogate::new(None);
    study::run_search(&s, false, &fresh, None, false).unwrap();
    let all: u64 = fresh.trials_run();
    assert!(redone < all, "redid {redone} of {all}");
}

#[test]
fn the_real_search_is_bit_identical_on_one_and_two_threads() {
    let s = parse(&feasible_text());
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let sim = Simulator {
                protocol: s.protocol,
                progress: &rover_opt::estimate::Silent,
                backend: &rover_opt::cluster::Local,
            };
            let r = study::run_search(&s, true, &sim, None, false).unwrap();
            (
                study::designs_csv(&r),
                study::pareto_csv(&r, &s.robustness.factors),
            )
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert!(one.0.lines().count() > 3, "{}", one.0);
}

#[test]
fn a_killed_study_resumes_from_its_journal_to_the_same_files() {
    let d = Dir::new();
    d.write("tiny.toml", &feasible_text());
    let full = d.run(&["study", "tiny.toml", "--quick", "--out", "a"]);
    assert!(full.status.success(), "{}", stderr(&full));
    // Start, kill -9 part-way, resume. Without --out a smoke run writes beside the study's
    // results, never over them.
    let name = parse(&feasible_text()).name;
    let b = format!("results/{name}-quick");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rover-opt"))
        .args(["study", "tiny.toml", "--quick"])
        .current_dir(d.path(""))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the journal holds something, then kill.
    let journal = d.path(&format!("{b}/journal.jsonl"));
    for _ in 0..600 {
        if std::fs::metadata(&journal)
            .map(|m| m.len() > 200)
            .unwrap_or(false)
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    let _ = child.wait();
    let text = std::fs::read_to_string(&journal).unwrap();
    let lines = text.lines().count();
    assert!(lines >= 2, "killed before any trial was journalled");
    if d.path(&format!("{b}/designs.csv")).exists() {
        // The run finished before the kill reached it: cut the journal to its first half and
        // tear its last line, so the resume still has trials to redo.
        let keep: Vec<&str> = text.lines().take(lines.div_ceil(2)).collect();
        let torn = &text.lines().nth(keep.len()).unwrap_or("{")[..1];
        std::fs::write(&journal, keep.join("\n") + "\n" + torn).unwrap();
        for f in ["designs.csv", "pareto.csv", "summary.json"] {
            std::fs::remove_file(d.path(&b).join(f)).unwrap();
        }
    }
    let resumed = d.run(&["study", "tiny.toml", "--quick", "--resume"]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    for f in ["designs.csv", "pareto.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(d.path("a").join(f)).unwrap(),
            std::fs::read(d.path(&b).join(f)).unwrap(),
            "{f} differs after resume"
        );
    }
    assert!(!d.path(&format!("results/{name}")).exists());
}

#[test]
fn bad_search_tables_are_one_line_errors() {
    let d = Dir::new();
    let text = feasible_text().replace("diameter_m = [0.03, 0.11]", "diameter_m = [0.11, 0.03]");
    d.write("bad.toml", &text);
    let o = d.run(&["study", "bad.toml", "--out", "out"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let line = text
        .lines()
        .position(|l| l.starts_with("diameter_m"))
        .unwrap()
        + 1;
    assert!(
        err.contains(&format!("bad.toml:{line}:")) && err.contains("search.diameter_m"),
        "{err}"
    );
    assert!(!d.path("out").exists());
    // Nothing could be feasible: a budget below the lightest design, an envelope below the
    // smallest.
    for (from, to, key) in [
        (
            "mass_budget_kg = 4.4",
            "mass_budget_kg = 3.4",
            "search.mass_budget_kg",
        ),
        // A drive family so weak that the baseline's drives outweigh its halves.
        (
            "[robustness]",
            "[search.mass]\ntorque_density_n_m_per_kg = 0.1\n[robustness]",
            "search.mass.torque_density_n_m_per_kg",
        ),
        (
            "[robustness]",
            "[search.mass]\nhub_kg = -0.01\n[robustness]",
            "search.mass.hub_kg",
        ),
        (
            "[robustness]",
            "[search.mass]\nhub_kg = 0.2\n[robustness]",
            "search.mass.hub_kg",
        ),
        (
            "envelope_m = [0.34, 0.33, 0.16]",
            "envelope_m = [0.34, 0.33, 0.05]",
            "search.envelope_m",
        ),
        // The front needs success and mass; energy is the only third objective.
        (
            "budgets = 3\n",
            "budgets = 3\nobjectives = [\"success\", \"energy\"]\n",
            "search.objectives",
        ),
        (
            "budgets = 3\n",
            "budgets = 3\nobjectives = [\"success\", \"mass\", \"speed\"]\n",
            "search.objectives",
        ),
        // One reliability objective, not both.
        (
            "budgets = 3\n",
            "budgets = 3\nobjectives = [\"success\", \"mean_free_path\", \"mass\"]\n",
            "search.objectives",
        ),
        // The mean free path needs its required distance, and only it takes one.
        (
            "budgets = 3\n",
            "budgets = 3\nobjectives = [\"mean_free_path\", \"mass\"]\n",
            "search.required_mean_free_path_m",
        ),
        (
            "budgets = 3\n",
            "budgets = 3\nrequired_mean_free_path_m = 5.0\n",
            "search.required_mean_free_path_m",
        ),
        (
            "budgets = 3\n",
            "budgets = 3\nobjectives = [\"mean_free_path\", \"mass\"]\nrequired_mean_free_path_m = -1.0\n",
            "search.required_mean_free_path_m",
        ),
        (
            "budgets = 3\n",
            "budgets = 3\nobjectives = [\"mean_free_path\", \"mass\"]\nrequired_mean_free_path_m = nan\n",
            "search.required_mean_free_path_m",
        ),
        // Trials too few to meet the requirement even if all cross: no design could be
        // recommended (final trials) or shown a σ margin (robustness trials).
        (
            "full_trials = 5\nfinal_trials = 4",
            "full_trials = 5\nfinal_trials = 2",
            "search.final_trials",
        ),
        (
            "factors = [1.0, 2.0]\ntrials = 3",
            "factors = [1.0, 2.0]\ntrials = 2",
            "robustness.trials",
        ),
    ] {
        let text = feasible_text().replace(from, to);
        assert_ne!(text, feasible_text(), "{from}");
        d.write("bad3.toml", &text);
        let o = d.run(&["study", "bad3.toml", "--out", "out"]);
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains(key), "{}", stderr(&o));
        assert!(!d.path("out").exists());
    }
    // The fewest that could: 3 of 3 crossing give a one-sided Wilson bound of
    // 3 / (3 + 1.645²) = 0.526 ≥ 0.5, 2 of 2 only 0.425.
    let text = feasible_text().replace(
        "factors = [1.0, 2.0]\ntrials = 3",
        "factors = [1.0, 2.0]\ntrials = 2",
    );
    d.write("bad4.toml", &text);
    let err = stderr(&d.run(&["study", "bad4.toml", "--out", "out"]));
    assert!(
        err.contains("`robustness.trials` = 2: at least 3 (2 of 2 crossing give a one-sided bound of 0.425, below the required 0.5)"),
        "{err}"
    );
    let text = feasible_text().replace("budgets = 3\n", "budgets = 3\nbudget = 4\n");
    d.write("bad2.toml", &text);
    let o = d.run(&["study", "bad2.toml", "--out", "out"]);
    assert!(
        stderr(&o).contains("unknown field `budget`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn ctrl_c_says_what_is_kept_and_how_to_resume_and_a_resume_says_what_it_replayed() {
    let d = Dir::new();
    d.write("tiny.toml", &feasible_text());
    // The full effort: long enough that the interrupt lands mid-run.
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_rover-opt"))
        .args(["study", "tiny.toml", "--out", "c"])
        .current_dir(d.path(""))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let journal = d.path("c/journal.jsonl");
    for _ in 0..1500 {
        if std::fs::metadata(&journal).is_ok_and(|m| m.len() > 200) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(err.contains("journal.jsonl"), "{err}");
    assert!(
        err.contains("study tiny.toml --out c --resume"),
        "the exact command to continue: {err}"
    );
    // A resumed quick run over a finished journal replays every trial it needs.
    assert!(
        d.run(&["study", "tiny.toml", "--quick", "--out", "q"])
            .status
            .success()
    );
    let again = d.run(&["study", "tiny.toml", "--quick", "--out", "q", "--resume"]);
    let err = stderr(&again);
    let replayed: u64 = err
        .lines()
        .find_map(|l| l.strip_prefix("resumed: "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no `resumed:` line in {err}"));
    assert!(replayed > 0, "{err}");
}

/// The recommendation is the design the rule picks: on the stand-in runner (success grows
/// with wheel diameter, so with mass), the lightest front design whose fresh one-sided lower
/// bound meets the required rate — every lighter one falls short — and the runner-up the
/// next lightest that meets it; summary.json names them.
#[test]
fn the_recommendation_is_the_lightest_design_that_meets_the_bound() {
    let s = parse(&feasible_text());
    let r = study::run_search(&s, false, &Surrogate::new(None), None, false).unwrap();
    let required = s.estimator.required;
    let pick = study::recommend(&r.front, Reliability::Success, required);
    let chosen = pick
        .chosen
        .expect("the feasible space holds designs that meet the bound");
    let mass = |i: usize| r.front[i].evaluated.derived.mass;
    assert!(r.front[chosen].fresh.lower_bound >= required);
    for (i, f) in r.front.iter().enumerate() {
        if mass(i) < mass(chosen) {
            assert!(
                f.fresh.lower_bound < required,
                "F{} is lighter and meets it",
                i + 1
            );
        }
    }
    if let Some(j) = pick.runner_up {
        assert!(r.front[j].fresh.lower_bound >= required && mass(j) >= mass(chosen));
        for (i, f) in r.front.iter().enumerate() {
            if i != chosen && mass(i) < mass(j) {
                assert!(
                    f.fresh.lower_bound < required,
                    "F{} comes before the runner-up",
                    i + 1
                );
            }
        }
    }
    let d = Dir::new();
    let out = d.path("out");
    study::write_search(&s, &r, &out, false).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["recommended"]["label"], format!("F{}", chosen + 1));
    let rec = &summary["recommended"];
    assert_eq!(rec["mass_kg"].as_f64().unwrap(), mass(chosen));
    assert!(
        rec["mission"]["mean_free_path_m"].is_number() || rec["mission"]["immobilisations"] == 0
    );
    // Its mass part by part, summing to its mass.
    let b = &rec["mass_breakdown_kg"];
    let parts: f64 = ["body_kg", "link_kg", "drives_kg", "struts_kg", "wheels_kg"]
        .iter()
        .map(|k| b[k].as_f64().unwrap())
        .sum();
    assert!((parts - mass(chosen)).abs() < 1e-9, "{b}");
    assert!(b["drives_kg"].as_f64().unwrap() > 0.0);
    // Each front design names the constraints it sits at: the budget exactly when its mass
    // is within 0.5% below it, the envelope's length exactly when it is within 1 mm of it.
    let budget = s.search.as_ref().unwrap().constraints.mass;
    let length = s.search.as_ref().unwrap().constraints.envelope[0];
    for f in summary["front"].as_array().unwrap() {
        let named: Vec<&str> = (f["limited_by"].as_array().unwrap().iter())
            .map(|v| v.as_str().unwrap())
            .collect();
        let m = f["mass_kg"].as_f64().unwrap();
        assert_eq!(
            named.contains(&format!("mass budget {budget:.2} kg").as_str()),
            m >= budget * 0.995,
            "{m} kg: {named:?}"
        );
        let l = f["size_m"][0].as_f64().unwrap();
        assert_eq!(
            named.contains(&"envelope length"),
            l >= length - 1e-3,
            "{l} m: {named:?}"
        );
    }
}

/// report.html is one page that a browser shows with no network and no other file: every
/// figure the Markdown report shows is inline, and nothing refers outside the page.
#[test]
fn the_html_report_holds_every_figure_inline_and_refers_to_nothing() {
    let s = parse(&feasible_text());
    let r = study::run_search(&s, false, &Surrogate::new(None), None, false).unwrap();
    let d = Dir::new();
    let out = d.path("out");
    study::write_search(&s, &r, &out, false).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    let figures: Vec<&str> = md
        .match_indices("](")
        .map(|(i, _)| {
            let rest = &md[i + 2..];
            &rest[..rest.find(')').unwrap()]
        })
        .filter(|t| t.ends_with(".svg"))
        .collect();
    assert!(figures.len() >= 4, "{figures:?}");
    assert_eq!(page.matches("<figure><svg").count(), figures.len());
    for f in &figures {
        // The figure's own drawing is in the page: its caption text, taken from the file.
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        let body = &svg[svg.find("<svg").unwrap()..];
        let first_text = body.split("<text").nth(1).unwrap();
        let caption = &first_text[first_text.find('>').unwrap() + 1..first_text.find('<').unwrap()];
        assert!(page.contains(caption), "{f}: {caption}");
    }
    for external in [
        "src=", "href=", "http:", "https:", "url(", "@import", "<link",
    ] {
        assert!(!page.contains(external), "{external}");
    }
    // The tables are HTML tables.
    assert!(page.matches("<table>").count() >= 3);
}

/// A study on soil is judged on soil throughout: the search's terrains, the fresh ones the
/// front is re-estimated on, and the rougher ones of the robustness sweep.
#[test]
fn a_soil_study_runs_every_trial_on_soil() {
    let text = feasible_text().replace("samples = 32\n", "samples = 32\nsoil = \"gravel\"\n");
    assert_ne!(text, feasible_text());
    let s = parse(&text);
    let runner = Surrogate::new(None);
    let r = study::run_search(&s, false, &runner, None, false).unwrap();
    assert!(!r.front.is_empty());
    let on_soil = runner.on_soil.lock().unwrap();
    let fresh = runner
        .calls
        .lock()
        .unwrap()
        .iter()
        .filter(|c| c.1 == r.fresh_seed)
        .count();
    assert!(fresh > 0, "no fresh trials");
    assert!(
        on_soil.iter().all(|&s| s),
        "{} of {} requests rigid",
        on_soil.iter().filter(|s| !**s).count(),
        on_soil.len()
    );
}

/// The search's front against an exhaustive lattice of the space, on the stand-in: every
/// design on the lattice's own front (5 levels of each normalised variable × both joints, the
/// feasible ones, each on the search terrains' full trials) is matched by a design the search
/// simulated in full — a lower bound at least as high at a mass at most 1% above. The search is
/// continuous and the lattice coarse, so the search may do better, never worse than that.
/// `study::lattice_check` (what `study --lattice 5` runs) finds the same lattice, estimates,
/// front and matches.
#[test]
fn the_search_front_matches_an_exhaustive_lattice_on_the_stand_in() {
    use rover_opt::estimate::Estimate;
    use rover_opt::optimize::derived;
    use rover_opt::rover::Joint;
    let s = parse(&feasible_text());
    let spec = s.search.clone().unwrap();
    let params = study::search_params(&s, &spec);
    let runner = Surrogate::new(None);
    let r = study::run_search(&s, false, &runner, None, false).unwrap();
    let bank = s.bank(s.robustness.terrain, s.sigma_scale(), 0.0);
    let n = r.effort.full_trials;
    let levels = [0.0, 0.25, 0.5, 0.75, 1.0];
    let mut lattice = Vec::new();
    for joint in Joint::ALL {
        for e in levels {
            for c in levels {
                for b in levels {
                    for a in levels {
                        let d = spec.space.design(&[a, b, c, e], joint);
                        // Lattice points on the clearance's floor (the hub) coincide.
                        if !feasible(&d, &params, &spec.constraints)
                            || lattice.iter().any(|&(l, _, _)| l == d)
                        {
                            continue;
                        }
                        let outs = runner.run(&d, &params, &bank, 1.0, 0..n).unwrap();
                        let lb = Estimate::from_outcomes(&outs, s.estimator.interval).lower_bound;
                        lattice.push((d, lb, derived(&d, &params).mass));
                    }
                }
            }
        }
    }
    assert!(
        lattice.len() > 100,
        "{} feasible lattice designs",
        lattice.len()
    );
    let non_dominated = |all: &[(f64, f64)], lb: f64, m: f64| {
        !all.iter()
            .any(|&(lb2, m2)| lb2 >= lb && m2 <= m && (lb2 > lb || m2 < m))
    };
    let scores: Vec<(f64, f64)> = lattice.iter().map(|&(_, lb, m)| (lb, m)).collect();
    let front: Vec<_> = (lattice.iter())
        .filter(|&&(_, lb, m)| non_dominated(&scores, lb, m))
        .collect();
    // The lattice front has a trade-off to match: more than one level of reliability.
    assert!(front.len() >= 2, "{front:?}");
    let found: Vec<(usize, f64, f64)> = (r.designs.iter())
        .filter_map(|e| {
            let est = e.estimate?;
            (est.trials == n).then_some((e.id, est.lower_bound, e.derived.mass))
        })
        .collect();
    for (d, lb, m) in front {
        assert!(
            found
                .iter()
                .any(|&(_, lb2, m2)| lb2 >= *lb && m2 <= m * 1.01),
            "lattice design {d:?} (lower bound {lb:.3}, {m:.3} kg) is beaten by every design the search found: {found:?}"
        );
    }

    // The library's check: the same feasible designs in the same order, the same estimate
    // where it simulates (it screens as the search does), its front the non-dominated set of
    // what it simulated, and each front design's match a search design that does match it.
    let check = study::lattice_check(&s, &r, &runner, None, 5).unwrap();
    assert_eq!(check.points.len(), lattice.len());
    assert_eq!(check.trials, n);
    let mut simulated = Vec::new();
    for (p, &(d, lb, m)) in check.points.iter().zip(&lattice) {
        assert_eq!(p.design, d);
        assert_eq!(p.derived.mass.to_bits(), m.to_bits());
        if let Some(x) = p.estimate {
            assert_eq!(x.lower_bound.to_bits(), lb.to_bits(), "{d:?}");
            simulated.push((p.id, lb, m));
        }
    }
    assert!(simulated.len() > 50, "{} simulated", simulated.len());
    let sim_scores: Vec<(f64, f64)> = simulated.iter().map(|&(_, lb, m)| (lb, m)).collect();
    let mut expected: Vec<usize> = (simulated.iter())
        .filter(|&&(_, lb, m)| non_dominated(&sim_scores, lb, m))
        .map(|&(i, _, _)| i)
        .collect();
    let mut got: Vec<usize> = check.front.iter().map(|&(i, _)| i).collect();
    expected.sort_unstable();
    got.sort_unstable();
    assert_eq!(got, expected);
    assert_eq!(check.unmatched().count(), 0);
    assert!(check.fresh.is_empty(), "nothing missed, nothing re-run");
    // Against a search that found nothing, every lattice-front design is missed, and each is
    // then run on the front's fresh terrains with the front's trials.
    let mut none = r.clone();
    none.designs.clear();
    let missed = study::lattice_check(&s, &none, &runner, None, 5).unwrap();
    assert_eq!(missed.unmatched().count(), missed.front.len());
    assert_eq!(missed.fresh.len(), missed.front.len());
    let fresh = s
        .bank(s.robustness.terrain, s.sigma_scale(), 0.0)
        .reseeded(r.fresh_seed);
    for (i, x) in &missed.fresh {
        let d = missed.points[*i].design;
        let outs = runner
            .run(&d, &params, &fresh, 1.0, 0..r.effort.final_trials)
            .unwrap();
        assert_eq!(*x, Estimate::from_outcomes(&outs, s.estimator.interval));
    }
    for &(i, by) in &check.front {
        let (_, lb, m) = simulated.iter().find(|p| p.0 == i).copied().unwrap();
        let by = by.expect("matched");
        let &(_, lb2, m2) = found
            .iter()
            .find(|f| f.0 == by)
            .expect("a full search design");
        assert!(lb2 >= lb && m2 <= m * 1.01, "{i} matched by {by}");
    }
    // And it writes that as lattice.csv: a header and one row per lattice design.
    let csv = study::lattice_csv(&check);
    assert_eq!(csv.lines().count(), check.points.len() + 1);
    assert_eq!(
        csv.lines().filter(|l| l.contains(",true,")).count(),
        check.front.len()
    );
    // With the check in the result, the study writes it and the report says what it found.
    let mut r = r;
    let front_len = check.front.len();
    r.lattice = Some(check);
    let d = Dir::new();
    study::write_search(&s, &r, &d.path("out"), false).unwrap();
    assert_eq!(
        std::fs::read_to_string(d.path("out/lattice.csv")).unwrap(),
        csv
    );
    let report = std::fs::read_to_string(d.path("out/report.md")).unwrap();
    assert!(report.contains("## Lattice check"), "{report}");
    assert!(
        report.contains(&format!(
            "Of the {front_len} designs on the lattice's own front (lower bound ↑, mass ↓), {front_len} are matched"
        )),
        "{report}"
    );
}

/// A lattice check cut off part-way (a crash inside its trials) resumes from the journal it
/// shares with the search: the same check, with at most the wave the crash was in run again.
#[test]
fn an_interrupted_lattice_check_resumes_to_the_same_check() {
    let s = parse(&feasible_text());
    let d = Dir::new();
    let journal = d.path("journal.jsonl");
    let r = study::run_search(&s, false, &Surrogate::new(None), Some(&journal), false).unwrap();
    let runner = Surrogate::new(None);
    let reference = study::lattice_check(&s, &r, &runner, None, 4).unwrap();
    let total = runner.trials_run();
    let wave = 32 * r.effort.full_trials;
    assert!(
        total > 3 * wave,
        "{total} trials: too few waves to cut inside"
    );
    let cut = total / 2;
    let crashed = study::lattice_check(&s, &r, &Surrogate::new(Some(cut)), Some(&journal), 4);
    assert!(
        crashed.is_err(),
        "the stand-in crash at {cut} did not happen"
    );
    let again = Surrogate::new(None);
    let resumed = study::lattice_check(&s, &r, &again, Some(&journal), 4).unwrap();
    assert_eq!(resumed, reference);
    let redone = again.trials_run();
    assert!(
        redone <= total - cut + wave && redone < total,
        "redid {redone} of {total} after a cut at {cut}"
    );
}

/// The stopping rule: per joint, every round but the last added at least the plateau fraction
/// of the hypervolume, and the last either added less (plateau) or was the round limit; the
/// hypervolume never falls.
#[test]
fn rounds_stop_on_the_hypervolume_plateau_or_at_the_limit() {
    use rover_opt::optimize::Stop;
    use rover_opt::rover::Joint;
    // With energy as an objective (on the stand-in whose bigger wheels spend less), a round
    // also goes on while its energy leg saves: both must fall below the plateau.
    let cases = [(4, 0.01, false), (6, 0.0, false), (2, 0.5, false)];
    let energy_cases = [(4, 0.01, true), (6, 0.001, true)];
    for (rounds, plateau, energy) in cases.into_iter().chain(energy_cases) {
        let mut text = feasible_text().replace(
            "final_trials = 4\n[search.quick]",
            &format!(
                "final_trials = 4\nmax_rounds = {rounds}\nplateau = {plateau}\n[search.quick]"
            ),
        );
        if energy {
            text = text.replace(
                "budgets = 3\n",
                "budgets = 3\nobjectives = [\"success\", \"mass\", \"energy\"]\n",
            );
        }
        let s = parse(&text);
        let runner = Surrogate {
            energy_falls_with_d: energy,
            ..Surrogate::new(None)
        };
        let r = study::run_search(&s, false, &runner, None, false).unwrap();
        let saving = |x: &rover_opt::optimize::Round| {
            assert_eq!(x.energy_saving.is_some(), energy, "{x:?}");
            x.energy_saving.unwrap_or(0.0)
        };
        for joint in Joint::ALL {
            let rs: Vec<_> = r.rounds.iter().filter(|(_, x)| x.joint == joint).collect();
            assert!(!rs.is_empty() && rs.len() as u64 <= rounds, "{rs:?}");
            let (last, earlier) = rs.split_last().unwrap();
            for (i, (_, x)) in earlier.iter().enumerate() {
                assert_eq!(x.round, i as u64 + 1);
                assert!(
                    (x.gain >= plateau || saving(x) >= plateau) && x.stopped.is_none(),
                    "{x:?}"
                );
            }
            match last.1.stopped {
                Some(Stop::Plateau) => {
                    assert!(
                        last.1.gain < plateau && saving(&last.1) < plateau,
                        "{last:?}"
                    )
                }
                Some(Stop::MaxRounds) => assert_eq!(last.1.round, rounds),
                None => panic!("the last round must say why it was the last: {last:?}"),
            }
        }
        if energy {
            assert!(
                r.rounds.iter().any(|(_, x)| saving(x) > 0.0),
                "the energy leg saved nothing: {:?}",
                r.rounds
            );
        }
        // The hypervolume recorded at each round's end is the running curve's value there.
        for (at, x) in &r.rounds {
            assert_eq!(r.hypervolume[at - 1].to_bits(), x.hypervolume.to_bits());
        }
        assert!(r.hypervolume.windows(2).all(|w| w[1] >= w[0]));
    }
}

/// Energy per metre as a third objective, on the stand-in (energy 1 + w per trial, so wider
/// wheels spend more and failures, covering less, spend more per metre): the front is the set
/// no simulated design beats on all three, it keeps every (score, mass) of the search's own
/// two-objective front, the hypervolume (on success and mass) is that front's, and the
/// results say so.
#[test]
fn energy_as_a_third_objective_keeps_the_two_objective_front_and_what_saves_energy() {
    use rover_opt::optimize::{Archive, ArchivePoint, Objectives, dominates_on, hypervolume};
    let two = parse(&feasible_text());
    let text = feasible_text().replace(
        "budgets = 3\n",
        "budgets = 3\nobjectives = [\"success\", \"mass\", \"energy\"]\n",
    );
    let three = parse(&text);
    assert_eq!(
        three.search.as_ref().unwrap().objectives,
        Objectives::SuccessMassEnergy
    );
    let r2 = study::run_search(&two, false, &Surrogate::new(None), None, false).unwrap();
    let r3 = study::run_search(&three, false, &Surrogate::new(None), None, false).unwrap();
    let point = |e: &study::Evaluated| {
        e.estimate.map(|x| ArchivePoint {
            id: e.id,
            score: x.lower_bound,
            mass: e.derived.mass,
            energy: x.energy_per_metre,
        })
    };
    let simulated: Vec<ArchivePoint> = r3.designs.iter().filter_map(point).collect();
    let front: Vec<ArchivePoint> = (r3.front.iter())
        .map(|f| point(&f.evaluated).unwrap())
        .collect();
    for p in &front {
        assert!(
            !simulated
                .iter()
                .any(|q| dominates_on(q, p, Objectives::SuccessMassEnergy)),
            "{p:?} is dominated on three objectives"
        );
    }
    for q in &simulated {
        let on_front = front.iter().any(|p| p.id == q.id);
        let beaten_or_tied = simulated.iter().any(|p| {
            dominates_on(p, q, Objectives::SuccessMassEnergy)
                || (p.id != q.id
                    && front.iter().any(|f| f.id == p.id)
                    && p.score == q.score
                    && p.mass == q.mass
                    && p.energy == q.energy)
        });
        assert!(on_front || beaten_or_tied, "{q:?} left off the front");
    }
    let mut archive = Archive::new();
    simulated.iter().for_each(|p| archive.add(*p));
    for p in archive.front() {
        assert!(
            front.iter().any(|q| q.score == p.score && q.mass == p.mass),
            "two-objective front design {p:?} missing from the three-objective front"
        );
    }
    let budget = three.search.as_ref().unwrap().constraints.mass;
    assert_eq!(
        r3.hypervolume.last().unwrap().to_bits(),
        hypervolume(&archive.front(), budget).to_bits()
    );
    // On the stand-in the narrowest wheels spend least, and the front holds designs that the
    // two objectives leave off.
    assert!(
        front.len() > archive.front().len(),
        "{} {}",
        front.len(),
        archive.front().len()
    );
    assert!(r2.front.len() < front.len());
    // Written out: the objectives in the summary, the projections drawn and inlined.
    let d = Dir::new();
    std::fs::create_dir_all(d.path("out")).unwrap();
    study::write_search(&three, &r3, &d.path("out"), false).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary["objectives"],
        serde_json::json!(["success", "mass", "energy"])
    );
    let svg = std::fs::read_to_string(d.path("out/projections.svg")).unwrap();
    for axis in ["rover mass [kg]", "energy per metre [J/m, log scale]"] {
        assert!(svg.contains(axis), "projections.svg lacks the axis {axis}");
    }
    let md = std::fs::read_to_string(d.path("out/report.md")).unwrap();
    assert!(md.contains("energy per metre ↓") && md.contains("(projections.svg)"));
    let html = std::fs::read_to_string(d.path("out/report.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), 5, "every figure inline");
    // Without the key: two objectives, and no projections.
    std::fs::create_dir_all(d.path("two")).unwrap();
    study::write_search(&two, &r2, &d.path("two"), false).unwrap();
    assert!(!d.path("two/projections.svg").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("two/summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary["objectives"],
        serde_json::json!(["success", "mass"])
    );
}

/// The energy leg (each round's Nelder–Mead on energy per metre among the designs as
/// reliable as the best, under the full budget) looks for the front's low-energy end. On the
/// stand-in whose bigger wheels spend less (0.01 J·m / D a trial) and cross surely from
/// D = 100 mm, the three-objective search finds a design at the best bound that spends less
/// per metre than any the two-objective search met at that bound, at the top of the space's
/// D (110 mm: the budget and the envelope allow it): the direction it was sent in.
#[test]
fn the_energy_leg_finds_the_low_energy_end_of_the_front() {
    use rover_opt::optimize::{Limit, limits};
    let two = parse(&feasible_text());
    let three = parse(&feasible_text().replace(
        "budgets = 3\n",
        "budgets = 3\nobjectives = [\"success\", \"mass\", \"energy\"]\n",
    ));
    let runner = || Surrogate {
        energy_falls_with_d: true,
        ..Surrogate::new(None)
    };
    let r2 = study::run_search(&two, false, &runner(), None, false).unwrap();
    let r3 = study::run_search(&three, false, &runner(), None, false).unwrap();
    let best = |r: &study::SearchResult| {
        (r.designs.iter())
            .filter_map(|e| e.estimate.map(|x| x.lower_bound))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    assert_eq!(
        best(&r2).to_bits(),
        best(&r3).to_bits(),
        "the same best bound"
    );
    let least = |r: &study::SearchResult| {
        (r.designs.iter())
            .filter(|e| e.estimate.is_some_and(|x| x.lower_bound >= best(r)))
            .min_by(|a, b| {
                // Energy here depends on D alone: of equal energies, the lightest.
                let j = |e: &study::Evaluated| e.estimate.unwrap().energy_per_metre;
                (j(a).total_cmp(&j(b))).then(a.derived.mass.total_cmp(&b.derived.mass))
            })
            .unwrap()
            .clone()
    };
    let (e2, e3) = (least(&r2), least(&r3));
    let j = |e: &study::Evaluated| e.estimate.unwrap().energy_per_metre;
    assert!(j(&e3) < j(&e2), "{} J/m against {} J/m", j(&e3), j(&e2));
    assert!(e3.design.wheel_diameter > e2.design.wheel_diameter);
    // It is on the front, at D's upper bound.
    assert!(r3.front.iter().any(|f| f.evaluated.id == e3.id));
    let s = three.search.as_ref().unwrap();
    let at = limits(
        &e3.design,
        &e3.derived,
        &s.space,
        &s.constraints,
        &r3.budgets,
    );
    assert!(at.contains(&Limit::Bound(0, true)), "{at:?}");
}

/// A study may rank designs by the mean distance between immobilisations instead of the
/// success rate. On the traverse stand-in (an exponential immobilisation rate that falls with
/// the wheel diameter): the front is non-dominated on (mean free path lower bound, mass) over
/// every simulated design; racing stops a design only when its mean free path's upper end
/// falls short of the incumbent's bound; the recommendation is the lightest front design whose
/// fresh bound meets `required_mean_free_path_m` (every lighter one falls short); and the
/// result files carry the objective, its bound and its required distance.
#[test]
fn a_search_on_the_mean_free_path_ranks_races_and_recommends_by_it() {
    let text = feasible_text().replace(
        "budgets = 3\n",
        "budgets = 3\nobjectives = [\"mean_free_path\", \"mass\"]\nrequired_mean_free_path_m = 0.3\n",
    );
    let s = parse(&text);
    let spec = s.search.clone().unwrap();
    assert_eq!(spec.reliability, Reliability::MeanFreePath);
    assert_eq!(spec.required, 0.3);
    let r = study::run_search(&s, false, &Surrogate::traverses(), None, false).unwrap();
    let rel = Reliability::MeanFreePath;
    let bound = |e: &rover_opt::estimate::Estimate| rel.bound(e);
    let simulated: Vec<_> = r.designs.iter().filter(|e| e.estimate.is_some()).collect();
    assert!(simulated.len() > 5, "{} simulated", simulated.len());
    let front_ids: Vec<usize> = r.front.iter().map(|f| f.evaluated.id).collect();
    for e in &simulated {
        let (b, m) = (bound(&e.estimate.unwrap()), e.derived.mass);
        let beaten = simulated.iter().any(|o| {
            let (b2, m2) = (bound(&o.estimate.unwrap()), o.derived.mass);
            b2 >= b && m2 <= m && (b2 > b || m2 < m)
        });
        // Designs dominated on success may sit on this front, and the reverse: the axis is
        // the mean free path's. Of designs that tie on both, the front keeps the first.
        let tied_on_front = r.front.iter().any(|f| {
            let x = f.evaluated.estimate.unwrap();
            bound(&x) == b && f.evaluated.derived.mass == m
        });
        assert_eq!(
            !beaten,
            front_ids.contains(&e.id) || tied_on_front,
            "design {} (bound {b:.3} m, {m:.3} kg)",
            e.id
        );
    }
    // Racing: a design stopped after its first trials could not reach the bound of a design
    // raced in full before it under the same budget.
    for (i, e) in r.designs.iter().enumerate() {
        if e.status != rover_opt::optimize::Status::RacedOut {
            continue;
        }
        let x = e.estimate.unwrap();
        let upper = rel.upper(&x);
        assert!(upper.is_finite(), "raced out with no immobilisation");
        let incumbent = (r.designs[..i].iter())
            .filter(|o| o.budget == e.budget && o.status == rover_opt::optimize::Status::Full)
            .map(|o| bound(&o.estimate.unwrap()))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(upper < incumbent, "design {i}: {upper} ≥ {incumbent}");
    }
    let pick = study::recommend(&r.front, rel, 0.3);
    let chosen = pick.chosen.expect("the wide wheels meet 0.3 m");
    assert!(bound(&r.front[chosen].fresh) >= 0.3);
    for f in &r.front[..chosen] {
        assert!(bound(&f.fresh) < 0.3, "a lighter front design meets it");
    }
    let d = Dir::new();
    let out = d.path("out");
    study::write_search(&s, &r, &out, false).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["objectives"][0], "mean_free_path");
    assert_eq!(summary["required"], 0.3);
    assert_eq!(summary["recommended"]["label"], format!("F{}", chosen + 1));
    let fresh_bound = summary["recommended"]["fresh"]["mean_free_path_lower_bound_m"]
        .as_f64()
        .unwrap();
    assert_eq!(fresh_bound, bound(&r.front[chosen].fresh));
    let csv = std::fs::read_to_string(out.join("designs.csv")).unwrap();
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with(",immobilisations,exposure_m,mean_free_path_lower_bound_m"),
        "{}",
        csv.lines().next().unwrap()
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Pareto front (mean free path lower bound ↑, mass ↓)"));
    assert!(
        report.contains("≥ 0.3 m)"),
        "the recommendation states the bound it meets"
    );
    // A success study's files are unchanged by the option: no mean-free-path columns.
    let plain = parse(&feasible_text());
    let r = study::run_search(&plain, false, &Surrogate::new(None), None, false).unwrap();
    assert!(!study::designs_csv(&r).contains("mean_free_path"));
}
