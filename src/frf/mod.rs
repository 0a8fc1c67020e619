//! Frequency response functions: `ny × nu × nf` complex data with optional uncertainty, and
//! their nonparametric estimation ([`periodic`]) with confidence regions ([`confidence`]).

pub mod confidence;
pub mod distortion;
#[doc(hidden)]
pub mod estimate;
pub mod exact;
pub mod figures;
#[doc(hidden)]
pub mod file;
pub mod lpm;
mod model;
pub mod periodic;
pub mod quality;
pub mod report;
pub mod welch;

use crate::C64;
use crate::error::{Error, Result};
use crate::lti::StateSpace;
pub use estimate::detect;
pub use estimate::{
    EstimateReport, EstimateRequest, Estimator, Excitation, H1Request, LpmRequest, PeriodicMethod,
    PeriodicRequest, PlotRequest, estimate,
};
pub use file::{is_table, is_universal_file};
pub use model::{BodeOutput, BodeRequest, Frequencies, MAX_POINTS, bode};
use std::collections::BTreeMap;

/// Circular confidence regions around each estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Confidence {
    /// Confidence level in (0, 1).
    pub p: f64,
    /// Disc radius per element and frequency, `[output][input][frequency]` flat.
    pub radius: Vec<f64>,
}

/// How strongly each input was excited at each line, and the mask of lines where it was too
/// weak for its column of the estimate to be trusted.
#[derive(Debug, Clone, PartialEq)]
pub struct InputLevel {
    /// What `level_db` measures.
    pub basis: LevelBasis,
    /// Level per input and frequency, `[input][frequency]` flat, dB (clamped to ±300).
    pub level_db: Vec<f64>,
    /// A line is weak for an input when its level lies below this, dB.
    pub threshold_db: f64,
    /// Weak lines, `[input][frequency]` flat (also: no excitation at all).
    pub weak: Vec<bool>,
}

/// The reference of an [`InputLevel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LevelBasis {
    /// Power relative to the input's strongest bin (random excitation: H1, LPM).
    Strongest,
    /// Signal-to-noise ratio of the input's period mean (periodic excitation).
    Snr,
}

impl InputLevel {
    /// Levels from per-input powers `power[input][frequency]` relative to each input's largest
    /// (random excitation), weak below `threshold_db`.
    pub fn relative(power: &[Vec<f64>], threshold_db: f64) -> InputLevel {
        let mut level_db = Vec::new();
        for p in power {
            let top = p.iter().copied().fold(0.0, f64::max);
            level_db.extend(p.iter().map(|&v| clamp_db(if top > 0.0 { v / top } else { 0.0 })));
        }
        let weak = level_db.iter().map(|&l| l < threshold_db).collect();
        InputLevel { basis: LevelBasis::Strongest, level_db, threshold_db, weak }
    }

    /// Levels as SNR `power/noise` per input and frequency (periodic excitation), weak below
    /// `threshold_db` or where the power is below `1e-12` of the input's strongest line (no
    /// excitation, whatever the noise).
    pub fn snr(power: &[Vec<f64>], noise: &[Vec<f64>], threshold_db: f64) -> InputLevel {
        let (mut level_db, mut weak) = (Vec::new(), Vec::new());
        for (p, n) in power.iter().zip(noise) {
            let top = p.iter().copied().fold(0.0, f64::max);
            for (&v, &w) in p.iter().zip(n) {
                let l = if w > 0.0 {
                    clamp_db(v / w)
                } else if v > 0.0 {
                    300.0
                } else {
                    -300.0
                };
                level_db.push(l);
                weak.push(l < threshold_db || v <= 1e-12 * top);
            }
        }
        InputLevel { basis: LevelBasis::Snr, level_db, threshold_db, weak }
    }

    /// Number of weak (input, line) pairs.
    pub fn weak_count(&self) -> usize {
        self.weak.iter().filter(|w| **w).count()
    }
}

/// `10·log10(x)` clamped to ±300 dB (0 gives −300).
fn clamp_db(x: f64) -> f64 {
    if x > 0.0 { (10.0 * x.log10()).clamp(-300.0, 300.0) } else { -300.0 }
}

/// The largest magnitude of a response part or std an FRF may hold: 10¹⁵⁰, so that its squares
/// (powers, |1 + L|², disc radii) stay finite in every stage. A larger value is an overflow
/// (documented in docs/formats.md).
pub const FRF_MAX: f64 = 1e150;

/// A (measured or modelled) frequency response, indexed `[output][input][frequency]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    /// Input names (nu).
    pub inputs: Vec<String>,
    /// Output names (ny).
    pub outputs: Vec<String>,
    /// Frequencies in Hz, strictly increasing.
    pub freq_hz: Vec<f64>,
    /// Response, flat in `[output][input][frequency]` order; see [`Frf::at`].
    pub response: Vec<C64>,
    /// Complex standard deviation `σ_G = sqrt(E|Ĝ − G|²)` of the reported estimate, same
    /// layout as `response`.
    pub std: Option<Vec<f64>>,
    /// Coherence in `[0, 1]`, same layout.
    pub coherence: Option<Vec<f64>>,
    /// Degrees of freedom of the noise estimate behind `std` (per experiment).
    pub dof: Option<f64>,
    /// Confidence discs: level `p` and radius per element, same layout as `response`.
    pub confidence: Option<Confidence>,
    /// Excitation level per input and line, with the weak-input mask (estimates only).
    pub input_level: Option<InputLevel>,
    /// Operating point as free key → value pairs.
    pub operating_point: BTreeMap<String, f64>,
}

impl Frf {
    /// Check shapes, finiteness and increasing frequencies.
    ///
    /// # Errors
    /// An FRF that breaks an invariant ([`Frf::validate`]).
    pub fn new(
        inputs: Vec<String>,
        outputs: Vec<String>,
        freq_hz: Vec<f64>,
        response: Vec<C64>,
    ) -> Result<Self> {
        let frf = Frf {
            inputs,
            outputs,
            freq_hz,
            response,
            std: None,
            coherence: None,
            dof: None,
            confidence: None,
            input_level: None,
            operating_point: BTreeMap::new(),
        };
        frf.validate()?;
        Ok(frf)
    }

    /// Largest `σ/|G|` over lines and elements (a zero response counts as the smallest
    /// positive number), or `None` without a std.
    pub fn max_relative_std(&self) -> Option<f64> {
        let std = self.std.as_ref()?;
        Some(
            std.iter()
                .zip(&self.response)
                .map(|(s, v)| s / v.norm().max(f64::MIN_POSITIVE))
                .fold(0.0, f64::max),
        )
    }

    /// The headline numbers of an FRF file (docs/cli.md): `outputs`, `inputs`, `lines`,
    /// `f_min_hz`/`f_max_hz`, and `max_relative_std` when it has a std.
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        v.insert("outputs".into(), self.outputs.len().into());
        v.insert("inputs".into(), self.inputs.len().into());
        v.insert("lines".into(), self.freq_hz.len().into());
        if let (Some(lo), Some(hi)) = (self.freq_hz.first(), self.freq_hz.last()) {
            v.insert("f_min_hz".into(), (*lo).into());
            v.insert("f_max_hz".into(), (*hi).into());
        }
        if let Some(w) = self.max_relative_std() {
            v.insert("max_relative_std".into(), w.into());
        }
        v
    }

    /// The response as plain arrays for a figure ([`crate::plot::bode::Response`]): values,
    /// confidence radii and the weak-input mask.
    pub fn plot_data(&self) -> crate::plot::bode::Response<'_> {
        crate::plot::bode::Response {
            inputs: &self.inputs,
            outputs: &self.outputs,
            freq_hz: &self.freq_hz,
            values: &self.response,
            radius: self.confidence.as_ref().map(|c| c.radius.as_slice()),
            weak: self.input_level.as_ref().map(|l| l.weak.as_slice()),
        }
    }

    /// Shape `(ny, nu, nf)`.
    pub fn shape(&self) -> (usize, usize, usize) {
        (self.outputs.len(), self.inputs.len(), self.freq_hz.len())
    }

    fn index(&self, o: usize, i: usize, f: usize) -> usize {
        let (_, nu, nf) = self.shape();
        (o * nu + i) * nf + f
    }

    /// Response from input `i` to output `o` at frequency index `f`.
    pub fn at(&self, o: usize, i: usize, f: usize) -> C64 {
        self.response[self.index(o, i, f)]
    }

    /// The response from input `i` to output `o` over all frequencies.
    pub fn element(&self, o: usize, i: usize) -> &[C64] {
        let start = self.index(o, i, 0);
        &self.response[start..start + self.freq_hz.len()]
    }

    /// Whether line `f` is weak for input `i` (false without an input level).
    pub fn weak(&self, i: usize, f: usize) -> bool {
        self.input_level.as_ref().is_some_and(|l| l.weak[i * self.freq_hz.len() + f])
    }

    /// Standard deviation of element `(o, i)`, if present.
    pub fn element_std(&self, o: usize, i: usize) -> Option<&[f64]> {
        let start = self.index(o, i, 0);
        self.std.as_ref().map(|s| &s[start..start + self.freq_hz.len()])
    }

    /// Check every invariant of the type.
    ///
    /// # Errors
    /// No output, input or frequency; arrays that do not match the shape; a confidence level
    /// outside (0, 1); negative or non-finite std, coherence or radii; frequencies that are
    /// negative, non-finite or not increasing; a non-finite response.
    pub fn validate(&self) -> Result<()> {
        let (ny, nu, nf) = self.shape();
        let len = ny * nu * nf;
        if ny == 0 || nu == 0 || nf == 0 {
            return Err(Error::data("an FRF needs at least one output, input and frequency"));
        }
        if self.response.len() != len {
            return Err(Error::data(format!(
                "response has {} values, expected {ny}×{nu}×{nf}",
                self.response.len()
            )));
        }
        if let Some(c) = self.confidence.as_ref().filter(|c| !(c.p > 0.0 && c.p < 1.0)) {
            return Err(Error::data(format!("confidence level {} must lie in (0, 1)", c.p)));
        }
        for (name, v) in [
            ("std", &self.std),
            ("coherence", &self.coherence),
            ("confidence.radius", &self.confidence.as_ref().map(|c| c.radius.clone())),
        ] {
            if let Some(v) = v {
                if v.len() != len {
                    return Err(Error::data(format!("{name} has {} values, expected {len}", v.len())));
                }
                if let Some(k) = v.iter().position(|x| !x.is_finite() || *x < 0.0) {
                    return Err(Error::data(format!(
                        "{name} must be finite and non-negative, found {} at {}",
                        crate::error::show_number(v[k]),
                        self.place(k)
                    )));
                }
                if let Some(k) = v.iter().position(|x| *x > FRF_MAX) {
                    return Err(Error::data(format!(
                        "{name} {} at {} is beyond the FRF range (at most {FRF_MAX:e}): an overflow?",
                        crate::error::show_number(v[k]),
                        self.place(k)
                    )));
                }
            }
        }
        if let Some(k) = self.coherence.as_ref().and_then(|c| c.iter().position(|&x| x > 1.0 + 1e-9)) {
            return Err(Error::data(format!(
                "coherence must lie in [0, 1], found {} (value #{})",
                self.coherence.as_ref().map_or(0.0, |c| c[k]),
                k + 1
            )));
        }
        if let Some(d) = self.dof.filter(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(Error::data(format!(
                "dof must be a positive number of degrees of freedom, found {d}"
            )));
        }
        if let Some(l) = &self.input_level {
            if l.level_db.len() != nu * nf || l.weak.len() != nu * nf {
                return Err(Error::data(format!(
                    "input_level has {} levels and {} mask values, expected {nu}×{nf}",
                    l.level_db.len(),
                    l.weak.len()
                )));
            }
            if l.level_db.iter().any(|x| !x.is_finite()) || !l.threshold_db.is_finite() {
                return Err(Error::data("input_level must be finite"));
            }
        }
        if let Some(f) = self.freq_hz.iter().position(|f| !f.is_finite() || *f < 0.0) {
            return Err(Error::data(format!("frequency #{} is not a non-negative number", f + 1)));
        }
        if let Some(w) = self.freq_hz.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::data(format!(
                "frequencies must increase strictly (#{} = {} Hz, #{} = {} Hz)",
                w + 1,
                self.freq_hz[w],
                w + 2,
                self.freq_hz[w + 1]
            )));
        }
        if let Some(k) = self.response.iter().position(|c| !c.re.is_finite() || !c.im.is_finite()) {
            return Err(Error::data(format!(
                "the response at {} is not finite ({})",
                self.place(k),
                self.response[k]
            )));
        }
        if let Some(k) = self.response.iter().position(|c| c.re.abs().max(c.im.abs()) > FRF_MAX) {
            let c = self.response[k];
            return Err(Error::data(format!(
                "the response at {} is ({}, {}), beyond the FRF range (parts of at most {FRF_MAX:e}): an overflow?",
                self.place(k),
                crate::error::show_number(c.re),
                crate::error::show_number(c.im)
            )));
        }
        Ok(())
    }

    /// Where the flat index `k` of a `[output][input][frequency]` array lies, for messages:
    /// `y ← u at 0.7 Hz`.
    fn place(&self, k: usize) -> String {
        let (nu, nf) = (self.inputs.len().max(1), self.freq_hz.len().max(1));
        let (o, i, f) = (k / (nu * nf), (k / nf) % nu, k % nf);
        match (self.outputs.get(o), self.inputs.get(i), self.freq_hz.get(f)) {
            (Some(y), Some(u), Some(hz)) => format!("{y} ← {u} at {} Hz", crate::error::show_number(*hz)),
            _ => format!("value #{}", k + 1),
        }
    }

    /// Build from one `ny × nu` matrix per frequency.
    ///
    /// # Errors
    /// Matrices not of the names' shape, or an FRF that breaks an invariant ([`Frf::validate`]).
    pub fn from_matrices(
        inputs: Vec<String>,
        outputs: Vec<String>,
        freq_hz: Vec<f64>,
        values: &[nalgebra::DMatrix<C64>],
    ) -> Result<Frf> {
        let response = flatten_matrices(values, outputs.len(), inputs.len());
        Frf::new(inputs, outputs, freq_hz, response)
    }

    /// The frequency response of a model at `freq_hz`.
    ///
    /// # Errors
    /// A model with a pole at one of the frequencies, or frequencies that are not increasing.
    pub fn from_model(model: &StateSpace, freq_hz: &[f64]) -> Result<Frf> {
        let g = model.frequency_response(freq_hz)?;
        Frf::from_matrices(model.inputs.clone(), model.outputs.clone(), freq_hz.to_vec(), &g)
    }
}

/// Index of the line in `freq_hz` equal to `f` within 1e-9 relative (how a requested frequency
/// is matched to a measured line everywhere).
pub fn line_index(freq_hz: &[f64], f: f64) -> Option<usize> {
    freq_hz.iter().position(|&g| (g - f).abs() <= 1e-9 * f.abs().max(1e-300))
}

impl Frf {
    /// The FRF at a subset of its lines, each of `freq_hz` matched within 1e-9 relative (std,
    /// coherence and confidence follow); a frequency that is not one of its lines is an error.
    ///
    /// # Errors
    /// A frequency that is not one of the FRF's lines.
    pub fn select_lines(&self, freq_hz: &[f64]) -> Result<Frf> {
        let mut idx: Vec<usize> = freq_hz
            .iter()
            .map(|&f| {
                line_index(&self.freq_hz, f).ok_or_else(|| {
                    Error::usage(format!("{f} Hz is not one of the FRF's {} lines", self.freq_hz.len()))
                })
            })
            .collect::<Result<_>>()?;
        idx.sort_unstable();
        idx.dedup();
        let (ny, nu, nf) = self.shape();
        let pick = |v: &[f64]| -> Vec<f64> {
            (0..ny * nu).flat_map(|e| idx.iter().map(move |&l| v[e * nf + l])).collect()
        };
        let response =
            (0..ny * nu).flat_map(|e| idx.iter().map(move |&l| self.response[e * nf + l])).collect();
        let mut out = Frf::new(
            self.inputs.clone(),
            self.outputs.clone(),
            idx.iter().map(|&l| self.freq_hz[l]).collect(),
            response,
        )?;
        out.std = self.std.as_deref().map(pick);
        out.coherence = self.coherence.as_deref().map(pick);
        out.dof = self.dof;
        out.confidence = self.confidence.as_ref().map(|c| Confidence { p: c.p, radius: pick(&c.radius) });
        out.input_level = self.input_level.as_ref().map(|l| {
            let per_input = |v: &[f64]| -> Vec<f64> {
                (0..nu).flat_map(|i| idx.iter().map(move |&k| v[i * nf + k])).collect()
            };
            InputLevel {
                basis: l.basis,
                level_db: per_input(&l.level_db),
                threshold_db: l.threshold_db,
                weak: (0..nu).flat_map(|i| idx.iter().map(move |&k| l.weak[i * nf + k])).collect(),
            }
        });
        out.operating_point = self.operating_point.clone();
        Ok(out)
    }
}

/// `points` frequencies log-spaced from `f_lo` to `f_hi` (both > 0) inclusive, for drawing
/// models; the ends are exact.
///
/// # Errors
/// Non-positive or non-finite ends, `f_lo ≥ f_hi`, or fewer than 2 points.
pub fn log_grid(f_lo: f64, f_hi: f64, points: usize) -> Result<Vec<f64>> {
    if !(f_lo > 0.0 && f_hi > f_lo && f_hi.is_finite()) || points < 2 {
        return Err(Error::usage(format!(
            "a log grid needs 0 < f_lo < f_hi and at least 2 points (got {f_lo}, {f_hi}, {points})"
        )));
    }
    let ratio = (f_hi / f_lo).ln();
    let mut out: Vec<f64> =
        (0..points).map(|k| f_lo * (ratio * k as f64 / (points - 1) as f64).exp()).collect();
    out[0] = f_lo;
    out[points - 1] = f_hi;
    Ok(out)
}

/// Flatten one `ny × nu` matrix per frequency into the `[output][input][frequency]` layout.
pub fn flatten_matrices<T: nalgebra::Scalar + Copy>(
    values: &[nalgebra::DMatrix<T>],
    ny: usize,
    nu: usize,
) -> Vec<T> {
    let nf = values.len();
    let mut out = Vec::with_capacity(ny * nu * nf);
    for o in 0..ny {
        for i in 0..nu {
            out.extend(values.iter().map(|m| m[(o, i)]));
        }
    }
    out
}
