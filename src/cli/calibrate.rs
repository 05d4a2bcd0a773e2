//! `rover-opt calibrate FILE`: fit a calibration file's parameters to its field cells.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::CliError;
use super::study::{
    Bar, RunArgs, Runner, load, manifest, note_replacing, replayed_line, resume_on_interrupt,
    with_threads,
};
use crate::study;

#[derive(Debug, Args)]
pub(super) struct CalibrateArgs {
    /// The calibration file: a study file with observed cells and a [calibrate] table.
    file: PathBuf,
    #[command(flatten)]
    run: RunArgs,
    /// Continue an interrupted calibration from its journal, re-simulating no finished cell.
    #[arg(long)]
    resume: bool,
}

pub(super) fn run(a: CalibrateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let start = std::time::Instant::now();
    let study = load(&a.file, &a.run.out)?;
    // Refused before anything is announced or written.
    study::calibrate_spec(&study)?;
    let runner = Runner::new(a.run.backend, &study, a.resume)?;
    note_replacing(&study.out_dir, "summary.json");
    let journal = study.out_dir.join("journal.jsonl");
    resume_on_interrupt(&journal);
    let (result, replayed) = with_threads(a.run.threads, || {
        let bar = Bar::new(None, "calibrate");
        study::calibrate_with(
            study::FieldSimulator::new(&study, Some(&journal), a.resume, &bar)?
                .on(runner.backend()),
        )
    })??;
    if let Some(line) = replayed_line(a.resume, replayed, &journal) {
        eprintln!("{line}");
    }
    let mut written = study::write_calibration(&study, &result, &study.out_dir)?;
    manifest(&study, (start, a.run.threads), &mut written)?;
    runner.finish()?;
    let r = study::calibration_report(&study, &result);
    if a.run.json {
        super::print_json(out, &r)?;
    } else {
        let mut s = String::new();
        for p in &r.parameters {
            s += &format!(
                "{} = {:.4}  (95% profile interval [{:.4}, {:.4}]{})\n",
                p.name,
                p.value,
                p.ci[0],
                p.ci[1],
                if p.ci_open.contains(&true) {
                    ", reaching the searched range's end"
                } else {
                    ""
                }
            );
        }
        s += &format!(
            "deviance {:.2} on {} dof, p = {}; inside the field interval: {} fitted, {} left out\n",
            r.deviance,
            r.dof,
            r.p_value.map_or("—".into(), |p| format!("{p:.3}")),
            r.inside,
            r.loo_inside
        );
        s += "  terrain  rover      joint   field   rover-opt  left out\n";
        for c in &r.cells {
            let f = |v: Option<[u64; 2]>| v.map_or("—".to_string(), |[k, n]| format!("{k}/{n}"));
            s += &format!(
                "  {:<8} {:<10} {:<6} {:>6}  {:>9}  {:>8}\n",
                c.terrain,
                c.preset,
                c.joint,
                c.observed.map_or("held".into(), |v| f(Some(v))),
                f(Some(c.predicted)),
                f(c.loo_predicted)
            );
        }
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        s += &format!("wrote {}\n", names.join(", "));
        out.write_all(s.as_bytes())?;
    }
    Ok(())
}
