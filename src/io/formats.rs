//! The versioned file formats — the public contract documented in `docs/formats.md` with
//! JSON Schemas in `docs/schema/`: `frfkit/signal@1`, `frfkit/frf@1`, `frfkit/model@1`.
//!
//! Each format is a serde struct (`*File`) plus conversions to and from the domain types.
//! Field order is fixed by the struct, maps are `BTreeMap`s, so equal inputs give
//! byte-identical files.

use super::json;
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::lti::{Domain, Method, Rational, StateSpace, TransferFunction, default_names};
use crate::numerics::linalg::to_rows as rows_of;
use crate::signal::lines::LineSet;
use crate::signal::metrics::Metrics;
use crate::signal::multisine::CrestReport;
use crate::signal::{Excitation, Phases, Signal};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Schema tag of the signal format.
pub const SIGNAL_SCHEMA: &str = "frfkit/signal@1";
/// Schema tag of the FRF format.
pub const FRF_SCHEMA: &str = "frfkit/frf@1";
/// Schema tag of the model format.
pub const MODEL_SCHEMA: &str = "frfkit/model@1";

/// Where a file came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// `frfkit <version>`.
    pub tool: String,
    /// The command line's arguments after the program name.
    pub command: Vec<String>,
    /// Input files as named on the command line, with their SHA-256.
    pub inputs: Vec<InputFile>,
}

/// One input file of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputFile {
    /// Path as given.
    pub file: String,
    /// Lowercase hex SHA-256 of its bytes.
    pub sha256: String,
}

// ---------------------------------------------------------------------------------------------
// frfkit/signal@1

/// `frfkit/signal@1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalFile {
    /// Always [`SIGNAL_SCHEMA`].
    pub schema: String,
    /// `multisine`, `swept-sine`, `prbs` or `prms`.
    pub kind: String,
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Samples per period `N`.
    pub samples_per_period: usize,
    /// Period in seconds, `N/fs`.
    pub period_s: f64,
    /// Periods per experiment file.
    pub periods: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Kind-specific design parameters.
    pub design: DesignParams,
    /// Listed lines: excited lines (multisine) or the lines in band (broadband kinds).
    pub lines: LineList,
    /// Requested lines left unexcited (odd / random-odd multisines).
    pub detection_lines: DetectionList,
    /// Per-channel amplitudes, phases and metrics.
    pub channels: Vec<ChannelFile>,
    /// Direction matrix `[channel][experiment]`.
    pub directions: Vec<Vec<f64>>,
    /// Condition number of the direction matrix (absent when rank-deficient).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub directions_condition: Option<f64>,
    /// The experiment files written, one per direction.
    pub experiments: Vec<ExperimentRef>,
    /// Origin.
    pub provenance: Provenance,
}

/// Kind-specific design parameters; fields that do not apply are absent.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignParams {
    /// Multisine phases: `schroeder` or `random`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases: Option<String>,
    /// Multisine line set: `full`, `odd` or `random-odd`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line_set: Option<String>,
    /// Random-odd group size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<usize>,
    /// Amplitude profile.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<String>,
    /// Crest-factor minimisation iterations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crest_iterations: Option<usize>,
    /// Zippered line sets (one experiment, interleaved lines per channel).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zipper: Option<bool>,
    /// Swept sine: start frequency in Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_start_hz: Option<f64>,
    /// Swept sine: stop frequency in Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_stop_hz: Option<f64>,
    /// PRBS register length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<u32>,
    /// PRBS feedback taps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub taps: Option<Vec<u32>>,
    /// PRBS / PRMS samples per bit or level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clock_samples: Option<usize>,
    /// PRMS number of levels (absent: continuous).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub levels: Option<usize>,
    /// PRBS / PRMS band of the listed lines.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<[f64; 2]>,
    /// Largest `|r|` over experiments and channels, offsets excluded.
    pub peak: f64,
}

/// Lines as harmonic index and frequency.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineList {
    /// Harmonic indices `k`.
    pub k: Vec<usize>,
    /// Frequencies `k·fs/N` in Hz.
    pub freq_hz: Vec<f64>,
}

/// Detection lines.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectionList {
    /// Harmonic indices.
    pub k: Vec<usize>,
    /// Frequencies in Hz.
    pub freq_hz: Vec<f64>,
    /// `odd` or `even` per line.
    pub kind: Vec<String>,
}

/// One excitation channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelFile {
    /// Column name in the experiment CSV.
    pub name: String,
    /// Operating-point offset added to the samples.
    pub offset: f64,
    /// Cosine amplitude `A_l` per listed line.
    pub amplitude: Vec<f64>,
    /// Phase `φ_l` in radians per listed line.
    pub phase_rad: Vec<f64>,
    /// Metrics of the base waveform.
    pub metrics: Metrics,
    /// Crest-factor minimisation outcome.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crest_optimization: Option<CrestReport>,
}

/// One experiment file of the set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentRef {
    /// File name, relative to the signal JSON's directory.
    pub file: String,
    /// Direction vector (one entry per channel).
    pub direction: Vec<f64>,
}

fn line_set_name(s: LineSet) -> (&'static str, Option<usize>) {
    match s {
        LineSet::Full => ("full", None),
        LineSet::Odd => ("odd", None),
        LineSet::RandomOdd { group } => ("random-odd", Some(group)),
    }
}

impl SignalFile {
    /// Describe a designed signal; `profile` is the profile as the user gave it, `files` the
    /// experiment file names (one per direction).
    pub fn from_signal(
        sig: &Signal,
        profile: Option<String>,
        files: &[String],
        provenance: Provenance,
    ) -> SignalFile {
        let spec = &sig.spec;
        let grid = sig.grid();
        let mut design = DesignParams { peak: spec.peak, ..Default::default() };
        match &spec.excitation {
            Excitation::Multisine { line_set, phases, crest_iterations, .. } => {
                let (ls, group) = line_set_name(*line_set);
                design.phases = Some(match phases {
                    Phases::Schroeder => "schroeder".into(),
                    Phases::Random => "random".into(),
                });
                design.line_set = Some(ls.into());
                design.group = group;
                design.profile = profile;
                design.crest_iterations = Some(*crest_iterations);
                design.zipper = Some(matches!(spec.layout, crate::signal::Layout::Zipper));
            }
            Excitation::SweptSine { f_start_hz, f_stop_hz } => {
                design.f_start_hz = Some(*f_start_hz);
                design.f_stop_hz = Some(*f_stop_hz);
            }
            Excitation::Prbs { order, clock_samples, band_hz } => {
                design.order = Some(*order);
                design.taps = crate::signal::prbs::taps(*order).map(<[u32]>::to_vec);
                design.clock_samples = Some(*clock_samples);
                design.band_hz = band_hz.map(|(a, b)| [a, b]);
            }
            Excitation::Prms { clock_samples, levels, band_hz } => {
                design.clock_samples = Some(*clock_samples);
                design.levels = *levels;
                design.band_hz = band_hz.map(|(a, b)| [a, b]);
            }
        }
        let d = &sig.directions;
        SignalFile {
            schema: SIGNAL_SCHEMA.into(),
            kind: spec.excitation.kind_name().into(),
            fs_hz: spec.fs_hz,
            samples_per_period: spec.samples_per_period,
            period_s: spec.samples_per_period as f64 / spec.fs_hz,
            periods: spec.periods,
            seed: spec.seed,
            design,
            lines: LineList { k: sig.harmonics.clone(), freq_hz: sig.freq_hz() },
            detection_lines: DetectionList {
                k: sig.detection.iter().map(|l| l.k).collect(),
                freq_hz: sig.detection.iter().map(|l| grid.freq_hz(l.k)).collect(),
                kind: sig
                    .detection
                    .iter()
                    .map(|l| if l.odd { "odd".to_string() } else { "even".to_string() })
                    .collect(),
            },
            channels: sig
                .channels
                .iter()
                .map(|c| ChannelFile {
                    name: c.name.clone(),
                    offset: c.offset,
                    amplitude: c.amplitude.clone(),
                    phase_rad: c.phase_rad.clone(),
                    metrics: c.metrics,
                    crest_optimization: c.crest,
                })
                .collect(),
            directions: (0..d.nrows()).map(|i| d.row(i).iter().copied().collect()).collect(),
            directions_condition: sig.directions_condition.is_finite().then_some(sig.directions_condition),
            experiments: files
                .iter()
                .enumerate()
                .map(|(e, f)| ExperimentRef {
                    file: f.clone(),
                    direction: d.column(e).iter().copied().collect(),
                })
                .collect(),
            provenance,
        }
    }

    /// Read and check a signal file: lines consistent with `k·fs/N`, array lengths.
    pub fn read(path: &Path) -> Result<SignalFile> {
        let s: SignalFile = json::read_with_schema(path, SIGNAL_SCHEMA)?;
        s.check().map_err(|e| e.context(path.display()))?;
        Ok(s)
    }

    fn check(&self) -> Result<()> {
        if !(self.fs_hz > 0.0 && self.samples_per_period >= 2) {
            return Err(Error::data("fs_hz must be positive and samples_per_period ≥ 2"));
        }
        if self.lines.k.len() != self.lines.freq_hz.len() {
            return Err(Error::data("lines.k and lines.freq_hz differ in length"));
        }
        for (&k, &f) in self.lines.k.iter().zip(&self.lines.freq_hz) {
            let expect = k as f64 * self.fs_hz / self.samples_per_period as f64;
            if (f - expect).abs() > 1e-9 * expect.max(1.0) || 2 * k >= self.samples_per_period || k == 0 {
                return Err(Error::data(format!("line k = {k} at {f} Hz is not k·fs/N below fs/2")));
            }
        }
        for c in &self.channels {
            if c.amplitude.len() != self.lines.k.len() || c.phase_rad.len() != self.lines.k.len() {
                return Err(Error::data(format!(
                    "channel '{}': one amplitude and phase per line needed",
                    c.name
                )));
            }
        }
        if self.directions.len() != self.channels.len() {
            return Err(Error::data("directions needs one row per channel"));
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// frfkit/frf@1

/// `frfkit/frf@1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrfFile {
    /// Always [`FRF_SCHEMA`].
    pub schema: String,
    /// Input names.
    pub inputs: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Frequencies in Hz.
    pub freq_hz: Vec<f64>,
    /// Real part `[output][input][frequency]`.
    pub re: Vec<Vec<Vec<f64>>>,
    /// Imaginary part, same shape.
    pub im: Vec<Vec<Vec<f64>>>,
    /// Complex standard deviation of the estimate, same shape.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<Vec<Vec<Vec<f64>>>>,
    /// Coherence, same shape.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coherence: Option<Vec<Vec<Vec<f64>>>>,
    /// Degrees of freedom of the noise estimate behind `std`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dof: Option<f64>,
    /// Confidence discs around the response.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confidence: Option<ConfidenceFile>,
    /// Operating point.
    #[serde(default)]
    pub operating_point: BTreeMap<String, f64>,
    /// Origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

/// Confidence discs: level and radius `[output][input][frequency]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfidenceFile {
    /// Confidence level in (0, 1).
    pub p: f64,
    /// Disc radius around each response value.
    pub radius: Vec<Vec<Vec<f64>>>,
}

fn nest<T: Copy>(flat: &[T], ny: usize, nu: usize, nf: usize) -> Vec<Vec<Vec<T>>> {
    (0..ny)
        .map(|o| (0..nu).map(|i| flat[(o * nu + i) * nf..(o * nu + i + 1) * nf].to_vec()).collect())
        .collect()
}

fn flatten(what: &str, v: &[Vec<Vec<f64>>], ny: usize, nu: usize, nf: usize) -> Result<Vec<f64>> {
    if v.len() != ny || v.iter().any(|r| r.len() != nu || r.iter().any(|c| c.len() != nf)) {
        return Err(Error::data(format!(
            "'{what}' must have shape [{ny}][{nu}][{nf}] (outputs × inputs × frequencies)"
        )));
    }
    Ok(v.iter().flatten().flatten().copied().collect())
}

impl FrfFile {
    /// The file form of an FRF.
    pub fn from_frf(frf: &Frf, provenance: Provenance) -> FrfFile {
        let (ny, nu, nf) = frf.shape();
        let re: Vec<f64> = frf.response.iter().map(|c| c.re).collect();
        let im: Vec<f64> = frf.response.iter().map(|c| c.im).collect();
        FrfFile {
            schema: FRF_SCHEMA.into(),
            inputs: frf.inputs.clone(),
            outputs: frf.outputs.clone(),
            freq_hz: frf.freq_hz.clone(),
            re: nest(&re, ny, nu, nf),
            im: nest(&im, ny, nu, nf),
            std: frf.std.as_ref().map(|s| nest(s, ny, nu, nf)),
            coherence: frf.coherence.as_ref().map(|s| nest(s, ny, nu, nf)),
            dof: frf.dof,
            confidence: frf
                .confidence
                .as_ref()
                .map(|c| ConfidenceFile { p: c.p, radius: nest(&c.radius, ny, nu, nf) }),
            operating_point: frf.operating_point.clone(),
            provenance: Some(provenance),
        }
    }

    /// The FRF it describes, checked.
    pub fn to_frf(&self) -> Result<Frf> {
        let (ny, nu, nf) = (self.outputs.len(), self.inputs.len(), self.freq_hz.len());
        let re = flatten("re", &self.re, ny, nu, nf)?;
        let im = flatten("im", &self.im, ny, nu, nf)?;
        let mut frf = Frf {
            inputs: self.inputs.clone(),
            outputs: self.outputs.clone(),
            freq_hz: self.freq_hz.clone(),
            response: re.iter().zip(&im).map(|(&r, &i)| C64::new(r, i)).collect(),
            std: self.std.as_ref().map(|s| flatten("std", s, ny, nu, nf)).transpose()?,
            coherence: self.coherence.as_ref().map(|s| flatten("coherence", s, ny, nu, nf)).transpose()?,
            dof: self.dof,
            confidence: self
                .confidence
                .as_ref()
                .map(|c| {
                    Ok::<_, Error>(crate::frf::Confidence {
                        p: c.p,
                        radius: flatten("confidence.radius", &c.radius, ny, nu, nf)?,
                    })
                })
                .transpose()?,
            operating_point: self.operating_point.clone(),
        };
        frf.validate()?;
        frf.operating_point = self.operating_point.clone();
        Ok(frf)
    }

    /// Read an FRF file.
    pub fn read(path: &Path) -> Result<Frf> {
        let f: FrfFile = json::read_with_schema(path, FRF_SCHEMA)?;
        f.to_frf().map_err(|e| e.context(path.display()))
    }
}

// ---------------------------------------------------------------------------------------------
// frfkit/model@1

/// `frfkit/model@1`: `state_space`, `transfer_function`, or both (then the state space is the
/// model and the transfer function must agree with it; `fit` writes both for SISO models).
/// `fit` and `realization` carry the diagnostics of the command that produced the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Always [`MODEL_SCHEMA`].
    pub schema: String,
    /// `continuous` or `discrete`.
    pub domain: String,
    /// Sample time in seconds (discrete only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Input names (default `u1..`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Output names (default `y1..`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// State-space matrices.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_space: Option<StateSpaceFile>,
    /// Transfer function(s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transfer_function: Option<TransferFunctionFile>,
    /// Diagnostics of `frfkit fit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<crate::fit::FitReport>,
    /// Diagnostics of `frfkit realize`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realization: Option<crate::fit::kung::RealizationReport>,
    /// Origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

/// Matrices as arrays of rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct StateSpaceFile {
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
}

impl StateSpaceFile {
    /// The matrices of `ss` as rows.
    pub fn of(ss: &StateSpace) -> StateSpaceFile {
        StateSpaceFile { a: rows_of(&ss.a), b: rows_of(&ss.b), c: rows_of(&ss.c), d: rows_of(&ss.d) }
    }
}

/// Numerator and denominator coefficients in descending powers, either one SISO pair or
/// matrices `[output][input][coefficient]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct TransferFunctionFile {
    pub num: Coefficients,
    pub den: Coefficients,
}

/// SISO coefficients or a matrix of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Coefficients {
    /// One polynomial.
    Siso(Vec<f64>),
    /// `[output][input][coefficient]`.
    Matrix(Vec<Vec<Vec<f64>>>),
}

/// A model as read: either representation.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    /// State space.
    StateSpace(StateSpace),
    /// Transfer-function matrix.
    TransferFunction(TransferFunction),
}

impl Model {
    /// State-space form (transfer functions are realised, see
    /// [`TransferFunction::to_state_space`]).
    pub fn to_state_space(&self) -> Result<StateSpace> {
        match self {
            Model::StateSpace(s) => Ok(s.clone()),
            Model::TransferFunction(t) => t.to_state_space(),
        }
    }
}

/// A state space and a transfer function given for the same model must agree: compared at six
/// points off the stability boundary (`|p| = ω`, angles 15°–165° for s; `|z| = 1.5`) within
/// 1e-6 relative (ample for coefficient round-off, far below any edit).
fn check_agree(ss: &StateSpace, tf: &TransferFunction) -> Result<()> {
    let (ny, nu) = tf.shape();
    if ny != ss.n_outputs() || nu != ss.n_inputs() {
        return Err(Error::data(format!(
            "transfer_function is {ny}×{nu} but state_space is {}×{}",
            ss.n_outputs(),
            ss.n_inputs()
        )));
    }
    let poles = ss.poles();
    let radius = match ss.domain {
        Domain::Continuous => poles.iter().map(|p| p.norm()).fold(1.0, f64::max),
        Domain::Discrete { .. } => 1.5,
    };
    for k in 0..6 {
        let angle = (15.0 + 30.0 * k as f64).to_radians();
        let p = C64::from_polar(radius, angle);
        let a = ss.eval_at(p).ok();
        let b = tf.eval_at(p);
        if let Some(a) = a {
            for (x, y) in a.iter().zip(b.iter()) {
                if !(x.re.is_finite() && x.im.is_finite() && y.re.is_finite() && y.im.is_finite()) {
                    continue;
                }
                if (x - y).norm() > 1e-6 * x.norm().max(y.norm()).max(1e-300) {
                    return Err(Error::data(format!(
                        "transfer_function and state_space describe different models (at p = {p:.3}: {y:.6e} vs {x:.6e})"
                    )));
                }
            }
        }
    }
    Ok(())
}

fn matrix(what: &str, rows: &[Vec<f64>], nrows: usize, ncols: Option<usize>) -> Result<DMatrix<f64>> {
    if rows.len() != nrows {
        return Err(Error::data(format!("state_space.{what} has {} rows, expected {nrows}", rows.len())));
    }
    let ncols = ncols.or_else(|| rows.first().map(Vec::len)).unwrap_or(0);
    if let Some(i) = rows.iter().position(|r| r.len() != ncols) {
        return Err(Error::data(format!(
            "state_space.{what}: row {} has {} entries, expected {ncols}",
            i + 1,
            rows[i].len()
        )));
    }
    Ok(DMatrix::from_fn(nrows, ncols, |i, j| rows[i][j]))
}

impl ModelFile {
    /// The file form of a state-space model.
    pub fn from_state_space(
        ss: &StateSpace,
        description: Option<String>,
        provenance: Provenance,
    ) -> ModelFile {
        ModelFile {
            schema: MODEL_SCHEMA.into(),
            domain: match ss.domain {
                Domain::Continuous => "continuous".into(),
                Domain::Discrete { .. } => "discrete".into(),
            },
            dt: ss.domain.dt(),
            inputs: Some(ss.inputs.clone()),
            outputs: Some(ss.outputs.clone()),
            description,
            state_space: Some(StateSpaceFile::of(ss)),
            transfer_function: None,
            fit: None,
            realization: None,
            provenance: Some(provenance),
        }
    }

    /// Add the SISO transfer function `num/den` of the same model.
    pub fn with_transfer_function(mut self, tf: &Rational) -> ModelFile {
        self.transfer_function = Some(TransferFunctionFile {
            num: Coefficients::Siso(tf.num.clone()),
            den: Coefficients::Siso(tf.den.clone()),
        });
        self
    }

    /// The model it describes, checked.
    pub fn to_model(&self) -> Result<Model> {
        let domain = match (self.domain.as_str(), self.dt) {
            ("continuous", None) => Domain::Continuous,
            ("continuous", Some(_)) => return Err(Error::data("a continuous model has no 'dt'")),
            ("discrete", Some(dt)) if dt.is_finite() && dt > 0.0 => Domain::Discrete { dt },
            ("discrete", _) => {
                return Err(Error::data("a discrete model needs a positive 'dt' in seconds"));
            }
            (d, _) => {
                return Err(Error::data(format!("domain '{d}' is neither continuous nor discrete")));
            }
        };
        let tf =
            self.transfer_function.as_ref().map(|tf| self.transfer_function_model(tf, domain)).transpose()?;
        match (&self.state_space, tf) {
            (Some(ss), tf) => {
                let n = ss.a.len();
                let d = matrix("d", &ss.d, ss.d.len(), None)?;
                let (ny, nu) = (d.nrows(), d.ncols());
                let a = matrix("a", &ss.a, n, Some(n))?;
                let b = matrix("b", &ss.b, n, Some(nu))?;
                let c = matrix("c", &ss.c, ny, Some(n))?;
                let inputs = self.inputs.clone().unwrap_or_else(|| default_names("u", nu));
                let outputs = self.outputs.clone().unwrap_or_else(|| default_names("y", ny));
                let ss = StateSpace::new(a, b, c, d, domain, inputs, outputs)?;
                if let Some(tf) = tf {
                    check_agree(&ss, &tf)?;
                }
                Ok(Model::StateSpace(ss))
            }
            (None, Some(tf)) => Ok(Model::TransferFunction(tf)),
            (None, None) => Err(Error::data("a model needs 'state_space' or 'transfer_function'")),
        }
    }

    fn transfer_function_model(&self, tf: &TransferFunctionFile, domain: Domain) -> Result<TransferFunction> {
        let (num, den) = match (&tf.num, &tf.den) {
            (Coefficients::Siso(n), Coefficients::Siso(d)) => (vec![vec![n.clone()]], vec![vec![d.clone()]]),
            (Coefficients::Matrix(n), Coefficients::Matrix(d)) => (n.clone(), d.clone()),
            _ => {
                return Err(Error::data(
                    "transfer_function num and den must both be SISO lists or both matrices",
                ));
            }
        };
        let ny = num.len();
        let nu = num.first().map_or(0, Vec::len);
        if ny == 0 || nu == 0 || den.len() != ny || num.iter().chain(&den).any(|r| r.len() != nu) {
            return Err(Error::data(
                "transfer_function num and den must be matrices of the same shape [output][input]",
            ));
        }
        let elements = (0..ny)
            .map(|i| {
                (0..nu)
                    .map(|j| {
                        Rational::new(num[i][j].clone(), den[i][j].clone()).map_err(|e| {
                            if ny * nu > 1 {
                                e.context(format!("transfer_function element [{}][{}]", i + 1, j + 1))
                            } else {
                                e
                            }
                        })
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        let inputs = self.inputs.clone().unwrap_or_else(|| default_names("u", nu));
        let outputs = self.outputs.clone().unwrap_or_else(|| default_names("y", ny));
        let tf = TransferFunction { elements, domain, inputs, outputs };
        // validates names and dimensions
        tf.to_state_space()?;
        Ok(tf)
    }

    /// Read a model file.
    pub fn read(path: &Path) -> Result<Model> {
        let f: ModelFile = json::read_with_schema(path, MODEL_SCHEMA)?;
        f.to_model().map_err(|e| e.context(path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prov() -> Provenance {
        Provenance { tool: "frfkit test".into(), command: vec![], inputs: vec![] }
    }

    #[test]
    fn frf_round_trips_exactly() {
        let frf = Frf::new(
            vec!["u1".into(), "u2".into()],
            vec!["y1".into()],
            vec![0.1, 0.2, 1.0 / 3.0],
            (0..6).map(|i| C64::new(1.0 / (i as f64 + 0.7), -(i as f64).sqrt())).collect(),
        )
        .unwrap();
        let text = json::to_pretty_string(&FrfFile::from_frf(&frf, prov())).unwrap();
        let back: FrfFile = json::parse_with_schema(text.as_bytes(), FRF_SCHEMA).unwrap();
        assert_eq!(back.to_frf().unwrap(), frf);
        assert_eq!(frf.at(0, 1, 2), frf.response[5]);
    }

    #[test]
    fn model_forms_and_errors() {
        let tf = r#"{"schema": "frfkit/model@1", "domain": "continuous",
                     "transfer_function": {"num": [1], "den": [1, 5, 100]}}"#;
        let f: ModelFile = json::parse_with_schema(tf.as_bytes(), MODEL_SCHEMA).unwrap();
        let ss = f.to_model().unwrap().to_state_space().unwrap();
        assert_eq!(ss.n_states(), 2);
        let file = ModelFile::from_state_space(&ss, None, prov());
        let text = json::to_pretty_string(&file).unwrap();
        let back: ModelFile = json::parse_with_schema(text.as_bytes(), MODEL_SCHEMA).unwrap();
        assert_eq!(back.to_model().unwrap(), Model::StateSpace(ss));
        let bad = r#"{"schema": "frfkit/model@1", "domain": "discrete",
                      "state_space": {"a": [[1]], "b": [[1, 2]], "c": [[1]], "d": [[0]]}, "dt": 0.001}"#;
        let f: ModelFile = json::parse_with_schema(bad.as_bytes(), MODEL_SCHEMA).unwrap();
        assert!(
            f.to_model().unwrap_err().to_string().contains("state_space.b: row 1 has 2 entries, expected 1")
        );
        let nodt = r#"{"schema": "frfkit/model@1", "domain": "discrete",
                      "state_space": {"a": [], "b": [], "c": [[]], "d": [[2]]}}"#;
        let f: ModelFile = json::parse_with_schema(nodt.as_bytes(), MODEL_SCHEMA).unwrap();
        assert!(f.to_model().unwrap_err().to_string().contains("positive 'dt'"));
    }

    #[test]
    fn both_representations_must_agree() {
        let tf = Rational::new(vec![1.0], vec![1.0, 5.0, 100.0]).unwrap();
        let ss = TransferFunction {
            elements: vec![vec![tf.clone()]],
            domain: Domain::Continuous,
            inputs: vec!["u".into()],
            outputs: vec!["y".into()],
        }
        .to_state_space()
        .unwrap();
        let file = ModelFile::from_state_space(&ss, None, prov()).with_transfer_function(&tf);
        let text = json::to_pretty_string(&file).unwrap();
        let back: ModelFile = json::parse_with_schema(text.as_bytes(), MODEL_SCHEMA).unwrap();
        assert_eq!(back.to_model().unwrap(), Model::StateSpace(ss.clone()));
        // a transfer function edited by 1e-4 no longer describes the state space
        let edited = Rational::new(vec![1.0], vec![1.0, 5.0, 100.01]).unwrap();
        let file = ModelFile::from_state_space(&ss, None, prov()).with_transfer_function(&edited);
        let err = file.to_model().unwrap_err().to_string();
        assert!(err.contains("describe different models"), "{err}");
        let none = r#"{"schema": "frfkit/model@1", "domain": "continuous"}"#;
        let f: ModelFile = json::parse_with_schema(none.as_bytes(), MODEL_SCHEMA).unwrap();
        let err = f.to_model().unwrap_err().to_string();
        assert!(err.contains("needs 'state_space' or 'transfer_function'"), "{err}");
    }
}

// ---------------------------------------------------------------------------------------------
// frfkit/estimate-report@1 and frfkit/convergence@1

/// Schema tag of the estimation report.
pub const REPORT_SCHEMA: &str = "frfkit/estimate-report@1";
/// Schema tag of the convergence file.
pub const CONVERGENCE_SCHEMA: &str = "frfkit/convergence@1";

/// Largest SNR written: a noise-free line (σ = 0) reads as this value.
pub const SNR_CAP: f64 = 1e15;

/// `frfkit/estimate-report@1`: what the measurement looked like, per experiment and signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportFile {
    /// Always [`REPORT_SCHEMA`].
    pub schema: String,
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Samples per period.
    pub samples_per_period: usize,
    /// The estimated lines in Hz.
    pub lines_hz: Vec<f64>,
    /// One entry per experiment file.
    pub experiments: Vec<ReportExperiment>,
    /// Normality of the per-period estimates (with `--normality`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normality: Option<NormalityReport>,
    /// Noise versus nonlinear distortion of the best linear approximation (with
    /// `--realisations M`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustReport>,
    /// Origin.
    pub provenance: Provenance,
}

/// The robust method's split of the BLA's variance, `[output][input][frequency]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustReport {
    /// Number of random-phase realisations.
    pub realisations: usize,
    /// The estimated lines in Hz.
    pub freq_hz: Vec<f64>,
    /// Standard deviation of the BLA due to noise.
    pub noise_std: Vec<Vec<Vec<f64>>>,
    /// Standard deviation of the BLA due to stochastic nonlinear distortions.
    pub nonlinear_std: Vec<Vec<Vec<f64>>>,
}

/// One experiment of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportExperiment {
    /// The file.
    pub file: String,
    /// Periods used.
    pub periods: usize,
    /// Periods discarded at the start.
    pub transient_periods: usize,
    /// Per signal, at the lines: amplitude, spread and SNR (eqs. 3.7–3.9).
    pub channels: Vec<ReportChannel>,
    /// Frequencies of the non-excited bins up to the highest line.
    pub non_excited_hz: Vec<f64>,
    /// Frequencies of the detection lines of an odd / random-odd design.
    pub detection_hz: Vec<f64>,
}

/// One signal of one experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportChannel {
    /// Column name.
    pub name: String,
    /// `output`, `input` or `reference`.
    pub role: String,
    /// Cosine amplitude of the period mean `2|X̄|/√N` per line.
    pub amplitude: Vec<f64>,
    /// Sample standard deviation over periods (eq. 3.9), same scale.
    pub std: Vec<f64>,
    /// `|X̄|/σ_X` per line (eq. 3.7), capped at [`SNR_CAP`].
    pub snr: Vec<f64>,
    /// RMS over periods of the amplitude at each non-excited bin (noise, leakage, distortion).
    pub non_excited_level: Vec<f64>,
    /// Amplitude of the period mean at each detection line.
    pub detection_level: Vec<f64>,
    /// Standard deviation of that mean from the spread over periods (the noise floor there).
    pub detection_noise: Vec<f64>,
}

/// Lilliefors (and, with many periods, Jarque–Bera) tests of the per-period estimates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalityReport {
    /// Significance level.
    pub alpha: f64,
    /// Per line: `[output][input]` p-values of the real and imaginary parts.
    pub lines: Vec<NormalityLine>,
    /// Number of (line, element) cases where either part is rejected.
    pub rejected: usize,
    /// Number of (line, element) cases tested.
    pub tested: usize,
}

/// Normality at one line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalityLine {
    /// Line frequency in Hz.
    pub freq_hz: f64,
    /// Lilliefors p-values of the real parts, `[output][input]`.
    pub lilliefors_re: Vec<Vec<f64>>,
    /// Lilliefors p-values of the imaginary parts.
    pub lilliefors_im: Vec<Vec<f64>>,
    /// Jarque–Bera p-values of the real parts (30 periods or more).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jarque_bera_re: Option<Vec<Vec<f64>>>,
    /// Jarque–Bera p-values of the imaginary parts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jarque_bera_im: Option<Vec<Vec<f64>>>,
}

/// `frfkit/convergence@1`: `e_R(m)` of eq. (4.4) per experiment and signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceFile {
    /// Always [`CONVERGENCE_SCHEMA`].
    pub schema: String,
    /// One series per experiment and output.
    pub series: Vec<ConvergenceSeries>,
    /// Origin.
    pub provenance: Provenance,
}

/// One `e_R(m)` curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceSeries {
    /// Experiment file.
    pub file: String,
    /// Signal.
    pub channel: String,
    /// `e_R(m)` for `m = 1..P`.
    pub e_r: Vec<f64>,
}

/// Schema tag of the LPM side output.
pub const LPM_SCHEMA: &str = "frfkit/lpm@1";

/// `frfkit/lpm@1`: the transient term and output noise level the local polynomial method
/// separated from the FRF, per output and bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LpmFile {
    /// Always [`LPM_SCHEMA`].
    pub schema: String,
    /// Output names.
    pub outputs: Vec<String>,
    /// Frequencies in Hz.
    pub freq_hz: Vec<f64>,
    /// Transient term `T(k)` (scaled like the DFT of eq. 3.1), real part `[output][frequency]`.
    pub transient_re: Vec<Vec<f64>>,
    /// Imaginary part.
    pub transient_im: Vec<Vec<f64>>,
    /// Standard deviation of the output noise per bin, `sqrt(C_v,ii)`, same scale.
    pub noise_std: Vec<Vec<f64>>,
    /// Polynomial degree.
    pub degree: usize,
    /// Half-width of the local window.
    pub half_width: usize,
    /// Noise degrees of freedom per window.
    pub dof: f64,
    /// Origin.
    pub provenance: Provenance,
}

// ---------------------------------------------------------------------------------------------
// frfkit/decoupling@1

/// Schema tag of the decoupling file.
pub const DECOUPLING_SCHEMA: &str = "frfkit/decoupling@1";

/// `frfkit/decoupling@1`: the chosen static compensators, every method's scores, and the
/// interaction measures per FRF and line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecouplingFile {
    /// Always [`DECOUPLING_SCHEMA`].
    pub schema: String,
    /// Method of `tu`, `ty`.
    pub method: String,
    /// Plant input names (the columns of `tu`'s rows act on these).
    pub inputs: Vec<String>,
    /// Plant output names.
    pub outputs: Vec<String>,
    /// Pre-compensator `T_u` (rows): `u = T_u u_T`.
    pub tu: Vec<Vec<f64>>,
    /// Post-compensator `T_y` (rows): `y_T = T_y y`, `G_d = T_y G T_u`.
    pub ty: Vec<Vec<f64>>,
    /// The lines in Hz.
    pub freq_hz: Vec<f64>,
    /// `W(ω)` at the lines.
    pub weight: Vec<f64>,
    /// Every method, best eq. (5.9) criterion first.
    pub ranking: Vec<crate::decouple::MethodResult>,
    /// Methods that could not be computed, with the reason.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failed: Vec<String>,
    /// Per FRF: the interaction measures before and after decoupling.
    pub frfs: Vec<DecouplingFrf>,
    /// With a controller: `| |S_d(1,1)| − |S(1,1)| | / |S(1,1)|` per FRF and line (Figure 5.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<SensitivityComparison>,
    /// Origin.
    pub provenance: Provenance,
}

/// Interaction measures of one FRF, one value per line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecouplingFrf {
    /// The FRF file.
    pub file: String,
    /// The decoupled FRF written for it.
    pub decoupled: String,
    /// µ-interaction of G.
    pub mu_before: Vec<f64>,
    /// µ-interaction of `G_d` (exact for 2 × 2, else the upper bound).
    pub mu_after: Vec<f64>,
    /// n > 2: the lower bound of µ of `G_d`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_after_lower: Option<Vec<f64>>,
    /// One-way interaction `max_{i≠j}|E_ij|` of G.
    pub one_way_before: Vec<f64>,
    /// The same of `G_d`.
    pub one_way_after: Vec<f64>,
    /// `σ̄(G)/σ(G)`.
    pub condition: Vec<f64>,
    /// RGA of G, real part `[i][j][line]`.
    pub rga_re: Vec<Vec<Vec<f64>>>,
    /// Imaginary part.
    pub rga_im: Vec<Vec<Vec<f64>>>,
}

/// Eqs. (5.7)–(5.8) compared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivityComparison {
    /// The controller model file.
    pub controller: String,
    /// `[frf][line]`.
    pub s11_relative_error: Vec<Vec<f64>>,
}

// ---------------------------------------------------------------------------------------------
// frfkit/loopshape@1

/// Schema tag of the loop-shaping analysis file.
pub const LOOPSHAPE_SCHEMA: &str = "frfkit/loopshape@1";

/// `frfkit/loopshape@1`: margins of every loop on every FRF and the worst case, the loop-at-a-time
/// and full closed-loop analysis, and optionally the time domain on a model and the gain tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopshapeFile {
    /// Always [`LOOPSHAPE_SCHEMA`].
    pub schema: String,
    /// The FRF files, in order.
    pub frfs: Vec<String>,
    /// The decoupling file whose `T_u`, `T_y` surround the diagonal controller, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decoupling: Option<String>,
    /// The controller file the design was read from, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
    /// How the controllers were evaluated: `continuous`, or `zoh|foh|tustin` at `fs_hz`.
    pub evaluation: String,
    /// Loop rate of a discrete evaluation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fs_hz: Option<f64>,
    /// Skew σ of the disk margins.
    pub skew: f64,
    /// One entry per loop with a controller, in closing order (sequential loop closing).
    pub loops: Vec<LoopResult>,
    /// n > 1: every loop broken with all other loops closed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loop_at_a_time: Vec<LoopResult>,
    /// The full closed loop per FRF.
    pub closed_loop: Vec<ClosedLoopResult>,
    /// Step responses on the nominal model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_domain: Option<TimeDomainResult>,
    /// Gain tuning (eq. 5.15).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tuning: Option<TuningResult>,
    /// With `--uncertainty`: robust stability of the design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustCheck>,
    /// Origin.
    pub provenance: Provenance,
}

/// One loop: its controller, the margins per FRF and the worst case over them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopResult {
    /// Loop index (1-based): the diagonal element of `T_y·G·T_u` it closes.
    pub index: usize,
    /// The controller expression.
    pub controller: String,
    /// Loops closed while this one is analysed: the loop sees the equivalent plant of
    /// eq. (5.13) with these closed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub closed_before: Vec<usize>,
    /// Margins per FRF, in the order of `frfs`.
    pub per_frf: Vec<crate::loopshape::margins::Margins>,
    /// The worst case over the FRFs.
    pub worst: crate::loopshape::margins::WorstCase,
    /// With `--intervals`: per FRF, the margins' intervals from its std (null without std).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub intervals: Vec<Option<crate::loopshape::design::MarginIntervals>>,
}

/// The closed loop with every loop closed, on one FRF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosedLoopResult {
    /// The FRF file.
    pub frf: String,
    /// Generalised Nyquist verdict.
    pub nyquist: crate::loopshape::mimo::NyquistVerdict,
    /// Peak singular values of S, T, KS, SG.
    pub peaks: crate::loopshape::design::ClosedLoopPeaks,
    /// Peak `|T_ij|` per element, `[output][reference]`.
    pub t_peaks: Vec<Vec<crate::loopshape::margins::Peak>>,
}

/// The closed-loop step-response matrix on a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeDomainResult {
    /// The model file.
    pub model: String,
    /// Sample rate of the simulation (the model's, or `fs_hz`).
    pub fs_hz: f64,
    /// Discretisation of the controllers.
    pub method: String,
    /// Samples per step.
    pub samples: usize,
    /// The step responses (CSV) written beside.
    pub csv: String,
    /// Figures per element `[output][reference]`.
    pub metrics: Vec<Vec<crate::loopshape::time::StepMetrics>>,
    /// Eq. (5.15) with the given weights, when tuning.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
}

/// Gain tuning by eq. (5.15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuningResult {
    /// Weights, row-major over the step matrix (diagonal: 2-norm, off-diagonal: ∞-norm).
    pub weights: Vec<f64>,
    /// Required worst-case phase margin in degrees (constraint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_pm_deg: Option<f64>,
    /// Allowed worst-case ‖S‖∞ in dB (constraint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_ms_db: Option<f64>,
    /// Factor per loop on the given controller.
    pub gains: Vec<f64>,
    /// The tuned controllers.
    pub controllers: Vec<Option<String>>,
    /// Cost of the given controllers.
    pub cost_start: f64,
    /// Cost of the tuned ones.
    pub cost: f64,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Step figures of the tuned loop.
    pub metrics: Vec<Vec<crate::loopshape::time::StepMetrics>>,
    /// Margins of the tuned loops at every operating point.
    pub loops: Vec<LoopResult>,
    /// Margin requirements the optimum violates, per loop and FRF.
    pub violations: Vec<String>,
}

// ---------------------------------------------------------------------------------------------
// frfkit/controller@1 and frfkit/discrete-controller@1

/// Schema tag of the controller file.
pub const CONTROLLER_SCHEMA: &str = "frfkit/controller@1";
/// Schema tag of the exported discrete controller.
pub const DISCRETE_CONTROLLER_SCHEMA: &str = "frfkit/discrete-controller@1";

/// One loop's controller in a controller file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerLoop {
    /// Loop (1-based).
    pub index: usize,
    /// Block expression (the source of truth).
    pub expr: String,
    /// Its rational part: numerator in descending powers of s (informative, checked on read).
    pub num: Vec<f64>,
    /// Denominator.
    pub den: Vec<f64>,
    /// Delay in seconds.
    pub delay_s: f64,
}

/// A discretisation request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscretizationSpec {
    /// `zoh`, `foh` or `tustin`.
    pub method: String,
    /// Loop rate.
    pub fs_hz: f64,
    /// Tustin prewarp frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prewarp_hz: Option<f64>,
}

impl DiscretizationSpec {
    /// From a sample time and method.
    pub fn from_method(dt: f64, m: Method) -> DiscretizationSpec {
        DiscretizationSpec {
            method: m.name().into(),
            fs_hz: 1.0 / dt,
            prewarp_hz: match m {
                Method::Tustin { prewarp_hz } => prewarp_hz,
                _ => None,
            },
        }
    }
    /// `(dt, method)`.
    pub fn to_method(&self) -> Result<(f64, Method)> {
        if !(self.fs_hz.is_finite() && self.fs_hz > 0.0) {
            return Err(Error::data(format!("fs_hz {} must be positive", self.fs_hz)));
        }
        let m = match self.method.as_str() {
            "zoh" => Method::Zoh,
            "foh" => Method::Foh,
            "tustin" => Method::Tustin { prewarp_hz: self.prewarp_hz },
            other => return Err(Error::data(format!("unknown discretisation '{other}' (zoh, foh, tustin)"))),
        };
        if self.prewarp_hz.is_some() && self.method != "tustin" {
            return Err(Error::data("prewarp_hz is for the tustin method"));
        }
        Ok((1.0 / self.fs_hz, m))
    }
}

/// `frfkit/controller@1`: `K = T_u · diag(C_i) · T_y`, readable and editable (edit `expr`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Always [`CONTROLLER_SCHEMA`].
    pub schema: String,
    /// Plant inputs (the controller's outputs u).
    pub inputs: Vec<String>,
    /// Plant outputs (the controller's inputs e = r − y).
    pub outputs: Vec<String>,
    /// The loops with a controller (the others are open).
    pub loops: Vec<ControllerLoop>,
    /// `T_u` rows, `nu × n`.
    pub tu: Vec<Vec<f64>>,
    /// `T_y` rows, `n × ny`.
    pub ty: Vec<Vec<f64>>,
    /// Sequential closing order (1-based).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub close: Vec<usize>,
    /// How the controller runs on the target (absent: continuous).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discretization: Option<DiscretizationSpec>,
    /// Origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

fn matrix_of(name: &str, r: &[Vec<f64>]) -> Result<DMatrix<f64>> {
    let cols = r.first().map_or(0, Vec::len);
    if r.is_empty() || cols == 0 || r.iter().any(|row| row.len() != cols) {
        return Err(Error::data(format!("{name}: rows must be non-empty and of equal length")));
    }
    if r.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::data(format!("{name} has a non-finite entry")));
    }
    Ok(crate::numerics::linalg::from_rows(r))
}

impl ControllerFile {
    /// The file form of `design` for a plant with `inputs`, `outputs`.
    pub fn from_design(
        d: &crate::loopshape::design::Design,
        inputs: Vec<String>,
        outputs: Vec<String>,
        provenance: Provenance,
    ) -> ControllerFile {
        ControllerFile {
            schema: CONTROLLER_SCHEMA.into(),
            inputs,
            outputs,
            loops: d
                .loops
                .iter()
                .enumerate()
                .filter_map(|(i, c)| {
                    c.as_ref().map(|c| ControllerLoop {
                        index: i + 1,
                        expr: c.expr.clone(),
                        num: c.tf.num.clone(),
                        den: c.tf.den.clone(),
                        delay_s: c.delay_s,
                    })
                })
                .collect(),
            tu: rows_of(&d.tu),
            ty: rows_of(&d.ty),
            close: d.close.iter().map(|c| c + 1).collect(),
            discretization: d.discrete.map(|(dt, m)| DiscretizationSpec::from_method(dt, m)),
            provenance: Some(provenance),
        }
    }

    /// The design it describes (disk skew 0), checked: shapes, loop indices, and that `num`,
    /// `den`, `delay_s` are those of `expr`.
    pub fn to_design(&self) -> Result<crate::loopshape::design::Design> {
        use crate::loopshape::controller::Controller;
        let tu = matrix_of("tu", &self.tu)?;
        let ty = matrix_of("ty", &self.ty)?;
        let n = tu.ncols();
        if tu.nrows() != self.inputs.len() || ty.ncols() != self.outputs.len() || ty.nrows() != n {
            return Err(Error::data(format!(
                "tu is {}×{} and ty {}×{}, for {} inputs and {} outputs",
                tu.nrows(),
                tu.ncols(),
                ty.nrows(),
                ty.ncols(),
                self.inputs.len(),
                self.outputs.len()
            )));
        }
        let mut loops: Vec<Option<Controller>> = vec![None; n];
        for l in &self.loops {
            if l.index == 0 || l.index > n {
                return Err(Error::data(format!("loop {}: the structure has loops 1..{n}", l.index)));
            }
            if loops[l.index - 1].is_some() {
                return Err(Error::data(format!("loop {} is given twice", l.index)));
            }
            let c = Controller::parse(&l.expr).map_err(|e| e.context(format!("loop {}", l.index)))?;
            let close = |a: &[f64], b: &[f64]| {
                let scale = b.iter().map(|v| v.abs()).fold(0.0, f64::max);
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * scale)
            };
            if !close(&l.num, &c.tf.num) || !close(&l.den, &c.tf.den) || (l.delay_s - c.delay_s).abs() > 1e-15
            {
                return Err(Error::data(format!(
                    "loop {}: num/den/delay_s are not those of expr '{}' (edit expr; the coefficients are informative)",
                    l.index, l.expr
                )));
            }
            loops[l.index - 1] = Some(c);
        }
        let discrete = self.discretization.as_ref().map(DiscretizationSpec::to_method).transpose()?;
        let close = self
            .close
            .iter()
            .map(|&c| if c >= 1 { Ok(c - 1) } else { Err(Error::data("close: loops are 1-based")) })
            .collect::<Result<_>>()?;
        crate::loopshape::design::Design::new(loops, tu, ty, discrete, close, 0.0)
    }

    /// Read and check a controller file.
    pub fn read(path: &Path) -> Result<ControllerFile> {
        let f: ControllerFile = json::read_with_schema(path, CONTROLLER_SCHEMA)?;
        f.to_design().map_err(|e| e.context(path.display()))?;
        Ok(f)
    }
}

/// One loop of an exported discrete controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteLoopFile {
    /// Loop (1-based).
    pub index: usize,
    /// The continuous expression.
    pub expr: String,
    /// Delay in samples (inside `sections` and `state_space`).
    pub delay_samples: usize,
    /// Cascade of sections `[b0, b1, b2, a0, a1, a2]` (`a0 = 1`), transposed direct form II.
    pub sections: Vec<[f64; 6]>,
    /// The loop's SISO discrete model `e_i → c_i`.
    pub state_space: StateSpaceFile,
}

/// `frfkit/discrete-controller@1`: the controller for a real-time target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteControllerFile {
    /// Always [`DISCRETE_CONTROLLER_SCHEMA`].
    pub schema: String,
    /// Discretisation and rate.
    pub discretization: DiscretizationSpec,
    /// Sample time in seconds.
    pub dt: f64,
    /// Controller inputs (error signals, one per plant output).
    pub inputs: Vec<String>,
    /// Controller outputs (plant inputs).
    pub outputs: Vec<String>,
    /// `T_u` rows.
    pub tu: Vec<Vec<f64>>,
    /// `T_y` rows.
    pub ty: Vec<Vec<f64>>,
    /// The loops with a controller.
    pub loops: Vec<DiscreteLoopFile>,
    /// The whole MIMO controller `e → u` as one discrete model.
    pub state_space: StateSpaceFile,
    /// The C files written beside.
    pub c_files: Vec<String>,
    /// Origin.
    pub provenance: Provenance,
}

impl DiscreteControllerFile {
    /// The file form of `dc`.
    pub fn new(
        dc: &crate::loopshape::export::DiscreteController,
        inputs: Vec<String>,
        outputs: Vec<String>,
        c_files: Vec<String>,
        provenance: Provenance,
    ) -> Result<DiscreteControllerFile> {
        let whole = dc.state_space(inputs.clone(), outputs.clone())?;
        Ok(DiscreteControllerFile {
            schema: DISCRETE_CONTROLLER_SCHEMA.into(),
            discretization: DiscretizationSpec::from_method(dc.dt, dc.method),
            dt: dc.dt,
            inputs,
            outputs,
            tu: rows_of(&dc.tu),
            ty: rows_of(&dc.ty),
            loops: dc
                .loops
                .iter()
                .flatten()
                .map(|l| DiscreteLoopFile {
                    index: l.index + 1,
                    expr: l.expr.clone(),
                    delay_samples: l.delay_samples,
                    sections: l.sections.clone(),
                    state_space: StateSpaceFile::of(&l.model),
                })
                .collect(),
            state_space: StateSpaceFile::of(&whole),
            c_files,
            provenance,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// frfkit/uncertainty@1 and frfkit/robust-check@1

/// Schema tag of the uncertainty file.
pub const UNCERTAINTY_SCHEMA: &str = "frfkit/uncertainty@1";
/// Schema tag of a robust-stability check.
pub const ROBUST_CHECK_SCHEMA: &str = "frfkit/robust-check@1";

/// Where the nominal came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NominalSource {
    /// `frf` (a measured or modelled FRF file), `model` (evaluated at the lines) or `center`
    /// (element-wise centres of the minimal enclosing circles of the set).
    pub kind: String,
    /// The file, for `frf` and `model`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

/// The radii after removing what measurement noise explains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseCorrection {
    /// Confidence level of the noise discs.
    pub p: f64,
    /// σ̄ radius per line.
    pub radius: Vec<f64>,
    /// Element-wise radii `[o][i][line]`.
    pub elementwise_radius: crate::uncertainty::ElementRadii,
}

/// The given nominal compared with the centre nominal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GivenNominal {
    /// The given nominal file.
    pub file: String,
    /// Its σ̄ radius per line.
    pub radius: Vec<f64>,
    /// Its static bound.
    pub static_bound: f64,
    /// `100·(1 − static bound(center)/static bound(given))`: conservatism removed by the centre.
    pub static_reduction_pct: f64,
    /// The same as the mean over lines of the radius ratio.
    pub mean_reduction_pct: f64,
}

/// `frfkit/uncertainty@1`: a nominal, the covering radii of a set of FRFs and their bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintyFile {
    /// Always [`UNCERTAINTY_SCHEMA`].
    pub schema: String,
    /// Perturbation structure.
    pub structure: crate::uncertainty::Structure,
    /// Plant input names.
    pub inputs: Vec<String>,
    /// Plant output names.
    pub outputs: Vec<String>,
    /// The lines in Hz.
    pub freq_hz: Vec<f64>,
    /// Where the nominal came from.
    pub nominal: NominalSource,
    /// Nominal response, real part `[o][i][line]`.
    pub nominal_re: Vec<Vec<Vec<f64>>>,
    /// Imaginary part.
    pub nominal_im: Vec<Vec<Vec<f64>>>,
    /// The FRFs of the set.
    pub set: Vec<String>,
    /// σ̄ (SISO: |·|) covering radius per line.
    pub radius: Vec<f64>,
    /// Index into `set` of the FRF that sets the radius, per line.
    pub worst_frf: Vec<usize>,
    /// Element-wise radii `[o][i][line]`.
    pub elementwise_radius: crate::uncertainty::ElementRadii,
    /// With std in the set and `--noise-p`: the corrected radii.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseCorrection>,
    /// With `--nominal center` and a given nominal: the comparison.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub given_nominal: Option<GivenNominal>,
    /// Which radius the bounds cover: `raw` or `noise-corrected`.
    pub bound_on: String,
    /// `max` of that radius over the lines (Figure 4.15's final γ).
    pub static_bound: f64,
    /// The rational overbound.
    pub weight: crate::uncertainty::weight::WeightFit,
    /// Origin.
    pub provenance: Provenance,
}

impl UncertaintyFile {
    /// The nominal response per line.
    pub fn nominal_matrices(&self) -> Result<Vec<DMatrix<C64>>> {
        let (ny, nu, nf) = (self.outputs.len(), self.inputs.len(), self.freq_hz.len());
        let ok = |m: &Vec<Vec<Vec<f64>>>| {
            m.len() == ny && m.iter().all(|r| r.len() == nu && r.iter().all(|c| c.len() == nf))
        };
        if !ok(&self.nominal_re) || !ok(&self.nominal_im) || self.radius.len() != nf {
            return Err(Error::data(format!(
                "the nominal or radius does not match {ny} outputs × {nu} inputs × {nf} lines"
            )));
        }
        Ok((0..nf)
            .map(|l| {
                DMatrix::from_fn(ny, nu, |o, i| C64::new(self.nominal_re[o][i][l], self.nominal_im[o][i][l]))
            })
            .collect())
    }

    /// The radius the bounds cover.
    pub fn bounded_radius(&self) -> &[f64] {
        match &self.noise {
            Some(n) if self.bound_on == "noise-corrected" => &n.radius,
            _ => &self.radius,
        }
    }

    /// Read and check.
    pub fn read(path: &Path) -> Result<UncertaintyFile> {
        let f: UncertaintyFile = json::read_with_schema(path, UNCERTAINTY_SCHEMA)?;
        f.nominal_matrices().map_err(|e| e.context(path.display()))?;
        Ok(f)
    }
}

/// Robust stability of one controller against one uncertainty model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustCheck {
    /// The uncertainty file.
    pub uncertainty: String,
    /// Structure and its test, e.g. `‖w T‖∞`.
    pub structure: crate::uncertainty::Structure,
    /// The test.
    pub test: String,
    /// With the radius at the lines as the weight.
    pub lines: crate::uncertainty::RobustPeak,
    /// With the static bound.
    pub static_bound: crate::uncertainty::RobustPeak,
    /// With the rational weight.
    pub weight: crate::uncertainty::RobustPeak,
}

/// `frfkit/robust-check@1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustCheckFile {
    /// Always [`ROBUST_CHECK_SCHEMA`].
    pub schema: String,
    /// The controller file.
    pub controller: String,
    /// The check.
    pub check: RobustCheck,
    /// Origin.
    pub provenance: Provenance,
}

// ---------------------------------------------------------------------------------------------
// frfkit/variator-params@1

/// Schema tag of the variator parameter file.
pub const VARIATOR_PARAMS_SCHEMA: &str = "frfkit/variator-params@1";

/// `frfkit/variator-params@1`: the physical parameters of a pushbelt variator (SI units; speeds
/// in the centrifugal coefficients in rpm, as in eqs. 2.4–2.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariatorParamsFile {
    /// Always [`VARIATOR_PARAMS_SCHEMA`].
    pub schema: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The parameters.
    pub params: crate::variator::Params,
}

impl VariatorParamsFile {
    /// Read and validate.
    pub fn read(path: &Path) -> Result<crate::variator::Params> {
        let f: VariatorParamsFile = json::read_with_schema(path, VARIATOR_PARAMS_SCHEMA)?;
        f.params.validate().map_err(|e| e.context(path.display()))?;
        Ok(f.params)
    }
}

// ---------------------------------------------------------------------------------------------
// frfkit/kappa@1 and frfkit/variator@1

/// Schema tag of the thrust-ratio curve file.
pub const KAPPA_SCHEMA: &str = "frfkit/kappa@1";
/// Schema tag of the variator model file written by `variator-fit`.
pub const VARIATOR_SCHEMA: &str = "frfkit/variator@1";

/// One averaged steady segment of an equilibrium experiment (thesis §6.3.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EquilibriumPoint {
    /// First and last data row averaged (1-based, inclusive).
    pub rows: [usize; 2],
    /// Mean primary pressure [Pa].
    pub pp: f64,
    /// Mean secondary pressure [Pa].
    pub ps: f64,
    /// Mean primary speed [rpm].
    pub np: f64,
    /// Mean secondary speed [rpm].
    pub ns: f64,
    /// `r_s = N_s/N_p`.
    pub rs: f64,
    /// `F_p` [N], eq. (2.4).
    pub fp: f64,
    /// `F_s` [N], eq. (2.5).
    pub fs: f64,
    /// `κ = F_p/F_s`.
    pub kappa: f64,
}

impl EquilibriumPoint {
    /// From a detected segment.
    pub fn of(s: &crate::variator::equilibrium::Segment) -> EquilibriumPoint {
        EquilibriumPoint {
            rows: [s.range.0 + 1, s.range.1],
            pp: s.pp,
            ps: s.ps,
            np: s.np,
            ns: s.ns,
            rs: s.rs,
            fp: s.fp,
            fs: s.fs,
            kappa: s.kappa,
        }
    }
}

/// `frfkit/kappa@1`: a thrust-ratio curve `κ(r_s)` (smoothed from equilibrium points, or an
/// exact table), with the points it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KappaFile {
    /// Always [`KAPPA_SCHEMA`].
    pub schema: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The curve.
    pub curve: crate::variator::kappa::KappaCurve,
    /// The equilibrium points (when fitted from an experiment).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<EquilibriumPoint>,
    /// Origin (absent for hand-made tables).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

impl KappaFile {
    /// Check the curve: two or more increasing ratios, finite values, equal lengths.
    pub fn validate(&self) -> Result<()> {
        let c = &self.curve;
        let n = c.rs.len();
        if n < 2 || c.ln_kappa.len() != n || c.dln_kappa.len() != n {
            return Err(Error::data(
                "the κ curve needs two or more points and equally long rs, ln_kappa, dln_kappa",
            ));
        }
        if let Some(k) = (0..n).find(|&k| {
            !(c.rs[k].is_finite() && c.rs[k] > 0.0 && c.ln_kappa[k].is_finite() && c.dln_kappa[k].is_finite())
                || (k > 0 && c.rs[k] <= c.rs[k - 1])
        }) {
            return Err(Error::data(format!(
                "κ curve point {}: r_s must be positive and increasing, values finite",
                k + 1
            )));
        }
        Ok(())
    }

    /// Read a curve from a `frfkit/kappa@1` file or the `kappa` of a `frfkit/variator@1` file.
    pub fn read_curve(path: &Path) -> Result<crate::variator::kappa::KappaCurve> {
        let bytes = super::read_bytes(path)?;
        let tag = serde_json::from_slice::<serde_json::Value>(&bytes)
            .ok()
            .and_then(|v| v.get("schema").and_then(|s| s.as_str()).map(str::to_string));
        let f: KappaFile = if tag.as_deref() == Some(VARIATOR_SCHEMA) {
            let v: VariatorFile =
                json::parse_with_schema(&bytes, VARIATOR_SCHEMA).map_err(|e| e.context(path.display()))?;
            v.kappa
        } else {
            json::parse_with_schema(&bytes, KAPPA_SCHEMA).map_err(|e| e.context(path.display()))?
        };
        f.validate().map_err(|e| e.context(path.display()))?;
        Ok(f.curve)
    }
}

/// The error of a model prediction on one FRF element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementErrorEntry {
    /// Input (FRF name).
    pub input: String,
    /// Output (FRF name).
    pub output: String,
    /// `true` for the element the parameter was fitted on.
    pub fitted: bool,
    /// RMS of `|ln(H_model/H)|` over the lines.
    pub rms_log_error: f64,
    /// RMS magnitude error [dB].
    pub mag_db_rms: f64,
    /// RMS phase error [deg].
    pub phase_deg_rms: f64,
}

/// A model fitted at one operating point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariatorPoint {
    /// The FRF file.
    pub file: String,
    /// Speed ratio.
    pub rs: f64,
    /// Secondary clamping force [N].
    pub fs_n: f64,
    /// Primary clamping force `κ(r_s) F_s` [N].
    pub fp_n: f64,
    /// Primary angular velocity [rad/s].
    pub omega_p: f64,
    /// `ln κ` and `∂ln κ/∂r_s` from the curve.
    pub ln_kappa: f64,
    /// Slope.
    pub dln_kappa: f64,
    /// σ_CMM (CMM) or c_r [N·s/m] (Shafai).
    pub value: f64,
    /// The model's pole [Hz].
    pub pole_hz: f64,
    /// Error of every element.
    pub errors: Vec<ElementErrorEntry>,
}

/// CMM results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmmResult {
    /// σ_CMM fitted per operating point.
    pub points: Vec<VariatorPoint>,
    /// `σ_CMM(r_s)`: `[r_s, σ]`, increasing `r_s` (Figure 6.7a).
    pub sigma_vs_rs: Vec<[f64; 2]>,
    /// `σ_CMM(F_s)`: `[F_s, σ]`, increasing `F_s` (Figure 6.7b).
    pub sigma_vs_fs: Vec<[f64; 2]>,
}

/// Shafai results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShafaiResult {
    /// The single damping constant of every operating point [N·s/m].
    pub cr: f64,
    /// The moving-pulley mass used [kg] (0: the mass term dropped).
    pub mass_kg: f64,
    /// Its errors per operating point (`value` = `cr`).
    pub points: Vec<VariatorPoint>,
    /// The damping each point alone would take: `[r_s, c_r]`.
    pub cr_per_point: Vec<[f64; 2]>,
    /// Operating point (r_s) with the worst fitted-element error.
    pub worst_rs: f64,
}

/// `frfkit/variator@1`: CMM and Shafai models fitted to variator FRFs (`variator-fit`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariatorFile {
    /// Always [`VARIATOR_SCHEMA`].
    pub schema: String,
    /// The parameters used.
    pub params: crate::variator::Params,
    /// The thrust-ratio curve used (fitted here or read).
    pub kappa: KappaFile,
    /// What the FRFs' inputs are: `forces` or `pressures`.
    pub inputs: String,
    /// Element the parameters were fitted on: `[input, output]` names.
    pub fitted_element: [String; 2],
    /// CMM.
    pub cmm: CmmResult,
    /// Shafai.
    pub shafai: ShafaiResult,
    /// Origin.
    pub provenance: Provenance,
}

impl VariatorFile {
    /// Read.
    pub fn read(path: &Path) -> Result<VariatorFile> {
        json::read_with_schema(path, VARIATOR_SCHEMA)
    }
}
