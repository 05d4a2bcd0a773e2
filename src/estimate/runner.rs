//! The trial runner behind searches and calibrations: the simulator, or a stand-in in tests.

use std::ops::Range;

use super::{Progress, TerrainBank};
use crate::cluster::{Backend, BackendError, Request};
use crate::rover::{Design, RoverParams};
use crate::sim::{Protocol, TrialOutcome};

/// One request of a wave: a design and its parameters on trials `ks` of a bank at σ × scale.
pub type Ask<'a> = (Design, &'a RoverParams, &'a TerrainBank, f64, Range<u64>);

/// Runs trials for a search or a calibration: the real simulator, or a stand-in in tests.
pub trait TrialRunner: Sync {
    /// Outcomes of `params`/`design` on trials `ks` of `bank` at σ × `scale`.
    fn run(
        &self,
        design: &Design,
        params: &RoverParams,
        bank: &TerrainBank,
        scale: f64,
        ks: Range<u64>,
    ) -> Result<Vec<TrialOutcome>, BackendError>;

    /// Outcomes of several such requests, `(design, params, bank, scale, ks)`, in order: one
    /// wave for a backend that gains from it (a cluster), else one request at a time.
    fn run_wave(&self, wave: &[Ask]) -> Result<Vec<Vec<TrialOutcome>>, BackendError> {
        (wave.iter())
            .map(|(d, p, b, scale, ks)| self.run(d, p, b, *scale, ks.clone()))
            .collect()
    }

    /// A fingerprint of the runner's physics, which changes whenever the code would give
    /// different outcomes: a journal written under another one is not resumed.
    fn physics(&self) -> u64;

    /// A new phase of the run begins, of at most `total` trials if known (for progress).
    fn phase(&self, _name: &str, _total: Option<u64>) {}
}

/// The simulator, under a protocol, on a backend (this machine, or a cluster).
pub struct Simulator<'a> {
    /// The trial protocol.
    pub protocol: Protocol,
    /// Where finished trials are reported.
    pub progress: &'a dyn Progress,
    /// Where the trials run: each call to [`TrialRunner::run`] is one wave.
    pub backend: &'a dyn Backend,
}

impl TrialRunner for Simulator<'_> {
    fn physics(&self) -> u64 {
        crate::sim::physics_fingerprint(&self.protocol)
    }

    fn phase(&self, name: &str, total: Option<u64>) {
        self.progress.phase(name, total);
    }

    fn run(
        &self,
        design: &Design,
        params: &RoverParams,
        bank: &TerrainBank,
        scale: f64,
        ks: Range<u64>,
    ) -> Result<Vec<TrialOutcome>, BackendError> {
        let wave = [Request {
            design: *design,
            params: params.clone(),
            bank: bank.clone(),
            scale,
            protocol: self.protocol,
            ks,
        }];
        let mut ran = self.backend.run(&wave, self.progress)?;
        Ok(ran.pop().expect("one request, one result"))
    }

    fn run_wave(&self, wave: &[Ask]) -> Result<Vec<Vec<TrialOutcome>>, BackendError> {
        let wave: Vec<Request> = (wave.iter())
            .map(|(d, p, b, scale, ks)| Request {
                design: *d,
                params: (*p).clone(),
                bank: (*b).clone(),
                scale: *scale,
                protocol: self.protocol,
                ks: ks.clone(),
            })
            .collect();
        self.backend.run(&wave, self.progress)
    }
}
