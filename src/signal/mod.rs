//! Excitation design (§3.4.4, §4.3): multisines (Schroeder, random phase, odd / random-odd
//! line sets, crest-factor minimisation), periodic swept sines, PRBS and PRMS, single-channel
//! or MIMO (direction sets of §4.7 or zippered line sets).
//!
//! [`design`] turns a [`SignalSpec`] into a [`Signal`]: one period of every channel's base
//! waveform, the excited lines with their amplitude and phase, the direction matrix of the
//! experiment set and the quality metrics of [`metrics`]. [`Signal::experiment`] expands one
//! experiment to its full length with operating-point offsets added.

mod figures;
mod file;
pub mod lines;
pub mod metrics;
pub mod multisine;
pub mod prbs;
pub mod prms;
pub mod profile;
mod stage;
pub mod sweep;

use crate::error::{Error, Result};
use crate::spectral::dft;
use lines::{DetectionLine, Grid, LineSet, show};
use metrics::Metrics;
use multisine::CrestReport;
use nalgebra::DMatrix;
use profile::Profile;
pub use stage::{Period, period_samples};

/// Phases of a multisine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phases {
    /// Schroeder phases: eq. (3.28) for equal amplitudes, Schroeder's power-weighted
    /// generalisation for shaped amplitude profiles (see `multisine::schroeder_phases_for`).
    Schroeder,
    /// Independent uniform phases from the seed.
    Random,
}

/// The excitation kind and its own parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum Excitation {
    /// Sum of cosines at chosen lines, eq. (3.28).
    Multisine {
        /// Requested lines in Hz (each must lie on the grid `k·fs/N`).
        lines: lines::Lines,
        /// Which requested lines are excited.
        line_set: LineSet,
        /// Phase choice.
        phases: Phases,
        /// Relative amplitude per line.
        profile: Profile,
        /// Crest-factor minimisation iterations (0 = off).
        crest_iterations: usize,
    },
    /// Periodic up-and-down swept sine, eq. (3.27).
    SweptSine {
        /// Start (lowest) frequency `k1·f0` in Hz.
        f_start_hz: f64,
        /// Stop (highest) frequency `k2·f0` in Hz.
        f_stop_hz: f64,
    },
    /// Maximum-length PRBS.
    Prbs {
        /// Register length `n`; the period is `clock_samples·(2^n − 1)` samples.
        order: u32,
        /// Samples per bit (clock period `Tc = clock_samples/fs`).
        clock_samples: usize,
        /// Band whose lines are listed as lines of interest (default: all below Nyquist).
        band_hz: Option<(f64, f64)>,
    },
    /// Pseudo-random multi-level signal.
    Prms {
        /// Samples per held level.
        clock_samples: usize,
        /// Number of discrete levels (None = continuous uniform levels).
        levels: Option<usize>,
        /// Band whose lines are listed as lines of interest (default: all below Nyquist).
        band_hz: Option<(f64, f64)>,
    },
}

impl Excitation {
    /// Kind name as used on the command line and in files.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Excitation::Multisine { .. } => "multisine",
            Excitation::SweptSine { .. } => "swept-sine",
            Excitation::Prbs { .. } => "prbs",
            Excitation::Prms { .. } => "prms",
        }
    }
}

/// A direction matrix as the user names it.
#[derive(Debug, Clone, PartialEq)]
pub enum Directions {
    /// One experiment per channel.
    Identity,
    /// The Sylvester–Hadamard matrix (a power-of-two channel count).
    Hadamard,
    /// Rows (one per channel), columns the experiments.
    Rows(Vec<Vec<f64>>),
}

impl Directions {
    /// The matrix for `n` channels.
    ///
    /// # Errors
    /// Rows of unequal length or not one per channel; a Hadamard matrix of a channel count that
    /// is not a power of two.
    pub fn matrix(&self, n: usize) -> Result<DMatrix<f64>> {
        match self {
            Directions::Identity => Ok(DMatrix::identity(n, n)),
            Directions::Hadamard => hadamard(n),
            Directions::Rows(rows) => {
                let ncol = rows.first().map_or(0, Vec::len);
                if ncol == 0 || rows.iter().any(|r| r.len() != ncol) {
                    return Err(Error::usage("direction rows must be non-empty and of equal length")
                        .with_field("directions"));
                }
                if rows.len() != n {
                    return Err(Error::usage(format!(
                        "the direction matrix has {} rows but there are {n} channels",
                        rows.len()
                    ))
                    .with_field("directions"));
                }
                Ok(DMatrix::from_fn(n, ncol, |i, j| rows[i][j]))
            }
        }
    }
}

/// How the channels of a MIMO excitation are combined into experiments.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// One experiment per column `d_e` of the matrix (channels × experiments): channel `c` of
    /// experiment `e` carries `d_ce·s(t)` with the common base signal `s` (§4.7).
    Directions(DMatrix<f64>),
    /// One experiment; the excited lines are dealt out round-robin to the channels, so every
    /// input excites its own interleaved line set (multisines only).
    Zipper,
}

/// Everything [`design`] needs.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSpec {
    /// Kind and kind-specific parameters.
    pub excitation: Excitation,
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Samples per period `N`.
    pub samples_per_period: usize,
    /// Periods written per experiment.
    pub periods: usize,
    /// Channel names (one per channel).
    pub names: Vec<String>,
    /// Operating-point offset per channel, added to the written samples (eq. 4.5).
    pub offsets: Vec<f64>,
    /// Channel combination.
    pub layout: Layout,
    /// Largest `|r(n)|` over all experiments and channels, offsets excluded.
    pub peak: f64,
    /// Seed of every random choice.
    pub seed: u64,
}

/// One channel of a designed signal.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelDesign {
    /// Channel name.
    pub name: String,
    /// Operating-point offset.
    pub offset: f64,
    /// Amplitude `A_l` of the cosine at each listed line (0 where this channel is silent).
    pub amplitude: Vec<f64>,
    /// Phase `φ_l` in radians at each listed line.
    pub phase_rad: Vec<f64>,
    /// One period of the base waveform, offset excluded.
    pub waveform: Vec<f64>,
    /// Quality measures of the base waveform at this channel's lines.
    pub metrics: Metrics,
    /// Crest-factor minimisation outcome, if it ran.
    pub crest: Option<CrestReport>,
}

/// A designed excitation.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// The request it was designed from.
    pub spec: SignalSpec,
    /// Harmonic indices of the listed lines (excited lines, or the lines in band of a
    /// broadband kind), ascending.
    pub harmonics: Vec<usize>,
    /// Requested but unexcited lines (odd / random-odd sets).
    pub detection: Vec<DetectionLine>,
    /// Per-channel designs.
    pub channels: Vec<ChannelDesign>,
    /// Direction matrix, channels × experiments.
    pub directions: DMatrix<f64>,
    /// Condition number of the direction matrix (∞ when it has rank below the channel count).
    pub directions_condition: f64,
    /// Non-fatal remarks for the user.
    pub warnings: Vec<String>,
}

impl Signal {
    /// The DFT grid of one period.
    pub fn grid(&self) -> Grid {
        Grid { fs_hz: self.spec.fs_hz, samples_per_period: self.spec.samples_per_period }
    }
    /// Listed line frequencies in Hz.
    pub fn freq_hz(&self) -> Vec<f64> {
        let g = self.grid();
        self.harmonics.iter().map(|&k| g.freq_hz(k)).collect()
    }
    /// Number of experiments (columns of the direction matrix).
    pub fn n_experiments(&self) -> usize {
        self.directions.ncols()
    }
    /// Samples of experiment `e`, one vector per channel, `N·periods` long, offsets added.
    pub fn experiment(&self, e: usize) -> Vec<Vec<f64>> {
        let len = self.spec.samples_per_period * self.spec.periods;
        self.channels
            .iter()
            .enumerate()
            .map(|(c, ch)| {
                let d = self.directions[(c, e)];
                (0..len).map(|i| ch.offset + d * ch.waveform[i % ch.waveform.len()]).collect()
            })
            .collect()
    }
}

/// Sylvester–Hadamard matrix of order `n` (a power of two), entries ±1.
///
/// # Errors
/// A channel count that is not a power of two.
pub fn hadamard(n: usize) -> Result<DMatrix<f64>> {
    if n == 0 || !n.is_power_of_two() {
        return Err(Error::usage(format!("hadamard directions need a power-of-two channel count, not {n}")));
    }
    let mut h = DMatrix::from_element(1, 1, 1.0);
    while h.nrows() < n {
        let m = h.nrows();
        let mut next = DMatrix::zeros(2 * m, 2 * m);
        for i in 0..m {
            for j in 0..m {
                let v = h[(i, j)];
                next[(i, j)] = v;
                next[(i, j + m)] = v;
                next[(i + m, j)] = v;
                next[(i + m, j + m)] = -v;
            }
        }
        h = next;
    }
    Ok(h)
}

/// Design the excitation described by `spec`.
///
/// # Errors
/// A non-positive rate or peak, a period of fewer than 2 samples, no period, names and offsets of
/// different counts, a direction matrix that does not fit, lines off the grid, a kind whose
/// parameters are invalid.
pub fn design(spec: &SignalSpec) -> Result<Signal> {
    check_spec(spec)?;
    let n = spec.samples_per_period;
    let mut warnings = Vec::new();
    let (directions, directions_condition) = directions_of(spec, &mut warnings)?;
    let grid = Grid { fs_hz: spec.fs_hz, samples_per_period: n };
    let (harmonics, detection, mut channels) = match &spec.excitation {
        Excitation::Multisine { .. } => multisine_channels(spec, &grid)?,
        other => {
            let (waveform, band) = broadband_waveform(other, &grid, spec.seed)?;
            let harmonics = band_lines(&waveform, &grid, band)?;
            let chans = spec
                .names
                .iter()
                .zip(&spec.offsets)
                .map(|(name, &offset)| ChannelDesign {
                    name: name.clone(),
                    offset,
                    amplitude: Vec::new(),
                    phase_rad: Vec::new(),
                    waveform: waveform.clone(),
                    metrics: Metrics::default(), // computed after scaling
                    crest: None,
                })
                .collect();
            (harmonics, Vec::new(), chans)
        }
    };
    scale_to_peak(spec, &directions, &harmonics, &mut channels)?;
    Ok(Signal {
        spec: spec.clone(),
        harmonics,
        detection,
        channels,
        directions,
        directions_condition,
        warnings,
    })
}

/// The request checks of [`design`].
fn check_spec(spec: &SignalSpec) -> Result<()> {
    let n = spec.samples_per_period;
    let nch = spec.names.len();
    if !(spec.fs_hz.is_finite() && spec.fs_hz > 0.0) {
        return Err(Error::usage("the sample rate must be positive"));
    }
    if n < 2 {
        return Err(Error::usage("a period needs at least 2 samples"));
    }
    if spec.periods == 0 {
        return Err(Error::usage("at least one period is needed"));
    }
    crate::limits::check_samples("a period", n, "period_samples")?;
    crate::limits::product_samples(
        &format!("a record of {} periods", spec.periods),
        n,
        spec.periods,
        "periods",
    )?;
    if nch == 0 || spec.offsets.len() != nch {
        return Err(Error::usage(format!("{nch} channel names but {} offsets", spec.offsets.len())));
    }
    if !(spec.peak.is_finite() && spec.peak > 0.0) {
        return Err(Error::usage("the peak amplitude must be positive"));
    }
    Ok(())
}

/// The direction matrix (one experiment per column; a zipper is one column of ones) and its
/// condition number, with a warning when it cannot identify every input column.
fn directions_of(spec: &SignalSpec, warnings: &mut Vec<String>) -> Result<(DMatrix<f64>, f64)> {
    let nch = spec.names.len();
    let directions = match &spec.layout {
        Layout::Directions(d) => {
            if d.nrows() != nch {
                return Err(Error::usage(format!(
                    "the direction matrix has {} rows but there are {nch} channels",
                    d.nrows()
                )));
            }
            if d.iter().any(|v| !v.is_finite()) || d.ncols() == 0 {
                return Err(Error::usage("the direction matrix must be finite and non-empty"));
            }
            d.clone()
        }
        Layout::Zipper => {
            if !matches!(spec.excitation, Excitation::Multisine { .. }) {
                return Err(Error::usage("zippered line sets need a multisine"));
            }
            DMatrix::from_element(nch, 1, 1.0)
        }
    };
    let sv = crate::numerics::linalg::svd_real(&directions)?.s;
    let smax = sv.iter().copied().fold(0.0, f64::max);
    let smin = if sv.len() < nch { 0.0 } else { sv.iter().copied().fold(f64::INFINITY, f64::min) };
    let rank = sv.iter().filter(|&&s| s > 1e-12 * smax).count();
    let condition = if rank < nch || smin == 0.0 { f64::INFINITY } else { smax / smin };
    if matches!(spec.layout, Layout::Directions(_)) && rank < nch {
        warnings.push(format!(
            "the direction matrix has rank {rank} < {nch} channels: these experiments cannot identify every input column"
        ));
    }
    Ok((directions, condition))
}

/// The multisine of every channel at unit scale: the excited lines (after the line set), the
/// detection lines, and each channel's lines (all, or its own share of a zipper), phases and
/// waveform.
fn multisine_channels(
    spec: &SignalSpec,
    grid: &Grid,
) -> Result<(Vec<usize>, Vec<DetectionLine>, Vec<ChannelDesign>)> {
    let Excitation::Multisine { lines, line_set, phases, profile, crest_iterations } = &spec.excitation
    else {
        return Err(Error::usage("not a multisine"));
    };
    let (n, nch) = (spec.samples_per_period, spec.names.len());
    let requested = lines.harmonics(grid)?;
    let (excited, detection) = lines::apply_line_set(&requested, *line_set, spec.seed)?;
    let freqs: Vec<f64> = excited.iter().map(|&k| grid.freq_hz(k)).collect();
    let rel = profile.amplitudes(&freqs)?;
    let owner = |i: usize| match spec.layout {
        Layout::Zipper => i % nch,
        Layout::Directions(_) => usize::MAX,
    };
    let random = multisine::random_phases(excited.len(), spec.seed);
    let chans = (0..nch)
        .map(|c| {
            let mine: Vec<usize> =
                (0..excited.len()).filter(|&i| owner(i) == usize::MAX || owner(i) == c).collect();
            if mine.is_empty() {
                return Err(Error::usage(format!(
                    "channel {} gets no line of its own: zippering needs at least as many lines as channels",
                    spec.names[c]
                )));
            }
            let ks: Vec<usize> = mine.iter().map(|&i| excited[i]).collect();
            let amp: Vec<f64> = mine.iter().map(|&i| rel[i]).collect();
            let mut ph: Vec<f64> = match phases {
                Phases::Schroeder => multisine::schroeder_phases_for(&amp),
                Phases::Random => mine.iter().map(|&i| random[i]).collect(),
            };
            let crest = (*crest_iterations > 0).then(|| {
                let (p, rep) = multisine::minimize_crest(n, &ks, &amp, &ph, *crest_iterations);
                ph = p;
                rep
            });
            let waveform = multisine::synthesize(n, &ks, &amp, &ph);
            let mut amplitude = vec![0.0; excited.len()];
            let mut phase_rad = vec![0.0; excited.len()];
            for (j, &i) in mine.iter().enumerate() {
                amplitude[i] = amp[j];
                phase_rad[i] = ph[j];
            }
            Ok(ChannelDesign {
                name: spec.names[c].clone(),
                offset: spec.offsets[c],
                amplitude,
                phase_rad,
                waveform,
                metrics: Metrics::default(), // computed after scaling
                crest,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((excited, detection, chans))
}

/// Scale every channel so that the largest `|d_ce · s_c(n)|` equals the requested peak, and
/// describe each at its lines (a broadband waveform from its DFT) with its metrics.
fn scale_to_peak(
    spec: &SignalSpec,
    directions: &DMatrix<f64>,
    harmonics: &[usize],
    channels: &mut [ChannelDesign],
) -> Result<()> {
    let mut largest = 0.0f64;
    for (c, ch) in channels.iter().enumerate() {
        let p = ch.waveform.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = directions.row(c).iter().fold(0.0f64, |m, v| m.max(v.abs()));
        largest = largest.max(p * d);
    }
    if largest == 0.0 {
        return Err(Error::usage("the designed signal is identically zero"));
    }
    let scale = spec.peak / largest;
    let root_n = (spec.samples_per_period as f64).sqrt();
    for ch in channels {
        ch.waveform.iter_mut().for_each(|v| *v *= scale);
        if ch.amplitude.is_empty() {
            // broadband kinds: describe the waveform at the listed lines from its DFT
            let spec_c = dft(&ch.waveform);
            ch.amplitude = harmonics.iter().map(|&k| 2.0 * spec_c[k].norm() / root_n).collect();
            ch.phase_rad = harmonics.iter().map(|&k| spec_c[k].arg()).collect();
        } else {
            ch.amplitude.iter_mut().for_each(|a| *a *= scale);
        }
        let own: Vec<usize> =
            harmonics.iter().zip(&ch.amplitude).filter(|(_, a)| **a > 0.0).map(|(k, _)| *k).collect();
        ch.metrics = metrics::metrics(&ch.waveform, &own);
    }
    Ok(())
}

/// A frequency band `(lo, hi)` in Hz, if restricted.
type Band = Option<(f64, f64)>;

/// Base waveform (unit scale) of a broadband kind and the band of its lines of interest.
fn broadband_waveform(exc: &Excitation, grid: &Grid, seed: u64) -> Result<(Vec<f64>, Band)> {
    let n = grid.samples_per_period;
    match *exc {
        Excitation::SweptSine { f_start_hz, f_stop_hz } => {
            if !n.is_multiple_of(2) {
                return Err(Error::usage(
                    "a swept sine needs an even number of samples per period (up and down halves)",
                ));
            }
            // f0 = 1/T0 with T0 = N/(2 fs): the up-sweep covers half the period
            let half = Grid { fs_hz: grid.fs_hz, samples_per_period: n / 2 };
            let k_of = |f: f64, what: &str| {
                half.harmonic(f).map_err(|e| {
                    let x = f / half.resolution_hz();
                    if f.is_finite() && x >= 1.0 && 2.0 * x.ceil() < half.samples_per_period as f64 {
                        Error::usage(format!(
                            "swept-sine {what} {} Hz is not a multiple of f0 = 2·fs/N = {} Hz (fs = {} Hz, N = {n}); nearest: {} Hz, {} Hz",
                            crate::error::show_number(f),
                            show(half.resolution_hz()),
                            show(grid.fs_hz),
                            show(half.freq_hz(x.floor() as usize)),
                            show(half.freq_hz(x.ceil() as usize)),
                        ))
                    } else {
                        Error::usage(format!("swept-sine {what}: {}", e.message()))
                    }
                })
            };
            let k1 = k_of(f_start_hz, "start")?;
            let k2 = k_of(f_stop_hz, "stop")?;
            if k2 <= k1 {
                return Err(Error::usage("the swept sine must sweep up: stop > start"));
            }
            if 2.0 * f_stop_hz >= grid.fs_hz {
                return Err(Error::usage("the swept sine's stop frequency must lie below fs/2"));
            }
            Ok((sweep::swept_sine(n, k1, k2), Some((f_start_hz, f_stop_hz))))
        }
        Excitation::Prbs { order, clock_samples, band_hz } => {
            if prbs::taps(order).is_none() || order > 24 {
                return Err(Error::usage(format!("PRBS order must lie in 2..=24, not {order}")));
            }
            let expect = clock_samples * ((1usize << order) - 1);
            if clock_samples == 0 || expect != n {
                return Err(Error::usage(format!(
                    "a PRBS of order {order} with {clock_samples} samples per bit has a period of {expect} samples, not {n}"
                )));
            }
            Ok((prbs::prbs(order, clock_samples), band_hz))
        }
        Excitation::Prms { clock_samples, levels, band_hz } => {
            if clock_samples == 0 || !n.is_multiple_of(clock_samples) {
                return Err(Error::usage(format!(
                    "the PRMS period ({n} samples) must be a multiple of the hold length ({clock_samples} samples)"
                )));
            }
            if let Some(l) = levels
                && l < 2
            {
                return Err(Error::usage("a PRMS needs at least 2 levels"));
            }
            Ok((prms::prms(n, clock_samples, levels, seed), band_hz))
        }
        Excitation::Multisine { .. } => unreachable!("multisines are designed line by line"),
    }
}

/// Lines of interest of a broadband waveform: the bins inside `band` (default all bins
/// `1 ≤ k < N/2`) whose amplitude is not zero to rounding (PRBS/PRMS spectra have exact
/// zeros at multiples of the clock frequency).
fn band_lines(waveform: &[f64], grid: &Grid, band: Option<(f64, f64)>) -> Result<Vec<usize>> {
    let spec = dft(waveform);
    let (lo, hi) = band.unwrap_or((0.0, grid.fs_hz / 2.0));
    let top = spec.iter().skip(1).map(|v| v.norm()).fold(0.0, f64::max);
    let ks: Vec<usize> = (1..=grid.max_harmonic())
        .filter(|&k| {
            let f = grid.freq_hz(k);
            f >= lo * (1.0 - 1e-12) && f <= hi * (1.0 + 1e-12) && spec[k].norm() > 1e-9 * top
        })
        .collect();
    if ks.is_empty() {
        return Err(Error::usage(format!(
            "no excited line lies in the band {} .. {} Hz",
            show(lo),
            show(hi)
        )));
    }
    Ok(ks)
}
