//! `rover-opt calibrate`: a study's field cells simulated at candidate parameter values, on the
//! study's common random terrains, and fitted with [`crate::calibrate`].
//!
//! **Resume.** Every simulated cell is journalled (`journal.jsonl` in the results folder, the
//! study search's journal format, keyed by the cell's full design, parameters, terrain model
//! and σ scale); a resumed run replays it and simulates only what is missing, so an interrupted
//! calibration finishes with bit-identical results.

use std::borrow::Cow;
use std::path::Path;

use super::LoadError;
use super::journal::Journal;
use super::{CalibrateSpec, Observed, Study, StudyError, Target};
use crate::calibrate::{self, Calibration, CellSimulator, Memo, Problem};
use crate::cluster::{Backend, Local, Request};
use crate::estimate::{Progress, TerrainBank};
use crate::fnv::Fnv;
use crate::rover::{self, Design, RoverParams};
use crate::sim::Outcome;
use crate::terrain::Soil;

/// The study's simulator over its observed cells, parameters applied from θ.
pub struct FieldSimulator<'a> {
    study: &'a Study,
    spec: &'a CalibrateSpec,
    /// One bank per terrain kind, at the file's σ (θ scales it).
    banks: Vec<TerrainBank>,
    progress: &'a dyn Progress,
    /// Where the cells' trials run (this machine unless [`FieldSimulator::on`] says else).
    backend: &'a dyn Backend,
    journal: Journal,
    /// Cells simulated (not replayed) so far.
    pub simulated: usize,
    /// Trials replayed from the journal when it was opened.
    pub replayed: u64,
}

impl<'a> FieldSimulator<'a> {
    /// A simulator for `study`'s cells, journalling to `journal` (resuming it if `resume`).
    pub fn new(
        study: &'a Study,
        journal: Option<&Path>,
        resume: bool,
        progress: &'a dyn Progress,
    ) -> Result<Self, StudyError> {
        let spec = calibrate_spec(study)?;
        let banks = (0..study.terrains.len())
            .map(|i| study.bank(i, 1.0, 0.0))
            .collect();
        let journal = Journal::open(journal, resume, || fingerprint(study))?;
        Ok(Self {
            replayed: journal.replayed,
            study,
            spec,
            banks,
            progress,
            backend: &Local,
            journal,
            simulated: 0,
        })
    }

    /// The same simulator with its trials run on `backend`: each calibration step is a wave.
    pub fn on(self, backend: &'a dyn Backend) -> Self {
        Self { backend, ..self }
    }

    /// Cell `c`'s rover and σ scale at `theta`.
    pub fn cell(&self, c: &Observed, theta: &[f64]) -> (Design, RoverParams, f64) {
        let (d, p, scale, _) = self.cell_with_soil(c, theta);
        (d, p, scale)
    }

    /// Cell `c`'s rover, σ scale and ground material (its terrain's soil with the
    /// calibrated soil parameters) at `theta`.
    pub fn cell_with_soil(
        &self,
        c: &Observed,
        theta: &[f64],
    ) -> (Design, RoverParams, f64, Option<Soil>) {
        let mut soil = self.study.terrains[c.terrain].soil;
        let (mut d, mut p) = self.study.rover.build_with(c.preset, c.joint);
        for (k, v) in &c.overrides {
            rover::set(&mut d, &mut p, k, *v).expect("validated at load");
        }
        let mut scale = 1.0;
        for (par, &x) in self.spec.parameters.iter().zip(theta) {
            match &par.target {
                Target::Sigma => scale *= x,
                Target::SigmaOf(t) if *t == c.terrain => scale *= x,
                Target::SigmaOf(_) => {}
                // The range was checked against every cell's rover at load; an interior value
                // of a range whose ends are accepted is accepted too.
                Target::Set(k) => rover::set(&mut d, &mut p, k, x).expect("validated range"),
                Target::Soil { key, terrain } if terrain.is_none_or(|t| t == c.terrain) => {
                    if let Some(s) = soil.as_mut() {
                        s.set(key, x);
                    }
                }
                Target::Soil { .. } => {}
            }
        }
        (d, p, scale, soil)
    }
}

/// The study's `[calibrate]` table, or the error for a file without one.
pub fn calibrate_spec(study: &Study) -> Result<&CalibrateSpec, StudyError> {
    study.calibrate.as_ref().ok_or_else(|| {
        LoadError::Value {
            path: study.path.clone(),
            line: 1,
            key: "calibrate".into(),
            value: "(missing)".into(),
            allowed: "a [calibrate] table with [[calibrate.parameter]] entries".into(),
        }
        .into()
    })
}

/// A journal key: everything a cell's outcomes depend on besides the fingerprint.
fn key(d: &Design, p: &RoverParams, bank: &TerrainBank, scale: f64) -> String {
    let mut h = Fnv::default();
    h.write(format!("{d:?}|{p:?}|{}", bank.model_text()).as_bytes());
    format!("cell:{:016x}:{:016x}", h.0, scale.to_bits())
}

/// The protocol, grid, seed and physics of the study: a journal under another is refused.
fn fingerprint(study: &Study) -> String {
    let physics = crate::sim::physics_fingerprint(&study.protocol);
    let mut h = Fnv::default();
    let grids: Vec<_> = study.terrains.iter().map(|t| t.grid).collect();
    h.write(format!("{:?}|{grids:?}|{}", study.protocol, study.estimator.seed).as_bytes());
    h.write(&physics.to_le_bytes());
    format!("{:016x}", h.0)
}

impl CellSimulator for FieldSimulator<'_> {
    type Error = StudyError;

    fn trials(&self) -> u64 {
        self.study.estimator.trials
    }

    fn phase(&mut self, name: &str) {
        self.progress.phase(name, None);
    }

    fn successes(&mut self, cells: &[usize], theta: &[f64]) -> Result<Vec<u64>, StudyError> {
        let n = self.trials();
        let banks = &self.banks;
        let plans: Vec<_> = cells
            .iter()
            .map(|&c| {
                let cell = &self.study.observed[c];
                let (d, p, scale, soil) = self.cell_with_soil(cell, theta);
                // The terrain's own bank, or a clone of it (the same heights) of another soil.
                let bank = &banks[cell.terrain];
                let bank = if soil == bank.soil() {
                    Cow::Borrowed(bank)
                } else {
                    Cow::Owned(bank.clone().with_soil(soil))
                };
                let k = key(&d, &p, &bank, scale);
                (bank, (d, p), scale, k)
            })
            .collect();
        // Every missing trial of every cell in one wave (cells differ in cost).
        let missing: Vec<(usize, u64)> = (plans.iter().enumerate())
            .map(|(i, pl)| {
                (
                    i,
                    self.journal.done.get(&pl.3).map_or(0, |v| v.len() as u64),
                )
            })
            .filter(|&(_, have)| have < n)
            .collect();
        let wave: Vec<Request> = (missing.iter())
            .map(|&(i, have)| {
                let (bank, (d, p), scale, _) = &plans[i];
                Request {
                    design: *d,
                    params: p.clone(),
                    bank: bank.clone().into_owned(),
                    scale: *scale,
                    protocol: self.study.protocol,
                    ks: have..n,
                }
            })
            .collect();
        let ran = self.backend.run(&wave, self.progress)?;
        for (&(i, have), new) in missing.iter().zip(ran) {
            self.journal.record(&plans[i].3, have, &new)?;
            self.simulated += 1;
        }
        Ok(plans
            .iter()
            .map(|pl| {
                self.journal.done[&pl.3][..n as usize]
                    .iter()
                    .filter(|o| o.outcome == Outcome::Success)
                    .count() as u64
            })
            .collect())
    }
}

/// The calibration problem of a study: its parameters' ranges, its cells' counts.
pub fn problem(study: &Study) -> Option<Problem> {
    let spec = study.calibrate.as_ref()?;
    Some(Problem {
        ranges: spec.parameters.iter().map(|p| p.range).collect(),
        observed: study.observed.iter().map(|o| o.counts).collect(),
        grid: spec.grid,
    })
}

/// Runs the calibration of `study` (rayon's current pool; the result does not depend on its
/// size), journalling to `journal`.
pub fn run_calibration(
    study: &Study,
    journal: Option<&Path>,
    resume: bool,
    progress: &dyn Progress,
) -> Result<Calibration, StudyError> {
    Ok(calibrate_with(FieldSimulator::new(study, journal, resume, progress)?)?.0)
}

/// Runs the calibration on `sim`, returning it with the trials `sim` replayed from its journal.
pub fn calibrate_with(sim: FieldSimulator) -> Result<(Calibration, u64), StudyError> {
    let replayed = sim.replayed;
    let problem = problem(sim.study).expect("FieldSimulator::new checked [calibrate]");
    let mut memo = Memo::new(sim);
    Ok((calibrate::calibrate(&mut memo, &problem)?, replayed))
}
