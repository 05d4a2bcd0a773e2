//! Calibration against field counts: a known truth is recovered, a cell's own observation never
//! enters the fit that predicts it, the real simulator's cells are deterministic, resumable and
//! thread-count invariant, and bad calibration files are one-line errors that write nothing.

use std::path::Path;

use rover_opt::calibrate::{
    self, CellSimulator, Memo, PROFILE_DROP, Problem, ln_binomial, ln_predictive, maximise, profile,
};
use rover_opt::estimate::{Silent, terrain_seed};
use rover_opt::study::{self, FieldSimulator};

use crate::util::{Dir, assert_one_line_error};

/// A stand-in simulator with the structure of the real one: cell i succeeds on trial k when
/// the trial's uniform draw (common to every θ) is below a logistic curve in θ, so successes
/// are monotone step functions of θ like the real counts.
struct Logistic {
    /// (parameter index, centre, steepness) per cell.
    cells: Vec<(usize, f64, f64)>,
    seed: u64,
    trials: u64,
}

impl Logistic {
    fn p(&self, c: usize, theta: &[f64]) -> f64 {
        let (j, centre, k) = self.cells[c];
        1.0 / (1.0 + (k * (theta[j] - centre)).exp())
    }
}

impl CellSimulator for Logistic {
    type Error = std::convert::Infallible;
    fn trials(&self) -> u64 {
        self.trials
    }
    fn successes(&mut self, cells: &[usize], theta: &[f64]) -> Result<Vec<u64>, Self::Error> {
        Ok(cells
            .iter()
            .map(|&c| {
                let p = self.p(c, theta);
                (0..self.trials)
                    .filter(|&k| {
                        let u = terrain_seed(self.seed ^ ((c as u64) << 32), k) >> 11;
                        (u as f64 / (1u64 << 53) as f64) < p
                    })
                    .count() as u64
            })
            .collect())
    }
}

/// Six cells: three driven by θ₀ and three by θ₁, at staggered centres so that together they
/// pin each parameter.
fn logistic(seed: u64, trials: u64) -> Logistic {
    Logistic {
        cells: vec![
            (0, 0.8, 4.0),
            (0, 1.2, 4.0),
            (0, 1.6, 4.0),
            (1, 0.9, 3.0),
            (1, 1.3, 3.0),
            (1, 1.7, 3.0),
        ],
        seed,
        trials,
    }
}

/// "Field" counts: the simulator itself at θ*, on other draws (another seed).
fn observe(truth: &[f64], cells: usize) -> Vec<Option<[u64; 2]>> {
    let mut field = logistic(99, 30);
    let mut theta = truth.to_vec();
    theta.resize(2, 1.0);
    let s = field
        .successes(&(0..cells).collect::<Vec<_>>(), &theta)
        .unwrap();
    s.into_iter().map(|k| Some([k, 30])).collect()
}

#[test]
fn the_binomial_likelihood_is_the_binomial_distribution() {
    // ln C(30, 12) + 12 ln 0.4 + 18 ln 0.6, with C(30, 12) = 86 493 225.
    let exact = 86_493_225f64.ln() + 12.0 * 0.4f64.ln() + 18.0 * 0.6f64.ln();
    assert!((ln_binomial(12, 30, 0.4) - exact).abs() < 1e-10);
    // It sums to one over k.
    let total: f64 = (0..=30).map(|k| ln_binomial(k, 30, 0.37).exp()).sum();
    assert!((total - 1.0).abs() < 1e-12, "{total}");
    // Jeffreys smoothing keeps 0/30 and 30/30 finite and symmetric.
    assert_eq!(calibrate::smoothed(0, 30), 0.5 / 31.0);
    assert_eq!(calibrate::smoothed(30, 30), 30.5 / 31.0);
    // The predictive sums to one over the field's k, and with a huge simulation it is the
    // binomial at the simulated rate.
    let total: f64 = (0..=30).map(|k| ln_predictive(k, 30, 7, 20).exp()).sum();
    assert!((total - 1.0).abs() < 1e-10, "{total}");
    let (s, m) = (400_000, 1_000_000);
    let exact = ln_binomial(12, 30, (s as f64 + 0.5) / (m as f64 + 1.0));
    assert!((ln_predictive(12, 30, s, m) - exact).abs() < 1e-3);
    // Its tails are heavier than that binomial's: after 0/30 simulated, 6/30 in the field is
    // unlikely but not the 1e-6 the binomial at 0.5/31 makes it.
    let (wide, narrow) = (
        ln_predictive(6, 30, 0, 30),
        ln_binomial(6, 30, calibrate::smoothed(0, 30)),
    );
    assert!(wide > narrow + 2.0, "{wide} vs {narrow}");
    // The deviance of counts against their own rates is zero; against another rate, it is
    // twice the log-likelihood ratio.
    let obs = [[12, 30], [0, 30]];
    assert!(calibrate::deviance(&obs, &[0.4, 1e-300]).abs() < 1e-9);
    let d = calibrate::deviance(&[[12, 30]], &[0.5]);
    let lr = 2.0 * (ln_binomial(12, 30, 0.4) - ln_binomial(12, 30, 0.5));
    assert!((d - lr).abs() < 1e-10, "{d} vs {lr}");
}

#[test]
fn one_parameter_is_recovered_with_an_interval_that_covers_it() {
    for truth in [0.9, 1.25, 1.5] {
        let problem = Problem {
            ranges: vec![[0.4, 2.4]],
            observed: observe(&[truth], 3),
            grid: 9,
        };
        // Only the θ₀ cells.
        let mut sim = logistic(7, 30);
        sim.cells.truncate(3);
        let mut memo = Memo::new(sim);
        let c = calibrate::calibrate(&mut memo, &problem).unwrap();
        let [lo, hi] = c.profiles[0].ci;
        assert!(
            lo <= truth && truth <= hi,
            "θ* {truth} outside [{lo}, {hi}]"
        );
        assert!(hi - lo < 0.6, "an uninformative interval [{lo}, {hi}]");
        // The interval's ends are where the profile has dropped by χ²₁(0.95)/2.
        let threshold = c.fit.log_likelihood - PROFILE_DROP;
        for (x, l) in &c.profiles[0].points {
            if *x > lo && *x < hi {
                assert!(
                    *l >= threshold - 1e-12,
                    "{x} inside the interval but below it"
                );
            }
        }
        // The fit is at least as good as every point run on all the observed cells (the
        // search's, the profiles' and the leave-one-out refits'), the coarse grid's among them.
        let evaluated = memo.evaluated(&[0, 1, 2]);
        assert!(evaluated.len() > 9, "{} points run", evaluated.len());
        for theta in &evaluated {
            let s = memo.successes(&[0, 1, 2], theta).unwrap();
            let l: f64 = (0..3)
                .map(|i| {
                    let [k, n] = problem.observed[i].unwrap();
                    ln_predictive(k, n, s[i], 30)
                })
                .sum();
            assert!(
                l <= c.fit.log_likelihood + 1e-12,
                "{theta:?}: {l} above the fit"
            );
        }
        // The fit is at least as good as every point of the coarse grid.
        for g in 0..9 {
            let x = 0.4 + 2.0 * g as f64 / 8.0;
            let s = memo.successes(&[0, 1, 2], &[x]).unwrap();
            let l: f64 = (0..3)
                .map(|i| {
                    let [k, n] = problem.observed[i].unwrap();
                    ln_predictive(k, n, s[i], 30)
                })
                .sum();
            assert!(l <= c.fit.log_likelihood + 1e-12);
        }
    }
}

#[test]
fn two_parameters_are_both_recovered() {
    let truth = [1.1, 1.4];
    let problem = Problem {
        ranges: vec![[0.4, 2.4], [0.4, 2.4]],
        observed: observe(&truth, 6),
        grid: 5,
    };
    let mut memo = Memo::new(logistic(7, 30));
    let c = calibrate::calibrate(&mut memo, &problem).unwrap();
    for (j, (t, profile)) in truth.iter().zip(&c.profiles).enumerate() {
        let [lo, hi] = profile.ci;
        assert!(
            lo <= *t && *t <= hi,
            "θ{j}* {t} outside [{lo}, {hi}] (fit {:?})",
            c.fit.theta
        );
    }
    assert_eq!(c.dof, 4);
    let p = c.p_value.unwrap();
    assert!(
        p > 0.01,
        "a true model fails its goodness-of-fit test: p = {p}"
    );
}

#[test]
fn a_cells_own_observation_never_enters_the_fit_that_predicts_it() {
    let mut observed = observe(&[1.2], 3);
    observed.push(None); // a held-back cell: the third θ₀ cell again, unobserved
    let mut sim = logistic(7, 30);
    sim.cells.truncate(3);
    sim.cells.push(sim.cells[2]);
    let problem = Problem {
        ranges: vec![[0.4, 2.4]],
        observed,
        grid: 9,
    };
    let base = calibrate::calibrate(&mut Memo::new(sim_clone(&sim)), &problem).unwrap();
    assert_eq!(base.loo[3], None, "held back: nothing to leave out");
    // The held-back cell is predicted at the fit, exactly as if it were not in the problem.
    let mut without = problem.clone();
    without.observed.pop();
    let mut sim3 = sim_clone(&sim);
    sim3.cells.pop();
    let alone = calibrate::calibrate(&mut Memo::new(sim3), &without).unwrap();
    assert_eq!(base.fit, alone.fit);
    assert_eq!(
        base.predicted[3],
        sim_clone(&sim).successes(&[3], &base.fit.theta).unwrap()[0]
    );
    // Whatever a cell's observation says, its leave-one-out prediction does not move; the
    // full fit does, so the observation is used there.
    for c in 0..3 {
        let mut moved = false;
        for k in [0, 15, 30] {
            let mut p = problem.clone();
            p.observed[c] = Some([k, 30]);
            let r = calibrate::calibrate(&mut Memo::new(sim_clone(&sim)), &p).unwrap();
            assert_eq!(r.loo[c], base.loo[c], "cell {c}, observed {k}/30");
            assert_eq!(
                r.loo_theta[c], base.loo_theta[c],
                "cell {c}, observed {k}/30"
            );
            moved |= r.fit != base.fit;
        }
        assert!(moved, "cell {c}'s observation never changed the full fit");
    }
}

fn sim_clone(s: &Logistic) -> Logistic {
    Logistic {
        cells: s.cells.clone(),
        seed: s.seed,
        trials: s.trials,
    }
}

/// A calibration file over brick with the small-wheel rover, FREE and FIXED, at `seed`, with
/// `observed` lines for its cells.
fn brick_study(seed: u64, trials: u64, observed: &str, extra: &str) -> String {
    format!(
        r#"name = "brick_cal"
{extra}
[[terrain]]
name = "brick"
hurst = 0.36
sigma = 0.008

[rover]
preset = "paper-d60"

[estimator]
seed = {seed}
trials = {trials}

{observed}

[calibrate]
grid = 5

[[calibrate.parameter]]
name = "sigma_scale"
range = [0.7, 1.7]
"#
    )
}

fn cells(counts: [Option<[u64; 2]>; 2]) -> String {
    let mut s = String::new();
    for (joint, c) in ["free", "fixed"].iter().zip(counts) {
        s += &format!(
            "[[observed]]\nterrain = \"brick\"\npreset = \"paper-d60\"\njoint = \"{joint}\"\n"
        );
        if let Some([k, n]) = c {
            s += &format!("successes = {k}\ntrials = {n}\n");
        }
        s += "\n";
    }
    s
}

#[test]
fn the_real_simulator_recovers_a_sigma_scale_it_generated() {
    // "Field" counts: rover-opt itself at σ × 1.2 on the terrains of another seed.
    let truth = 1.2;
    let generator = study::parse(
        Path::new("gen.toml"),
        &brick_study(11, 24, &cells([Some([0, 24]), Some([0, 24])]), ""),
    )
    .unwrap();
    let mut sim = FieldSimulator::new(&generator, None, false, &Silent).unwrap();
    let field = sim.successes(&[0, 1], &[truth]).unwrap();
    // Informative cells: neither all nor none get across.
    assert!(field.iter().all(|k| *k > 0 && *k < 24), "{field:?}");
    let text = brick_study(
        20070401,
        24,
        &cells([Some([field[0], 24]), Some([field[1], 24])]),
        "",
    );
    let cal = study::parse(Path::new("cal.toml"), &text).unwrap();
    // The fit and its profile interval, as `calibrate` computes them; the leave-one-out refits
    // it goes on to do are not what this asserts (and would double its cost).
    let problem = study::problem(&cal).unwrap();
    let mut memo = Memo::new(FieldSimulator::new(&cal, None, false, &Silent).unwrap());
    let fit = maximise(&mut memo, &problem, &[0, 1], &[]).unwrap();
    let [lo, hi] = profile(&mut memo, &problem, &[0, 1], &fit, 0).unwrap().ci;
    assert!(
        lo <= truth && truth <= hi,
        "σ × {truth} outside [{lo}, {hi}] (fit {:?})",
        fit.theta
    );
    assert!(hi - lo < 0.8, "[{lo}, {hi}]");
}

#[test]
fn cells_are_resumed_from_the_journal_and_do_not_depend_on_the_thread_count() {
    let dir = Dir::new();
    let text = brick_study(5, 6, &cells([Some([1, 6]), None]), "");
    let s = study::parse(&dir.path("cal.toml"), &text).unwrap();
    let journal = dir.path("journal.jsonl");
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| {
        let mut sim = FieldSimulator::new(&s, Some(&journal), false, &Silent).unwrap();
        let r = sim.successes(&[0, 1], &[1.3]).unwrap();
        assert_eq!(sim.simulated, 2);
        r
    });
    let two = pool(2).install(|| {
        let mut sim = FieldSimulator::new(&s, None, false, &Silent).unwrap();
        sim.successes(&[0, 1], &[1.3]).unwrap()
    });
    assert_eq!(one, two);
    // Resumed: the journal has both cells, nothing is simulated again.
    let mut sim = FieldSimulator::new(&s, Some(&journal), true, &Silent).unwrap();
    assert_eq!(sim.successes(&[1, 0], &[1.3]).unwrap(), [one[1], one[0]]);
    assert_eq!(sim.simulated, 0);
    // A journal of another study (another seed) is refused, not mixed in.
    let other = study::parse(
        &dir.path("cal.toml"),
        &brick_study(6, 6, &cells([Some([1, 6]), None]), ""),
    )
    .unwrap();
    let e = FieldSimulator::new(&other, Some(&journal), true, &Silent)
        .err()
        .unwrap();
    assert!(e.to_string().contains("different study"), "{e}");
}

#[test]
fn bad_calibration_files_are_one_line_errors_that_write_nothing() {
    let dir = Dir::new();
    let observed = cells([Some([3, 30]), None]);
    let run = |name: &str, text: &str, needles: &[&str]| {
        dir.write(name, text);
        let o = dir.run(&["calibrate", name, "--out", "out"]);
        assert_one_line_error(&o, needles);
        assert!(!dir.path("out").exists(), "{name}: results written");
    };
    let base = brick_study(1, 30, &observed, "");
    run(
        "unknown.toml",
        &base.replace("name = \"sigma_scale\"", "name = \"sigma_scal\""),
        &[
            "unknown.toml:",
            "calibrate.parameter[0].name",
            "sigma_scal",
            "sigma_scale",
        ],
    );
    run(
        "empty.toml",
        &base.replace("range = [0.7, 1.7]", "range = [1.2, 1.2]"),
        &["empty.toml:", "calibrate.parameter[0].range", "min < max"],
    );
    run(
        "counts_param.toml",
        &base
            .replace("name = \"sigma_scale\"", "name = \"disks\"")
            .replace("range = [0.7, 1.7]", "range = [3.0, 9.0]"),
        &[
            "counts_param.toml:",
            "calibrate.parameter[0].name",
            "disks",
            "continuous",
        ],
    );
    run(
        "counts.toml",
        &base.replace("successes = 3", "successes = 31"),
        &[
            "counts.toml:",
            "observed[0].successes",
            "31",
            "at most `trials` = 30",
        ],
    );
    run(
        "none.toml",
        &brick_study(1, 30, &cells([None, None]), ""),
        &["none.toml:", "calibrate", "no observed cell"],
    );
    // The same checks on a field CSV, by line.
    dir.write(
        "field.csv",
        "terrain,preset,joint,successes,trials\nbrick,paper-d60,free,3,30\nbrick,paper-d60,fixed,31,30\n",
    );
    run(
        "csv.toml",
        &brick_study(1, 30, "", "observed_csv = \"field.csv\""),
        &["field.csv:3:", "successes", "at most `trials` = 30"],
    );
    // Line numbers: the unknown name is on its own line of the file.
    dir.write(
        "unknown.toml",
        &base.replace("name = \"sigma_scale\"", "name = \"sigma_scal\""),
    );
    let line = base
        .lines()
        .position(|l| l.contains("\"sigma_scale\""))
        .unwrap()
        + 1;
    let o = dir.run(&["calibrate", "unknown.toml", "--out", "out"]);
    assert_one_line_error(&o, &[&format!("unknown.toml:{line}:")]);
}

/// Soil parameters are calibration names: `soil.<key>` for every terrain on soil or
/// `soil.<key>.<terrain>` for one. The cell on that terrain meets the soil at the trial value
/// (and only that cell), its outcomes change with it, and bad names or ranges are one-line
/// errors.
#[test]
fn soil_parameters_are_calibrated_by_name() {
    let soil_study = |name: &str, range: &str| {
        brick_study(3, 6, &cells([Some([3, 6]), Some([3, 6])]), "")
            .replace("paper-d60", "paper-d90")
            .replace(
                "sigma = 0.008\n",
                "sigma = 0.005\nsoil = \"gravel\"\n\n[[terrain]]\nname = \"rigid\"\nhurst = 0.36\nsigma = 0.008\n",
            )
            .replace("name = \"sigma_scale\"", &format!("name = \"{name}\""))
            .replace("range = [0.7, 1.7]", &format!("range = {range}"))
    };
    let s = study::parse(
        Path::new("soil.toml"),
        &soil_study("soil.friction_deg.brick", "[20.0, 45.0]"),
    )
    .unwrap();
    let mut sim = FieldSimulator::new(&s, None, false, &Silent).unwrap();
    let (_, _, scale, soil) = sim.cell_with_soil(&s.observed[0], &[25.0]);
    assert_eq!(scale.to_bits(), 1f64.to_bits());
    let soil = soil.expect("brick is on soil here");
    assert!(
        (soil.friction.to_degrees() - 25.0).abs() < 1e-12,
        "{soil:?}"
    );
    // Weaker soil, fewer crossings; firmer, more (6 trials each, the same terrains).
    let weak = sim.successes(&[0, 1], &[8.0]).unwrap();
    let firm = sim.successes(&[0, 1], &[45.0]).unwrap();
    assert!(
        weak.iter().sum::<u64>() < firm.iter().sum::<u64>(),
        "{weak:?} {firm:?}"
    );

    let dir = Dir::new();
    let run = |file: &str, text: String, needles: &[&str]| {
        dir.write(file, &text);
        let o = dir.run(&["calibrate", file, "--out", "out"]);
        assert_one_line_error(&o, needles);
    };
    run(
        "key.toml",
        soil_study("soil.friction", "[20.0, 45.0]"),
        &["key.toml:", "calibrate.parameter[0].name", "friction_deg"],
    );
    run(
        "range.toml",
        soil_study("soil.friction_deg", "[20.0, 95.0]"),
        &["range.toml:", "calibrate.parameter[0].range", "φ < 90°"],
    );
    run(
        "rigid.toml",
        soil_study("soil.k_phi.rigid", "[1e6, 1e8]"),
        &["rigid.toml:", "calibrate.parameter[0].name", "rigid"],
    );
}
