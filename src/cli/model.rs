//! `frfkit model ...`: utilities on model files (frequency response, discretisation, step
//! response), all through `frfkit::lti`.

use super::common::{self, Context};
use clap::{Subcommand, ValueEnum};
use frfkit::frf::{Frf, log_grid};
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::envelope::Envelope;
use frfkit::lti::{Domain, Method, StateSpace};
use frfkit::plot::bode::{Series, Style, bode_svg};
use frfkit::plot::time::{Panel, Trace, time_grid_svg};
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

pub fn run(a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    match a.command {
        ModelCommand::Bode(a) => bode(a, ctx),
        ModelCommand::Discretize(a) => discretize(a, ctx),
        ModelCommand::D2c(a) => d2c(a, ctx),
        ModelCommand::Step(a) => step(a, ctx),
    }
}

fn read_model(path: &Path) -> Result<StateSpace> {
    frfkit::lti::StateSpace::read(path)
}

fn positive(option: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(Error::usage(format!("{option} {v} must be positive"))) }
}

fn bode(a: BodeArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let model = read_model(&a.model)?;
    let mut inputs: Vec<&Path> = vec![&a.model];
    let freq = match (&a.lines, &a.lines_of, a.fmin, a.fmax) {
        (Some(list), _, _, _) => {
            let mut f = frfkit::signal::lines::parse_list(list).map_err(|e| e.context("--lines"))?;
            f.sort_by(f64::total_cmp);
            f
        }
        (None, Some(path), _, _) => {
            inputs.push(path);
            frfkit::frf::Frf::read(path)?.freq_hz
        }
        (None, None, Some(lo), Some(hi)) => {
            log_grid(lo, hi, a.points).map_err(|e| e.context("--fmin/--fmax"))?
        }
        _ => {
            return Err(Error::usage("give the frequencies: --lines, --lines-of or --fmin and --fmax").into());
        }
    };
    if let Domain::Discrete { dt } = model.domain
        && let Some(f) = freq.iter().find(|&&f| f * dt > 0.5 * (1.0 + 1e-12))
    {
        return Err(Error::usage(format!(
            "{f} Hz lies above the Nyquist frequency {} Hz of {}",
            0.5 / dt,
            a.model.display()
        ))
        .into());
    }
    let frf = Frf::from_model(&model, &freq).map_err(|e| e.context(a.model.display()))?;
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &frf.to_envelope(ctx.provenance(&inputs)?))?;
    if a.plot {
        let svg = bode_svg(
            &format!("Frequency response of {}", common::file_name(&a.model)),
            &[Series { label: "model", frf: &frf, style: Style::Line }],
        )?;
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
) -> crate::cli::error::CliResult<()> {
    let file = Envelope::new(model.to_file(Some(description)), Some(ctx.provenance(&[input])?));
    let mut set = OutputSet::new();
    common::write_json(&mut set, out, &file)?;
    common::commit(ctx, set)?;
    Ok(())
}

fn discretize(a: DiscretizeArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let model = read_model(&a.model)?;
    if a.prewarp.is_some() && a.method != C2dChoice::Tustin {
        return Err(Error::usage("--prewarp is for --method tustin").into());
    }
    let dt = 1.0 / positive("--fs", a.fs)?;
    let method = match a.method {
        C2dChoice::Zoh => Method::Zoh,
        C2dChoice::Foh => Method::Foh,
        C2dChoice::Tustin => Method::Tustin { prewarp_hz: a.prewarp },
    };
    let d = model.c2d(dt, method).map_err(|e| e.context(a.model.display()))?;
    let prewarp = a.prewarp.map_or(String::new(), |f| format!(" prewarped at {f} Hz"));
    let description =
        format!("{}{prewarp} discretisation at {} Hz of {}", method.name(), a.fs, a.model.display());
    write_model(ctx, &a.out, &d, description, &a.model)
}

fn d2c(a: D2cArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let model = read_model(&a.model)?;
    let method = match a.method {
        D2cChoice::Zoh => Method::Zoh,
        D2cChoice::Tustin => Method::Tustin { prewarp_hz: None },
    };
    let c = model.d2c(method).map_err(|e| e.context(a.model.display()))?;
    let description = format!("continuous ({} inverse) equivalent of {}", method.name(), a.model.display());
    write_model(ctx, &a.out, &c, description, &a.model)
}

/// Most samples a step response may have.
const MAX_STEP_SAMPLES: usize = 10_000_000;

fn step(a: StepArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let model = read_model(&a.model)?;
    let t_end = match a.t_end {
        Some(t) => positive("--t-end", t)?,
        None => model.response_horizon(),
    };
    let (discrete, fs) = match (model.domain, a.fs) {
        (Domain::Discrete { .. }, Some(_)) => {
            return Err(Error::usage(
                "--fs is for continuous models (a discrete model steps at its own rate)",
            )
            .into());
        }
        (Domain::Discrete { dt }, None) => (model.clone(), 1.0 / dt),
        (Domain::Continuous, fs) => {
            let fs = match fs {
                Some(f) => positive("--fs", f)?,
                None => 1000.0 / t_end,
            };
            (model.c2d(1.0 / fs, Method::Zoh).map_err(|e| e.context(a.model.display()))?, fs)
        }
    };
    let count = (t_end * fs).round() as usize + 1;
    if count > MAX_STEP_SAMPLES {
        return Err(Error::usage(format!(
            "{count} samples ({t_end} s at {fs} Hz) exceed the limit of {MAX_STEP_SAMPLES}: shorten --t-end"
        ))
        .into());
    }
    let s = discrete.step_response(count);
    let (ny, nu) = (model.n_outputs(), model.n_inputs());
    let mut names = Vec::with_capacity(ny * nu);
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(ny * nu);
    for o in 0..ny {
        for i in 0..nu {
            names.push(format!("{}/{}", model.outputs[o], model.inputs[i]));
            cols.push(s.iter().map(|m| m[(o, i)]).collect());
        }
    }
    let mut set = OutputSet::new();
    let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
    write_experiment(&mut set, &a.out, fs, 0.0, &names, &refs)?;
    if a.plot {
        let panels: Vec<(String, Panel)> = (0..ny * nu)
            .map(|k| {
                let (o, i) = (k / nu, k % nu);
                let caption = format!("from {} to {}", model.inputs[i], model.outputs[o]);
                (
                    caption,
                    Panel {
                        y_desc: model.outputs[o].clone(),
                        traces: vec![Trace { label: &names[k], values: &cols[k] }],
                    },
                )
            })
            .collect();
        let svg = time_grid_svg(
            &format!("Step response of {}", common::file_name(&a.model)),
            fs,
            0.0,
            (ny, nu),
            &panels,
        )?;
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    common::commit(ctx, set)?;
    Ok(())
}
