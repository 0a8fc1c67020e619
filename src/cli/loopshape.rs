//! `frfkit loopshape`: controller design on measured FRFs (thesis §4.2, §4.5, §5.2.5, §5.4) and
//! `frfkit loopshape export`: the discrete controller for a real-time target.

use super::common::{self, Context};
use super::error::CliResult;
use clap::{Subcommand, ValueEnum};
use frfkit::control::{ControllerFile, Design};
use frfkit::decouple::file::DecouplingFile;
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::loopshape::{
    self, AnalyseRequest, Compared, Decoupling, DesignRequest, ExportRequest, IntervalRequest,
    TimeDomainRequest, TuningRequest,
};
use frfkit::lti::{Method, StateSpace};
use frfkit::stage::Notes;
use frfkit::uncertainty;
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DiscretizeChoice {
    /// first-order hold (the thesis' choice, §4.5)
    Foh,
    /// zero-order hold
    Zoh,
    /// bilinear transform (with --prewarp)
    Tustin,
}

fn method(choice: DiscretizeChoice, prewarp: Option<f64>) -> Result<Method> {
    match choice {
        DiscretizeChoice::Foh | DiscretizeChoice::Zoh if prewarp.is_some() => {
            Err(Error::usage("--prewarp is for --discretize tustin"))
        }
        DiscretizeChoice::Foh => Ok(Method::Foh),
        DiscretizeChoice::Zoh => Ok(Method::Zoh),
        DiscretizeChoice::Tustin => Ok(Method::Tustin { prewarp_hz: prewarp }),
    }
}

/// Design controllers on measured FRFs: margins, SLC, MIMO closed loop, steps, tuning, export.
///
/// Margins per loop and worst case over all FRFs, sequential loop closing, the full MIMO closed
/// loop, step responses on a model and gain tuning — or export a discrete controller
/// (`frfkit loopshape export`).
///
/// Each --loop I=EXPR puts the controller EXPR on loop I (1-based) of the decoupled plant
/// G_d = T_y·G·T_u (T_u, T_y from --decoupling, else I): L_I = (G_d)_II·C_I at the measured
/// lines, or with --close the equivalent plant of eq. 5.13. Per loop and FRF: every gain and
/// phase crossover (quadratic interpolation in log f between lines, never beyond the band),
/// phase, gain and lower gain margin, ‖S‖∞, ‖T‖∞, modulus and delay margin, the disk margin of
/// skew --skew; then the worst case over the FRFs, printed like Tables 4.1/5.1. With n > 1 also
/// the loop-at-a-time margins (each loop broken, all others closed) and, always, the closed loop
/// K = T_u·diag(C_i)·T_y per FRF: peaks of σ̄(S), σ̄(T), σ̄(KS), σ̄(SG) and the generalised
/// Nyquist verdict on det(I + L).
///
/// Controller blocks (frequencies in Hz): a number (gain), int = 1/s, pi(f) = (s/ω+1)/s,
/// pid(fi,fd,fr), pole(f) = 1/(s+ω), lp1(f), lp2(f,ζ), lead(fz,fp), notch(f,ζz,ζp),
/// tf(b0,b1,…;a0,a1,…), delay(T); multiplied with '*'. With --fs the controller is discretised
/// (--discretize, default foh) and evaluated at z = e^{jωT}.
///
/// Examples:
///   frfkit loopshape g.frf.json --loop 1="2 * pi(0.5) * lp1(20)" -o loops.json --plot
///   frfkit loopshape rs*.frf.json --decoupling dec.json --fs 1000 --close 2 --then 1 \
///       --loop 2="1.15e6 * pole(20) * pole(40) * pi(0.25)" \
///       --loop 1="1e6 * pole(20) * pole(40) * pi(0.25)" \
///       --model nominal.json --step-gains 1=0.5,3 --save-controller k.json -o loops.json --plot
///   frfkit loopshape export k.json --fs 1000 -o k-discrete.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment, args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<LoopshapeCommand>,
    #[command(flatten)]
    pub analyse: AnalyseArgs,
}

#[derive(Subcommand, Debug)]
pub enum LoopshapeCommand {
    /// Export a controller file as a discrete controller: state space, second-order sections, C source
    Export(ExportArgs),
}

#[derive(clap::Args, Debug)]
pub struct AnalyseArgs {
    /// FRFs of the plant (frfkit/frf@1), e.g. one per operating point
    #[arg(value_name = "FRF", required = true)]
    pub frfs: Vec<PathBuf>,
    /// A loop and its controller: I=EXPR (repeatable)
    #[arg(long = "loop", value_name = "I=EXPR", required_unless_present = "controller")]
    pub loops: Vec<String>,
    /// Controller (frfkit/controller@1, model@1 or discrete-controller@2; docs/cli.md "Controllers") instead of --loop/--decoupling/--close
    #[arg(long, value_name = "FILE", conflicts_with_all = ["loops", "decoupling", "close"])]
    pub controller: Option<PathBuf>,
    /// Another controller (any kind, as --controller) to analyse beside this design on the same
    /// FRFs, model and uncertainty (§5.4; repeatable): its margins, closed loop, steps and robust
    /// check in the summary and the file, its steps overlaid in OUT-step.svg, and with --plot
    /// OUT-compare-t.svg, the |T_ij| of all controllers on --model (Figure 5.11)
    #[arg(long, value_name = "FILE")]
    pub compare: Vec<PathBuf>,
    /// Sequential loop closing (§5.2.5): close this loop first (repeatable, in order, also as
    /// `--close 2 --then 1`); every later loop is analysed on the equivalent plant with the loops
    /// closed before it (eq. 5.13)
    #[arg(long, value_name = "I", visible_alias = "then")]
    pub close: Vec<usize>,
    /// Decoupling file (from decouple): its T_u and T_y surround the diagonal controller
    #[arg(long, value_name = "FILE")]
    pub decoupling: Option<PathBuf>,
    /// Loop rate in Hz: evaluate the discretised controllers (default: a controller file's own)
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Discretisation with --fs (and of the controllers in the time domain)
    #[arg(long, value_enum, default_value = "foh")]
    pub discretize: DiscretizeChoice,
    /// Tustin prewarp frequency in Hz
    #[arg(long, value_name = "HZ")]
    pub prewarp: Option<f64>,
    /// Skew σ of the disk margins (0 balanced, 1: 1/‖S‖∞, −1: 1/‖T‖∞)
    #[arg(long, value_name = "SIGMA", default_value_t = 0.0, allow_hyphen_values = true)]
    pub skew: f64,
    /// Margin intervals from the FRF std: sample each FRF's confidence region N times
    #[arg(long, value_name = "N")]
    pub intervals: Option<usize>,
    /// Two-sided level of --intervals
    #[arg(long, value_name = "P", default_value_t = 0.95)]
    pub level: f64,
    /// Seed of the --intervals sampling
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Open-loop poles of the plant in the right half plane (generalised Nyquist P)
    #[arg(long, value_name = "P", default_value_t = 0)]
    pub open_loop_unstable: usize,
    /// Plant poles at s = 0 (added to the controllers' integrators for the Nyquist indentation)
    #[arg(long, value_name = "M", default_value_t = 0)]
    pub plant_integrators: usize,
    /// Nominal model (frfkit/model@1, e.g. from fit): closed-loop step-response matrix
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Length of the step responses in s (default: the closed loop's settling horizon, ≤ 30 s)
    #[arg(long, value_name = "S")]
    pub step_time: Option<f64>,
    /// Overlay step responses with loop I's gain scaled by each factor (Figure 5.6): I=K1,K2,…
    #[arg(long, value_name = "I=K,…", requires = "model")]
    pub step_gains: Option<String>,
    /// Tune the loop gains by eq. 5.15 on --model: n² weights row-major (2×2: w_pp,w_ps,w_sp,w_ss)
    #[arg(long, value_name = "W,…", requires = "model")]
    pub tune_gains: Option<String>,
    /// Tuning constraint: worst-case phase margin over all FRFs at least this, in degrees
    #[arg(long, value_name = "DEG", requires = "tune_gains")]
    pub min_pm: Option<f64>,
    /// Tuning constraint: worst-case ‖S‖∞ over all FRFs at most this, in dB
    #[arg(long, value_name = "DB", requires = "tune_gains")]
    pub max_ms: Option<f64>,
    /// Uncertainty model (frfkit/uncertainty@1, from `frfkit uncertainty`): add its robust-stability test
    #[arg(long, value_name = "FILE")]
    pub uncertainty: Option<PathBuf>,
    /// Also write the closed-loop FRFs per input FRF: OUT-cl/NAME-{S,T,KS,SG}.json (frfkit/frf@1)
    #[arg(long)]
    pub closed_loop_frfs: bool,
    /// Write the design as a controller file (frfkit/controller@1; the tuned one with --tune-gains)
    #[arg(long, value_name = "FILE")]
    pub save_controller: Option<PathBuf>,
    /// Analysis to write (frfkit/loopshape@1)
    #[arg(short, long, value_name = "FILE", required = true)]
    pub out: Option<PathBuf>,
    /// Also write OUT-loopI.svg (Bode of L with its margins marked), OUT-loopI-nyquist.svg, OUT-loopI-st.svg (|S|, |T|),
    /// OUT-t.svg (|T_ij| grid), OUT-det.svg (det(I + L)) and with --model OUT-step.svg
    #[arg(long)]
    pub plot: bool,
}

/// Export a controller file as a discrete controller for a real-time target.
///
/// Writes OUT (frfkit/discrete-controller@2: per loop the discrete state space and second-order
/// sections [b0, b1, b2, 1, a1, a2], the whole MIMO controller e → u as one state-space model)
/// and beside it OUT.c and OUT.h: a dependency-free C99 implementation (transposed direct form II
/// sections between the static T_y and T_u) with NAME_reset(state) and NAME_step(state, e, u),
/// coefficients with 17 significant digits.
///
/// Example:
///   frfkit loopshape export k.json --fs 1000 --discretize foh -o k-1khz.json
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct ExportArgs {
    /// Controller (frfkit/controller@1, or a full controller: model@1 / discrete-controller@2)
    #[arg(value_name = "CONTROLLER")]
    pub controller: PathBuf,
    /// Loop rate in Hz (default: the file's discretisation)
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Discretisation (default: the file's, else foh)
    #[arg(long, value_enum)]
    pub discretize: Option<DiscretizeChoice>,
    /// Tustin prewarp frequency in Hz
    #[arg(long, value_name = "HZ")]
    pub prewarp: Option<f64>,
    /// C identifier prefix (default: the output's file stem, sanitised)
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
    /// Discrete controller to write (frfkit/discrete-controller@2); OUT.c and OUT.h beside
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    match a.command {
        Some(LoopshapeCommand::Export(e)) => export(e, ctx),
        None => analyse(a.analyse, ctx),
    }
}

fn parse_loop(spec: &str) -> Result<(usize, String)> {
    let (i, expr) = spec
        .split_once('=')
        .ok_or_else(|| Error::usage(format!("--loop '{spec}': expected I=EXPR, e.g. 1=\"2 * pi(0.5)\"")))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| Error::usage(format!("--loop '{spec}': the loop index must be a number")))?;
    Ok((i, expr.to_string()))
}

fn discretization(fs: Option<f64>, m: Method) -> Result<Option<(f64, Method)>> {
    match fs {
        Some(fs) if fs > 0.0 && fs.is_finite() => Ok(Some((1.0 / fs, m))),
        Some(fs) => Err(Error::usage(format!("--fs {fs} must be a positive loop rate"))),
        None => Ok(None),
    }
}

/// The design from the controller file, or from --loop, --decoupling and --close.
fn build_design(a: &AnalyseArgs, frf: &Frf) -> Result<(Design, Notes)> {
    let m = method(a.discretize, a.prewarp)?;
    if let Some(p) = &a.controller {
        let d = frfkit::control::AnyController::read(p)?.design_on(
            &p.display().to_string(),
            &frf.inputs,
            &frf.outputs,
            a.fs,
            m,
            a.skew,
        )?;
        return Ok((d, Notes::new()));
    }
    let decoupling = a
        .decoupling
        .as_ref()
        .map(|p| {
            let d = Envelope::<DecouplingFile>::read(p)?.body;
            Ok::<_, Error>(Decoupling {
                tu: d.tu,
                ty: d.ty,
                inputs: d.inputs,
                outputs: d.outputs,
                source: p.display().to_string(),
            })
        })
        .transpose()?;
    let req = DesignRequest {
        loops: a.loops.iter().map(|s| parse_loop(s)).collect::<Result<_>>()?,
        decoupling,
        close: a.close.clone(),
        discrete: discretization(a.fs, m)?,
        skew: a.skew,
    };
    loopshape::design(&req, frf)
}

impl AnalyseArgs {
    /// The stage request (the design is built by [`build_design`]).
    fn request(&self, out: &Path) -> Result<AnalyseRequest> {
        let time_domain = match &self.model {
            None => None,
            Some(mp) => Some(TimeDomainRequest {
                source: mp.display().to_string(),
                method: method(self.discretize, self.prewarp)?,
                step_time: self.step_time,
                step_gains: self.step_gains.as_deref().map(step_gains).transpose()?,
                tuning: self
                    .tune_gains
                    .as_deref()
                    .map(|w| {
                        Ok::<_, Error>(TuningRequest {
                            weights: common::numbers("--tune-gains", w)?,
                            min_pm_deg: self.min_pm,
                            max_ms_db: self.max_ms,
                        })
                    })
                    .transpose()?,
                csv_name: common::file_name(&step_csv_path(out)),
            }),
        };
        Ok(AnalyseRequest {
            frf_names: self.frfs.iter().map(|p| p.display().to_string()).collect(),
            decoupling: self.decoupling.as_ref().map(|p| p.display().to_string()),
            controller: self.controller.as_ref().map(|p| p.display().to_string()),
            intervals: self.intervals.map(|samples| IntervalRequest {
                samples,
                level: self.level,
                seed: self.seed,
            }),
            open_loop_unstable: self.open_loop_unstable,
            plant_integrators: self.plant_integrators,
            time_domain,
            closed_loop_frfs: self.closed_loop_frfs,
            plot: self.plot,
        })
    }
}

/// `--step-gains I=K1,K2,…`.
fn step_gains(spec: &str) -> Result<(usize, Vec<f64>)> {
    let (i, ks) = spec
        .split_once('=')
        .ok_or_else(|| Error::usage(format!("--step-gains '{spec}': expected I=K1,K2,…")))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| Error::usage(format!("--step-gains '{spec}': {i} is not a loop with a controller")))?;
    Ok((i, common::numbers("--step-gains", ks)?))
}

fn step_csv_path(out: &Path) -> PathBuf {
    common::with_suffix(&common::json_stem(out), "-step.csv")
}

fn analyse(mut a: AnalyseArgs, ctx: &Context) -> CliResult<()> {
    a.frfs = common::expand_inputs(&a.frfs)?;
    // required by clap unless a subcommand is given
    let out = a.out.clone().ok_or_else(|| Error::usage("loopshape needs -o FILE"))?;
    let frfs: Vec<Frf> = a.frfs.iter().map(|p| Frf::read(p)).collect::<Result<_>>()?;
    let (design, design_notes) = build_design(&a, &frfs[0])?;
    ctx.notes(&design_notes);
    let req = a.request(&out)?;
    let model = a.model.as_deref().map(StateSpace::read).transpose()?;
    let unc = a.uncertainty.as_deref().map(uncertainty::Model::read).transpose()?;
    let unc_name = a.uncertainty.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
    let m = method(a.discretize, a.prewarp)?;
    let compared: Vec<Compared> = a
        .compare
        .iter()
        .map(|p| {
            let name = p.display().to_string();
            let design = frfkit::control::AnyController::read(p)?.design_on(
                &name,
                &frfs[0].inputs,
                &frfs[0].outputs,
                a.fs,
                m,
                a.skew,
            )?;
            Ok(Compared { name, design })
        })
        .collect::<Result<_>>()?;
    let rep = loopshape::analyse(
        &req,
        &frfs,
        &design,
        model.as_ref(),
        unc.as_ref().map(|u| (u, unc_name.as_str())),
        &compared,
    )?;
    let stem = common::json_stem(&out);
    let mut set = OutputSet::new();
    if let Some(csv) = &rep.step_csv {
        set.write_bytes(&step_csv_path(&out), csv.as_bytes())?;
    }
    common::write_figures(&mut set, &stem, &rep.figures)?;
    let dir = common::with_suffix(&stem, "-cl");
    let names = if rep.closed_loop_frfs.is_empty() {
        Vec::new()
    } else {
        common::unique_names_in(&dir, &a.frfs, "closed-loop FRFs")?
    };
    for ((per, p), n) in rep.closed_loop_frfs.iter().zip(&a.frfs).zip(&names) {
        let name = common::file_name(&common::json_stem(n));
        for (tag, g) in per {
            let path = dir.join(format!("{name}-{tag}.json"));
            common::write_json(&mut set, &path, &g.to_envelope(ctx.provenance(&[p.as_path()])?))?;
        }
    }
    // every input of the run: the analysis and a saved (possibly tuned) controller depend on them
    let mut inputs: Vec<&Path> = a.frfs.iter().map(PathBuf::as_path).collect();
    inputs.extend(a.decoupling.as_deref());
    inputs.extend(a.controller.as_deref());
    inputs.extend(a.compare.iter().map(PathBuf::as_path));
    inputs.extend(a.model.as_deref());
    inputs.extend(a.uncertainty.as_deref());
    let provenance = ctx.provenance(&inputs)?;
    if let Some(p) = &a.save_controller {
        if rep.saved.full.is_some() {
            // a full controller stays a model (frfkit/model@1)
            let k = rep.saved.state_space(frfs[0].outputs.clone(), frfs[0].inputs.clone())?;
            common::write_json(&mut set, p, &Envelope::new(k.to_file(None), Some(provenance.clone())))?;
        } else {
            let cf = ControllerFile::from_design(&rep.saved, frfs[0].inputs.clone(), frfs[0].outputs.clone());
            common::write_json(&mut set, p, &Envelope::new(cf, Some(provenance.clone())))?;
        }
    }
    common::write_json(&mut set, &out, &Envelope::new(rep.file.clone(), Some(provenance)))?;
    ctx.notes(&rep.notes);
    ctx.values(rep.values());
    common::commit(ctx, set)?;
    Ok(())
}

fn export(a: ExportArgs, ctx: &Context) -> CliResult<()> {
    let f = frfkit::control::AnyController::read(&a.controller)?;
    let (file_dt, file_m) = match (&f.design.full, f.design.discrete) {
        (Some(k), _) => (k.domain.dt(), None),
        (None, Some((dt, m))) => (Some(dt), Some(m)),
        (None, None) => (None, None),
    };
    let dt = match a.fs {
        Some(fs) if fs > 0.0 && fs.is_finite() => 1.0 / fs,
        Some(fs) => return Err(Error::usage(format!("--fs {fs} must be a positive loop rate")).into()),
        None => file_dt.ok_or_else(|| {
            Error::usage(format!("{}: no discretisation in the file; give --fs", a.controller.display()))
        })?,
    };
    let m = match (a.discretize, file_m) {
        (Some(c), _) => method(c, a.prewarp)?,
        (None, Some(m)) if a.prewarp.is_none() => m,
        (None, _) => method(DiscretizeChoice::Foh, a.prewarp)?,
    };
    let stem = common::json_stem(&a.out);
    let c_name = match &a.name {
        Some(n) => n.clone(),
        None => {
            let s: String = common::file_name(&stem)
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            if s.starts_with(|c: char| c.is_ascii_digit()) { format!("c_{s}") } else { s }
        }
    };
    let (hp, cp) = (common::with_suffix(&stem, ".h"), common::with_suffix(&stem, ".c"));
    let req = ExportRequest {
        dt,
        method: m,
        c_name,
        header_file: common::file_name(&hp),
        c_files: vec![common::file_name(&cp), common::file_name(&hp)],
    };
    let rep = loopshape::export(&req, &f, &a.controller.display().to_string())?;
    ctx.values(rep.values());
    let mut set = OutputSet::new();
    set.write_bytes(&hp, rep.header.as_bytes())?;
    set.write_bytes(&cp, rep.source.as_bytes())?;
    common::write_json(&mut set, &a.out, &Envelope::new(rep.file, Some(ctx.provenance(&[&a.controller])?)))?;
    for n in &rep.notes.0 {
        ctx.say(format!("{}: {}", common::file_name(&a.out), n.text()));
    }
    common::commit(ctx, set)?;
    Ok(())
}
