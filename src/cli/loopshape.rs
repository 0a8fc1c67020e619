//! `frfkit loopshape`: controller design on measured FRFs (thesis §4.2, §4.5, §5.2.5, §5.4) and
//! `frfkit loopshape export`: the discrete controller for a real-time target.

use super::common::{self, Context};
use clap::{Subcommand, ValueEnum};
use frfkit::control::controller::Controller;
use frfkit::control::{ControllerFile, Design};
use frfkit::decouple;
use frfkit::decouple::file::DecouplingFile;
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::loopshape::design::{ClosedLoopAnalysis, LoopAnalysis};
use frfkit::loopshape::export::DiscreteController;
use frfkit::loopshape::file::{
    ClosedLoopResult, DiscreteControllerFile, EvaluationKind, LoopResult, LoopshapeFile, TimeDomainResult,
    TuningResult,
};
use frfkit::loopshape::time::{self, StepMatrix};
use frfkit::lti::{Domain, Method};
use frfkit::plot::bode::{Series, Style, bode_svg};
use frfkit::plot::time::{Panel, Trace, time_grid_svg};
use frfkit::plot::xy::{Curve, line_svg, semilogx_panels_svg};
use frfkit::{C64, Error, Result};
use nalgebra::DMatrix;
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
    /// Controller file (frfkit/controller@1, e.g. from --save-controller) instead of --loop/--decoupling/--close
    #[arg(long, value_name = "FILE", conflicts_with_all = ["loops", "decoupling", "close"])]
    pub controller: Option<PathBuf>,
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
    /// Also write OUT-loopI.svg (Bode of L), OUT-loopI-nyquist.svg, OUT-loopI-st.svg (|S|, |T|),
    /// OUT-t.svg (|T_ij| grid), OUT-det.svg (det(I + L)) and with --model OUT-step.svg
    #[arg(long)]
    pub plot: bool,
}

/// Export a controller file as a discrete controller for a real-time target.
///
/// Writes OUT (frfkit/discrete-controller@1: per loop the discrete state space and second-order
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
    /// Controller file (frfkit/controller@1)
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
    /// Discrete controller to write (frfkit/discrete-controller@1); OUT.c and OUT.h beside
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
}

pub fn run(a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    match a.command {
        Some(LoopshapeCommand::Export(e)) => export(e, ctx),
        None => analyse(a.analyse, ctx),
    }
}

fn parse_loop(spec: &str, n: usize) -> Result<(usize, Controller)> {
    let (i, expr) = spec
        .split_once('=')
        .ok_or_else(|| Error::usage(format!("--loop '{spec}': expected I=EXPR, e.g. 1=\"2 * pi(0.5)\"")))?;
    let i: usize = i.trim().parse().ok().filter(|&i| i >= 1 && i <= n).ok_or_else(|| {
        Error::usage(format!("--loop '{spec}': the loop index must be 1..{n} (the plant has {n} loops)"))
    })?;
    let c = Controller::parse(expr).map_err(|e| e.context(format!("--loop {i}")))?;
    Ok((i, c))
}

fn discretization(fs: Option<f64>, m: Method) -> Result<Option<(f64, Method)>> {
    match fs {
        Some(fs) if fs > 0.0 && fs.is_finite() => Ok(Some((1.0 / fs, m))),
        Some(fs) => Err(Error::usage(format!("--fs {fs} must be a positive loop rate"))),
        None => Ok(None),
    }
}

/// The design from the command line or the controller file.
fn build_design(a: &AnalyseArgs, frf: &Frf, ctx: &Context) -> Result<Design> {
    let m = method(a.discretize, a.prewarp)?;
    if let Some(p) = &a.controller {
        let f = ControllerFile::read(p)?;
        if f.inputs != frf.inputs || f.outputs != frf.outputs {
            return Err(Error::data(format!(
                "{}: the controller is for inputs {:?} and outputs {:?}, the FRFs have {:?} and {:?}",
                p.display(),
                f.inputs,
                f.outputs,
                frf.inputs,
                frf.outputs
            )));
        }
        let mut d = f.to_design().map_err(|e| e.context(p.display()))?;
        if a.fs.is_some() {
            d.discrete = discretization(a.fs, m)?;
        }
        d.skew = a.skew;
        return Ok(d);
    }
    let (ny, nu, _) = frf.shape();
    let (tu, ty) = match &a.decoupling {
        Some(p) => {
            let d = Envelope::<DecouplingFile>::read(p)?.body;
            let (tu, ty) = (decouple::from_rows(&d.tu), decouple::from_rows(&d.ty));
            if d.inputs != frf.inputs || d.outputs != frf.outputs || tu.nrows() != nu || ty.ncols() != ny {
                return Err(Error::data(format!(
                    "{}: the decoupling is for inputs {:?} and outputs {:?}, the FRFs have {:?} and {:?}",
                    p.display(),
                    d.inputs,
                    d.outputs,
                    frf.inputs,
                    frf.outputs
                )));
            }
            (tu, ty)
        }
        None => {
            if ny != nu {
                return Err(Error::data("a non-square plant needs --decoupling to define its loops"));
            }
            (DMatrix::identity(nu, nu), DMatrix::identity(ny, ny))
        }
    };
    let n = tu.ncols();
    let mut loops: Vec<Option<Controller>> = vec![None; n];
    for spec in &a.loops {
        let (i, c) = parse_loop(spec, n)?;
        if loops[i - 1].is_some() {
            return Err(Error::usage(format!("--loop {i} is given twice")));
        }
        loops[i - 1] = Some(c);
    }
    let close = a
        .close
        .iter()
        .map(|&c| {
            if c >= 1 && c <= n {
                Ok(c - 1)
            } else {
                Err(Error::usage(format!("--close {c}: the loops are 1..{n}")))
            }
        })
        .collect::<Result<_>>()?;
    if loops.iter().any(Option::is_none) && n > 1 {
        ctx.say("note: loops without --loop are open (C = 0) in the closed-loop analysis");
    }
    Design::new(loops, tu, ty, discretization(a.fs, m)?, close, a.skew)
}

fn to_results(d: &Design, an: &[LoopAnalysis]) -> Vec<LoopResult> {
    an.iter()
        .map(|l| LoopResult {
            index: l.index + 1,
            controller: d.loops[l.index].as_ref().map_or(String::new(), |c| c.expr.clone()),
            closed_before: l.closed_before.iter().map(|c| c + 1).collect(),
            per_frf: l.margins.clone(),
            worst: l.worst.clone(),
            intervals: Vec::new(),
        })
        .collect()
}

fn analyse(mut a: AnalyseArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    a.frfs = common::expand_inputs(&a.frfs)?;
    // required by clap unless a subcommand is given
    let out = a.out.clone().ok_or_else(|| Error::usage("loopshape needs -o FILE"))?;
    let frfs: Vec<Frf> = a.frfs.iter().map(|p| frfkit::frf::Frf::read(p)).collect::<Result<_>>()?;
    for (f, p) in frfs.iter().zip(&a.frfs).skip(1) {
        if f.inputs != frfs[0].inputs || f.outputs != frfs[0].outputs {
            return Err(Error::data(format!(
                "{}: channels {:?} → {:?}, but {} has {:?} → {:?}",
                p.display(),
                f.inputs,
                f.outputs,
                a.frfs[0].display(),
                frfs[0].inputs,
                frfs[0].outputs
            ))
            .into());
        }
    }
    let design = build_design(&a, &frfs[0], ctx)?;
    for (f, p) in frfs.iter().zip(&a.frfs) {
        design.check(f).map_err(|e| e.context(p.display()))?;
    }
    let labels: Vec<String> = a.frfs.iter().map(|p| common::file_name(p)).collect();
    let mut set = OutputSet::new();
    let analyses = design.analyse_loops(&frfs)?;
    let mut loops = to_results(&design, &analyses);
    if let Some(samples) = a.intervals {
        for (r, an) in loops.iter_mut().zip(&analyses) {
            r.intervals = frfs
                .iter()
                .map(|f| design.intervals(f, an.index, samples, a.level, a.seed))
                .collect::<Result<_>>()?;
        }
        if frfs.iter().all(|f| f.std.is_none()) {
            ctx.say("warning: --intervals: no FRF carries std; no intervals computed");
        }
    }
    let n_with = design.loops.iter().flatten().count();
    let lat = if design.loops.len() > 1 && n_with > 1 {
        to_results(&design, &design.loop_at_a_time(&frfs)?)
    } else {
        Vec::new()
    };
    let closed: Vec<ClosedLoopAnalysis> = frfs
        .iter()
        .zip(&a.frfs)
        .map(|(f, p)| {
            design
                .closed_loop(f, a.plant_integrators, a.open_loop_unstable)
                .map_err(|e| e.context(p.display()))
        })
        .collect::<Result<_>>()?;
    let closed_results: Vec<ClosedLoopResult> = closed
        .iter()
        .zip(&a.frfs)
        .map(|(c, p)| ClosedLoopResult {
            frf: p.display().to_string(),
            nyquist: c.nyquist.clone(),
            peaks: c.peaks.clone(),
            t_peaks: c.t_elements.clone(),
        })
        .collect();
    // time domain and tuning on the model
    let stem = common::json_stem(&out);
    let mut time_domain = None;
    let mut tuning = None;
    let mut saved = design.clone();
    if let Some(mp) = &a.model {
        let model = frfkit::lti::StateSpace::read(mp)?;
        if model.inputs != frfs[0].inputs || model.outputs != frfs[0].outputs {
            return Err(Error::data(format!(
                "{}: the model maps {:?} → {:?}, the FRFs {:?} → {:?}",
                mp.display(),
                model.inputs,
                model.outputs,
                frfs[0].inputs,
                frfs[0].outputs
            ))
            .into());
        }
        let plant = time::discrete_plant(&model, design.discrete.map(|(dt, _)| dt))
            .map_err(|e| e.context(mp.display()))?;
        let Domain::Discrete { dt } = plant.domain else { unreachable!("discrete_plant") };
        let m = design.discrete.map_or(method(a.discretize, a.prewarp)?, |(_, m)| m);
        let cl = time::design_loop(&design, &plant, m)?;
        let samples = match a.step_time {
            Some(t) if t > 0.0 && t.is_finite() => (t / dt).round().max(2.0) as usize,
            Some(t) => return Err(Error::usage(format!("--step-time {t} must be positive")).into()),
            None => ((cl.response_horizon().min(30.0)) / dt).round().max(2.0) as usize,
        };
        let growth = cl.poles().iter().map(|p| p.norm()).fold(0.0, f64::max);
        let samples = if growth >= 1.0 {
            ctx.say(format!(
                "warning: the closed loop on {} is unstable (|z| = {growth:.4}): the step responses diverge; shown until they grow by e^10",
                common::file_name(mp)
            ));
            samples.min((10.0 / growth.ln().max(1e-9)).ceil().max(2.0) as usize)
        } else {
            samples
        };
        let nominal = time::step_matrix(&cl, samples)?;
        let mut variants: Vec<(String, StepMatrix)> = vec![("design".into(), nominal.clone())];
        if let Some(spec) = &a.step_gains {
            let (i, ks) = spec
                .split_once('=')
                .ok_or_else(|| Error::usage(format!("--step-gains '{spec}': expected I=K1,K2,…")))?;
            let i: usize = i
                .trim()
                .parse()
                .ok()
                .filter(|i| (1..=design.loops.len()).contains(i) && design.loops[i - 1].is_some())
                .ok_or_else(|| {
                    Error::usage(format!("--step-gains '{spec}': {i} is not a loop with a controller"))
                })?;
            for k in common::numbers("--step-gains", ks)? {
                let mut g = vec![1.0; design.loops.len()];
                g[i - 1] = k;
                let cl = time::design_loop(&design.scaled(&g)?, &plant, m)?;
                variants.push((format!("C{i} ×{k}"), time::step_matrix(&cl, samples)?));
            }
        }
        let mut cost = None;
        if let Some(w) = &a.tune_gains {
            let weights = common::numbers("--tune-gains", w)?;
            let penalty =
                |d: &Design| -> Result<f64> { Ok(violation(&d.analyse_loops(&frfs)?, a.min_pm, a.max_ms).0) };
            let t = time::tune_gains(&design, &plant, m, &weights, samples, &penalty)?;
            cost = Some(t.cost_start);
            let tuned = design.scaled(&t.gains)?;
            let tuned_an = tuned.analyse_loops(&frfs)?;
            let (_, violations) = violation(&tuned_an, a.min_pm, a.max_ms);
            let tuned_step = time::step_matrix(&time::design_loop(&tuned, &plant, m)?, samples)?;
            variants.push(("tuned (eq. 5.15)".into(), tuned_step.clone()));
            tuning = Some(TuningResult {
                weights,
                min_pm_deg: a.min_pm,
                max_ms_db: a.max_ms,
                gains: t.gains.clone(),
                controllers: tuned.loops.iter().map(|c| c.as_ref().map(|c| c.expr.clone())).collect(),
                cost_start: t.cost_start,
                cost: t.cost,
                evaluations: t.evaluations,
                metrics: tuned_step.metrics.clone(),
                loops: to_results(&tuned, &tuned_an),
                violations,
            });
            saved = tuned;
        }
        let csv = common::with_suffix(&stem, "-step.csv");
        set.write_bytes(&csv, step_csv(&variants, dt).as_bytes())?;
        if a.plot {
            let svg = step_svg(&variants, dt, &plant.outputs)?;
            set.write_bytes(&common::with_suffix(&stem, "-step.svg"), svg.as_bytes())?;
        }
        time_domain = Some(TimeDomainResult {
            model: mp.display().to_string(),
            fs_hz: 1.0 / dt,
            method: m.kind(),
            samples,
            csv: common::file_name(&csv),
            metrics: nominal.metrics.clone(),
            cost,
        });
    }
    if a.plot {
        for (an, r) in analyses.iter().zip(&loops) {
            let i = r.index;
            let plant = match (an.closed_before.is_empty(), a.decoupling.is_some() || a.controller.is_some())
            {
                (false, _) => format!("G_eq (loops {:?} closed)", r.closed_before),
                (true, true) => format!("(T_y·G·T_u)_{i}{i}"),
                (true, false) => format!("G_{i}{i}"),
            };
            plot_loop(&stem, i, &plant, &labels, &an.gains, &mut set)?;
        }
        plot_closed_loop(&stem, &labels, &closed, &frfs[0].outputs, &mut set)?;
    }
    if a.closed_loop_frfs {
        let dir = common::with_suffix(&stem, "-cl");
        let (ins, outs) = (&frfs[0].inputs, &frfs[0].outputs);
        let r: Vec<String> = outs.iter().map(|o| format!("r_{o}")).collect();
        let e: Vec<String> = outs.iter().map(|o| format!("e_{o}")).collect();
        let du: Vec<String> = ins.iter().map(|u| format!("d_{u}")).collect();
        for ((c, p), f) in closed.iter().zip(&a.frfs).zip(&frfs) {
            let name = common::file_name(&common::json_stem(p));
            for (tag, m, i, o) in
                [("S", &c.s, &r, &e), ("T", &c.t, &r, outs), ("KS", &c.ks, &r, ins), ("SG", &c.sg, &du, outs)]
            {
                let mut g = Frf::from_matrices(i.clone(), o.clone(), c.freq_hz.clone(), m)?;
                g.operating_point = f.operating_point.clone();
                let file = g.to_envelope(ctx.provenance(&[p.as_path()])?);
                common::write_json(&mut set, &dir.join(format!("{name}-{tag}.json")), &file)?;
            }
        }
    }
    // every input of the run: the analysis and a saved (possibly tuned) controller depend on them
    let mut inputs: Vec<&Path> = a.frfs.iter().map(PathBuf::as_path).collect();
    inputs.extend(a.decoupling.as_deref());
    inputs.extend(a.controller.as_deref());
    inputs.extend(a.model.as_deref());
    inputs.extend(a.uncertainty.as_deref());
    let provenance = ctx.provenance(&inputs)?;
    if let Some(p) = &a.save_controller {
        let cf = ControllerFile::from_design(&saved, frfs[0].inputs.clone(), frfs[0].outputs.clone());
        common::write_json(&mut set, p, &Envelope::new(cf, Some(provenance.clone())))?;
    }
    let robust = match &a.uncertainty {
        Some(p) => {
            let u = frfkit::uncertainty::file::Model::read(p)?;
            if u.inputs != frfs[0].inputs || u.outputs != frfs[0].outputs {
                return Err(Error::data(format!(
                    "{}: the uncertainty model is for {:?} → {:?}, the FRFs {:?} → {:?}",
                    p.display(),
                    u.inputs,
                    u.outputs,
                    frfs[0].inputs,
                    frfs[0].outputs
                ))
                .into());
            }
            if let Some((dt, _)) = design.discrete
                && let Some(bad) = u.freq_hz.iter().find(|&&f| f * dt > 0.5)
            {
                return Err(Error::usage(format!(
                    "{}: line {bad} Hz lies above the Nyquist frequency of --fs",
                    p.display()
                ))
                .into());
            }
            Some(frfkit::uncertainty::robust_check(&u, &design.controller()?, &p.display().to_string())?)
        }
        None => None,
    };
    let file = LoopshapeFile {
        frfs: a.frfs.iter().map(|p| p.display().to_string()).collect(),
        decoupling: a.decoupling.as_ref().map(|p| p.display().to_string()),
        controller: a.controller.as_ref().map(|p| p.display().to_string()),
        evaluation: EvaluationKind::of(design.discrete),
        fs_hz: design.discrete.map(|(dt, _)| 1.0 / dt),
        skew: design.skew,
        loops,
        loop_at_a_time: lat,
        closed_loop: closed_results,
        time_domain,
        tuning,
        robust,
    };
    common::write_json(&mut set, &out, &Envelope::new(file.clone(), Some(provenance)))?;
    report(ctx, &file, &labels);
    common::commit(ctx, set)?;
    Ok(())
}

/// Penalty (relative violations summed) and messages for margins below `min_pm` or ‖S‖∞ above
/// `max_ms` (dB) on any loop and FRF.
fn violation(an: &[LoopAnalysis], min_pm: Option<f64>, max_ms: Option<f64>) -> (f64, Vec<String>) {
    let (mut p, mut msgs) = (0.0, Vec::new());
    for l in an {
        for (k, m) in l.margins.iter().enumerate() {
            if let (Some(req), Some(pm)) = (min_pm, &m.phase_margin)
                && pm.phase_margin_deg < req
            {
                p += (req - pm.phase_margin_deg) / req.abs().max(1.0);
                msgs.push(format!(
                    "loop {} FRF {}: PM {:.1}° < {req}°",
                    l.index + 1,
                    k + 1,
                    pm.phase_margin_deg
                ));
            }
            if let Some(req) = max_ms
                && m.ms.db > req
            {
                p += (m.ms.db - req) / req.abs().max(1.0);
                msgs.push(format!("loop {} FRF {}: ‖S‖∞ {:.2} dB > {req} dB", l.index + 1, k + 1, m.ms.db));
            }
        }
    }
    (p, msgs)
}

fn step_csv(variants: &[(String, StepMatrix)], dt: f64) -> String {
    let n = variants[0].1.y.len();
    let nr = variants[0].1.y[0].len();
    let len = variants[0].1.y[0][0].len();
    let mut cols = vec!["time".to_string()];
    for (v, _) in variants {
        for i in 0..n {
            for j in 0..nr {
                cols.push(format!("{v}: y{}<-r{}", i + 1, j + 1).replace(',', ";"));
            }
        }
    }
    let mut out = cols.join(",") + "\n";
    for k in 0..len {
        out += &format!("{}", k as f64 * dt);
        for (_, m) in variants {
            for row in &m.y {
                for y in row {
                    out += &format!(",{}", y[k]);
                }
            }
        }
        out += "\n";
    }
    out
}

fn step_svg(variants: &[(String, StepMatrix)], dt: f64, outputs: &[String]) -> Result<String> {
    let n = variants[0].1.y.len();
    let mut panels = Vec::new();
    for (i, out) in outputs.iter().enumerate().take(n) {
        for j in 0..n {
            let traces = variants.iter().map(|(l, m)| Trace { label: l, values: &m.y[i][j] }).collect();
            panels.push((
                format!("{out} ← r{} ({})", j + 1, if i == j { "tracking" } else { "interaction" }),
                Panel { y_desc: "y".into(), traces },
            ));
        }
    }
    time_grid_svg("Closed-loop step responses on the model (Figure 5.6)", 1.0 / dt, 0.0, (n, n), &panels)
}

fn report(ctx: &Context, f: &LoopshapeFile, labels: &[String]) {
    for r in &f.loops {
        say_table(ctx, r, labels, "");
    }
    if !f.loop_at_a_time.is_empty() {
        ctx.say("loop-at-a-time (each loop broken, all others closed):");
        for r in &f.loop_at_a_time {
            let w = &r.worst;
            let pm =
                w.phase_margin.as_ref().map_or("—".into(), |p| format!("{:.1}°", p.value.phase_margin_deg));
            let gm =
                w.gain_margin.as_ref().map_or("—".into(), |g| format!("{:.2} dB", g.value.gain_margin_db));
            let disk = r.per_frf.iter().map(|m| m.disk.alpha).fold(f64::INFINITY, f64::min);
            ctx.say(format!(
                "  loop {}: PM {pm}, GM {gm}, ‖S‖∞ {:.2} dB, disk α {disk:.3} (worst over FRFs)",
                r.index, w.ms.value.db
            ));
        }
    }
    ctx.say("closed loop K = T_u·diag(C_i)·T_y, generalised Nyquist on det(I + L):");
    for (c, l) in f.closed_loop.iter().zip(labels) {
        let v = &c.nyquist;
        let verdict = if v.stable {
            "stable".to_string()
        } else {
            format!("UNSTABLE ({} closed-loop pole(s) in the RHP)", v.closed_loop_unstable)
        };
        ctx.say(format!(
            "  {l}: {verdict}; N = {}, P = {}, m = {}; σ̄(S) {:.2} dB @ {:.3} Hz, σ̄(T) {:.2} dB @ {:.3} Hz",
            v.encirclements,
            v.open_loop_unstable,
            v.integrators,
            c.peaks.s.db,
            c.peaks.s.f_hz,
            c.peaks.t.db,
            c.peaks.t.f_hz
        ));
        for w in &v.warnings {
            ctx.say(format!("warning: {l}: {w}"));
        }
    }
    if let Some(t) = &f.time_domain {
        ctx.say(format!("step responses on {} at {} Hz ({}):", t.model, t.fs_hz, t.method));
        say_steps(ctx, &t.metrics);
    }
    if let Some(r) = &f.robust {
        super::uncertainty::say_check(ctx, r);
    }
    if let Some(t) = &f.tuning {
        ctx.say(format!(
            "gain tuning (eq. 5.15, weights {:?}): cost {:.4} → {:.4} in {} evaluations, gains ×{:?}",
            t.weights, t.cost_start, t.cost, t.evaluations, t.gains
        ));
        say_steps(ctx, &t.metrics);
        for r in &t.loops {
            say_table(ctx, r, labels, "tuned ");
        }
        for v in &t.violations {
            ctx.say(format!("warning: the tuned design violates {v}"));
        }
    }
}

fn say_steps(ctx: &Context, m: &[Vec<frfkit::loopshape::time::StepMetrics>]) {
    for (i, row) in m.iter().enumerate() {
        for (j, e) in row.iter().enumerate() {
            if i == j {
                ctx.say(format!(
                    "  y{0}←r{0}: rise {1}, overshoot {2}, settling {3}, final {4:.4}",
                    i + 1,
                    e.rise_time_s.map_or("—".into(), |t| format!("{:.4} s", t)),
                    e.overshoot_pct.map_or("—".into(), |o| format!("{o:.1} %")),
                    e.settling_time_s.map_or("—".into(), |t| format!("{t:.3} s")),
                    e.final_value
                ));
            } else {
                ctx.say(format!(
                    "  y{}←r{}: peak interaction {:.4} @ {:.4} s",
                    i + 1,
                    j + 1,
                    e.peak,
                    e.peak_time_s
                ));
            }
        }
    }
}

fn say_table(ctx: &Context, r: &LoopResult, labels: &[String], prefix: &str) {
    let closed = if r.closed_before.is_empty() {
        String::new()
    } else {
        format!(" on the equivalent plant with loop(s) {:?} closed (eq. 5.13)", r.closed_before)
    };
    ctx.say(format!(
        "{prefix}loop {}: C = {}{closed}; worst case over {} FRF(s):",
        r.index,
        r.controller,
        r.per_frf.len()
    ));
    let w = &r.worst;
    let key = format!("{}loop{}", prefix.replace(' ', "_"), r.index);
    if let Some(g) = &w.gain_margin {
        ctx.value(&format!("{key}.gm_db"), g.value.gain_margin_db);
    }
    if let Some(p) = &w.phase_margin {
        ctx.value(&format!("{key}.pm_deg"), p.value.phase_margin_deg);
    }
    ctx.value(&format!("{key}.ms_db"), w.ms.value.db);
    ctx.value(&format!("{key}.mt_db"), w.mt.value.db);
    match &w.gain_margin {
        Some(g) => ctx.say(format!(
            "  GM      {:>8.2} dB  @ {:>8.3} Hz  ({})",
            g.value.gain_margin_db, g.value.f_hz, labels[g.frf]
        )),
        None => ctx.say("  GM      no phase crossover in the data"),
    }
    match &w.phase_margin {
        Some(p) => ctx.say(format!(
            "  PM      {:>8.2} °   @ {:>8.3} Hz  ({})",
            p.value.phase_margin_deg, p.value.f_hz, labels[p.frf]
        )),
        None => ctx.say("  PM      no gain crossover in the data"),
    }
    ctx.say(format!(
        "  ‖S‖∞    {:>8.2} dB  @ {:>8.3} Hz  ({})",
        w.ms.value.db, w.ms.value.f_hz, labels[w.ms.frf]
    ));
    ctx.say(format!(
        "  ‖T‖∞    {:>8.2} dB  @ {:>8.3} Hz  ({})",
        w.mt.value.db, w.mt.value.f_hz, labels[w.mt.frf]
    ));
    let disk = r.per_frf.iter().zip(labels).min_by(|a, b| a.0.disk.alpha.total_cmp(&b.0.disk.alpha));
    if let Some((m, l)) = disk {
        let upper = m.disk.gain_upper.map_or("∞".to_string(), |g| format!("{:.2} dB", 20.0 * g.log10()));
        ctx.say(format!(
            "  disk    α = {:.3} (σ = {}): gain {:.2} dB … {upper}, phase ±{:.1}°  @ {:.3} Hz  ({l})",
            m.disk.alpha,
            m.disk.skew,
            20.0 * m.disk.gain_lower.max(1e-300).log10(),
            m.disk.phase_deg,
            m.disk.f_hz
        ));
    }
    for (iv, l) in r.intervals.iter().zip(labels) {
        if let Some(iv) = iv {
            let pm = iv.phase_margin_deg.map_or("—".into(), |p| format!("[{:.2}, {:.2}]°", p[0], p[1]));
            let gm = iv.gain_margin_db.map_or("—".into(), |g| format!("[{:.2}, {:.2}] dB", g[0], g[1]));
            ctx.say(format!(
                "  {:.0} % intervals ({l}, {} samples): PM {pm}, GM {gm}, ‖S‖∞ [{:.2}, {:.2}] dB",
                iv.level * 100.0,
                iv.samples,
                iv.ms_db[0],
                iv.ms_db[1]
            ));
        }
    }
    for (m, l) in r.per_frf.iter().zip(labels) {
        if m.lower_gain_margin.is_some() {
            ctx.say(format!(
                "warning: loop {} on {l} is conditionally stable (a lower gain margin exists)",
                r.index
            ));
        }
        for wmsg in &m.warnings {
            ctx.say(format!("warning: loop {} on {l}: {wmsg}", r.index));
        }
    }
}

fn plot_loop(
    stem: &Path,
    i: usize,
    plant: &str,
    labels: &[String],
    gains: &[(Vec<f64>, Vec<C64>)],
    set: &mut OutputSet,
) -> Result<()> {
    let frfs: Vec<Frf> = gains
        .iter()
        .map(|(f, l)| Frf::new(vec!["e".into()], vec![format!("L{i}")], f.clone(), l.clone()))
        .collect::<Result<_>>()?;
    let series: Vec<Series> =
        frfs.iter().zip(labels).map(|(f, l)| Series { label: l, frf: f, style: Style::Line }).collect();
    let svg = bode_svg(&format!("Loop {i}: L = {plant}·C{i}"), &series)?;
    set.write_bytes(&common::with_suffix(stem, &format!("-loop{i}.svg")), svg.as_bytes())?;
    let values: Vec<Vec<C64>> = gains.iter().map(|(_, l)| l.clone()).collect();
    let svg = nyquist_svg(&format!("Nyquist of L{i} (|Re|, |Im| ≤ 5)"), "L", &values, labels, -1.0)?;
    set.write_bytes(&common::with_suffix(stem, &format!("-loop{i}-nyquist.svg")), svg.as_bytes())?;
    let s_db: Vec<Vec<f64>> =
        gains.iter().map(|(_, l)| l.iter().map(|v| -20.0 * (1.0 + v).norm().log10()).collect()).collect();
    let t_db: Vec<Vec<f64>> = gains
        .iter()
        .map(|(_, l)| l.iter().map(|v| 20.0 * (v / (1.0 + v)).norm().log10()).collect())
        .collect();
    let freqs: Vec<&[f64]> = gains.iter().map(|(f, _)| f.as_slice()).collect();
    let svg = semilogx_panels_svg(
        &format!("Sensitivity and complementary sensitivity of loop {i}"),
        "Magnitude [dB]",
        &[
            ("|S| = |1/(1 + L)|".into(), curves(&freqs, &s_db, labels)),
            ("|T| = |L/(1 + L)|".into(), curves(&freqs, &t_db, labels)),
        ],
        2,
    )?;
    set.write_bytes(&common::with_suffix(stem, &format!("-loop{i}-st.svg")), svg.as_bytes())?;
    Ok(())
}

fn curves<'a>(freqs: &[&'a [f64]], vals: &'a [Vec<f64>], labels: &'a [String]) -> Vec<Curve<'a>> {
    vals.iter().zip(freqs).zip(labels).map(|((y, f), l)| Curve { label: l, x: f, y }).collect()
}

/// Nyquist diagram of `values` with the unit circle around the origin and a cross at `(point, 0)`.
fn nyquist_svg(
    title: &str,
    what: &str,
    values: &[Vec<C64>],
    labels: &[String],
    point: f64,
) -> Result<String> {
    let circle_x: Vec<f64> = (0..=200).map(|k| (std::f64::consts::TAU * k as f64 / 200.0).cos()).collect();
    let circle_y: Vec<f64> = (0..=200).map(|k| (std::f64::consts::TAU * k as f64 / 200.0).sin()).collect();
    let inside = |v: &&C64| v.re.abs() <= 5.0 && v.im.abs() <= 5.0;
    let re: Vec<Vec<f64>> = values.iter().map(|l| l.iter().filter(inside).map(|v| v.re).collect()).collect();
    let im: Vec<Vec<f64>> = values.iter().map(|l| l.iter().filter(inside).map(|v| v.im).collect()).collect();
    let (cx, cy) = (vec![point - 0.1, point + 0.1, point, point, point], vec![0.0, 0.0, 0.0, 0.1, -0.1]);
    let mut cs: Vec<Curve> =
        re.iter().zip(&im).zip(labels).map(|((x, y), l)| Curve { label: l, x, y }).collect();
    cs.push(Curve { label: "unit circle", x: &circle_x, y: &circle_y });
    let mark = format!("{point}");
    cs.push(Curve { label: &mark, x: &cx, y: &cy });
    line_svg(title, &format!("Re {what}"), &format!("Im {what}"), &cs)
}

fn plot_closed_loop(
    stem: &Path,
    labels: &[String],
    closed: &[ClosedLoopAnalysis],
    outputs: &[String],
    set: &mut OutputSet,
) -> Result<()> {
    let ny = outputs.len();
    let freqs: Vec<&[f64]> = closed.iter().map(|c| c.freq_hz.as_slice()).collect();
    let mut mags: Vec<Vec<Vec<f64>>> = Vec::new();
    for o in 0..ny {
        for r in 0..ny {
            mags.push(
                closed
                    .iter()
                    .map(|c| c.t.iter().map(|t| 20.0 * t[(o, r)].norm().max(1e-300).log10()).collect())
                    .collect(),
            );
        }
    }
    let panels: Vec<(String, Vec<Curve>)> = (0..ny * ny)
        .map(|k| (format!("|T| {} ← r{}", outputs[k / ny], k % ny + 1), curves(&freqs, &mags[k], labels)))
        .collect();
    let svg = semilogx_panels_svg(
        "Complementary sensitivity T = G K (I + G K)⁻¹ (Figure 5.11)",
        "Magnitude [dB]",
        &panels,
        ny,
    )?;
    set.write_bytes(&common::with_suffix(stem, "-t.svg"), svg.as_bytes())?;
    let dets: Vec<Vec<C64>> = closed.iter().map(|c| c.det.clone()).collect();
    let svg =
        nyquist_svg("Generalised Nyquist: det(I + L) (|Re|, |Im| ≤ 5)", "det(I + L)", &dets, labels, 0.0)?;
    set.write_bytes(&common::with_suffix(stem, "-det.svg"), svg.as_bytes())?;
    Ok(())
}

fn export(a: ExportArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let f = ControllerFile::read(&a.controller)?;
    let design = f.to_design().map_err(|e| e.context(a.controller.display()))?;
    let (file_dt, file_m) = match design.discrete {
        Some((dt, m)) => (Some(dt), Some(m)),
        None => (None, None),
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
    let dc = DiscreteController::new(&design, dt, m).map_err(|e| e.context(a.controller.display()))?;
    let stem = common::json_stem(&a.out);
    let base = common::file_name(&stem);
    let name = match &a.name {
        Some(n) => n.clone(),
        None => {
            let s: String = base.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
            if s.starts_with(|c: char| c.is_ascii_digit()) { format!("c_{s}") } else { s }
        }
    };
    let (hp, cp) = (common::with_suffix(&stem, ".h"), common::with_suffix(&stem, ".c"));
    let (h, c) = dc.c_source(&name, &common::file_name(&hp))?;
    let mut set = OutputSet::new();
    set.write_bytes(&hp, h.as_bytes())?;
    set.write_bytes(&cp, c.as_bytes())?;
    let file = DiscreteControllerFile::new(
        &dc,
        f.outputs.iter().map(|o| format!("e_{o}")).collect(),
        f.inputs.clone(),
        vec![common::file_name(&cp), common::file_name(&hp)],
    )?;
    common::write_json(
        &mut set,
        &a.out,
        &Envelope::new(file.clone(), Some(ctx.provenance(&[&a.controller])?)),
    )?;
    ctx.say(format!(
        "{}: {} loop(s) at {} Hz ({}), {} section(s), {} states",
        common::file_name(&a.out),
        file.loops.len(),
        1.0 / dt,
        m.name(),
        file.loops.iter().map(|l| l.sections.len()).sum::<usize>(),
        file.state_space.a.len()
    ));
    common::commit(ctx, set)?;
    Ok(())
}
