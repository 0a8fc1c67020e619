//! `frfkit estimate-frf`: nonparametric FRF from periodic-excitation experiments.

mod h1;
mod lpm;
mod report;

use super::common::{self, Context};
use clap::ValueEnum;
use frfkit::frf::periodic::{self, Channels, Estimated, Method, NoiseEstimate, Options, PeriodCollector};
use frfkit::frf::report::Role;
use frfkit::frf::{Confidence, Frf, flatten_matrices};
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::{ExperimentSource, ReadOptions, open_experiment_with};
use frfkit::io::signal_file::SignalFile;
use frfkit::plot::bode::{Series, Style, bode_svg};
use frfkit::signal::lines::{self, Grid, show};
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
    /// Experiment files (.csv, .csv.gz, .mcap), one per excitation direction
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
    /// Excited lines in Hz, MATLAB-like (without --signal)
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
    /// The periods actually discarded (resolved from --transient-periods and the method)
    #[arg(skip)]
    pub transient_periods: usize,
    /// Noise covariance estimate
    #[arg(long, value_enum, default_value = "bins")]
    pub noise_estimate: NoiseChoice,
    /// Non-excited bins used on each side of a line by --noise-estimate bins
    #[arg(long, value_name = "D", default_value_t = 3)]
    pub noise_bins: usize,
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

pub(super) fn names(text: &str) -> Vec<String> {
    text.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()
}

/// Period, lines and sample rate of the excitation.
struct Excitation {
    grid: Grid,
    harmonics: Vec<usize>,
    default_refs: Vec<String>,
    /// Detection lines of an odd / random-odd design.
    detection: Vec<usize>,
}

fn excitation(a: &Args) -> Result<Excitation> {
    match &a.signal {
        Some(path) => {
            if a.period_samples.is_some() || a.lines.is_some() {
                return Err(Error::usage("give either --signal or --period-samples/--lines, not both"));
            }
            let s = SignalFile::read(path)?;
            if let Some(fs) = a.fs
                && ((fs - s.fs_hz) / s.fs_hz).abs() > 1e-9
            {
                return Err(Error::usage(format!(
                    "--fs {fs} Hz contradicts {} (fs_hz = {} Hz)",
                    path.display(),
                    s.fs_hz
                )));
            }
            Ok(Excitation {
                grid: Grid { fs_hz: s.fs_hz, samples_per_period: s.samples_per_period },
                harmonics: s.lines.k.clone(),
                default_refs: s.channels.iter().map(|c| c.name.clone()).collect(),
                detection: s.detection_lines.k.clone(),
            })
        }
        None => {
            let (Some(fs), Some(n), Some(list)) = (a.fs, a.period_samples, &a.lines) else {
                return Err(Error::usage("give --signal, or all of --fs, --period-samples and --lines"));
            };
            if n < 2 {
                return Err(Error::usage("--period-samples must be at least 2"));
            }
            let grid = Grid { fs_hz: fs, samples_per_period: n };
            let harmonics = grid.harmonics(&lines::parse_list(list)?)?;
            Ok(Excitation { grid, harmonics, default_refs: Vec::new(), detection: Vec::new() })
        }
    }
}

/// Harmonics left after --exclude-hz and --exclude-harmonics, and what was dropped.
fn exclusions(a: &Args, grid: &Grid, harmonics: &[usize]) -> Result<(Vec<usize>, Vec<usize>)> {
    let mut drop: Vec<usize> = Vec::new();
    if let Some(list) = &a.exclude_hz {
        for f in lines::parse_list(list)? {
            let k = grid.harmonic(f).map_err(|e| e.context("--exclude-hz"))?;
            if !harmonics.contains(&k) {
                return Err(Error::usage(format!("--exclude-hz: {} Hz is not an excited line", show(f))));
            }
            drop.push(k);
        }
    }
    if let Some(spec) = &a.exclude_harmonics {
        let (f0, n) = match spec.split_once(':') {
            Some((f, n)) => (f, Some(n)),
            None => (spec.as_str(), None),
        };
        let f0: f64 =
            f0.trim().parse().ok().filter(|v: &f64| v.is_finite() && *v > 0.0).ok_or_else(|| {
                Error::usage(format!("--exclude-harmonics: '{spec}' is not F0[:n] with F0 > 0"))
            })?;
        let n: Option<usize> = n
            .map(|n| {
                n.trim()
                    .parse()
                    .map_err(|_| Error::usage(format!("--exclude-harmonics: '{n}' is not a count")))
            })
            .transpose()?;
        let half = 0.5 * grid.resolution_hz();
        for &k in harmonics {
            let f = grid.freq_hz(k);
            let m = (f / f0).round();
            if m >= 1.0 && n.is_none_or(|n| m <= n as f64) && (f - m * f0).abs() <= half {
                drop.push(k);
            }
        }
    }
    let kept: Vec<usize> = harmonics.iter().copied().filter(|k| !drop.contains(k)).collect();
    if kept.is_empty() {
        return Err(Error::usage("every line is excluded"));
    }
    drop.sort_unstable();
    drop.dedup();
    Ok((kept, drop))
}

/// Stream one experiment into period spectra of the selected columns.
fn collect(
    path: &Path,
    columns: &[String],
    ex: &Excitation,
    ks: &[usize],
    extra: &[usize],
    a: &Args,
    read: &ReadOptions,
) -> Result<report::Collected> {
    let mut src: Box<dyn ExperimentSource> = open_experiment_with(path, read)?;
    let idx: Vec<usize> = columns.iter().map(|c| src.column_index(c)).collect::<Result<_>>()?;
    let n = ex.grid.samples_per_period;
    let noise_bins = match a.noise_estimate {
        NoiseChoice::Bins => a.noise_bins,
        NoiseChoice::Periods => 0,
    };
    let mut collector = PeriodCollector::new(n, ks, idx.len(), a.transient_periods, noise_bins);
    if noise_bins > 0 {
        // the noise bins weight each period by its position in the record: count first
        let rows = src.count_rows(&idx, Some(a.fs.unwrap_or(ex.grid.fs_hz)))?;
        if rows % n != 0 {
            return Err(Error::data(format!(
                "{}: {rows} rows are not a whole number of periods of {n} samples ({} periods and {} samples); trim the record or check the period",
                path.display(),
                rows / n,
                rows % n
            )));
        }
        let kept = (rows / n).saturating_sub(a.transient_periods);
        if kept < 2 {
            return Err(Error::data(format!(
                "{}: {} period(s) of {n} samples, but {} transient period(s) are discarded and at least 2 must remain to estimate the noise",
                path.display(),
                rows / n,
                a.transient_periods
            )));
        }
        collector.set_kept_periods(kept);
    }
    let mut extra_collector =
        (!extra.is_empty()).then(|| PeriodCollector::new(n, extra, idx.len(), a.transient_periods, 0));
    // the operating-point columns ride along after the estimator's columns
    let op_names = a.op_mean.as_deref().map(names).unwrap_or_default();
    let mut all_idx = idx.clone();
    for c in &op_names {
        all_idx.push(src.column_index(c)?);
    }
    let skip_rows = a.transient_periods * n;
    let (mut row_no, mut op_sums) = (0usize, vec![0.0; op_names.len()]);
    let timing = src.stream(&all_idx, Some(a.fs.unwrap_or(ex.grid.fs_hz)), &mut |row| {
        let (signals, op_values) = row.split_at(idx.len());
        collector.push(signals);
        if let Some(x) = extra_collector.as_mut() {
            x.push(signals);
        }
        if row_no >= skip_rows {
            for (s, v) in op_sums.iter_mut().zip(op_values) {
                *s += v;
            }
        }
        row_no += 1;
        Ok(())
    })?;
    if ((timing.fs_hz - ex.grid.fs_hz) / ex.grid.fs_hz).abs() > 1e-6 {
        return Err(Error::data(format!(
            "{}: sampled at {} Hz but the excitation is at {} Hz",
            path.display(),
            timing.fs_hz,
            ex.grid.fs_hz
        )));
    }
    let spectra = collector.finish().map_err(|e| e.context(path.display()))?;
    let extra = extra_collector.map(|x| x.finish()).transpose().map_err(|e| e.context(path.display()))?;
    let used = row_no.saturating_sub(skip_rows).max(1) as f64;
    let op_means = op_names.into_iter().zip(op_sums).map(|(k, s)| (k, s / used, used)).collect();
    Ok(report::Collected { spectra, extra, sha256: src.sha256_hex()?, op_means })
}

/// The input (channel) that excites each line of a zippered design, from the signal JSON's
/// per-channel amplitudes.
fn zipper_owners(a: &Args, ks: &[usize]) -> Result<Vec<usize>> {
    let path = a
        .signal
        .as_ref()
        .ok_or_else(|| Error::usage("--zipper needs the --signal of the zippered design"))?;
    let s = SignalFile::read(path)?;
    if s.design.zipper != Some(true) {
        return Err(Error::usage(format!(
            "{}: not a zippered design (design-signal --zipper)",
            path.display()
        )));
    }
    ks.iter()
        .map(|k| {
            let l = s.lines.k.iter().position(|x| x == k).expect("lines come from this signal");
            s.channels.iter().position(|c| c.amplitude[l] > 0.0).ok_or_else(|| {
                Error::data(format!("{}: line k = {k} is excited by no channel", path.display()))
            })
        })
        .collect()
}

/// Replace the discs by the exact ones of appendix C.3 (SISO, one experiment): per line the
/// relative noise levels `σ_y = sqrt(C_YY)/|Ȳ|`, `σ_u = sqrt(C_UU)/|Ū|` and the correlation
/// `ρ = C_YU/(Ȳ conj(Ū) σ_y σ_u)` of the means, then `R = r·|Ĝ|` with `g(r) = p`.
fn exact_radii(
    mut est: periodic::Estimate,
    exps: &[frfkit::frf::periodic::PeriodSpectra],
    ch: Channels,
    method: &Method,
    how: NoiseEstimate,
    p: f64,
    robust: bool,
) -> Result<periodic::Estimate> {
    if ch.ny != 1 || ch.nu != 1 || exps.len() != 1 || robust || !matches!(method, Method::Direct) {
        return Err(Error::usage(
            "--confidence-method exact applies to one SISO experiment with the direct method (the pdf of appendix C.3 is for Y/U)",
        ));
    }
    for (idx, &l) in est.kept.iter().enumerate() {
        let (c, _) = periodic::mean_covariance(&exps[0], l, 0, 2, how);
        let (y, u) = (exps[0].mean(0, l), exps[0].mean(1, l));
        let (cyy, cuu) = (c[(0, 0)].re.max(0.0), c[(1, 1)].re.max(0.0));
        if cuu == 0.0 {
            continue; // a noise-free input: the F disc already is exact (Gaussian output noise)
        }
        let (sy, su) = (cyy.sqrt() / y.norm(), cuu.sqrt() / u.norm());
        let rho = if cyy > 0.0 { c[(0, 1)] / (y * u.conj() * sy * su) } else { frfkit::C64::new(0.0, 0.0) };
        let noise = frfkit::frf::exact::RelativeNoise { sigma_y: sy, sigma_u: su, rho };
        let r = frfkit::frf::exact::radius(&noise, p)?;
        est.g.radius[idx][(0, 0)] = r * est.g.value[idx][(0, 0)].norm();
    }
    Ok(est)
}

/// Stage the Bode plot (with overlays) and the coherence plot of the estimate `g`, as asked.
fn write_plots(a: &Args, set: &mut OutputSet, g: &Frf, method: MethodChoice) -> Result<()> {
    if let Some(path) = &a.plot_coherence {
        let title = format!("Coherence ({} method)", method_name(method));
        set.write_bytes(path, frfkit::plot::bode::coherence_svg(&title, g)?.as_bytes())?;
    }
    if let Some(path) = &a.plot {
        let overlays: Vec<(String, Frf)> = a
            .overlay
            .iter()
            .map(|p| Ok((p.display().to_string(), frfkit::frf::Frf::read(p)?)))
            .collect::<Result<_>>()?;
        let label = a.out.display().to_string();
        let mut series = vec![Series { label: &label, frf: g, style: Style::Markers }];
        for (name, f) in &overlays {
            series.push(Series { label: name, frf: f, style: Style::Line });
        }
        let title = format!(
            "FRF estimate ({} method), {:.0} % confidence",
            method_name(method),
            100.0 * a.confidence
        );
        set.write_bytes(path, bode_svg(&title, &series)?.as_bytes())?;
    }
    Ok(())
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

/// `[output][input][frequency]` nesting of one matrix per frequency.
fn nest_matrices(m: &[nalgebra::DMatrix<f64>]) -> Vec<Vec<Vec<f64>>> {
    let (rows, cols) = m[0].shape();
    (0..rows).map(|i| (0..cols).map(|j| m.iter().map(|x| x[(i, j)]).collect()).collect()).collect()
}

pub(super) fn to_frf(
    est: &Estimated,
    inputs: &[String],
    outputs: &[String],
    freq: &[f64],
    p: f64,
) -> Result<Frf> {
    let (ny, nu) = (outputs.len(), inputs.len());
    let mut frf = Frf::from_matrices(inputs.to_vec(), outputs.to_vec(), freq.to_vec(), &est.value)?;
    frf.std = Some(flatten_matrices(&est.std, ny, nu));
    frf.confidence = Some(Confidence { p, radius: flatten_matrices(&est.radius, ny, nu) });
    frf.validate()?;
    Ok(frf)
}

pub fn run(mut a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    a.experiments = common::expand_inputs(&a.experiments)?;
    let periodic_lpm = a.method == MethodChoice::Lpm && (a.signal.is_some() || a.lines.is_some());
    a.transient_periods =
        a.transient_periods_arg.unwrap_or(if a.method == MethodChoice::Lpm { 0 } else { 1 });
    if periodic_lpm {
        // periodic excitation: LPM means removing the transient at each line (Pintelon et al.
        // 2011) inside the periodic estimator, with the LPM degree
        if a.noise_estimate != NoiseChoice::Bins {
            return Err(
                Error::usage("--method lpm with periodic excitation uses --noise-estimate bins").into()
            );
        }
        if a.lpm_out.is_some() || a.lpm_half_width.is_some() {
            return Err(Error::usage(
                "--lpm-out and --lpm-half-width apply to the LPM on random records (without --signal / --lines)",
            ).into());
        }
        a.transient_degree = Some(a.transient_degree.unwrap_or(a.lpm_degree));
        a.method = MethodChoice::Auto;
    }
    if !(a.confidence > 0.0 && a.confidence < 1.0) {
        return Err(Error::usage(format!("--confidence {} must lie in (0, 1)", a.confidence)).into());
    }
    if !(a.max_condition.is_finite() && a.max_condition >= 1.0) {
        return Err(Error::usage("--max-condition must be at least 1").into());
    }
    if a.noise_bins == 0 {
        return Err(Error::usage("--noise-bins must be at least 1").into());
    }
    if a.op_mean.is_some()
        && matches!(a.method, MethodChoice::H1 | MethodChoice::H1Indirect | MethodChoice::Lpm)
    {
        return Err(
            Error::usage("--op-mean applies to the periodic methods; give --op KEY=VALUE instead").into()
        );
    }
    if matches!(a.method, MethodChoice::H1 | MethodChoice::H1Indirect) {
        return h1::run(&a, ctx);
    }
    if a.method == MethodChoice::Lpm {
        return lpm::run(&a, ctx);
    }
    if a.lpm_out.is_some() || a.lpm_half_width.is_some() {
        return Err(Error::usage("--lpm-out and --lpm-half-width apply to --method lpm").into());
    }
    if a.segment_samples.is_some() || a.band.is_some() || a.daniell > 0 {
        return Err(Error::usage(
            "--segment-samples, --band and --daniell apply to --method h1 / h1-indirect",
        )
        .into());
    }
    let ex = excitation(&a)?;
    let (ks, dropped_by_user) = exclusions(&a, &ex.grid, &ex.harmonics)?;
    for k in &dropped_by_user {
        ctx.say(format!("excluded line {} Hz", show(ex.grid.freq_hz(*k))));
    }
    let outputs = names(&a.outputs);
    let inputs = a.inputs.as_deref().map(names).unwrap_or_default();
    let references = match &a.references {
        Some(r) => names(r),
        None => {
            // the signal's channels are the references when every file has those columns
            let all_have = !ex.default_refs.is_empty()
                && a.experiments.iter().all(|p| {
                    open_experiment_with(p, &ctx.read)
                        .map(|s| ex.default_refs.iter().all(|r| s.names().contains(r)))
                        .unwrap_or(false)
                });
            if all_have { ex.default_refs.clone() } else { Vec::new() }
        }
    };
    if outputs.is_empty() {
        return Err(Error::usage("--outputs lists no column").into());
    }
    let method = match a.method {
        MethodChoice::Auto if !references.is_empty() && !inputs.is_empty() => MethodChoice::Indirect,
        MethodChoice::Auto => MethodChoice::Direct,
        m => m,
    };
    let freq: Vec<f64> = ks.iter().map(|&k| ex.grid.freq_hz(k)).collect();
    let line_names: Vec<String> = freq.iter().map(|f| format!("{} Hz", show(*f))).collect();
    let controller = match method {
        MethodChoice::Controller => {
            let path = a
                .controller
                .as_ref()
                .ok_or_else(|| Error::usage("--method controller needs --controller"))?;
            let c = frfkit::lti::StateSpace::read(path)?;
            let c = c.c2d_zoh(1.0 / ex.grid.fs_hz).map_err(|e| e.context(path.display()))?;
            Some(c.frequency_response(&freq).map_err(|e| e.context(path.display()))?)
        }
        _ => {
            if a.controller.is_some() {
                return Err(Error::usage("--controller applies to --method controller only").into());
            }
            None
        }
    };
    let lib_method = match method {
        MethodChoice::Direct => Method::Direct,
        MethodChoice::Indirect => Method::Indirect,
        MethodChoice::DirectElementwise => Method::DirectElementwise,
        MethodChoice::Controller => Method::Controller(controller.expect("loaded above")),
        MethodChoice::Auto | MethodChoice::H1 | MethodChoice::H1Indirect | MethodChoice::Lpm => {
            unreachable!("resolved above")
        }
    };
    let use_inputs = !matches!(method, MethodChoice::Controller);
    // references are read whenever available: the direct methods use them to tell closed-loop
    // data (and warn), the indirect ones to estimate
    let use_refs = !references.is_empty();
    if matches!(method, MethodChoice::Indirect | MethodChoice::Controller) && references.is_empty() {
        return Err(Error::usage("this method needs the reference columns (--references)").into());
    }
    if use_inputs && inputs.is_empty() {
        return Err(Error::usage("this method needs the plant input columns (--inputs)").into());
    }
    let mut columns = outputs.clone();
    if use_inputs {
        columns.extend(inputs.iter().cloned());
    }
    if use_refs {
        columns.extend(references.iter().cloned());
    }
    if a.normality && a.report.is_none() {
        return Err(Error::usage("--normality writes its results into --report FILE").into());
    }
    // bins the report looks at besides the lines: non-excited bins up to the highest line and
    // the detection lines of an odd / random-odd design
    let extra: Vec<usize> = if a.report.is_some() {
        let top = ex.harmonics.iter().chain(&ex.detection).copied().max().unwrap_or(0);
        (1..=top).filter(|k| !ex.harmonics.contains(k)).collect()
    } else {
        Vec::new()
    };
    let mut exps = Vec::new();
    let mut hashes = Vec::new();
    let mut extras = Vec::new();
    let mut op_means: Vec<(String, f64, f64)> = Vec::new();
    let bar = ctx.progress(a.experiments.len() as u64, "files");
    for path in &a.experiments {
        bar.set_message(common::file_name(path));
        let got = collect(path, &columns, &ex, &ks, &extra, &a, &ctx.read)?;
        bar.inc(1);
        hashes.push(got.sha256);
        if op_means.is_empty() {
            op_means = got.op_means;
        } else {
            for (acc, (_, m, w)) in op_means.iter_mut().zip(got.op_means) {
                acc.1 = (acc.1 * acc.2 + m * w) / (acc.2 + w);
                acc.2 += w;
            }
        }
        extras.push(got.extra);
        let spectra = got.spectra;
        ctx.say(format!(
            "{}: {} period(s) of {} samples after {} transient period(s)",
            path.display(),
            spectra.periods,
            ex.grid.samples_per_period,
            a.transient_periods
        ));
        exps.push(spectra);
    }
    bar.finish_and_clear();
    // zippered excitation: regroup the lines of the one experiment into virtual experiments
    let mut freq = freq;
    let mut line_names = line_names;
    if a.zipper {
        if matches!(method, MethodChoice::Controller)
            || a.report.is_some()
            || a.realisations > 1
            || a.convergence.is_some()
            || a.confidence_method == ConfidenceChoice::Exact
        {
            return Err(Error::usage(
                "--zipper works with the direct, indirect and element-wise methods, without --report, --convergence, --realisations or exact discs",
            ).into());
        }
        let owners = zipper_owners(&a, &ks)?;
        if exps.len() != 1 {
            return Err(Error::usage("--zipper takes one experiment file").into());
        }
        let n_in = owners.iter().copied().max().map_or(0, |m| m + 1);
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut current: Vec<Option<usize>> = vec![None; n_in];
        for (l, &o) in owners.iter().enumerate() {
            current[o] = Some(l);
            if current.iter().all(Option::is_some) {
                groups.push(current.iter().map(|c| c.expect("all set")).collect());
                current = vec![None; n_in];
            }
        }
        if groups.is_empty() {
            return Err(Error::usage("--zipper: no group holds a line of every input").into());
        }
        exps = periodic::zipper_regroup(&exps[0], &groups)?;
        freq = groups.iter().map(|g| g.iter().map(|&l| freq[l]).sum::<f64>() / g.len() as f64).collect();
        line_names = freq.iter().map(|f| format!("{} Hz (zipper group)", show(*f))).collect();
        ctx.say(format!("zipper: {} groups of {n_in} interleaved lines", groups.len()));
    }
    if let Some(deg) = a.transient_degree {
        if a.noise_estimate != NoiseChoice::Bins {
            return Err(Error::usage("--transient-degree needs --noise-estimate bins").into());
        }
        exps = exps
            .iter()
            .zip(&a.experiments)
            .map(|(e, p)| e.with_transient_removed(deg).map_err(|err| err.context(p.display())))
            .collect::<Result<_>>()?;
    }
    let ch = Channels {
        ny: outputs.len(),
        nu: if use_inputs { inputs.len() } else { 0 },
        nr: if use_refs { references.len() } else { 0 },
    };
    let opts = Options {
        noise: match a.noise_estimate {
            NoiseChoice::Bins => NoiseEstimate::Bins,
            NoiseChoice::Periods => NoiseEstimate::Periods,
        },
        confidence: a.confidence,
        max_condition: a.max_condition,
        drop_singular: a.drop_singular,
    };
    let robust = if a.realisations > 1 {
        let m = a.realisations;
        if exps.len() % m != 0 {
            return Err(Error::usage(format!(
                "{} files cannot form {m} realisations of equally many experiments",
                exps.len()
            ))
            .into());
        }
        if a.t_out.is_some() || a.cs_out.is_some() {
            return Err(Error::usage("--t-out and --cs-out are not written by the robust method").into());
        }
        let per = exps.len() / m;
        let parts = exps
            .chunks(per)
            .map(|group| periodic::estimate(group, ch, &lib_method, &line_names, &opts))
            .collect::<Result<Vec<_>>>()?;
        Some((periodic::robust(&parts, a.confidence)?, parts.into_iter().next().expect("two or more")))
    } else {
        None
    };
    let est = match &robust {
        Some((r, first)) => {
            periodic::Estimate { g: r.bla.clone(), t: None, cs: None, coherence: None, ..first.clone() }
        }
        None => periodic::estimate(&exps, ch, &lib_method, &line_names, &opts)?,
    };
    let est = if a.confidence_method == ConfidenceChoice::Exact {
        exact_radii(est, &exps, ch, &lib_method, opts.noise, a.confidence, robust.is_some())?
    } else {
        est
    };
    for (_, why) in &est.dropped {
        ctx.say(format!("frfkit: warning: dropped {why}"));
    }
    if method == MethodChoice::Direct && est.closed_loop == Some(true) {
        ctx.say(
            "frfkit: warning: closed-loop data (CS varies over frequency): the direct method treats the measured input as noise-free although it carries fed-back noise, which biases it at low SNR; the indirect method uses the references",
        );
    }
    if let Some(r) = est.cross_input_ratio.filter(|r| *r > 1e-6) {
        ctx.say(format!(
            "frfkit: warning: the element-wise direct method ignores the cross inputs, here up to {:.1} % of the excited input: the estimate is biased by the interaction (thesis eqs. 4.9–4.10)",
            100.0 * r
        ));
    }
    let freq_kept: Vec<f64> = est.kept.iter().map(|&l| freq[l]).collect();
    let mut op = operating_point(&a)?;
    for (k, m, _) in op_means {
        if op.iter().any(|(o, _)| *o == k) {
            return Err(Error::usage(format!(
                "operating-point key '{k}' is given by both --op and --op-mean"
            ))
            .into());
        }
        op.push((k, m));
    }
    let noise_dof = exps
        .iter()
        .map(|e| match opts.noise {
            NoiseEstimate::Bins => e.noise_bins() as f64,
            NoiseEstimate::Periods => (e.periods - 1) as f64,
        })
        .fold(f64::INFINITY, f64::min);
    let finish = |mut frf: Frf| {
        frf.dof = Some(noise_dof);
        frf.operating_point.extend(op.iter().cloned());
        frf
    };
    let g_inputs = if use_inputs { inputs.clone() } else { frfkit::lti::default_names("u", outputs.len()) };
    let mut g = finish(to_frf(&est.g, &g_inputs, &outputs, &freq_kept, a.confidence)?);
    if let Some(coh) = &est.coherence
        && g.inputs.len() == coh[0].ncols()
    {
        g.coherence = Some(flatten_matrices(coh, outputs.len(), g.inputs.len()));
    }
    let mut inputs_used: Vec<(&Path, Option<String>)> =
        a.experiments.iter().map(PathBuf::as_path).zip(hashes.into_iter().map(Some)).collect();
    if let Some(s) = &a.signal {
        inputs_used.push((s, None));
    }
    if let Some(c) = &a.controller {
        inputs_used.push((c, None));
    }
    let prov = ctx.provenance_hashed(&inputs_used)?;
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &g.to_envelope(prov.clone()))?;
    if let Some(path) = &a.t_out {
        let t =
            est.t.as_ref().ok_or_else(|| Error::usage("--t-out needs the indirect or controller method"))?;
        let frf = finish(to_frf(t, &references, &outputs, &freq_kept, a.confidence)?);
        common::write_json(&mut set, path, &frf.to_envelope(prov.clone()))?;
    }
    if let Some(path) = &a.cs_out {
        let cs = est.cs.as_ref().ok_or_else(|| Error::usage("--cs-out needs the indirect method"))?;
        let frf = finish(to_frf(cs, &references, &inputs, &freq_kept, a.confidence)?);
        common::write_json(&mut set, path, &frf.to_envelope(prov.clone()))?;
    }
    write_plots(&a, &mut set, &g, method)?;
    let roles: Vec<(String, Role)> = outputs
        .iter()
        .map(|n| (n.clone(), Role::Output))
        .chain(inputs.iter().filter(|_| use_inputs).map(|n| (n.clone(), Role::Input)))
        .chain(references.iter().filter(|_| use_refs).map(|n| (n.clone(), Role::Reference)))
        .collect();
    if let Some((r, _)) = &robust {
        let ratio: Vec<f64> = r
            .nonlinear_std
            .iter()
            .zip(&r.noise_std)
            .flat_map(|(nl, n)| nl.iter().zip(n.iter()).map(|(a, b)| a / b).collect::<Vec<_>>())
            .collect();
        let mut sorted = ratio.clone();
        sorted.sort_by(f64::total_cmp);
        ctx.say(format!(
            "robust method: {} realisations; nonlinear-distortion std / noise std of the BLA: median {:.2}, max {:.2}",
            a.realisations,
            sorted[sorted.len() / 2],
            sorted[sorted.len() - 1]
        ));
    }
    if let Some(path) = &a.report {
        let normality = if a.normality {
            let nr = report::normality(&exps, ch, &lib_method, &est.kept, &freq, 0.05)?;
            ctx.say(format!(
                "normality (Lilliefors, α = 0.05): rejected in {} of {} (line, element) cases",
                nr.rejected, nr.tested
            ));
            Some(nr)
        } else {
            None
        };
        let mut rep = report::report(&a, &ex, &freq, &exps, &extras, &extra, &roles, normality);
        rep.robust = robust.as_ref().map(|(r, _)| frfkit::frf::report::RobustReport {
            realisations: a.realisations,
            freq_hz: freq_kept.clone(),
            noise_std: nest_matrices(&r.noise_std),
            nonlinear_std: nest_matrices(&r.nonlinear_std),
        });
        common::write_json(&mut set, path, &Envelope::new(rep, Some(prov.clone())))?;
    }
    if let Some(stem) = &a.convergence {
        let (file, svg) = report::convergence(&a, &exps, &roles)?;
        common::write_json(
            &mut set,
            &common::with_suffix(stem, ".json"),
            &Envelope::new(file, Some(prov.clone())),
        )?;
        set.write_bytes(&common::with_suffix(stem, ".svg"), svg.as_bytes())?;
    }
    let worst = est
        .g
        .std
        .iter()
        .zip(&est.g.value)
        .map(|(s, v)| s.max() / v.norm().max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max);
    ctx.value("method", method_name(method));
    ctx.value("lines", freq_kept.len());
    ctx.value("experiments", exps.len());
    ctx.value("max_relative_std", worst);
    let max_condition = est.condition.iter().cloned().fold(0.0, f64::max);
    ctx.value("max_condition", max_condition);
    ctx.say(format!(
        "{} method: {} line(s) from {} to {} Hz, {} experiment(s); largest std/|G| {:.2e}; largest excitation condition number {:.3e}",
        method_name(method),
        freq_kept.len(),
        show(freq_kept[0]),
        show(*freq_kept.last().expect("at least one line")),
        exps.len(),
        worst,
        max_condition
    ));
    common::commit(ctx, set)?;
    Ok(())
}

pub(super) fn method_name(m: MethodChoice) -> &'static str {
    match m {
        MethodChoice::Auto => "auto",
        MethodChoice::Direct => "direct",
        MethodChoice::Indirect => "indirect",
        MethodChoice::DirectElementwise => "element-wise direct",
        MethodChoice::Controller => "known-controller",
        MethodChoice::H1 => "H1",
        MethodChoice::H1Indirect => "indirect H1",
        MethodChoice::Lpm => "local polynomial",
    }
}
