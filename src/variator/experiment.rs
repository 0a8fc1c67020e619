//! `simulate --variator` as one library call: [`simulate_experiment`] runs the nonlinear CMM
//! variator ([`super::simulate::Cmm`]) through an equilibrium experiment (§6.3.2) or on pressure
//! deviations around an operating point (§6.4), and returns the logged record with its figure.

use super::Params;
use super::kappa::KappaCurve;
use super::simulate::{Cmm, Record, SigmaCurve, stepped_primary_pressure};
use crate::error::{Error, Result};
use crate::io::experiment::Experiment;
use crate::stage::{Notes, Progress, ProgressStep};

/// Which pressure of the operating point is given (the other is solved for the equilibrium).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GivenPressure {
    /// The primary pressure `p_p` \[Pa\].
    Primary(f64),
    /// The secondary pressure `p_s` \[Pa\].
    Secondary(f64),
}

/// The experiment to simulate.
#[derive(Debug, Clone, PartialEq)]
pub enum VariatorExperiment {
    /// The primary pressure stepped through the equilibria of `ratios` at constant secondary
    /// pressure, each held `hold_s` seconds, sampled at `fs_hz`.
    Equilibrium {
        /// Sample rate in Hz.
        fs_hz: f64,
        /// Secondary pressure \[Pa\].
        ps_pa: f64,
        /// Speed ratios of the steps.
        ratios: Vec<f64>,
        /// Seconds per step.
        hold_s: f64,
    },
    /// Pressure deviations (the reference's columns `dpp`, `dps` \[Pa\]) around the equilibrium at
    /// `rs`.
    OperatingPoint {
        /// Speed ratio of the operating point.
        rs: f64,
        /// The given pressure.
        pressure: GivenPressure,
        /// Start in the periodic steady state of this period (samples), else at `rs`.
        periodic_period: Option<usize>,
    },
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct VariatorSimRequest {
    /// The experiment.
    pub experiment: VariatorExperiment,
    /// Primary speed \[rpm\] (constant).
    pub np_rpm: f64,
    /// RK4 steps per sample.
    pub substeps: usize,
    /// Measurement noise std per logged column, in the order of [`Record::NAMES`].
    pub noise: [f64; 8],
    /// Seed of the noise.
    pub seed: u64,
    /// Draw the pressures, `x_s` and `r_s`.
    pub plot: bool,
    /// The parameter file's and the reference's names, for messages and the title.
    pub params_source: String,
    /// The reference's name.
    pub reference_source: String,
}

/// The simulated record.
#[derive(Debug, Clone)]
pub struct VariatorSimReport {
    /// Column names: the reference's, then [`Record::NAMES`].
    pub names: Vec<String>,
    /// The columns.
    pub columns: Vec<Vec<f64>>,
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Time of the first sample.
    pub t0: f64,
    /// The figure, when asked for.
    pub figure: Option<String>,
    /// The summary.
    pub notes: Notes,
}

/// Simulate the CMM variator with `params`, `kappa` and `sigma` (module doc); `reference` holds
/// the pressure deviations of an operating-point experiment. `progress` hears of the samples
/// done.
///
/// # Errors
/// A non-positive speed, a missing or unknown reference column, a reference shorter than the
/// period, a step of fewer than two samples, and what the model refuses (no equilibrium, a
/// non-positive clamping force, a ratio outside the κ curve).
pub fn simulate_experiment(
    req: &VariatorSimRequest,
    params: &Params,
    kappa: &KappaCurve,
    sigma: &SigmaCurve,
    reference: Option<&Experiment>,
    progress: &Progress<'_>,
) -> Result<VariatorSimReport> {
    let np = req.np_rpm;
    if !(np.is_finite() && np > 0.0) {
        return Err(Error::usage(format!("the primary speed {np} rpm must be positive")).with_field("np"));
    }
    let cmm = Cmm { params, kappa, sigma, np_rpm: np };
    let mut notes = Notes::new();
    let record = |rs0: f64, pp: &[f64], ps: &[f64], dt: f64| -> Result<Record> {
        let total = pp.len() as u64;
        cmm.record_with_progress(rs0, pp, ps, (dt, req.substeps), &|k| {
            progress(ProgressStep { done: k as u64, total, item: "" })
        })
    };
    let (fs_hz, t0, ref_names, ref_cols, mut rec) = match &req.experiment {
        VariatorExperiment::Equilibrium { fs_hz, ps_pa, ratios, hold_s } => {
            let hold = (hold_s * fs_hz).round() as usize;
            if hold < 2 {
                return Err(
                    Error::usage("each equilibrium step needs two or more samples").with_field("hold_s")
                );
            }
            let pp = stepped_primary_pressure(&cmm, ratios, *ps_pa, hold)?;
            let ps = vec![*ps_pa; pp.len()];
            let rec = record(ratios[0], &pp, &ps, 1.0 / fs_hz)?;
            notes.info(format!(
                "equilibrium experiment: {} steps of {hold} samples at p_s = {ps_pa} Pa",
                ratios.len()
            ));
            (*fs_hz, 0.0, Vec::new(), Vec::new(), rec)
        }
        VariatorExperiment::OperatingPoint { rs, pressure, periodic_period } => {
            let reference = reference.ok_or_else(|| {
                Error::usage("an operating-point experiment needs a reference").with_field("reference")
            })?;
            let rs0 = *rs;
            let (pp0, ps0) = match *pressure {
                GivenPressure::Primary(pp) => (pp, cmm.equilibrium_ps(rs0, pp)?),
                GivenPressure::Secondary(ps) => (cmm.equilibrium_pp(rs0, ps)?, ps),
            };
            let n = reference.len();
            let (mut pp, mut ps) = (vec![pp0; n], vec![ps0; n]);
            for (name, col) in reference.names.iter().zip(&reference.columns) {
                let target = match name.as_str() {
                    "dpp" => &mut pp,
                    "dps" => &mut ps,
                    other => {
                        return Err(Error::usage(format!(
                            "{}: reference column '{other}' is neither dpp nor dps (pressure deviations in Pa)",
                            req.reference_source
                        )));
                    }
                };
                for (p, d) in target.iter_mut().zip(col) {
                    *p += d;
                }
            }
            let dt = 1.0 / reference.fs_hz;
            let start = match periodic_period {
                None => rs0,
                Some(m) if *m > n => {
                    return Err(Error::data(format!(
                        "{}: {n} samples, shorter than one period of {m}",
                        req.reference_source
                    )));
                }
                Some(m) => cmm.periodic_start(rs0, &pp[..*m], &ps[..*m], dt, req.substeps)?,
            };
            let rec = record(start, &pp, &ps, dt).map_err(|e| e.context(&req.reference_source))?;
            let fs_n = rec.fp[0] / kappa.at(rs0)?.0.exp();
            notes.info(format!(
                "variator at r_s = {rs0}: p_p = {pp0} Pa, p_s = {ps0} Pa, F_s ≈ {fs_n:.0} N, N_p = {np} rpm"
            ));
            (reference.fs_hz, reference.t0, reference.names.clone(), reference.columns.clone(), rec)
        }
    };
    if req.noise.iter().any(|&s| s != 0.0) {
        rec.add_noise(&req.noise, req.seed);
    }
    let figure =
        req.plot.then(|| super::figures::simulation(&req.params_source, &rec, fs_hz, t0)).transpose()?;
    let names = ref_names.into_iter().chain(Record::NAMES.iter().map(|s| s.to_string())).collect();
    let columns = ref_cols.into_iter().chain(rec.columns().iter().map(|c| c.to_vec())).collect();
    Ok(VariatorSimReport { names, columns, fs_hz, t0, figure, notes })
}
