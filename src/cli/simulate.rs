//! `frfkit simulate`: run a plant model (optionally in a loop with a controller) on a
//! reference CSV and write the experiment CSV.

use super::common::{self, Context};
use super::error::CliResult;
use clap::ValueEnum;
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::experiment::read_experiment_with;
use frfkit::io::signal_file::SignalFile;
use frfkit::lti::StateSpace;
use frfkit::sim::{self, SignalInfo, SimConfig, SimRequest, StartAt};
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StartChoice {
    /// All states zero: the record starts with a transient
    Zero,
    /// Periodic steady state of the reference period (needs --signal): no transient
    Periodic,
}

/// Simulate an identification experiment: open loop (u = r) or closed loop (u = C(r − y_meas)).
///
/// Continuous models are discretised by zero-order hold at the data rate; discrete models must
/// have the data's sample time. The reference CSV holds absolute values: plant inputs in open
/// loop, output set-points in closed loop (one column each, besides `t`). Writes an experiment
/// CSV with columns t, the reference columns, the plant inputs and the plant outputs (named
/// from the models); with --true-frf the plant's exact FRF at the signal's lines.
///
/// With --variator instead of --plant: the nonlinear CMM variator (eq. 6.1 with eqs. 2.4–2.5)
/// driven by pressure deviations (reference columns dpp, dps \[Pa\]) around the equilibrium at
/// --rs, or an equilibrium experiment (--equilibrium). Writes t, the reference columns,
/// pp, ps \[Pa\], Np, Ns \[rpm\], Fp, Fs \[N\], xs \[m\], rs.
///
/// Examples:
///   frfkit simulate --plant g.json --reference sig.csv --noise 0.005 --seed 1 -o exp.csv
///   frfkit simulate --plant hyd.json --controller pi.json --reference hyd-d1.csv \
///       --signal hyd.json --op y1=7,y2=15 --noise y1=0.01,y2=0.01 -o exp-d1.csv --plot
///   frfkit simulate --variator params.json --kappa kappa.json --sigma 0.5=0.004,1.9=0.013 \
///       --np 2000 --rs 1.0 --pp 20e5 --reference var-d1.csv --signal var.json \
///       --start periodic --noise xs=2e-6,rs=1e-4 -o var-rs1.0-d1.csv
///   frfkit simulate --variator params.json --kappa kappa.json --sigma 0.004 --np 2000 \
///       --ps 10e5 --equilibrium 0.45:2:100 --hold-s 15 --fs 20 --noise Np=0.4,Ns=0.3 -o eq.csv
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Plant model (frfkit/model@1)
    #[arg(value_name = "FILE", long, required_unless_present = "variator", conflicts_with = "variator")]
    pub plant: Option<PathBuf>,
    /// Controller closing the loop u = C(r − y_meas): frfkit/model@1, controller@1 or discrete-controller@2
    #[arg(value_name = "FILE", long)]
    pub controller: Option<PathBuf>,
    /// Reference CSV (e.g. from design-signal)
    #[arg(value_name = "FILE", long, required_unless_present = "equilibrium")]
    pub reference: Option<PathBuf>,
    /// Sample rate in Hz when the reference has no `t` column
    #[arg(value_name = "HZ", long)]
    pub fs: Option<f64>,
    /// Signal JSON of the reference: its period (for --start periodic) and lines (for --true-frf)
    #[arg(value_name = "FILE", long)]
    pub signal: Option<PathBuf>,
    /// Output measurement noise std per output: NAME=SD[,NAME=SD...] or one SD for all
    #[arg(value_name = "SPEC", long)]
    pub noise: Option<String>,
    /// Input measurement noise std per logged input (not fed to the plant)
    #[arg(value_name = "SPEC", long)]
    pub input_noise: Option<String>,
    /// Seed of the noise streams
    #[arg(value_name = "SEED", long, default_value_t = 0)]
    pub seed: u64,
    /// Operating point: NAME=VALUE for plant inputs and outputs (logged values are op + δ)
    #[arg(value_name = "SPEC", long)]
    pub op: Option<String>,
    /// Initial state
    #[arg(long, value_enum, default_value = "zero")]
    pub start: StartChoice,
    /// Static output nonlinearity δy + c·δy³ per output: NAME=C[,NAME=C...] or one C for all
    #[arg(long, value_name = "SPEC")]
    pub output_cubic: Option<String>,
    /// Experiment CSV to write (.csv or .csv.gz)
    #[arg(value_name = "FILE", short, long)]
    pub out: PathBuf,
    /// Also write the plant's exact FRF (frfkit/frf@1) at the signal's lines (needs --signal)
    #[arg(value_name = "FILE", long)]
    pub true_frf: Option<PathBuf>,
    /// Also write SVGs beside the outputs (time series; Bode of the true FRF)
    #[arg(long)]
    pub plot: bool,
    /// Variator parameters (frfkit/variator-params@1): simulate the CMM variator instead of --plant
    #[arg(value_name = "FILE", long, help_heading = "Variator")]
    pub variator: Option<PathBuf>,
    /// Thrust-ratio curve κ(r_s) of the simulated variator (frfkit/kappa@1 or frfkit/variator@1)
    #[arg(value_name = "FILE", long, requires = "variator", help_heading = "Variator")]
    pub kappa: Option<PathBuf>,
    /// σ_CMM(r_s): R=SIGMA[,R=SIGMA...] (linear between ratios, constant beyond) or one SIGMA
    #[arg(value_name = "SPEC", long, requires = "variator", help_heading = "Variator")]
    pub sigma: Option<String>,
    /// Primary speed N_p \[rpm\] (constant)
    #[arg(value_name = "RPM", long, requires = "variator", help_heading = "Variator")]
    pub np: Option<f64>,
    /// Speed ratio of the operating point (the equilibrium the pressure deviations act around)
    #[arg(value_name = "R", long, requires = "variator", help_heading = "Variator")]
    pub rs: Option<f64>,
    /// Primary pressure of the operating point \[Pa\] (the secondary one is solved for)
    #[arg(value_name = "PA", long, requires = "variator", conflicts_with = "ps", help_heading = "Variator")]
    pub pp: Option<f64>,
    /// Secondary pressure of the operating point or of the equilibrium experiment \[Pa\]
    #[arg(value_name = "PA", long, requires = "variator", help_heading = "Variator")]
    pub ps: Option<f64>,
    /// Equilibrium experiment: step the primary pressure through the equilibria of ratios
    /// R1:R2:N at constant --ps, each held --hold-s
    #[arg(
        value_name = "R1:R2:N",
        long,
        requires = "variator",
        conflicts_with = "reference",
        help_heading = "Variator"
    )]
    pub equilibrium: Option<String>,
    /// Seconds each equilibrium step is held
    #[arg(value_name = "S", long, default_value_t = 15.0, help_heading = "Variator")]
    pub hold_s: f64,
    /// RK4 steps per sample
    #[arg(value_name = "N", long, default_value_t = 4, help_heading = "Variator")]
    pub substeps: usize,
}

impl Args {
    /// The stage request, the per-channel values resolved against the plant's names.
    fn request(&self, plant: &StateSpace, signal: Option<SignalInfo>) -> Result<SimRequest> {
        let (nu, ny) = (plant.n_inputs(), plant.n_outputs());
        let mut config = SimConfig::noise_free(nu, ny);
        config.seed = self.seed;
        if let Some(s) = &self.noise {
            config.output_noise_std = common::assignments("--noise", s, &plant.outputs, 0.0)?;
        }
        if let Some(s) = &self.input_noise {
            config.input_noise_std = common::assignments("--input-noise", s, &plant.inputs, 0.0)?;
        }
        if let Some(s) = &self.op {
            let all: Vec<String> = plant.inputs.iter().chain(&plant.outputs).cloned().collect();
            let v = common::assignments("--op", s, &all, 0.0)?;
            config.u_offset = v[..nu].to_vec();
            config.y_offset = v[nu..].to_vec();
        }
        if let Some(spec) = &self.output_cubic {
            config.output_cubic = common::assignments("--output-cubic", spec, &plant.outputs, 0.0)?;
        }
        let shown = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
        Ok(SimRequest {
            config,
            start: match self.start {
                StartChoice::Zero => StartAt::Zero,
                StartChoice::Periodic => StartAt::Periodic,
            },
            signal,
            true_frf: self.true_frf.is_some(),
            plot: self.plot,
            plant_source: shown(&self.plant),
            controller_source: shown(&self.controller),
            reference_source: shown(&self.reference),
        })
    }
}

/// The parts of a signal file a simulation uses.
pub fn signal_info(path: &Path) -> Result<SignalInfo> {
    let s = SignalFile::read(path)?;
    Ok(SignalInfo {
        fs_hz: s.fs_hz,
        samples_per_period: s.samples_per_period,
        lines_hz: s.lines.freq_hz,
        source: path.display().to_string(),
    })
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    let (Some(plant_path), Some(reference_path)) = (&a.plant, &a.reference) else {
        return Err(Error::usage("simulate needs --plant and --reference (or --variator)").into());
    };
    let plant = StateSpace::read(plant_path)?;
    let controller = a
        .controller
        .as_deref()
        .map(|p| frfkit::control::AnyController::read(p)?.delayed().map_err(|e| e.context(p.display())))
        .transpose()?;
    let reference = read_experiment_with(reference_path, a.fs, &ctx.read)?;
    let signal = a.signal.as_deref().map(signal_info).transpose()?;
    let out = sim::run(&a.request(&plant, signal)?, &plant, controller.as_ref(), &reference)?;
    let mut set = OutputSet::new();
    let cols: Vec<&[f64]> = out.columns.iter().map(Vec::as_slice).collect();
    write_experiment(&mut set, &a.out, out.fs_hz, out.t0, &out.names, &cols, ctx.gzip_level)?;
    let mut inputs: Vec<&Path> = vec![plant_path];
    inputs.extend(a.controller.as_deref());
    inputs.push(reference_path);
    inputs.extend(a.signal.as_deref());
    if let (Some(path), Some(frf)) = (&a.true_frf, &out.true_frf) {
        common::write_json(&mut set, path, &frf.to_envelope(ctx.provenance(&inputs)?))?;
        if let Some(svg) = &out.true_frf_figure {
            set.write_bytes(&common::svg_beside(path), svg.as_bytes())?;
        }
    }
    if let Some(svg) = &out.figure {
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    ctx.notes(&out.notes);
    ctx.values(frfkit::stage::series_values(&out.names, &out.columns));
    common::commit(ctx, set)?;
    Ok(())
}
