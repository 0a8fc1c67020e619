//! `frfkit model ...`: utilities on model files (frequency response, discretisation, step
//! response), all through `frfkit::lti`.

use super::common::{self, Context};
use super::error::CliResult;
use clap::{Subcommand, ValueEnum};
use frfkit::frf::{self, BodeRequest, Frequencies, Frf};
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::envelope::Envelope;
use frfkit::lti::{Method, MethodKind, StateSpace};
use frfkit::sim::{self, StepRequest};
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

/// Model utilities: frequency response, discretisation and its inverse, step response.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: ModelCommand,
}

#[derive(Subcommand, Debug)]
pub enum ModelCommand {
    Bode(BodeArgs),
    Discretize(DiscretizeArgs),
    D2c(D2cArgs),
    Step(StepArgs),
}

/// Frequency response of a model, written as an FRF (frfkit/frf@1).
///
/// Models and measurements then compare with the same tools (e.g. estimate-frf --overlay).
///
/// Examples:
///   frfkit model bode g.json --lines 0.1:0.1:0.5,0.7:0.2:1.9 -o g.frf.json
///   frfkit model bode g.json --fmin 0.01 --fmax 100 --points 400 -o g.frf.json --plot
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct BodeArgs {
    /// Model (frfkit/model@1)
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// Frequencies in Hz (list syntax, e.g. 0.1:0.1:1.5,2:15)
    #[arg(long, value_name = "LIST", conflicts_with_all = ["fmin", "fmax", "lines_of"])]
    pub lines: Option<String>,
    /// Use the lines of this FRF file
    #[arg(long, value_name = "FRF", conflicts_with_all = ["fmin", "fmax"])]
    pub lines_of: Option<PathBuf>,
    /// Lowest frequency of a log-spaced grid in Hz
    #[arg(long, value_name = "HZ", requires = "fmax")]
    pub fmin: Option<f64>,
    /// Highest frequency of a log-spaced grid in Hz
    #[arg(long, value_name = "HZ", requires = "fmin")]
    pub fmax: Option<f64>,
    /// Points of the log-spaced grid
    #[arg(long, value_name = "N", default_value_t = 200)]
    pub points: usize,
    /// FRF to write (frfkit/frf@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the Bode plot beside OUT (.svg)
    #[arg(long)]
    pub plot: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum C2dChoice {
    /// zero-order hold (exact for piecewise-constant inputs)
    Zoh,
    /// first-order (triangle) hold (exact for piecewise-linear inputs)
    Foh,
    /// bilinear transform, optionally prewarped (--prewarp)
    Tustin,
}

/// Discretise a continuous model (c2d).
///
/// Examples:
///   frfkit model discretize g.json --fs 1000 -o gd.json
///   frfkit model discretize c.json --fs 1000 --method tustin --prewarp 12 -o cd.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct DiscretizeArgs {
    /// Continuous model (frfkit/model@1)
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// Sample rate in Hz
    #[arg(long, value_name = "HZ")]
    pub fs: f64,
    /// Hold equivalent or transform
    #[arg(long, value_enum, default_value = "zoh")]
    pub method: C2dChoice,
    /// Tustin prewarp frequency in Hz: the response at this frequency is kept exactly
    #[arg(long, value_name = "HZ")]
    pub prewarp: Option<f64>,
    /// Discrete model to write (frfkit/model@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum D2cChoice {
    /// inverse zero-order hold (matrix logarithm; no poles on the negative real axis)
    Zoh,
    /// inverse bilinear transform
    Tustin,
}

/// Convert a discrete model to continuous time (d2c), the inverse of `model discretize`.
///
/// Example:
///   frfkit model d2c hyd.json --method zoh -o hyd-c.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct D2cArgs {
    /// Discrete model (frfkit/model@1)
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// Inverse of which discretisation
    #[arg(long, value_enum, default_value = "zoh")]
    pub method: D2cChoice,
    /// Continuous model to write (frfkit/model@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
}

/// Unit-step responses of a model: a CSV, and an SVG grid with --plot.
///
/// One column per output/input pair besides t, named OUTPUT/INPUT (e.g. pp/up); the SVG has
/// a panel per pair (rows outputs, columns inputs).
///
/// Discrete models are stepped at their sample time; continuous ones are sampled exactly
/// (zero-order hold of the step) at --fs, by default 1000 samples over the span. The default
/// span shows the whole transient (8 times the slowest time constant).
///
/// Example:
///   frfkit model step hyd.json --t-end 2 -o hyd-step.csv --plot
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct StepArgs {
    /// Model (frfkit/model@1)
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// Length of the response in seconds
    #[arg(long, value_name = "S")]
    pub t_end: Option<f64>,
    /// Sample rate in Hz for a continuous model
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Step-response CSV to write
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the SVG beside OUT
    #[arg(long)]
    pub plot: bool,
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    match a.command {
        ModelCommand::Bode(a) => bode(a, ctx),
        ModelCommand::Discretize(a) => discretize(a, ctx),
        ModelCommand::D2c(a) => d2c(a, ctx),
        ModelCommand::Step(a) => step(a, ctx),
    }
}

fn positive(option: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(Error::usage(format!("{option} {v} must be positive"))) }
}

fn bode(a: BodeArgs, ctx: &Context) -> CliResult<()> {
    let model = StateSpace::read(&a.model)?;
    let mut inputs: Vec<&Path> = vec![&a.model];
    let frequencies = match (&a.lines, &a.lines_of, a.fmin, a.fmax) {
        (Some(list), _, _, _) => {
            Frequencies::Lines(frfkit::signal::lines::parse_list(list).map_err(|e| e.context("--lines"))?)
        }
        (None, Some(path), _, _) => {
            inputs.push(path);
            Frequencies::Lines(Frf::read(path)?.freq_hz)
        }
        (None, None, Some(lo), Some(hi)) => Frequencies::Log { lo, hi, points: a.points },
        _ => {
            return Err(Error::usage("give the frequencies: --lines, --lines-of or --fmin and --fmax").into());
        }
    };
    let req = BodeRequest { frequencies, plot: a.plot, source: a.model.display().to_string() };
    let out = frf::bode(&req, &model)?;
    ctx.values(out.frf.values());
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &out.frf.to_envelope(ctx.provenance(&inputs)?))?;
    if let Some(svg) = &out.figure {
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    common::commit(ctx, set)?;
    Ok(())
}

fn write_model(
    ctx: &Context,
    out: &Path,
    model: &StateSpace,
    description: String,
    input: &Path,
) -> CliResult<()> {
    ctx.values(model.values());
    let file = Envelope::new(model.to_file(Some(description)), Some(ctx.provenance(&[input])?));
    let mut set = OutputSet::new();
    common::write_json(&mut set, out, &file)?;
    common::commit(ctx, set)?;
    Ok(())
}

fn discretize(a: DiscretizeArgs, ctx: &Context) -> CliResult<()> {
    let model = StateSpace::read(&a.model)?;
    if a.prewarp.is_some() && a.method != C2dChoice::Tustin {
        return Err(Error::usage("--prewarp is for --method tustin").into());
    }
    let dt = 1.0 / positive("--fs", a.fs)?;
    let kind = match a.method {
        C2dChoice::Zoh => MethodKind::Zoh,
        C2dChoice::Foh => MethodKind::Foh,
        C2dChoice::Tustin => MethodKind::Tustin,
    };
    let method = Method::of_kind(kind, a.prewarp)?;
    let d = model.c2d(dt, method).map_err(|e| e.context(a.model.display()))?;
    let prewarp = a.prewarp.map_or(String::new(), |f| format!(" prewarped at {f} Hz"));
    let description =
        format!("{}{prewarp} discretisation at {} Hz of {}", method.name(), a.fs, a.model.display());
    write_model(ctx, &a.out, &d, description, &a.model)
}

fn d2c(a: D2cArgs, ctx: &Context) -> CliResult<()> {
    let model = StateSpace::read(&a.model)?;
    let method = match a.method {
        D2cChoice::Zoh => Method::Zoh,
        D2cChoice::Tustin => Method::Tustin { prewarp_hz: None },
    };
    let c = model.d2c(method).map_err(|e| e.context(a.model.display()))?;
    let description = format!("continuous ({} inverse) equivalent of {}", method.name(), a.model.display());
    write_model(ctx, &a.out, &c, description, &a.model)
}

fn step(a: StepArgs, ctx: &Context) -> CliResult<()> {
    let model = StateSpace::read(&a.model)?;
    let req =
        StepRequest { t_end: a.t_end, fs_hz: a.fs, plot: a.plot, source: a.model.display().to_string() };
    let out = sim::step(&req, &model)?;
    ctx.values(frfkit::stage::series_values(&out.names, &out.columns));
    let mut set = OutputSet::new();
    let cols: Vec<&[f64]> = out.columns.iter().map(Vec::as_slice).collect();
    write_experiment(&mut set, &a.out, out.fs_hz, 0.0, &out.names, &cols, ctx.gzip_level)?;
    if let Some(svg) = &out.figure {
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    common::commit(ctx, set)?;
    Ok(())
}
