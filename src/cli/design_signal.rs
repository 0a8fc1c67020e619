//! `frfkit design-signal`: write an excitation (CSV per experiment + signal JSON + SVG).

use super::common::{self, Context};
use super::error::CliResult;
use clap::ValueEnum;
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::envelope::Envelope;
use frfkit::signal::lines::{self, LineSet};
use frfkit::signal::profile::Profile;
use frfkit::signal::{self, Directions, Excitation, Layout, Period, Phases, SignalSpec};
use frfkit::{Error, Result};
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
    /// Multisine lines in Hz, MATLAB-like: "0.1:0.1:1.5,2:15" (each on the grid k·fs/N), or by
    /// DFT bin: "bins:1:2:199"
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

fn directions(text: &str) -> Result<Directions> {
    Ok(match text {
        "identity" => Directions::Identity,
        "hadamard" => Directions::Hadamard,
        _ => Directions::Rows(
            text.split(';').map(|r| common::numbers("--directions", r)).collect::<Result<_>>()?,
        ),
    })
}

impl Args {
    /// The library request, and the amplitude profile as the user gave it (for the file).
    fn request(&self) -> Result<(SignalSpec, String)> {
        let nch = self.channels;
        if nch == 0 {
            return Err(Error::usage("--channels must be at least 1"));
        }
        let names: Vec<String> = match &self.names {
            Some(s) => s.split(',').map(|x| x.trim().to_string()).collect(),
            None => (1..=nch).map(|i| format!("r{i}")).collect(),
        };
        if names.len() != nch {
            return Err(Error::usage(format!("--names lists {} names for {nch} channels", names.len())));
        }
        let offsets = match &self.offset {
            Some(s) => common::numbers("--offset", s)?,
            None => vec![0.0; nch],
        };
        if offsets.len() != nch {
            return Err(Error::usage(format!("--offset lists {} values for {nch} channels", offsets.len())));
        }
        let (profile, profile_text) = match &self.profile_csv {
            Some(path) => (Profile::read_table(path)?, format!("table:{}", path.display())),
            None => (Profile::parse(&self.profile)?, self.profile.clone()),
        };
        let band = self.band.as_deref().map(|b| common::band("--band", b)).transpose()?;
        let excitation = match self.kind {
            Kind::Multisine => Excitation::Multisine {
                lines: lines::Lines::parse(
                    self.lines.as_deref().ok_or_else(|| Error::usage("a multisine needs --lines"))?,
                )
                .map_err(|e| e.with_field("lines"))?,
                line_set: match self.line_set {
                    LineSetChoice::Full => LineSet::Full,
                    LineSetChoice::Odd => LineSet::Odd,
                    LineSetChoice::RandomOdd => LineSet::RandomOdd { group: self.group },
                },
                phases: match self.phases {
                    PhaseChoice::Schroeder => Phases::Schroeder,
                    PhaseChoice::Random => Phases::Random,
                },
                profile,
                crest_iterations: self.crest_iterations,
            },
            Kind::SweptSine => {
                let (f_start_hz, f_stop_hz) =
                    band.ok_or_else(|| Error::usage("a swept sine needs --band F1:F2"))?;
                Excitation::SweptSine { f_start_hz, f_stop_hz }
            }
            Kind::Prbs => {
                Excitation::Prbs { order: self.order, clock_samples: self.clock_samples, band_hz: band }
            }
            Kind::Prms => {
                Excitation::Prms { clock_samples: self.clock_samples, levels: self.levels, band_hz: band }
            }
        };
        if self.kind != Kind::Multisine && self.lines.is_some() {
            return Err(Error::usage("--lines applies to multisines; use --band for the other kinds"));
        }
        let period = match (self.period_samples, self.period_s) {
            (Some(n), _) => Some(Period::Samples(n)),
            (None, Some(t)) => Some(Period::Seconds(t)),
            (None, None) => None,
        };
        let layout = if self.zipper {
            Layout::Zipper
        } else {
            Layout::Directions(directions(&self.directions)?.matrix(nch)?)
        };
        let spec = SignalSpec {
            samples_per_period: signal::period_samples(period, self.fs, &excitation)?,
            excitation,
            fs_hz: self.fs,
            periods: self.periods,
            names,
            offsets,
            layout,
            peak: self.peak,
            seed: self.seed,
        };
        Ok((spec, profile_text))
    }
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    let (spec, profile_text) = a.request()?;
    let sig = signal::design(&spec)?;
    let ne = sig.n_experiments();
    let ext = if a.gzip { ".csv.gz" } else { ".csv" };
    let csv_paths: Vec<PathBuf> = (0..ne)
        .map(|e| {
            let suffix = if ne == 1 { ext.to_string() } else { format!("-d{}{ext}", e + 1) };
            common::with_suffix(&a.out, &suffix)
        })
        .collect();
    let files: Vec<String> = csv_paths.iter().map(|p| common::file_name(p)).collect();
    let profile = matches!(spec.excitation, Excitation::Multisine { .. }).then_some(profile_text);
    let inputs: Vec<&std::path::Path> = a.profile_csv.iter().map(|p| p.as_path()).collect();
    let file = Envelope::new(sig.to_file(profile, &files), Some(ctx.provenance(&inputs)?));
    let mut set = OutputSet::new();
    let names: Vec<String> = sig.channels.iter().map(|c| c.name.clone()).collect();
    for (e, path) in csv_paths.iter().enumerate() {
        let data = sig.experiment(e);
        let cols: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
        write_experiment(&mut set, path, spec.fs_hz, 0.0, &names, &cols, ctx.gzip_level)?;
    }
    common::write_json(&mut set, &common::with_suffix(&a.out, ".json"), &file)?;
    if a.plot {
        set.write_bytes(&common::with_suffix(&a.out, ".svg"), sig.figure()?.as_bytes())?;
    }
    ctx.notes(&sig.notes());
    ctx.values(sig.values());
    common::commit(ctx, set)?;
    Ok(())
}
