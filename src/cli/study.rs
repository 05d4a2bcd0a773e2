//! `rover-opt study FILE` and `rover-opt robustness --study FILE`: run a study's case table or
//! robustness sweep and write its results.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::CliError;
use crate::cluster::{Backend, Local, Slurm, study_fingerprint};
use crate::estimate::Progress;
use crate::rover::{self, Design, Joint, Preset, RoverParams};
use crate::study::{self, Study};

/// Where a run writes, on how many threads, and how it prints: shared by `study` and
/// `calibrate`.
#[derive(Debug, Args)]
pub(super) struct RunArgs {
    /// Results folder (overrides the file's `[output] dir`).
    #[arg(long, value_name = "DIR")]
    pub(super) out: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub(super) threads: Option<usize>,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    pub(super) json: bool,
    /// Where the trials run: this machine, or a Slurm cluster (the study's `[backend]` table;
    /// the results folder must be on a filesystem the nodes share). Results are the same.
    #[arg(long, value_enum, default_value_t = BackendKind::Local)]
    pub(super) backend: BackendKind,
}

/// `--backend`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum BackendKind {
    /// This machine's cores.
    Local,
    /// Job arrays on a Slurm cluster, through `sbatch` and `squeue`.
    Slurm,
}

/// The backend of one run.
pub(super) enum Runner {
    Local(Local),
    Slurm(Box<Slurm>),
}

impl Runner {
    /// The backend `kind` for `study`; a Slurm run works in `.slurm` in the results folder,
    /// kept across an interrupted run for `--resume`.
    pub(super) fn new(kind: BackendKind, study: &Study, resume: bool) -> Result<Self, CliError> {
        Ok(match kind {
            BackendKind::Local => Runner::Local(Local),
            BackendKind::Slurm => Runner::Slurm(Box::new(
                Slurm::new(
                    study.backend.clone(),
                    &study.out_dir.join(".slurm"),
                    &study_fingerprint(&study.text),
                    resume,
                )
                .map_err(crate::study::StudyError::from)?,
            )),
        })
    }

    pub(super) fn backend(&self) -> &dyn Backend {
        match self {
            Runner::Local(l) => l,
            Runner::Slurm(s) => s.as_ref(),
        }
    }

    /// Cleans up once the results are written.
    pub(super) fn finish(self) -> Result<(), CliError> {
        if let Runner::Slurm(s) = self {
            s.finish().map_err(crate::study::StudyError::from)?;
        }
        Ok(())
    }
}

#[derive(Debug, Args)]
pub(super) struct StudyArgs {
    /// The study file (TOML).
    file: PathBuf,
    #[command(flatten)]
    run: RunArgs,
    /// A design search's smoke run: the study's `[search.quick]` effort.
    #[arg(long)]
    quick: bool,
    /// Continue an interrupted design search from its journal, redoing no finished trial.
    #[arg(long)]
    resume: bool,
    /// After a design search, check its front against an exhaustive lattice of N levels of
    /// each variable (2 to 9) × each joint, on the search's terrains: `lattice.csv`.
    #[arg(long, value_name = "N")]
    lattice: Option<usize>,
}

#[derive(Debug, Args)]
pub(super) struct RobustnessArgs {
    /// The study file (TOML): its terrain, protocol, estimator and `[robustness]` section.
    #[arg(long, value_name = "FILE")]
    study: PathBuf,
    /// A design to sweep: PRESET[:JOINT][,key=value…] (e.g. paper-d90:fixed,gear_offset=0.02);
    /// repeatable. Default: every preset × joint of the study's cases, or its rover.
    #[arg(long, value_name = "SPEC")]
    design: Vec<String>,
    /// Results folder (overrides the study's `[output] dir`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Where the trials run (see `study --backend`).
    #[arg(long, value_enum, default_value_t = BackendKind::Local)]
    backend: BackendKind,
    /// Continue an interrupted `--backend slurm` sweep, keeping the batches already done.
    #[arg(long)]
    resume: bool,
}

/// An indicatif bar on stderr; hidden when stderr is not a terminal.
pub(super) struct Bar(ProgressBar);

impl Bar {
    pub(super) fn new(total: Option<u64>, what: &str) -> Self {
        let bar = ProgressBar::with_draw_target(total, ProgressDrawTarget::stderr());
        bar.set_style(Self::style(total.is_some()));
        bar.set_message(what.to_owned());
        Self(bar)
    }

    /// A bar with a total and an ETA, or a plain counter; rates in whole trials per second
    /// (a tenth when below ten).
    fn style(total: bool) -> ProgressStyle {
        let template = if total {
            "{msg} [{bar:30}] {pos}/{len} trials, {rate}, ETA {eta}"
        } else {
            "{msg}: {pos} trials, {rate}"
        };
        ProgressStyle::with_template(template)
            .expect("a valid template")
            .with_key(
                "rate",
                |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let r = s.per_sec();
                    let _ = if r < 10.0 {
                        write!(w, "{r:.1} trials/s")
                    } else {
                        write!(w, "{r:.0} trials/s")
                    };
                },
            )
            .progress_chars("=> ")
    }
}

impl Progress for Bar {
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }

    fn phase(&self, name: &str, total: Option<u64>) {
        self.0.set_message(name.to_owned());
        self.0.set_position(0);
        self.0.set_length(total.unwrap_or(0));
        self.0.set_style(Bar::style(total.is_some()));
        self.0.reset_eta();
    }

    fn note(&self, line: &str) {
        self.0.suspend(|| eprintln!("{line}"));
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

/// Runs `f` on a pool of `threads` workers (or rayon's default pool).
pub(super) fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, CliError> {
    match threads {
        None => Ok(f()),
        Some(n) => {
            if n == 0 {
                return Err(CliError::Flag {
                    flag: "--threads",
                    message: "must be at least 1".into(),
                });
            }
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| CliError::Flag {
                    flag: "--threads",
                    message: e.to_string(),
                })?;
            Ok(pool.install(f))
        }
    }
}

pub(super) fn load(path: &Path, out: &Option<PathBuf>) -> Result<Study, CliError> {
    let mut s = study::load(path)?;
    if let Some(dir) = out {
        s.out_dir = dir.clone();
    }
    Ok(s)
}

/// Says, before anything runs, that results already in `dir` (found by `marker`) will be
/// replaced: shipped results are a reproduction target, and `--out` keeps them.
pub(super) fn note_replacing(dir: &Path, marker: &str) {
    if dir.join(marker).exists() {
        eprintln!(
            "replacing the results in {} (--out DIR writes elsewhere)",
            dir.display()
        );
    } else if !dir.exists() {
        eprintln!("writing to a new folder, {}", dir.display());
    }
}

pub(super) fn run_study(a: StudyArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let start = std::time::Instant::now();
    let mut study = load(&a.file, &a.run.out)?;
    if a.quick && a.run.out.is_none() {
        // A smoke run never lands on the study's own results.
        let name = format!("{}-quick", study.name);
        study.out_dir = study.out_dir.with_file_name(name);
    }
    if let Some(n) = a.lattice.filter(|n| !study::LATTICE_LEVELS.contains(n)) {
        return Err(CliError::Flag {
            flag: "--lattice",
            message: format!(
                "{n} levels per variable; allowed: {} to {}",
                study::LATTICE_LEVELS.start(),
                study::LATTICE_LEVELS.end()
            ),
        });
    }
    if study.search.is_some() {
        // Refused before anything is announced or written.
        let runner = Runner::new(a.run.backend, &study, a.resume)?;
        note_replacing(&study.out_dir, "summary.json");
        return run_search(&study, &a, runner, out);
    }
    if a.quick || a.lattice.is_some() || (a.resume && a.run.backend == BackendKind::Local) {
        return Err(CliError::Flag {
            flag: if a.quick {
                "--quick"
            } else if a.lattice.is_some() {
                "--lattice"
            } else {
                "--resume"
            },
            message: format!(
                "applies to design searches (and to case tables on --backend slurm); {} has no [search] table",
                study.path.display()
            ),
        });
    }
    if study.cases.is_none() {
        return Err(CliError::Study(
            study::LoadError::Value {
                path: study.path.clone(),
                line: 1,
                key: "cases".into(),
                value: "(missing)".into(),
                allowed: "a [cases] table: what the study runs".into(),
            }
            .into(),
        ));
    }
    let runner = Runner::new(a.run.backend, &study, a.resume)?;
    note_replacing(&study.out_dir, "summary.json");
    let bar = Bar::new(study::planned_trials(&study), &study.name);
    let result = with_threads(a.run.threads, || {
        study::run_cases_on(&study, runner.backend(), &bar)
    })??
    .expect("the study has cases");
    drop(bar);
    let mut written = study::write_cases(&study, &result, &study.out_dir)?;
    manifest(&study, (start, a.run.threads), &mut written)?;
    runner.finish()?;
    if a.run.json {
        out.write_all(study::summary_json(&study, &result).as_bytes())?;
    } else {
        for reading in std::iter::once(&result.reading).chain(&result.other_reading) {
            writeln!(out, "{} (σ × {}):", reading.label, reading.sigma_scale)?;
            writeln!(
                out,
                "  {:<8} {:<10} {:<6} {:>6} {:>6} {:>15} {:>6}  out/stuck/timeout/tipped  stopped by (high-centred/wheel lift/traction loss/blocked)",
                "terrain", "rover", "joint", "k/n", "p̂", "95% interval", "lower"
            )?;
            for c in &reading.cases {
                let e = &c.estimate;
                let f = &e.failures;
                writeln!(
                    out,
                    "  {:<8} {:<10} {:<6} {:>6} {:>6.2} {:>15} {:>6.2}  {:<24}  {}",
                    c.terrain,
                    c.preset.name(),
                    c.joint.name(),
                    format!("{}/{}", e.successes, e.trials),
                    e.p_hat,
                    format!("[{:.2}, {:.2}]", e.ci[0], e.ci[1]),
                    e.lower_bound,
                    format!("{}/{}/{}/{}", f.out, f.stuck, f.timeout, f.tipped),
                    f.causes
                )?;
            }
        }
        writeln!(out, "wrote {}", list(&written))?;
    }
    Ok(())
}

/// On Ctrl-C: say what is kept and the exact command that continues, then exit (130, as a
/// shell reports SIGINT). The journal is flushed batch by batch, so nothing else is needed.
pub(super) fn resume_on_interrupt(journal: &Path) {
    let mut args: Vec<String> = std::env::args().collect();
    if !args.iter().any(|a| a == "--resume") {
        args.push("--resume".into());
    }
    let quoted: Vec<String> = args
        .iter()
        .map(|a| {
            if a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./=:,".contains(c))
            {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect();
    let (journal, command) = (journal.display().to_string(), quoted.join(" "));
    // Only the first handler of a process is kept; a second registration is harmless.
    let _ = ctrlc::set_handler(move || {
        eprintln!(
            "\ninterrupted: the finished trials are kept in {journal}; continue with\n  {command}"
        );
        std::process::exit(130);
    });
}

/// Writes the run's manifest beside its results (the command as typed, the wall time since
/// `start`) and adds it to `written`.
pub(super) fn manifest(
    study: &Study,
    (start, threads): (std::time::Instant, Option<usize>),
    written: &mut Vec<PathBuf>,
) -> Result<(), CliError> {
    let command: Vec<String> = std::env::args().collect();
    let threads = threads.unwrap_or_else(rayon::current_num_threads);
    let wall = start.elapsed().as_secs_f64();
    written.push(study::write_manifest(
        study,
        &study.out_dir,
        &command.join(" "),
        threads,
        wall,
    )?);
    Ok(())
}

/// The line a resumed run prints.
pub(super) fn replayed_line(resume: bool, replayed: u64, journal: &Path) -> Option<String> {
    resume.then(|| {
        format!(
            "resumed: {replayed} trials replayed from {}",
            journal.display()
        )
    })
}

fn run_search(
    study: &Study,
    a: &StudyArgs,
    runner: Runner,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let start = std::time::Instant::now();
    let bar = Bar::new(None, &format!("{} search", study.name));
    let journal = study.out_dir.join("journal.jsonl");
    resume_on_interrupt(&journal);
    let sim = study::Simulator {
        protocol: study.protocol,
        progress: &bar,
        backend: runner.backend(),
    };
    let r = with_threads(a.run.threads, || {
        let mut r = study::run_search(study, a.quick, &sim, Some(&journal), a.resume)?;
        if let Some(n) = a.lattice {
            r.lattice = Some(study::lattice_check(study, &r, &sim, Some(&journal), n)?);
        }
        Ok::<_, study::StudyError>(r)
    })??;
    drop(bar);
    if let Some(line) = replayed_line(a.resume, r.replayed, &journal) {
        eprintln!("{line}");
    }
    let mut written = study::write_search(study, &r, &study.out_dir, a.quick)?;
    manifest(study, (start, a.run.threads), &mut written)?;
    runner.finish()?;
    if a.run.json {
        out.write_all(std::fs::read(study.out_dir.join("summary.json"))?.as_slice())?;
        return Ok(());
    }
    writeln!(
        out,
        "{} designs evaluated ({} simulated); Pareto front (fresh terrains):",
        r.designs.len(),
        r.designs.iter().filter(|d| d.estimate.is_some()).count()
    )?;
    // A search on the mean free path shows its one-sided bound too (the front's axis).
    let rel = r.reliability.0;
    let mfp = rel == crate::optimize::Reliability::MeanFreePath;
    writeln!(
        out,
        "  {:<9} {:<6} {:>6} {:>6} {:>6} {:>6} {:>7} {:>7} {:>15} {:>7}{}",
        "design",
        "joint",
        "D mm",
        "w mm",
        "c mm",
        "K N/m",
        "mass kg",
        "k/n",
        "95% interval",
        "σ margin",
        if mfp { "   MFP ≥ m" } else { "" }
    )?;
    let rows = r
        .front
        .iter()
        .enumerate()
        .map(|(i, f)| (format!("F{}", i + 1), f))
        .chain(r.baseline.iter().map(|b| ("baseline".to_owned(), b)));
    for (label, f) in rows {
        let d = &f.evaluated.design;
        let e = &f.fresh;
        let [dm, wm, cm, k] = d.in_report_units();
        writeln!(
            out,
            "  {:<9} {:<6} {dm:>6.1} {wm:>6.1} {cm:>6.1} {k:>6.0} {:>7.3} {:>7} {:>15} {:>7}{}",
            label,
            d.joint.name(),
            f.evaluated.derived.mass,
            format!("{}/{}", e.successes, e.trials),
            format!("[{:.2}, {:.2}]", e.ci[0], e.ci[1]),
            study::margin_text(f.margin, &study.robustness.factors),
            if mfp {
                format!(" {:>9.2}", rel.bound(e))
            } else {
                String::new()
            }
        )?;
    }
    if r.baseline.is_none() {
        writeln!(
            out,
            "  (the baseline does not meet the constraints: not simulated)"
        )?;
    }
    if let Some(check) = &r.lattice {
        lattice_lines(check, rel, out)?;
    }
    writeln!(out, "wrote {}", list(&written))?;
    Ok(())
}

/// What the lattice check found, for the terminal.
fn lattice_lines(
    check: &study::LatticeCheck,
    rel: crate::optimize::Reliability,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let simulated = check.points.iter().filter(|p| p.estimate.is_some()).count();
    let missed: Vec<_> = check.unmatched().collect();
    writeln!(
        out,
        "lattice check ({} levels, {} feasible designs, {simulated} simulated × {} trials): {} of {} lattice-front designs matched by the search (lower bound ≥, mass ≤ +{:.0}%)",
        check.levels,
        check.points.len(),
        check.trials,
        check.front.len() - missed.len(),
        check.front.len(),
        100.0 * study::LATTICE_MASS_TOLERANCE
    )?;
    for e in missed {
        let d = &e.design;
        let x = e.estimate.expect("front points were simulated");
        let [dm, wm, cm, k] = d.in_report_units();
        writeln!(
            out,
            "  not matched: lattice {} {} D {dm:.1} mm, w {wm:.1} mm, clearance {cm:.1} mm, K {k:.0} N/m, {:.3} kg, {}/{} (lower bound {:.3})",
            e.id,
            d.joint.name(),
            e.derived.mass,
            x.successes,
            x.trials,
            rel.bound(&x)
        )?;
        if let Some((_, f)) = check.fresh.iter().find(|(i, _)| *i == e.id) {
            writeln!(
                out,
                "    on fresh terrains: {}/{} (lower bound {:.3})",
                f.successes,
                f.trials,
                rel.bound(f)
            )?;
        }
    }
    Ok(())
}

fn list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parses `PRESET[:JOINT][,key=value…]` into a labelled design.
fn parse_design(spec: &str) -> Result<(String, Design, RoverParams), CliError> {
    let bad = |message: String| CliError::Flag {
        flag: "--design",
        message,
    };
    let mut parts = spec.split(',');
    let head = parts.next().unwrap_or("").trim();
    let (preset, joint) = head.split_once(':').unwrap_or((head, "free"));
    let preset: Preset =
        (preset.trim().parse()).map_err(|e| bad(format!("{e} in `{spec}` (a preset)")))?;
    let joint: Joint =
        (joint.trim().parse()).map_err(|e| bad(format!("{e} in `{spec}` (a joint)")))?;
    let (mut d, mut p) = preset.build(joint);
    for kv in parts {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| bad(format!("`{kv}` in `{spec}` is not key=value")))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{v}` in `{spec}` is not a number")))?;
        rover::set(&mut d, &mut p, k.trim(), v).map_err(|e| bad(format!("{spec}: {e}")))?;
    }
    Ok((spec.to_owned(), d, p))
}

/// A kebab-case enum value parsed through serde.
pub(super) fn run_robustness(a: RobustnessArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let start = std::time::Instant::now();
    let study = load(&a.study, &a.out)?;
    if a.resume && a.backend == BackendKind::Local {
        return Err(CliError::Flag {
            flag: "--resume",
            message: "applies to --backend slurm (a local sweep keeps no journal)".into(),
        });
    }
    let designs: Vec<_> = if a.design.is_empty() {
        match &study.cases {
            Some(c) => c
                .presets
                .iter()
                .flat_map(|&p| c.joints.iter().map(move |&j| (p, j)))
                .map(|(p, j)| {
                    let (d, params) = study.rover.build_with(p, j);
                    (format!("{} {}", p.name(), j.name()), d, params)
                })
                .collect(),
            None => {
                let (d, p) = study.rover.build();
                vec![("baseline".to_owned(), d, p)]
            }
        }
    } else {
        a.design
            .iter()
            .map(|s| parse_design(s))
            .collect::<Result<_, _>>()?
    };
    let r = &study.robustness;
    let series = 1 + u64::from(r.hurst_delta > 0.0);
    let total = designs.len() as u64 * r.factors.len() as u64 * r.trials * series;
    let runner = Runner::new(a.backend, &study, a.resume)?;
    note_replacing(&study.out_dir, "robustness.json");
    let bar = Bar::new(Some(total), &format!("{} robustness", study.name));
    let result = with_threads(a.threads, || {
        study::run_robustness_on(&study, &designs, runner.backend(), &bar)
    })??;
    drop(bar);
    let mut written = study::write_robustness(&study, &result, &study.out_dir)?;
    manifest(&study, (start, a.threads), &mut written)?;
    runner.finish()?;
    writeln!(
        out,
        "success against σ × factor on {} (required {}):",
        result.terrain, result.required
    )?;
    for row in &result.rows {
        let cells: Vec<String> = row
            .points
            .iter()
            .map(|p| {
                format!(
                    "×{}: {}/{} [{:.2}, {:.2}]",
                    p.factor,
                    p.estimate.successes,
                    p.estimate.trials,
                    p.estimate.ci[0],
                    p.estimate.ci[1]
                )
            })
            .collect();
        writeln!(
            out,
            "  {:<18} σ margin {:<6} {}",
            row.label,
            study::margin_text(row.margin, &r.factors),
            cells.join("  ")
        )?;
    }
    writeln!(out, "wrote {}", list(&written))?;
    Ok(())
}
