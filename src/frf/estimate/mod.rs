//! `estimate-frf` as one library call: [`estimate`] streams experiment records through the
//! chosen estimator — periodic (direct, indirect, element-wise, known controller, robust,
//! zippered, with transient removal), Welch H1 on random excitation, or the local polynomial
//! method — and returns the FRF of the plant (and of `T`, `CS`), the measurement report, the
//! convergence curves, the LPM side output, the plots and the summary.
//!
//! Sources are [`ExperimentSource`]s (CSV, gzip'd CSV or MCAP files, opened by the caller), read
//! once each, in constant memory for the periodic and H1 estimators.

pub mod detect;
mod measurement;
mod periodic;
mod random;
mod transient;

use super::periodic::{Estimated, NoiseEstimate};
use super::report::{ConvergenceFile, LpmFile, ReportFile};
use super::{Confidence, Frf, InputLevel, flatten_matrices};
use crate::error::{Error, Result};
use crate::io::experiment::ExperimentSource;
use crate::io::signal_file::SignalFile;
use crate::lti::StateSpace;
use crate::signal::lines::{Grid, Lines};
use crate::spectral::Window;
use crate::stage::{Notes, Progress};

/// Period, lines and channels of a periodic excitation.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// Sample rate and samples per period.
    pub grid: Grid,
    /// Harmonic indices of the excited lines.
    pub harmonics: Vec<usize>,
    /// The design's channel names (the references, when the records have them).
    pub channels: Vec<String>,
    /// Detection lines of an odd or random-odd design.
    pub detection: Vec<usize>,
    /// A zippered design: per listed line, the channel that excites it.
    pub zipper_owners: Option<Vec<Option<usize>>>,
    /// Where it came from (a signal file), for messages.
    pub source: String,
    /// Periods a record of the design holds (the signal file's `periods`): a guess of a
    /// record's length that is checked as it is read, never trusted (`None`: unknown).
    pub periods: Option<usize>,
}

impl Excitation {
    /// The excitation a signal file describes.
    pub fn from_signal_file(s: &SignalFile, source: impl Into<String>) -> Excitation {
        let owners = (s.design.zipper == Some(true)).then(|| {
            (0..s.lines.k.len()).map(|l| s.channels.iter().position(|c| c.amplitude[l] > 0.0)).collect()
        });
        Excitation {
            grid: Grid { fs_hz: s.fs_hz, samples_per_period: s.samples_per_period },
            harmonics: s.lines.k.clone(),
            channels: s.channels.iter().map(|c| c.name.clone()).collect(),
            detection: s.detection_lines.k.clone(),
            zipper_owners: owners,
            source: source.into(),
            periods: Some(s.periods),
        }
    }

    /// An excitation at `lines` (in Hz each on the grid `k·fs/N`, or by bin) with period `n` at `fs_hz`.
    ///
    /// # Errors
    /// A period of fewer than 2 samples, a line off the grid.
    pub fn from_lines(fs_hz: f64, n: usize, lines: &Lines) -> Result<Excitation> {
        if n < 2 {
            return Err(Error::usage("a period needs at least 2 samples").with_field("period_samples"));
        }
        let grid = Grid { fs_hz, samples_per_period: n };
        let harmonics = lines.harmonics(&grid)?;
        Ok(Excitation {
            grid,
            harmonics,
            channels: Vec::new(),
            detection: Vec::new(),
            zipper_owners: None,
            source: String::new(),
            periods: None,
        })
    }
}

/// The periodic estimators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeriodicMethod {
    /// Indirect when references are available, else direct.
    Auto,
    /// `G = Ȳ·Ū⁺` from measured plant inputs and outputs (open loop).
    Direct,
    /// `T = Ȳ·R̄⁺`, `CS = Ū·R̄⁺`, `G = T·CS⁻¹` (closed loop, eqs. 3.37–3.38).
    Indirect,
    /// `G_ij = Ȳ_ij/Ū_jj` from the experiment exciting input `j` (§4.6; biased in closed loop).
    DirectElementwise,
    /// `G = T·(I − T)⁻¹·C⁻¹` with a known controller (eq. 3.39).
    Controller,
}

/// A periodic estimate (§3.6–3.8, §4.6–4.7).
#[derive(Debug, Clone)]
pub struct PeriodicRequest {
    /// Lines, period and sample rate.
    pub excitation: Excitation,
    /// The estimator.
    pub method: PeriodicMethod,
    /// The controller of [`PeriodicMethod::Controller`] (inputs = errors) and its name; it is
    /// discretised by zero-order hold at the data rate.
    pub controller: Option<(StateSpace, String)>,
    /// Periods discarded at the start of every record.
    pub transient_periods: usize,
    /// Noise covariance estimate.
    pub noise: NoiseEstimate,
    /// Non-excited bins on each side of a line for [`NoiseEstimate::Bins`] (`2·noise_bins`
    /// non-excited bins nearest to each line for a one-period record).
    pub noise_bins: usize,
    /// One-period records: the non-excited DFT bins (harmonic indices) the noise comes from;
    /// `None` takes every non-excited bin (only the even ones of an odd design).
    pub noise_lines: Option<Vec<usize>>,
    /// Lines to drop, in Hz (each an excited line).
    pub exclude_hz: Vec<f64>,
    /// Drop lines within half a bin of the harmonics of `f0` (up to the `n`-th).
    pub exclude_harmonics: Option<(f64, Option<usize>)>,
    /// Largest condition number of the excitation matrix at a line.
    pub max_condition: f64,
    /// Drop singular lines with a warning instead of failing.
    pub drop_singular: bool,
    /// Disc radii by the exact pdf of appendix C.3 (SISO, one record, direct method).
    pub exact_discs: bool,
    /// Remove the transient at every line by a polynomial of this degree (needs noise bins).
    pub transient_degree: Option<usize>,
    /// One zippered experiment: groups of one line per input are estimated together.
    pub zipper: bool,
    /// Robust method: the records form this many consecutive groups, one realisation each.
    pub realisations: usize,
    /// The measurement report (SNR per line, levels at non-excited and detection lines, the
    /// steady-state check and, for odd designs, the nonlinear-distortion summary).
    pub report: bool,
    /// The report's non-excited bins reach up to this multiple of the highest excited line
    /// (where the harmonics of an odd design's distortion land); at least 1.
    pub detect_harmonic: usize,
    /// Detected distortion whose excess lies below this level relative to the output at the
    /// excited lines (dB) is "linear enough".
    pub distortion_threshold_db: f64,
    /// Draw the distortion summary (needs the report).
    pub distortion_plot: bool,
    /// Normality tests in the report.
    pub normality: bool,
    /// The convergence curves `e_R(m)` of eq. (4.4).
    pub convergence: bool,
    /// Operating point from the data: the mean of these columns over the periods used.
    pub op_mean: Vec<String>,
}

impl PeriodicRequest {
    /// The defaults of `frfkit estimate-frf`: [`PeriodicMethod::Auto`], one transient period
    /// dropped, the noise from 3 non-excited bins on each side of a line, lines refused above
    /// condition number 1e8, nothing excluded, no report.
    pub fn new(excitation: Excitation) -> Self {
        PeriodicRequest {
            excitation,
            method: PeriodicMethod::Auto,
            controller: None,
            transient_periods: 1,
            noise: NoiseEstimate::Bins,
            noise_bins: 3,
            noise_lines: None,
            detect_harmonic: 3,
            distortion_threshold_db: -40.0,
            distortion_plot: false,
            exclude_hz: Vec::new(),
            exclude_harmonics: None,
            max_condition: 1e8,
            drop_singular: false,
            exact_discs: false,
            transient_degree: None,
            zipper: false,
            realisations: 1,
            report: false,
            normality: false,
            convergence: false,
            op_mean: Vec::new(),
        }
    }

    /// The local polynomial method on periodic data (Pintelon, Schoukens, Vandersteen &
    /// Barbé 2011): the transient removed at every line by a polynomial of `degree` over the
    /// non-excited bins, so that no period need be discarded and the noise comes from the bins.
    #[must_use]
    pub fn with_lpm(mut self, degree: usize) -> Self {
        self.transient_degree = Some(degree);
        self.transient_periods = 0;
        self.noise = NoiseEstimate::Bins;
        self
    }

    /// Check the request on its own, before any record is read (`n_records` records): every
    /// number in its range, and the options that need or exclude each other (the normality
    /// tests and the distortion plot need the report; the known controller goes with its method
    /// only; a zippered excitation is one record, without report, convergence, realisations or
    /// exact discs; transient removal takes the noise from the bins; realisations divide the
    /// records and estimate neither T nor CS).
    ///
    /// # Errors
    /// The first violation, naming its field.
    pub fn validate(&self, req: &EstimateRequest, n_records: usize) -> Result<()> {
        let p = self;
        let field = |msg: String, f: &'static str| Err(Error::usage(msg).with_field(f));
        if !(p.max_condition.is_finite() && p.max_condition >= 1.0) {
            return field("the largest condition number must be at least 1".into(), "max_condition");
        }
        if p.noise_bins == 0 {
            return field("at least one noise bin is needed".into(), "noise_bins");
        }
        if p.normality && !p.report {
            return field("the normality tests are part of the report".into(), "normality");
        }
        let ex = &p.excitation;
        if let Some(fs) = req.fs_hz
            && ((fs - ex.grid.fs_hz) / ex.grid.fs_hz).abs() > 1e-9
        {
            return field(
                format!("a sample rate of {fs} Hz contradicts {} (fs_hz = {} Hz)", ex.source, ex.grid.fs_hz),
                "fs",
            );
        }
        match (p.method, &p.controller) {
            (PeriodicMethod::Controller, None) => {
                return field("the known-controller method needs the controller".into(), "controller");
            }
            (m, Some(_)) if m != PeriodicMethod::Controller => {
                return field(
                    "a controller applies to the known-controller method only".into(),
                    "controller",
                );
            }
            _ => {}
        }
        if p.detect_harmonic == 0 || p.detect_harmonic > 1000 {
            return field(
                format!("the detection harmonic {} must lie in 1…1000", p.detect_harmonic),
                "detect_harmonic",
            );
        }
        if !p.distortion_threshold_db.is_finite() {
            return field("the distortion threshold must be finite".into(), "distortion_threshold");
        }
        if p.distortion_plot && !p.report {
            return field("the distortion plot is drawn from the report".into(), "distortion_plot");
        }
        if p.zipper
            && (p.method == PeriodicMethod::Controller
                || p.report
                || p.realisations > 1
                || p.convergence
                || p.exact_discs)
        {
            return field(
                "zippered excitation works with the direct, indirect and element-wise methods, without the report, convergence, realisations or exact discs".into(),
                "zipper",
            );
        }
        if p.zipper && n_records != 1 {
            return field("a zippered excitation is one experiment".into(), "zipper");
        }
        if p.transient_degree.is_some() && p.noise != NoiseEstimate::Bins {
            return field("transient removal needs the noise bins".into(), "transient_degree");
        }
        if p.realisations == 0 {
            return field("at least one realisation".into(), "realisations");
        }
        if p.realisations > 1 && (req.t || req.cs) {
            return field("T and CS are not estimated by the robust method".into(), "realisations");
        }
        Ok(())
    }
}

/// Welch H1 on random excitation (eq. 3.22).
#[derive(Debug, Clone, PartialEq)]
pub struct H1Request {
    /// `G = S_yr·S_ur⁻¹` with the references as excitation (closed loop).
    pub indirect: bool,
    /// Samples per segment (resolution `fs/L`).
    pub segment_samples: usize,
    /// Overlap of consecutive segments in `[0, 1)`.
    pub overlap: f64,
    /// The window (§3.3.2).
    pub window: Window,
    /// Daniell smoothing over `2M + 1` bins.
    pub daniell: usize,
    /// Band of the estimate in Hz (default: every bin below fs/2).
    pub band: Option<(f64, f64)>,
    /// What each segment loses before it is windowed (a mean operating point, a drift).
    pub detrend: crate::spectral::Detrend,
}

/// The local polynomial method on one random record (Pintelon et al. 2010).
#[derive(Debug, Clone, PartialEq)]
pub struct LpmRequest {
    /// Polynomial degree.
    pub degree: usize,
    /// Half-width `R` of the local window (default: enough noise degrees of freedom).
    pub half_width: Option<usize>,
    /// Band of the estimate in Hz (default: every bin below fs/2).
    pub band: Option<(f64, f64)>,
    /// Also return the transient and the noise level per bin (`frfkit/lpm@1`).
    pub side_output: bool,
}

/// The estimator and its options.
#[derive(Debug, Clone)]
pub enum Estimator {
    /// Periodic excitation.
    Periodic(Box<PeriodicRequest>),
    /// Random excitation, Welch-averaged cross-spectra.
    H1(H1Request),
    /// Random excitation, local polynomial method.
    Lpm(LpmRequest),
}

/// The Bode plot of the estimate.
#[derive(Debug, Clone)]
pub struct PlotRequest {
    /// The estimate's label (its output file).
    pub label: String,
    /// FRFs to overlay (same channels), with their labels.
    pub overlays: Vec<(String, Frf)>,
}

/// What to estimate.
#[derive(Debug, Clone)]
pub struct EstimateRequest {
    /// The estimator.
    pub estimator: Estimator,
    /// Plant output columns.
    pub outputs: Vec<String>,
    /// Plant input columns.
    pub inputs: Vec<String>,
    /// Reference columns (`None`: a periodic design's channels, when every record has them).
    pub references: Option<Vec<String>>,
    /// Sample rate in Hz, for records without a time column (checked against one).
    pub fs_hz: Option<f64>,
    /// Confidence level of the discs.
    pub confidence: f64,
    /// Operating point copied into the FRFs.
    pub op: Vec<(String, f64)>,
    /// Also return `T`.
    pub t: bool,
    /// Also return `CS`.
    pub cs: bool,
    /// Draw the Bode plot with its confidence discs.
    pub plot: Option<PlotRequest>,
    /// Draw the coherence.
    pub plot_coherence: bool,
    /// Weak-input threshold in dB: H1 and LPM, power below the input's strongest bin (default
    /// −40); periodic, the input's SNR at the line (default 10). `None`: the default.
    pub weak_input_db: Option<f64>,
}

impl EstimateRequest {
    /// Estimate with `estimator` from these columns: references from a periodic design, the
    /// sample rate from the records' time column, 95 % discs, only `G`, no figures.
    pub fn new(estimator: Estimator, outputs: Vec<String>, inputs: Vec<String>) -> Self {
        EstimateRequest {
            estimator,
            outputs,
            inputs,
            references: None,
            fs_hz: None,
            confidence: 0.95,
            op: Vec::new(),
            t: false,
            cs: false,
            plot: None,
            plot_coherence: false,
            weak_input_db: None,
        }
    }
}

/// What [`estimate`] found.
#[derive(Debug, Clone)]
pub struct EstimateReport {
    /// The plant.
    pub g: Frf,
    /// The complementary sensitivity, when asked for.
    pub t: Option<Frf>,
    /// The control sensitivity, when asked for.
    pub cs: Option<Frf>,
    /// The measurement report (`frfkit/estimate-report@1`).
    pub report: Option<ReportFile>,
    /// The convergence curves and their plot (Figure 4.3).
    pub convergence: Option<(ConvergenceFile, String)>,
    /// The LPM's transient and noise (`frfkit/lpm@1`).
    pub lpm: Option<LpmFile>,
    /// The Bode plot.
    pub plot: Option<String>,
    /// The coherence plot (Figure 4.2).
    pub coherence_plot: Option<String>,
    /// The nonlinear-distortion plot of an odd design.
    pub distortion_plot: Option<String>,
    /// SHA-256 of every record, hashed as it was read.
    pub sha256: Vec<String>,
    /// The estimator as named in messages (`direct`, `indirect`, `H1`, ...).
    pub method: &'static str,
    /// Lines of the estimate.
    pub lines: usize,
    /// Records used.
    pub experiments: usize,
    /// Largest `σ/|G|` over lines and elements.
    pub max_relative_std: Option<f64>,
    /// Largest condition number of the excitation matrix.
    pub max_condition: Option<f64>,
    /// Fewest periods kept in any record (periodic methods).
    pub periods: Option<usize>,
    /// The summary, with warnings.
    pub notes: Notes,
}

impl EstimateReport {
    /// The headline numbers (docs/cli.md, `estimate-frf`): `method`, `lines`, `experiments`,
    /// `f_min_hz`/`f_max_hz`, `periods`, `max_relative_std` (largest std/|G| over lines and
    /// elements, when the estimate has a std), `max_condition`, and with a measurement report
    /// the distortion verdict of every output of every record (`distortion.FILE.CHANNEL`).
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        v.insert("method".into(), self.method.into());
        v.insert("lines".into(), self.lines.into());
        v.insert("experiments".into(), self.experiments.into());
        if let (Some(lo), Some(hi)) = (self.g.freq_hz.first(), self.g.freq_hz.last()) {
            v.insert("f_min_hz".into(), (*lo).into());
            v.insert("f_max_hz".into(), (*hi).into());
        }
        if let Some(p) = self.periods {
            v.insert("periods".into(), p.into());
        }
        let worst = self.max_relative_std.or_else(|| self.g.max_relative_std());
        if let Some(w) = worst {
            v.insert("max_relative_std".into(), w.into());
        }
        if let Some(c) = self.max_condition {
            v.insert("max_condition".into(), c.into());
        }
        for e in self.report.iter().flat_map(|r| &r.experiments) {
            for d in &e.distortion {
                let verdict = serde_json::to_value(d.verdict).unwrap_or_default();
                v.insert(format!("distortion.{}.{}", e.file, d.channel), verdict);
            }
        }
        v
    }
}

/// Estimate the FRF from `sources` (one per excitation direction, or one record) as `req` says
/// (module doc); `progress` hears of every record read.
///
/// # Errors
/// A request whose parts do not fit (the method's signals missing, options of another method),
/// missing columns, records that are not whole periods or sampled at another rate, singular
/// excitation, and everything the estimators refuse; errors name the record.
pub fn estimate(
    req: &EstimateRequest,
    sources: &mut [Box<dyn ExperimentSource>],
    progress: &Progress<'_>,
) -> Result<EstimateReport> {
    if !(req.confidence > 0.0 && req.confidence < 1.0) {
        return Err(Error::usage(format!("the confidence level {} must lie in (0, 1)", req.confidence))
            .with_field("confidence"));
    }
    if req.outputs.is_empty() {
        return Err(Error::usage("no output column").with_field("outputs"));
    }
    if req.weak_input_db.is_some_and(|v| !(-300.0..=300.0).contains(&v)) {
        return Err(Error::usage("the weak-input threshold must lie in −300…300 dB").with_field("weak_input"));
    }
    if sources.is_empty() {
        return Err(Error::usage("no experiment to estimate from"));
    }
    let mut notes = Notes::new();
    for src in sources.iter() {
        for n in src.notes() {
            notes.info(n);
        }
    }
    let mut report = match &req.estimator {
        Estimator::Periodic(p) => periodic::estimate(req, p, sources, progress),
        Estimator::H1(h) => random::h1(req, h, sources),
        Estimator::Lpm(l) => random::lpm(req, l, sources),
    }?;
    notes.extend(std::mem::take(&mut report.notes));
    report.notes = notes;
    Ok(report)
}

/// The FRF of an estimate with its std and discs.
fn to_frf(est: &Estimated, inputs: &[String], outputs: &[String], freq: &[f64], p: f64) -> Result<Frf> {
    let (ny, nu) = (outputs.len(), inputs.len());
    let mut frf = Frf::from_matrices(inputs.to_vec(), outputs.to_vec(), freq.to_vec(), &est.value)?;
    frf.std = Some(flatten_matrices(&est.std, ny, nu));
    frf.confidence = Some(Confidence { p, radius: flatten_matrices(&est.radius, ny, nu) });
    frf.validate()?;
    Ok(frf)
}

/// Default weak-input thresholds (see [`EstimateRequest::weak_input_db`]).
pub(super) const WEAK_RELATIVE_DB: f64 = -40.0;
pub(super) const WEAK_SNR_DB: f64 = 10.0;

/// Attach the input level to `g` and note how many lines are weak.
pub(super) fn mark_weak(g: &mut Frf, level: InputLevel, notes: &mut Notes) {
    let n = level.weak_count();
    if n > 0 {
        let nf = g.freq_hz.len();
        let per: Vec<String> = g
            .inputs
            .iter()
            .enumerate()
            .map(|(i, name)| {
                format!("{name}: {}", level.weak[i * nf..(i + 1) * nf].iter().filter(|w| **w).count())
            })
            .collect();
        let what = match level.basis {
            crate::frf::LevelBasis::Strongest => {
                format!("{} dB below the input's strongest bin", -level.threshold_db)
            }
            crate::frf::LevelBasis::Snr => format!("input SNR below {} dB", level.threshold_db),
        };
        notes.warn(format!(
            "{n} of {} (input, line) pairs have too weak an input ({what}; {}): marked in weak_input, drawn grey, skipped by fit ({{weak_input}} sets the threshold)",
            g.inputs.len() * nf,
            per.join(", ")
        ));
    }
    g.input_level = Some(level);
}

/// The plots of an estimate `g` by `method`.
fn plots(req: &EstimateRequest, g: &Frf, method: &str) -> Result<(Option<String>, Option<String>)> {
    let coherence = req.plot_coherence.then(|| super::figures::coherence(g, method)).transpose()?;
    let bode = match &req.plot {
        Some(p) => Some(super::figures::estimate(g, &p.label, &p.overlays, method, req.confidence)?),
        None => None,
    };
    Ok((bode, coherence))
}
