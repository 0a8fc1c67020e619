//! `frfkit estimate-frf`: nonparametric FRF from periodic-excitation experiments.

use super::common::{self, Context};
use super::error::CliResult;
use clap::ValueEnum;
use frfkit::frf::periodic::NoiseEstimate;
use frfkit::frf::{
    self, EstimateRequest, Estimator, Excitation, Frf, H1Request, LpmRequest, PeriodicMethod,
    PeriodicRequest, PlotRequest,
};
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::{ExperimentSource, ReadOptions, open_experiment_with, sample_rate_from_time};
use frfkit::io::signal_file::SignalFile;
use frfkit::lti::StateSpace;
use frfkit::signal::lines;
use frfkit::spectral::Window;
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodChoice {
    /// indirect when references are available, else direct
    Auto,
    /// G = Ȳ·Ū⁺ from measured plant inputs and outputs (open loop)
    Direct,
    /// T = Ȳ·R̄⁺, CS = Ū·R̄⁺, G = T·CS⁻¹ (closed loop, eqs. 3.37–3.38)
    Indirect,
    /// G_ij = Ȳ_ij/Ū_jj from the experiment exciting input j (§4.6; biased in closed loop)
    DirectElementwise,
    /// G = T·(I − T)⁻¹·C⁻¹ with a known controller (--controller, eq. 3.39)
    Controller,
    /// random excitation: G = S_yu·S_uu⁻¹ from averaged cross-spectra (eq. 3.22, Welch)
    H1,
    /// random excitation in closed loop: G = S_yr·S_ur⁻¹ (references as excitation)
    H1Indirect,
    /// local polynomial method: on random records a full LPM; with periodic excitation the
    /// transient is removed at every line from the neighbouring bins (keeps the transient period)
    Lpm,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ConfidenceChoice {
    /// |Ĝ − G|²/σ̂² ~ F(2, 2ν): circular complex Gaussian estimate
    F,
    /// exact pdf of (1 + y)/(1 + u), appendix C.3 (SISO)
    Exact,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NoiseChoice {
    /// full-record non-excited bins next to each line (robust to transients of fed-back noise)
    Bins,
    /// sample covariance over periods (eq. 3.9; overestimates noise that passed through a loop)
    Periods,
}

/// Estimate the FRF from periodic-excitation experiments (one file per excitation direction).
///
/// Each file is cut into periods of N samples; the first --transient-periods are dropped, every
/// other period is transformed at the excited lines and averaged. G, its complex standard
/// deviation and p-confidence discs are written to OUT (frfkit/frf@1); T and CS too with
/// --t-out / --cs-out. Lines, period and sample rate come from --signal (the design-signal
/// JSON) or from --fs, --period-samples and --lines.
///
/// Examples:
///   frfkit estimate-frf exp.csv --signal sig.json --inputs u --outputs y -o g.json --plot g.svg
///   frfkit estimate-frf cl-d1.csv.gz cl-d2.csv.gz --signal sig.json --inputs up,us \
///       --outputs pp,ps --references pp_ref,ps_ref --transient-periods 0 -o g.json --t-out t.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Experiment files (.csv, .csv.gz, .mcap, .mat, .mf4), one per excitation direction
    #[arg(value_name = "EXPERIMENT", required = true)]
    pub experiments: Vec<PathBuf>,
    /// Signal JSON of the excitation (lines, period, sample rate)
    #[arg(long, value_name = "FILE")]
    pub signal: Option<PathBuf>,
    /// Sample rate in Hz (without --signal, or when the files have no `t`)
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Samples per period (without --signal)
    #[arg(long, value_name = "N")]
    pub period_samples: Option<usize>,
    /// Excited lines in Hz, MATLAB-like, or by DFT bin ("bins:1:2:199") (without --signal)
    #[arg(long, value_name = "LIST")]
    pub lines: Option<String>,
    /// Plant output columns
    #[arg(long, value_name = "NAMES")]
    pub outputs: String,
    /// Plant input columns
    #[arg(long, value_name = "NAMES")]
    pub inputs: Option<String>,
    /// Reference columns (default with --signal: its channel names, if the files have them)
    #[arg(long, value_name = "NAMES")]
    pub references: Option<String>,
    /// Estimator
    #[arg(long, value_enum, default_value = "auto")]
    pub method: MethodChoice,
    /// Controller model for --method controller (frfkit/model@1, inputs = errors)
    #[arg(long, value_name = "FILE")]
    pub controller: Option<PathBuf>,
    /// Periods discarded at the start of every file (default 1; 0 with --method lpm)
    #[arg(long = "transient-periods", value_name = "P")]
    pub transient_periods_arg: Option<usize>,
    /// Noise covariance estimate
    #[arg(long, value_enum, default_value = "bins")]
    pub noise_estimate: NoiseChoice,
    /// Non-excited bins used on each side of a line by --noise-estimate bins (with one period
    /// per record: the 2·D nearest non-excited bins)
    #[arg(long, value_name = "D", default_value_t = 3)]
    pub noise_bins: usize,
    /// One period per record: the non-excited lines the noise comes from (Hz, or bins:LIST;
    /// default every non-excited bin, only the even ones of an odd design)
    #[arg(long, value_name = "LIST")]
    pub noise_lines: Option<String>,
    /// Lines to drop, in Hz (MATLAB-like list; each must be an excited line)
    #[arg(long, value_name = "LIST")]
    pub exclude_hz: Option<String>,
    /// Drop lines within half a bin of the harmonics of F0 (e.g. shaft speed): F0[:n]
    #[arg(long, value_name = "F0[:n]")]
    pub exclude_harmonics: Option<String>,
    /// Largest condition number of the excitation matrix at a line
    #[arg(long, value_name = "K", default_value_t = 1e8)]
    pub max_condition: f64,
    /// Drop singular lines with a warning instead of failing
    #[arg(long)]
    pub drop_singular: bool,
    /// Confidence level of the discs
    #[arg(long, value_name = "P", default_value_t = 0.95)]
    pub confidence: f64,
    /// Disc radius: f (circular Gaussian, F(2, 2ν) with the estimated std) or exact (the pdf of
    /// Pintelon et al. 2003, appendix C.3, valid at low input SNR; SISO periodic data)
    #[arg(long, value_enum, default_value = "f")]
    pub confidence_method: ConfidenceChoice,
    /// Operating point copied into the FRF: KEY=VALUE[,KEY=VALUE...]
    #[arg(long, value_name = "SPEC")]
    pub op: Option<String>,
    /// Operating point from the data: the mean of each named column over the periods used
    /// (all files), e.g. `rs,Fs,Fp,Np` for variator-fit
    #[arg(long, value_name = "NAMES")]
    pub op_mean: Option<String>,
    /// FRF JSON of the plant G
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write T (complementary sensitivity) as FRF JSON
    #[arg(long, value_name = "FILE")]
    pub t_out: Option<PathBuf>,
    /// Also write CS (control sensitivity) as FRF JSON
    #[arg(long, value_name = "FILE")]
    pub cs_out: Option<PathBuf>,
    /// Bode plot of G with its confidence discs as bars (SVG)
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Coherence plot of the estimate (like Figure 4.2), SVG
    #[arg(long, value_name = "FILE")]
    pub plot_coherence: Option<PathBuf>,
    /// FRF files to overlay on the plot (same inputs and outputs)
    #[arg(long, value_name = "FILE")]
    pub overlay: Vec<PathBuf>,
    /// Measurement report (frfkit/estimate-report@1): SNR per line (eq. 3.7), levels at the
    /// non-excited and detection lines, and with --normality the normality tests
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Test the per-period estimates for normality (Lilliefors; Jarque–Bera from 30 periods)
    #[arg(long)]
    pub normality: bool,
    /// The report's non-excited bins reach up to H times the highest excited line (where an
    /// odd design's distortion harmonics land)
    #[arg(long, value_name = "H", default_value_t = 3)]
    pub detect_harmonic: usize,
    /// Odd designs: detected distortion this far (dB) or more below the output at the excited
    /// lines is "linear enough"
    #[arg(long, value_name = "DB", default_value_t = -40.0, allow_hyphen_values = true)]
    pub distortion_threshold: f64,
    /// Weak-input threshold in dB: H1/LPM, power below the input's strongest bin (default −40);
    /// periodic, the input's SNR at the line (default 10). Weak lines are marked, drawn grey and
    /// skipped by fit
    #[arg(long, value_name = "DB", allow_hyphen_values = true)]
    pub weak_input: Option<f64>,
    /// Nonlinear-distortion plot (SVG) of an odd or random-odd design: output at the excited,
    /// odd and even bins and the noise level, with the verdict (needs --report)
    #[arg(long, value_name = "FILE")]
    pub distortion_plot: Option<PathBuf>,
    /// Convergence e_R(m) of eq. (4.4) for m = 1..P: writes STEM.json and STEM.svg
    #[arg(long, value_name = "STEM")]
    pub convergence: Option<PathBuf>,
    /// H1: samples per segment (the frequency resolution is fs/L)
    #[arg(long, value_name = "L")]
    pub segment_samples: Option<usize>,
    /// H1: overlap of consecutive segments, a fraction in [0, 1)
    #[arg(long, value_name = "F", default_value_t = 0.5)]
    pub overlap: f64,
    /// H1: window: rect, hann, hamming, blackman, bartlett or tukey:α (§3.3.2)
    #[arg(long, value_name = "W", default_value = "hann")]
    pub window: String,
    /// H1: Daniell smoothing over 2M+1 neighbouring bins
    #[arg(long, value_name = "M", default_value_t = 0)]
    pub daniell: usize,
    /// H1: remove each segment's mean or straight line before the window (an operating point
    /// or a drift otherwise leaks into the lowest bins), as scipy.signal.csd's detrend
    #[arg(long, value_enum, value_name = "TREND", default_value = "none")]
    pub detrend: DetrendChoice,
    /// H1 / LPM: frequency band F1:F2 of the estimate in Hz (default: every bin below fs/2)
    #[arg(long, value_name = "F1:F2")]
    pub band: Option<String>,
    /// Periodic methods: remove the transient at every line by a polynomial of this degree fitted
    /// to the full-record noise bins (needs --noise-estimate bins and more than degree + 1 bins)
    #[arg(long, value_name = "D")]
    pub transient_degree: Option<usize>,
    /// One zippered experiment (design-signal --zipper): the inputs excite interleaved lines;
    /// groups of one line per input are estimated together (column j at its own line)
    #[arg(long)]
    pub zipper: bool,
    /// Robust method: the files form M consecutive groups, one random-phase realisation each
    /// (every group one experiment per direction); G is their mean (the best linear
    /// approximation) and the report separates noise from nonlinear-distortion variance
    #[arg(long, value_name = "M", default_value_t = 1)]
    pub realisations: usize,
    /// LPM: polynomial degree
    #[arg(long, value_name = "D", default_value_t = 2)]
    pub lpm_degree: usize,
    /// LPM: half-width R of the local window (2R+1 bins; default leaves enough noise dof)
    #[arg(long, value_name = "R")]
    pub lpm_half_width: Option<usize>,
    /// LPM: also write the transient term and the output noise level per bin (frfkit/lpm@1)
    #[arg(long, value_name = "FILE")]
    pub lpm_out: Option<PathBuf>,
}

/// `--detrend`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DetrendChoice {
    /// Nothing removed
    None,
    /// Each segment's mean
    Mean,
    /// Each segment's least-squares line
    Linear,
}

impl Args {
    /// The excitation of the periodic methods: from --signal or from --fs, --period-samples and
    /// --lines.
    fn excitation(&self, read: &ReadOptions) -> Result<Excitation> {
        match &self.signal {
            Some(path) => {
                if self.period_samples.is_some() || self.lines.is_some() {
                    return Err(Error::usage("give either --signal or --period-samples/--lines, not both"));
                }
                let s = SignalFile::read(path)?;
                Ok(Excitation::from_signal_file(&s, path.display().to_string()))
            }
            None => {
                let (Some(n), Some(list)) = (self.period_samples, &self.lines) else {
                    return Err(Error::usage(
                        "give --signal, or --period-samples and --lines (and --fs without a time column)",
                    ));
                };
                if list.trim() == "auto" {
                    return self.lines_from_record(n, read);
                }
                let fs = match (self.fs, self.experiments.first()) {
                    (Some(fs), _) => fs,
                    (None, Some(first)) => {
                        let mut names = common::names(&self.outputs);
                        names.extend(self.inputs.as_deref().map(common::names).unwrap_or_default());
                        names.extend(self.references.as_deref().map(common::names).unwrap_or_default());
                        sample_rate_from_time(first, read, &names)?
                    }
                    (None, None) => return Err(Error::usage("no experiment file")),
                };
                Excitation::from_lines(fs, n, &lines::Lines::parse(list).map_err(|e| e.with_field("lines"))?)
            }
        }
    }

    /// `--lines auto`: the excited lines from the first record's reference (else its first
    /// plant input) spectrum ([`frfkit::frf::detect`]).
    fn lines_from_record(&self, n: usize, read: &ReadOptions) -> Result<Excitation> {
        let first = self.experiments.first().ok_or_else(|| Error::usage("no experiment file"))?;
        let refs = self.references.as_deref().map(common::names).unwrap_or_default();
        let inputs = self.inputs.as_deref().map(common::names).unwrap_or_default();
        let column = refs.first().or(inputs.first()).ok_or_else(|| {
            Error::usage(
                "--lines auto finds the lines in a reference or input column: give --references or --inputs",
            )
        })?;
        let mut src = open_experiment_with(first, read)?;
        let transient = self.transient_periods_arg.unwrap_or(usize::from(self.method != MethodChoice::Lpm));
        let (ex, _gap) = frfkit::frf::detect::from_record(src.as_mut(), column, self.fs, n, transient)?;
        Ok(ex)
    }

    /// `--exclude-harmonics F0[:n]`.
    fn exclude_harmonics(&self) -> Result<Option<(f64, Option<usize>)>> {
        let Some(spec) = &self.exclude_harmonics else { return Ok(None) };
        let (f0, n) = match spec.split_once(':') {
            Some((f, n)) => (f, Some(n)),
            None => (spec.as_str(), None),
        };
        let f0: f64 =
            f0.trim().parse().ok().filter(|v: &f64| v.is_finite() && *v > 0.0).ok_or_else(|| {
                Error::usage(format!("--exclude-harmonics: '{spec}' is not F0[:n] with F0 > 0"))
            })?;
        let n = n
            .map(|n| {
                n.trim()
                    .parse()
                    .map_err(|_| Error::usage(format!("--exclude-harmonics: '{n}' is not a count")))
            })
            .transpose()?;
        Ok(Some((f0, n)))
    }

    /// The estimator the flags choose, with its options; flags of another estimator are refused.
    fn estimator(&self, read: &ReadOptions) -> Result<Estimator> {
        let periodic_data = self.signal.is_some() || self.lines.is_some();
        let random = matches!(self.method, MethodChoice::H1 | MethodChoice::H1Indirect)
            || (self.method == MethodChoice::Lpm && !periodic_data);
        if self.op_mean.is_some() && random {
            return Err(Error::usage(
                "--op-mean applies to the periodic methods; give --op KEY=VALUE instead",
            ));
        }
        let band = self.band.as_deref().map(|b| common::band("--band", b)).transpose()?;
        if self.detrend != DetrendChoice::None
            && !matches!(self.method, MethodChoice::H1 | MethodChoice::H1Indirect)
        {
            return Err(Error::usage(
                "--detrend applies to H1's segments (periodic methods use whole periods: the mean is bin 0, never a line)",
            ));
        }
        match self.method {
            MethodChoice::H1 | MethodChoice::H1Indirect => {
                let l = self
                    .segment_samples
                    .ok_or_else(|| Error::usage("--method h1 needs --segment-samples"))?;
                if self.signal.is_some() || self.lines.is_some() || self.period_samples.is_some() {
                    return Err(Error::usage(
                        "H1 works on random excitation: --signal, --lines and --period-samples do not apply",
                    ));
                }
                return Ok(Estimator::H1(H1Request {
                    indirect: self.method == MethodChoice::H1Indirect,
                    segment_samples: l,
                    overlap: self.overlap,
                    window: Window::parse(&self.window)?,
                    daniell: self.daniell,
                    band,
                    detrend: match self.detrend {
                        DetrendChoice::None => frfkit::spectral::Detrend::None,
                        DetrendChoice::Mean => frfkit::spectral::Detrend::Mean,
                        DetrendChoice::Linear => frfkit::spectral::Detrend::Linear,
                    },
                }));
            }
            MethodChoice::Lpm if !periodic_data => {
                return Ok(Estimator::Lpm(LpmRequest {
                    degree: self.lpm_degree,
                    half_width: self.lpm_half_width,
                    band,
                    side_output: self.lpm_out.is_some(),
                }));
            }
            _ => {}
        }
        Ok(Estimator::Periodic(Box::new(self.periodic(read)?)))
    }

    /// The periodic estimator's request: the flag checks that apply to it, then the mapping.
    fn periodic(&self, read: &ReadOptions) -> Result<PeriodicRequest> {
        let lpm = self.method == MethodChoice::Lpm;
        if lpm {
            if self.noise_estimate != NoiseChoice::Bins {
                return Err(Error::usage("--method lpm with periodic excitation uses --noise-estimate bins"));
            }
            if self.lpm_out.is_some() || self.lpm_half_width.is_some() {
                return Err(Error::usage(
                    "--lpm-out and --lpm-half-width apply to the LPM on random records (without --signal / --lines)",
                ));
            }
        } else if self.lpm_out.is_some() || self.lpm_half_width.is_some() {
            return Err(Error::usage("--lpm-out and --lpm-half-width apply to --method lpm"));
        }
        if self.segment_samples.is_some() || self.band.is_some() || self.daniell > 0 {
            return Err(Error::usage(
                "--segment-samples, --band and --daniell apply to --method h1 / h1-indirect",
            ));
        }
        if self.zipper && self.signal.is_none() {
            return Err(Error::usage("--zipper needs the --signal of the zippered design"));
        }
        let controller = self
            .controller
            .as_ref()
            .map(|p| Ok::<_, Error>((StateSpace::read(p)?, p.display().to_string())))
            .transpose()?;
        let excitation = self.excitation(read)?;
        let noise_lines = self
            .noise_lines
            .as_deref()
            .map(|t| lines::Lines::parse(t)?.harmonics(&excitation.grid))
            .transpose()
            .map_err(|e| e.context("--noise-lines"))?;
        let req = PeriodicRequest {
            excitation,
            noise_lines,
            method: match self.method {
                MethodChoice::Direct => PeriodicMethod::Direct,
                MethodChoice::Indirect => PeriodicMethod::Indirect,
                MethodChoice::DirectElementwise => PeriodicMethod::DirectElementwise,
                MethodChoice::Controller => PeriodicMethod::Controller,
                _ => PeriodicMethod::Auto,
            },
            controller,
            transient_periods: self.transient_periods_arg.unwrap_or(1),
            noise: match self.noise_estimate {
                NoiseChoice::Bins => NoiseEstimate::Bins,
                NoiseChoice::Periods => NoiseEstimate::Periods,
            },
            noise_bins: self.noise_bins,
            exclude_hz: self.exclude_hz.as_deref().map(lines::parse_list).transpose()?.unwrap_or_default(),
            exclude_harmonics: self.exclude_harmonics()?,
            max_condition: self.max_condition,
            drop_singular: self.drop_singular,
            exact_discs: self.confidence_method == ConfidenceChoice::Exact,
            transient_degree: self.transient_degree,
            zipper: self.zipper,
            realisations: self.realisations,
            report: self.report.is_some(),
            normality: self.normality,
            detect_harmonic: self.detect_harmonic,
            distortion_threshold_db: self.distortion_threshold,
            distortion_plot: self.distortion_plot.is_some(),
            convergence: self.convergence.is_some(),
            op_mean: self.op_mean.as_deref().map(common::names).unwrap_or_default(),
        };
        Ok(if lpm {
            // periodic excitation: the LPM removes the transient at each line (Pintelon et al.
            // 2011) inside the periodic estimator, with the LPM degree
            let r = req.with_lpm(self.transient_degree.unwrap_or(self.lpm_degree));
            PeriodicRequest { transient_periods: self.transient_periods_arg.unwrap_or(0), ..r }
        } else {
            req
        })
    }

    /// The stage request.
    fn request(&self, read: &ReadOptions) -> Result<EstimateRequest> {
        let plot = self
            .plot
            .as_ref()
            .map(|_| {
                let overlays = self
                    .overlay
                    .iter()
                    .map(|p| Ok((p.display().to_string(), Frf::read(p)?)))
                    .collect::<Result<_>>()?;
                Ok::<_, Error>(PlotRequest { label: self.out.display().to_string(), overlays })
            })
            .transpose()?;
        Ok(EstimateRequest {
            estimator: self.estimator(read)?,
            outputs: common::names(&self.outputs),
            inputs: self.inputs.as_deref().map(common::names).unwrap_or_default(),
            references: self.references.as_deref().map(common::names),
            fs_hz: self.fs,
            confidence: self.confidence,
            op: operating_point(self)?,
            t: self.t_out.is_some(),
            cs: self.cs_out.is_some(),
            plot,
            plot_coherence: self.plot_coherence.is_some(),
            weak_input_db: self.weak_input,
        })
    }
}

/// `--op KEY=VALUE,...` as pairs.
fn operating_point(a: &Args) -> Result<Vec<(String, f64)>> {
    let Some(spec) = &a.op else { return Ok(Vec::new()) };
    spec.split(',')
        .map(|kv| {
            let (k, v) =
                kv.split_once('=').ok_or_else(|| Error::usage(format!("--op: '{kv}' is not KEY=VALUE")))?;
            let v: f64 = v
                .trim()
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| Error::usage(format!("--op: '{v}' is not a number")))?;
            Ok((k.trim().to_string(), v))
        })
        .collect()
}

pub fn run(mut a: Args, ctx: &Context) -> CliResult<()> {
    a.experiments = common::expand_inputs(&a.experiments)?;
    let req = a.request(&ctx.read)?;
    let mut sources: Vec<Box<dyn ExperimentSource>> =
        a.experiments.iter().map(|p| open_experiment_with(p, &ctx.read)).collect::<Result<_>>()?;
    let bar = ctx.progress(sources.len() as u64, "files");
    let rep = frf::estimate(&req, &mut sources, &|p| {
        bar.set_position(p.done);
        bar.set_message(common::file_name(Path::new(p.item)));
    });
    bar.finish_and_clear();
    let rep = rep?;
    let mut inputs: Vec<(&Path, Option<String>)> =
        a.experiments.iter().map(PathBuf::as_path).zip(rep.sha256.iter().cloned().map(Some)).collect();
    if matches!(req.estimator, Estimator::Periodic(_)) {
        inputs.extend(a.signal.as_deref().map(|s| (s, None)));
        inputs.extend(a.controller.as_deref().map(|c| (c, None)));
    }
    let prov = ctx.provenance_hashed(&inputs)?;
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &rep.g.to_envelope(prov.clone()))?;
    for (path, frf) in [(&a.t_out, &rep.t), (&a.cs_out, &rep.cs)] {
        if let (Some(path), Some(frf)) = (path, frf) {
            common::write_json(&mut set, path, &frf.to_envelope(prov.clone()))?;
        }
    }
    if let (Some(p), Some(svg)) = (&a.distortion_plot, &rep.distortion_plot) {
        set.write_bytes(p, svg.as_bytes())?;
    }
    if let (Some(p), Some(svg)) = (&a.plot_coherence, &rep.coherence_plot) {
        set.write_bytes(p, svg.as_bytes())?;
    }
    if let (Some(p), Some(svg)) = (&a.plot, &rep.plot) {
        set.write_bytes(p, svg.as_bytes())?;
    }
    if let (Some(p), Some(lpm)) = (&a.lpm_out, &rep.lpm) {
        common::write_json(&mut set, p, &Envelope::new(lpm.clone(), Some(prov.clone())))?;
    }
    if let (Some(p), Some(r)) = (&a.report, &rep.report) {
        common::write_json(&mut set, p, &Envelope::new(r.clone(), Some(prov.clone())))?;
    }
    if let (Some(stem), Some((file, svg))) = (&a.convergence, &rep.convergence) {
        common::write_json(
            &mut set,
            &common::with_suffix(stem, ".json"),
            &Envelope::new(file.clone(), Some(prov)),
        )?;
        set.write_bytes(&common::with_suffix(stem, ".svg"), svg.as_bytes())?;
    }
    ctx.notes(&rep.notes);
    ctx.values(rep.values());
    common::commit(ctx, set)?;
    Ok(())
}
