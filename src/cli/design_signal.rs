//! `frfkit design-signal`: write an excitation (CSV per experiment + signal JSON + SVG).

use super::common::{self, Context};
use clap::ValueEnum;
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::read_table;
use frfkit::plot::spectrum::{Channel, signal_svg};
use frfkit::signal::lines::{self, LineSet, show};
use frfkit::signal::profile::Profile;
use frfkit::signal::{self, Excitation, Layout, Phases, SignalSpec};
use frfkit::{Error, Result};
use nalgebra::DMatrix;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Kind {
    /// Sum of cosines at chosen lines, eq. (3.28)
    Multisine,
    /// Periodic swept sine, up then down, eq. (3.27)
    SweptSine,
    /// Maximum-length pseudo-random binary sequence
    Prbs,
    /// Pseudo-random multi-level signal
    Prms,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PhaseChoice {
    /// φk = −k(k−1)π/F (Schroeder 1970)
    Schroeder,
    /// Independent uniform phases from --seed
    Random,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LineSetChoice {
    /// Every requested line
    Full,
    /// Only odd harmonics k; requested even lines are left as detection lines
    Odd,
    /// Odd harmonics with one random line per --group left out (odd detection line)
    RandomOdd,
}

/// Design an excitation signal: Schroeder / random-phase multisine, swept sine, PRBS or PRMS.
///
/// Writes STEM.json (frfkit/signal@1: lines, amplitudes, phases, directions, metrics), one CSV
/// per experiment (STEM.csv, or STEM-d1.csv ... STEM-dE.csv for E directions) with a time
/// column `t` and one column per channel (offsets added), and with --plot STEM.svg. Metrics go
/// to stderr too.
///
/// Examples:
///   frfkit design-signal --fs 50 --period-s 10 --periods 50 \
///       --lines "0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10,14,20" --profile gain:2=3 -o sig --plot
///   frfkit design-signal --fs 1000 --period-s 10 --periods 100 --lines "0.1:0.1:1.5,2:15" \
///       --profile prop-f --channels 2 --directions hadamard --offset 7,15 -o hyd
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Signal kind
    #[arg(long, value_enum, default_value = "multisine")]
    pub kind: Kind,
    /// Sample rate in Hz
    #[arg(value_name = "HZ", long)]
    pub fs: f64,
    /// Samples per period N (PRBS: defaults to clock-samples·(2^order − 1))
    #[arg(value_name = "N", long, conflicts_with = "period_s")]
    pub period_samples: Option<usize>,
    /// Period in seconds (N = period·fs must be a whole number)
    #[arg(value_name = "SECONDS", long)]
    pub period_s: Option<f64>,
    /// Periods per experiment file
    #[arg(value_name = "P", long, default_value_t = 1)]
    pub periods: usize,
    /// Multisine lines in Hz, MATLAB-like: "0.1:0.1:1.5,2:15" (each on the grid k·fs/N)
    #[arg(value_name = "LIST", long)]
    pub lines: Option<String>,
    /// Multisine phases
    #[arg(long, value_enum, default_value = "schroeder")]
    pub phases: PhaseChoice,
    /// Which requested lines a multisine excites
    #[arg(long, value_enum, default_value = "full")]
    pub line_set: LineSetChoice,
    /// Group size of a random-odd line set
    #[arg(value_name = "G", long, default_value_t = 3)]
    pub group: usize,
    /// Amplitude profile: flat, prop-f (∝ f) or gain:F=X[,F=X...] (×X above F Hz)
    #[arg(value_name = "PROFILE", long, default_value = "flat", conflicts_with = "profile_csv")]
    pub profile: String,
    /// Amplitude profile table: CSV with columns freq_hz and amplitude (linear interpolation)
    #[arg(value_name = "FILE", long)]
    pub profile_csv: Option<PathBuf>,
    /// Crest-factor minimisation iterations for multisines (0 = off)
    #[arg(value_name = "N", long, default_value_t = 0)]
    pub crest_iterations: usize,
    /// Band F1:F2 in Hz: the sweep range (swept sine), or the listed lines (PRBS, PRMS)
    #[arg(value_name = "F1:F2", long)]
    pub band: Option<String>,
    /// PRBS register length n (period 2^n − 1 bits)
    #[arg(value_name = "n", long, default_value_t = 10)]
    pub order: u32,
    /// PRBS / PRMS samples per bit or held level (clock period Tc = clock-samples/fs)
    #[arg(value_name = "M", long, default_value_t = 1)]
    pub clock_samples: usize,
    /// PRMS number of discrete levels (default: continuous uniform levels)
    #[arg(value_name = "L", long)]
    pub levels: Option<usize>,
    /// Largest |r| over all experiments and channels, offsets excluded
    #[arg(value_name = "A", long, default_value_t = 1.0)]
    pub peak: f64,
    /// Number of channels (inputs of the experiment set)
    #[arg(value_name = "n", long, default_value_t = 1)]
    pub channels: usize,
    /// Direction matrix: identity, hadamard, or rows "1,1;1,-1" (columns are experiments)
    #[arg(value_name = "DIRS", long, default_value = "identity")]
    pub directions: String,
    /// One experiment whose channels excite interleaved line sets (multisines only)
    #[arg(long, conflicts_with = "directions")]
    pub zipper: bool,
    /// Channel names (default r1,r2,...)
    #[arg(value_name = "NAMES", long)]
    pub names: Option<String>,
    /// Operating-point offsets per channel, added to the written samples (eq. 4.5)
    #[arg(value_name = "VALUES", long)]
    pub offset: Option<String>,
    /// Seed of every random choice
    #[arg(value_name = "SEED", long, default_value_t = 0)]
    pub seed: u64,
    /// Output stem: writes STEM.json, STEM.csv or STEM-dE.csv, STEM.svg
    #[arg(value_name = "STEM", short, long)]
    pub out: PathBuf,
    /// Write the experiment CSVs gzip-compressed (.csv.gz)
    #[arg(long)]
    pub gzip: bool,
    /// Also write STEM.svg (one period and its amplitude spectrum)
    #[arg(long)]
    pub plot: bool,
}

fn samples_per_period(a: &Args) -> Result<usize> {
    if let Some(n) = a.period_samples {
        return Ok(n);
    }
    if let Some(t) = a.period_s {
        let n = t * a.fs;
        if !(n.is_finite() && n >= 1.0) || (n - n.round()).abs() > 1e-9 * n.max(1.0) {
            return Err(Error::usage(format!(
                "--period-s {t} at --fs {} gives {n} samples, not a whole number",
                show(a.fs)
            )));
        }
        return Ok(n.round() as usize);
    }
    match a.kind {
        Kind::Prbs if a.order <= 24 => Ok(a.clock_samples * ((1usize << a.order) - 1)),
        Kind::Prbs => Err(Error::usage(format!("PRBS order must lie in 2..=24, not {}", a.order))),
        _ => Err(Error::usage("give the period with --period-samples or --period-s")),
    }
}

fn directions(text: &str, n: usize) -> Result<DMatrix<f64>> {
    match text {
        "identity" => Ok(DMatrix::identity(n, n)),
        "hadamard" => signal::hadamard(n),
        _ => {
            let rows: Vec<Vec<f64>> =
                text.split(';').map(|r| common::numbers("--directions", r)).collect::<Result<_>>()?;
            let ncol = rows[0].len();
            if rows.iter().any(|r| r.len() != ncol) {
                return Err(Error::usage(format!("--directions '{text}': rows of unequal length")));
            }
            if rows.len() != n {
                return Err(Error::usage(format!(
                    "--directions '{text}' has {} rows but --channels is {n}",
                    rows.len()
                )));
            }
            Ok(DMatrix::from_fn(n, ncol, |i, j| rows[i][j]))
        }
    }
}

fn profile(a: &Args) -> Result<(Profile, String)> {
    match &a.profile_csv {
        Some(path) => {
            let table = read_table(path)?;
            let f = table.column("freq_hz")?;
            let amp = table.column("amplitude")?;
            if let Some(i) = (1..f.len()).find(|&i| f[i] <= f[i - 1]) {
                return Err(Error::data(format!(
                    "{}: line {}, column 'freq_hz': frequencies must increase",
                    path.display(),
                    i + 2
                )));
            }
            if let Some(i) = amp.iter().position(|&v| v <= 0.0) {
                return Err(Error::data(format!(
                    "{}: line {}, column 'amplitude': amplitudes must be positive",
                    path.display(),
                    i + 2
                )));
            }
            let points = f.iter().copied().zip(amp.iter().copied()).collect();
            Ok((Profile::Table(points), format!("table:{}", path.display())))
        }
        None => Ok((Profile::parse(&a.profile)?, a.profile.clone())),
    }
}

/// Build the library request from the arguments.
fn spec(a: &Args) -> Result<(SignalSpec, String)> {
    let n = samples_per_period(a)?;
    let nch = a.channels;
    if nch == 0 {
        return Err(Error::usage("--channels must be at least 1"));
    }
    let names: Vec<String> = match &a.names {
        Some(s) => s.split(',').map(|x| x.trim().to_string()).collect(),
        None => (1..=nch).map(|i| format!("r{i}")).collect(),
    };
    if names.len() != nch {
        return Err(Error::usage(format!("--names lists {} names for {nch} channels", names.len())));
    }
    let offsets = match &a.offset {
        Some(s) => common::numbers("--offset", s)?,
        None => vec![0.0; nch],
    };
    if offsets.len() != nch {
        return Err(Error::usage(format!("--offset lists {} values for {nch} channels", offsets.len())));
    }
    let (prof, prof_text) = profile(a)?;
    let band = a.band.as_deref().map(|b| common::band("--band", b)).transpose()?;
    let excitation = match a.kind {
        Kind::Multisine => Excitation::Multisine {
            lines_hz: lines::parse_list(
                a.lines.as_deref().ok_or_else(|| Error::usage("a multisine needs --lines"))?,
            )?,
            line_set: match a.line_set {
                LineSetChoice::Full => LineSet::Full,
                LineSetChoice::Odd => LineSet::Odd,
                LineSetChoice::RandomOdd => LineSet::RandomOdd { group: a.group },
            },
            phases: match a.phases {
                PhaseChoice::Schroeder => Phases::Schroeder,
                PhaseChoice::Random => Phases::Random,
            },
            profile: prof,
            crest_iterations: a.crest_iterations,
        },
        Kind::SweptSine => {
            let (f_start_hz, f_stop_hz) =
                band.ok_or_else(|| Error::usage("a swept sine needs --band F1:F2"))?;
            Excitation::SweptSine { f_start_hz, f_stop_hz }
        }
        Kind::Prbs => Excitation::Prbs { order: a.order, clock_samples: a.clock_samples, band_hz: band },
        Kind::Prms => Excitation::Prms { clock_samples: a.clock_samples, levels: a.levels, band_hz: band },
    };
    if a.kind != Kind::Multisine && a.lines.is_some() {
        return Err(Error::usage("--lines applies to multisines; use --band for the other kinds"));
    }
    let layout = if a.zipper { Layout::Zipper } else { Layout::Directions(directions(&a.directions, nch)?) };
    Ok((
        SignalSpec {
            excitation,
            fs_hz: a.fs,
            samples_per_period: n,
            periods: a.periods,
            names,
            offsets,
            layout,
            peak: a.peak,
            seed: a.seed,
        },
        prof_text,
    ))
}

pub fn run(a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let (spec, profile_text) = spec(&a)?;
    let sig = signal::design(&spec)?;
    for w in &sig.warnings {
        ctx.say(format!("frfkit: warning: {w}"));
    }
    let ne = sig.n_experiments();
    let ext = if a.gzip { ".csv.gz" } else { ".csv" };
    let csv_paths: Vec<PathBuf> = (0..ne)
        .map(|e| {
            if ne == 1 {
                common::with_suffix(&a.out, ext)
            } else {
                common::with_suffix(&a.out, &format!("-d{}{ext}", e + 1))
            }
        })
        .collect();
    let files: Vec<String> = csv_paths
        .iter()
        .map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default())
        .collect();
    let inputs: Vec<&std::path::Path> = a.profile_csv.iter().map(|p| p.as_path()).collect();
    let file = Envelope::new(
        sig.to_file(matches!(spec.excitation, Excitation::Multisine { .. }).then_some(profile_text), &files),
        Some(ctx.provenance(&inputs)?),
    );

    let mut set = OutputSet::new();
    let names: Vec<String> = sig.channels.iter().map(|c| c.name.clone()).collect();
    for (e, path) in csv_paths.iter().enumerate() {
        let data = sig.experiment(e);
        let cols: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
        write_experiment(&mut set, path, spec.fs_hz, 0.0, &names, &cols)?;
    }
    common::write_json(&mut set, &common::with_suffix(&a.out, ".json"), &file)?;
    if a.plot {
        // one trace per distinct base waveform (direction designs share one)
        let mut picked: Vec<(&signal::ChannelDesign, Vec<usize>)> = Vec::new();
        for c in &sig.channels {
            if !picked.iter().any(|(k, _)| k.waveform == c.waveform) {
                let own = sig
                    .harmonics
                    .iter()
                    .zip(&c.amplitude)
                    .filter(|(_, a)| **a > 0.0)
                    .map(|(k, _)| *k)
                    .collect();
                picked.push((c, own));
            }
        }
        let shared = picked.len() == 1 && sig.channels.len() > 1;
        let chans: Vec<Channel> = picked
            .iter()
            .map(|(c, l)| Channel {
                label: if shared { "base signal s(t)" } else { &c.name },
                period: &c.waveform,
                lines: l,
            })
            .collect();
        let title = format!(
            "{} · fs = {} Hz · N = {} · {} lines",
            spec.excitation.kind_name(),
            show(spec.fs_hz),
            spec.samples_per_period,
            sig.harmonics.len()
        );
        let svg = signal_svg(&title, spec.fs_hz, &chans)?;
        set.write_bytes(&common::with_suffix(&a.out, ".svg"), svg.as_bytes())?;
    }
    report(ctx, &sig);
    common::commit(ctx, set)?;
    Ok(())
}

fn report(ctx: &Context, sig: &signal::Signal) {
    let g = sig.grid();
    ctx.say(format!(
        "{}: fs = {} Hz, N = {} samples ({} s), {} period(s), {} line(s) from {} to {} Hz, {} experiment(s)",
        sig.spec.excitation.kind_name(),
        show(g.fs_hz),
        g.samples_per_period,
        show(g.samples_per_period as f64 / g.fs_hz),
        sig.spec.periods,
        sig.harmonics.len(),
        show(g.freq_hz(sig.harmonics[0])),
        show(g.freq_hz(*sig.harmonics.last().expect("at least one line"))),
        sig.n_experiments()
    ));
    if !sig.detection.is_empty() {
        ctx.say(format!("detection lines (unexcited): {}", sig.detection.len()));
    }
    for c in &sig.channels {
        let m = &c.metrics;
        ctx.say(format!(
            "{}: peak {:.4}, rms {:.4}, crest factor {:.3} (in-band Cr, eq. 3.24: {:.3}), time factor {:.3}, in-band power {:.2} %",
            c.name,
            m.peak,
            m.rms,
            m.crest_factor,
            m.crest_factor_effective,
            m.time_factor,
            100.0 * m.power_ratio
        ));
        if let Some(r) = c.crest {
            ctx.say(format!(
                "{}: crest-factor minimisation: {:.3} -> {:.3} in {} iterations",
                c.name, r.before, r.after, r.iterations
            ));
        }
    }
}
