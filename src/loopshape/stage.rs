//! `loopshape` as one library call: [`analyse`] runs every analysis of a [`Design`] on measured
//! FRFs — margins per loop with sequential loop closing, intervals, loop-at-a-time margins, the
//! full closed loop, step responses and gain tuning on a model, the robust-stability check
//! against an uncertainty model — and returns the `frfkit/loopshape@1` body with the figures
//! ([`super::figures`]), the closed-loop FRFs and the summary ([`super::summary`]); [`design`]
//! builds the design from loops and a decoupling.

use super::design::{ClosedLoopAnalysis, LoopAnalysis};
use super::figures::{closed_loop_figures, loop_figures, step_svg, t_grid_svg};
use super::file::{
    ClosedLoopResult, ComparedResult, EvaluationKind, LoopResult, LoopshapeFile, TimeDomainResult,
    TuningResult,
};
use super::time::{self, StepMatrix};
use crate::control::Design;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::io::names::{distinct_labels, file_name};
use crate::lti::{Domain, Method, StateSpace};
use crate::stage::{Figure, Notes};
use crate::uncertainty::{self, CheckedController};

/// A design from loops and an optional decoupling, as the user writes it.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRequest {
    /// Per loop (1-based index) its controller expression.
    pub loops: Vec<(usize, String)>,
    /// The compensators `T_u`, `T_y` (rows) of a decoupling, the plant channels it is for, and
    /// its name; without one, `T_u = T_y = I` (a square plant).
    pub decoupling: Option<Decoupling>,
    /// Sequential closing order (1-based loops).
    pub close: Vec<usize>,
    /// Loop sample time and discretisation (`None`: continuous).
    pub discrete: Option<(f64, Method)>,
    /// Skew of the disk margins.
    pub skew: f64,
}

impl DesignRequest {
    /// A continuous design of these loops (1-based index, controller expression), without
    /// decoupling, closed together, balanced disk margins.
    pub fn new(loops: Vec<(usize, String)>) -> Self {
        DesignRequest { loops, decoupling: None, close: Vec::new(), discrete: None, skew: 0.0 }
    }
}

/// Static compensators around the diagonal controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoupling {
    /// `T_u` rows, `nu × n`.
    pub tu: Vec<Vec<f64>>,
    /// `T_y` rows, `n × ny`.
    pub ty: Vec<Vec<f64>>,
    /// The plant inputs and outputs it is for.
    pub inputs: Vec<String>,
    /// Outputs.
    pub outputs: Vec<String>,
    /// Its name (file).
    pub source: String,
}

/// The design `req` describes for plants like `frf`, and a note when some loops stay open.
///
/// # Errors
/// A decoupling for other channels, a non-square plant without one, a loop index outside the
/// structure or given twice, a bad controller expression, a bad closing order.
pub fn design(req: &DesignRequest, frf: &Frf) -> Result<(Design, Notes)> {
    let (ny, nu, _) = frf.shape();
    let (tu, ty) = match &req.decoupling {
        Some(d) => {
            let (tu, ty) =
                (crate::numerics::linalg::from_rows(&d.tu), crate::numerics::linalg::from_rows(&d.ty));
            if d.inputs != frf.inputs || d.outputs != frf.outputs || tu.nrows() != nu || ty.ncols() != ny {
                return Err(Error::data(format!(
                    "{}: the decoupling is for inputs {:?} and outputs {:?}, the FRFs have {:?} and {:?}",
                    d.source, d.inputs, d.outputs, frf.inputs, frf.outputs
                )));
            }
            (tu, ty)
        }
        None => {
            if ny != nu {
                return Err(Error::data("a non-square plant needs a decoupling to define its loops")
                    .with_field("decoupling"));
            }
            (nalgebra::DMatrix::identity(nu, nu), nalgebra::DMatrix::identity(ny, ny))
        }
    };
    let n = tu.ncols();
    let mut loops: Vec<Option<crate::control::Controller>> = vec![None; n];
    for (i, expr) in &req.loops {
        let i = *i;
        if !(1..=n).contains(&i) {
            return Err(Error::usage(format!(
                "loop {i}: the loop index must be 1..{n} (the plant has {n} loops)"
            ))
            .with_field("loops"));
        }
        if loops[i - 1].is_some() {
            return Err(Error::usage(format!("loop {i} is given twice")).with_field("loops"));
        }
        loops[i - 1] = Some(
            crate::control::Controller::parse(expr)
                .map_err(|e| e.context(format!("loop {i}")).with_field("loops"))?,
        );
    }
    let close = req
        .close
        .iter()
        .map(|&c| {
            if (1..=n).contains(&c) {
                Ok(c - 1)
            } else {
                Err(Error::usage(format!("closing order: loop {c} is not one of 1..{n}")).with_field("close"))
            }
        })
        .collect::<Result<_>>()?;
    let mut notes = Notes::new();
    if loops.iter().any(Option::is_none) && n > 1 {
        notes.info("note: loops without a controller are open (C = 0) in the closed-loop analysis");
    }
    Ok((Design::new(loops, tu, ty, req.discrete, close, req.skew)?, notes))
}

/// Margin intervals from the FRFs' std.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalRequest {
    /// Samples of each FRF's confidence region (at most 100 000, `MAX_INTERVAL_SAMPLES`).
    pub samples: usize,
    /// Two-sided level.
    pub level: f64,
    /// Seed of the sampling.
    pub seed: u64,
}

/// Largest number of confidence-region samples per FRF for margin intervals (each is a full
/// margin analysis of every line), checked before any work.
pub const MAX_INTERVAL_SAMPLES: usize = 100_000;

/// Gain tuning by eq. (5.15).
#[derive(Debug, Clone, PartialEq)]
pub struct TuningRequest {
    /// `n²` weights, row-major over the step matrix.
    pub weights: Vec<f64>,
    /// Constraint: worst-case phase margin over all FRFs at least this \[°\].
    pub min_pm_deg: Option<f64>,
    /// Constraint: worst-case `‖S‖∞` over all FRFs at most this \[dB\].
    pub max_ms_db: Option<f64>,
}

/// The time domain on a nominal model.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeDomainRequest {
    /// The model's name (file).
    pub source: String,
    /// Discretisation of a continuous design's controllers.
    pub method: Method,
    /// Length of the step responses \[s\] (default: the closed loop's settling horizon, ≤ 30 s).
    pub step_time: Option<f64>,
    /// Overlay the steps with loop `i`'s (1-based) gain scaled by each factor (Figure 5.6).
    pub step_gains: Option<(usize, Vec<f64>)>,
    /// Tune the loop gains.
    pub tuning: Option<TuningRequest>,
    /// The name of the step-response CSV (recorded in the document).
    pub csv_name: String,
}

/// What to analyse.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyseRequest {
    /// Names of the FRFs (their files), in order.
    pub frf_names: Vec<String>,
    /// The decoupling file the structure came from, if any (recorded).
    pub decoupling: Option<String>,
    /// The controller file the design came from, if any (recorded).
    pub controller: Option<String>,
    /// Margin intervals.
    pub intervals: Option<IntervalRequest>,
    /// Open-loop poles of the plant in the right half plane (generalised Nyquist `P`).
    pub open_loop_unstable: usize,
    /// Plant poles at `s = 0`.
    pub plant_integrators: usize,
    /// Step responses and tuning on a model.
    pub time_domain: Option<TimeDomainRequest>,
    /// Also return the closed-loop FRFs `S`, `T`, `KS`, `SG` per input FRF.
    pub closed_loop_frfs: bool,
    /// Draw the figures.
    pub plot: bool,
}

impl AnalyseRequest {
    /// Margins of the design on the FRFs named so: a stable plant without integrators, no
    /// intervals, no time domain, no closed-loop FRFs, no figures.
    pub fn new(frf_names: Vec<String>) -> Self {
        AnalyseRequest {
            frf_names,
            decoupling: None,
            controller: None,
            intervals: None,
            open_loop_unstable: 0,
            plant_integrators: 0,
            time_domain: None,
            closed_loop_frfs: false,
            plot: false,
        }
    }
}

/// A controller to analyse beside the design (`--compare`, thesis §5.4): its name (file) and
/// its design (any controller: [`crate::control::AnyController::design_on`]).
#[derive(Debug, Clone)]
pub struct Compared {
    /// The controller file.
    pub name: String,
    /// The controller.
    pub design: Design,
}

/// Points of the comparison's `|T_ij|` grid on a model (log-spaced).
const COMPARE_POINTS: usize = 400;

/// What [`analyse`] found.
#[derive(Debug, Clone)]
pub struct AnalyseReport {
    /// The body of `frfkit/loopshape@1`.
    pub file: LoopshapeFile,
    /// The design to save: the tuned one after tuning, else the one analysed.
    pub saved: Design,
    /// The step responses as CSV (time and every variant's matrix), with a model.
    pub step_csv: Option<String>,
    /// Per input FRF: `("S", S)`, `("T", T)`, `("KS", KS)`, `("SG", SG)`, when asked for.
    pub closed_loop_frfs: Vec<Vec<(&'static str, Frf)>>,
    /// The step matrix (Figure 5.6), per loop the Bode and Nyquist plots of `L` and `|S|`,
    /// `|T|`, the `|T_ij|` grid (Figure 5.11) and `det(I + L)`, when asked for.
    pub figures: Vec<Figure>,
    /// The summary, in the order of Tables 4.1/5.1, with warnings.
    pub notes: Notes,
}

impl AnalyseReport {
    /// The headline numbers (docs/cli.md, `loopshape`): per loop (and `tuned_loop{N}` after a
    /// gain tuning) the worst margins over the FRFs — `loop{N}.gm_db`, `loop{N}.pm_deg` (when a
    /// crossing exists), `loop{N}.ms_db`, `loop{N}.mt_db` — and the robust check's values.
    pub fn values(&self) -> crate::stage::Values {
        let f = &self.file;
        let mut v = crate::stage::Values::new();
        let tuned = f.tuning.iter().flat_map(|t| t.loops.iter().map(|r| ("tuned_", r)));
        for (prefix, r) in f.loops.iter().map(|r| ("", r)).chain(tuned) {
            let w = &r.worst;
            let key = format!("{prefix}loop{}", r.index);
            if let Some(g) = &w.gain_margin {
                v.insert(format!("{key}.gm_db"), g.value.gain_margin_db.into());
            }
            if let Some(p) = &w.phase_margin {
                v.insert(format!("{key}.pm_deg"), p.value.phase_margin_deg.into());
            }
            v.insert(format!("{key}.ms_db"), w.ms.value.db.into());
            v.insert(format!("{key}.mt_db"), w.mt.value.db.into());
        }
        if let Some(r) = &f.robust {
            v.extend(r.values());
        }
        v
    }
}

fn to_results(d: &Design, an: &[LoopAnalysis]) -> Vec<LoopResult> {
    an.iter()
        .map(|l| LoopResult {
            index: l.index + 1,
            controller: match d.full {
                Some(_) => format!("K (full controller), loop broken at plant input {}", l.index + 1),
                None => d.loops[l.index].as_ref().map_or(String::new(), |c| c.expr.clone()),
            },
            closed_before: l.closed_before.iter().map(|c| c + 1).collect(),
            per_frf: l.margins.clone(),
            worst: l.worst.clone(),
            intervals: Vec::new(),
        })
        .collect()
}

/// Analyse `design` on `frfs` (the same channels; module doc). `model` is the nominal of the
/// time domain; `uncertainty` an uncertainty model (and its name) to check robust stability
/// against; `compared` other controllers analysed beside it (§5.4: margins, closed loop per
/// FRF, steps on the model and robust stability of each, the `|T_ij|` grid of all of them on
/// the model as in Figure 5.11, their steps overlaid as in Figure 5.13).
///
/// # Errors
/// FRFs of different channels, a structure that does not fit them, a line above the loop's
/// Nyquist frequency, a model or uncertainty model for other channels, bad tuning weights, and
/// what the analyses refuse.
pub fn analyse(
    req: &AnalyseRequest,
    frfs: &[Frf],
    design: &Design,
    model: Option<&StateSpace>,
    uncertainty: Option<(&uncertainty::Model, &str)>,
    compared: &[Compared],
) -> Result<AnalyseReport> {
    let names = &req.frf_names;
    // messages name the FRFs by their files
    let design = &Design { frf_names: names.clone(), ..design.clone() };
    check_request(req, frfs, design, compared)?;
    let first = &frfs[0];
    let labels: Vec<String> = distinct_labels(names);
    let mut notes = Notes::new();
    if design.full.is_some() {
        notes.info(
            "full controller: per-loop margins are loop-at-a-time at the plant inputs (the other inputs closed through K); sequential loop closing and gain tuning apply to designs of loops only",
        );
    }
    let analyses = design.analyse_loops(frfs)?;
    let mut loops = to_results(design, &analyses);
    if let Some(iv) = req.intervals {
        for (r, an) in loops.iter_mut().zip(&analyses) {
            r.intervals = frfs
                .iter()
                .map(|f| design.intervals(f, an.index, iv.samples, iv.level, iv.seed))
                .collect::<Result<_>>()?;
        }
        if frfs.iter().all(|f| f.std.is_none()) {
            notes.warn("margin intervals: no FRF carries std; no intervals computed");
        } else if design.full.is_some() {
            notes.warn("margin intervals: computed for designs of loops only, not for a full controller");
        }
    }
    let n_with = design.loops.iter().flatten().count();
    let lat = if design.loops.len() > 1 && n_with > 1 {
        to_results(design, &design.loop_at_a_time(frfs)?)
    } else {
        Vec::new()
    };
    let closed = closed_loops(design, frfs, names, req)?;
    let closed_results = closed_results_of(&closed, names);
    let mut figures = Vec::new();
    let mut saved = design.clone();
    let (mut time_domain, mut tuning, mut step_csv) = (None, None, None);
    let mut compared_steps = Vec::new();
    if let (Some(td), Some(model)) = (&req.time_domain, model) {
        let own = if compared.is_empty() {
            "design".to_string()
        } else {
            super::file::compared_label(req.controller.as_deref())
        };
        let out = time_domain_analysis(td, design, &own, model, frfs, compared, &mut notes)?;
        if req.plot {
            let title = if compared.is_empty() {
                "Closed-loop step responses on the model (Figure 5.6)"
            } else {
                "Closed-loop step responses of the controllers on the model (Figures 5.6, 5.13)"
            };
            figures.push(Figure::new("-step.svg", step_svg(title, &out.variants, out.dt, &out.outputs)?));
        }
        compared_steps = out.compared;
        step_csv = Some(step_table(&out.variants, out.dt));
        time_domain = Some(out.result);
        if let Some((t, tuned)) = out.tuning {
            tuning = Some(t);
            saved = tuned;
        }
    }
    if req.plot {
        figures.extend(loop_plots(req, design, &analyses, &loops, &labels)?);
        figures.extend(closed_loop_figures(&labels, &closed, &first.outputs)?);
    }
    let closed_loop_frfs = if req.closed_loop_frfs { closed_loop_frfs(&closed, frfs)? } else { Vec::new() };
    let robust = robust_check(design, uncertainty, first)?;
    let compared_results = compared_results(req, frfs, compared, &compared_steps, uncertainty)?;
    if req.plot && !compared.is_empty() {
        figures.push(comparison_figure(req, design, model, frfs, compared)?);
    }
    let file = LoopshapeFile {
        frfs: names.clone(),
        decoupling: req.decoupling.clone(),
        controller: req.controller.clone(),
        evaluation: EvaluationKind::of(design.discrete),
        fs_hz: design.discrete.map(|(dt, _)| 1.0 / dt),
        skew: design.skew,
        loops,
        loop_at_a_time: lat,
        closed_loop: closed_results,
        time_domain,
        tuning,
        robust,
        compared: compared_results,
    };
    notes.extend(file.notes(&labels));
    Ok(AnalyseReport { file, saved, step_csv, closed_loop_frfs, figures, notes })
}

/// The request checks of [`analyse`]: the interval limit, FRFs of the same channels, the
/// design (and every compared design) fitting each FRF.
fn check_request(req: &AnalyseRequest, frfs: &[Frf], design: &Design, compared: &[Compared]) -> Result<()> {
    if let Some(iv) = &req.intervals
        && iv.samples > MAX_INTERVAL_SAMPLES
    {
        return Err(Error::usage(format!(
            "{} samples of each FRF's confidence region are beyond the limit of {MAX_INTERVAL_SAMPLES}",
            iv.samples
        ))
        .with_field("intervals"));
    }
    let names = &req.frf_names;
    let first = frfs.first().ok_or_else(|| Error::usage("no FRF to analyse"))?;
    for (f, p) in frfs.iter().zip(names).skip(1) {
        if f.inputs != first.inputs || f.outputs != first.outputs {
            return Err(Error::data(format!(
                "{p}: channels {:?} → {:?}, but {} has {:?} → {:?}",
                f.inputs, f.outputs, names[0], first.inputs, first.outputs
            )));
        }
    }
    for (f, p) in frfs.iter().zip(names) {
        design.check(f).map_err(|e| e.context(p))?;
        for c in compared {
            c.design.check(f).map_err(|e| e.context(format!("{}: {p}", c.name)))?;
        }
    }
    Ok(())
}

/// Every loop's Bode, Nyquist and margin figures, titled by what the loop is and noted with
/// its Nyquist verdict per FRF.
fn loop_plots(
    req: &AnalyseRequest,
    design: &Design,
    analyses: &[LoopAnalysis],
    loops: &[LoopResult],
    labels: &[String],
) -> Result<Vec<Figure>> {
    let verdicts = design.loop_verdicts(analyses, req.plant_integrators, req.open_loop_unstable)?;
    let mut figures = Vec::new();
    for ((an, r), v) in analyses.iter().zip(loops).zip(&verdicts) {
        let i = r.index;
        let plant = match (
            design.full.is_some(),
            an.closed_before.is_empty(),
            req.decoupling.is_some() || req.controller.is_some(),
        ) {
            (true, true, _) => format!("(KG)_{i}{i}"),
            (true, false, _) => {
                format!("KG at plant input {i}, inputs {:?} closed through K", r.closed_before)
            }
            (false, false, _) => format!("G_eq (loops {:?} closed)·C{i}", r.closed_before),
            (false, true, true) => format!("(T_y·G·T_u)_{i}{i}·C{i}"),
            (false, true, false) => format!("G_{i}{i}·C{i}"),
        };
        let notes: Vec<String> = labels
            .iter()
            .zip(v)
            .map(|(l, v)| match v {
                Some(v) => format!("{l}: {}", v.headline()),
                None => format!(
                    "{l}: P of this loop unknown (MIMO plant with RHP poles or integrators): see det(I + L)"
                ),
            })
            .collect();
        figures.extend(loop_figures(i, &plant, labels, an, &notes)?);
    }
    Ok(figures)
}

/// The margins, closed loop, steps and robust stability of every compared controller.
fn compared_results(
    req: &AnalyseRequest,
    frfs: &[Frf],
    compared: &[Compared],
    compared_steps: &[(Vec<Vec<time::StepMetrics>>, Option<f64>)],
    uncertainty: Option<(&uncertainty::Model, &str)>,
) -> Result<Vec<ComparedResult>> {
    let names = &req.frf_names;
    let first = &frfs[0];
    let mut out = Vec::new();
    for (k, c) in compared.iter().enumerate() {
        let an = c.design.analyse_loops(frfs).map_err(|e| e.context(&c.name))?;
        let closed = closed_loops(&c.design, frfs, names, req).map_err(|e| e.context(&c.name))?;
        out.push(ComparedResult {
            controller: c.name.clone(),
            loops: to_results(&c.design, &an),
            closed_loop: closed_results_of(&closed, names),
            step_metrics: compared_steps.get(k).map(|s| s.0.clone()),
            max_pole_abs: compared_steps.get(k).and_then(|s| s.1),
            robust: robust_check(&c.design, uncertainty, first).map_err(|e| e.context(&c.name))?,
        });
    }
    Ok(out)
}

/// The full closed loop of `design` on every FRF.
fn closed_loops(
    design: &Design,
    frfs: &[Frf],
    names: &[String],
    req: &AnalyseRequest,
) -> Result<Vec<ClosedLoopAnalysis>> {
    frfs.iter()
        .zip(names)
        .map(|(f, p)| {
            design.closed_loop(f, req.plant_integrators, req.open_loop_unstable).map_err(|e| e.context(p))
        })
        .collect()
}

fn closed_results_of(closed: &[ClosedLoopAnalysis], names: &[String]) -> Vec<ClosedLoopResult> {
    closed
        .iter()
        .zip(names)
        .map(|(c, p)| ClosedLoopResult {
            frf: p.clone(),
            nyquist: c.nyquist.clone(),
            peaks: c.peaks.clone(),
            t_peaks: c.t_elements.clone(),
        })
        .collect()
}

/// Robust stability of `design` against the uncertainty model, if one is given.
fn robust_check(
    design: &Design,
    uncertainty: Option<(&uncertainty::Model, &str)>,
    first: &Frf,
) -> Result<Option<crate::uncertainty::file::RobustCheck>> {
    let Some((u, source)) = uncertainty else { return Ok(None) };
    if u.inputs != first.inputs || u.outputs != first.outputs {
        return Err(Error::data(format!(
            "{source}: the uncertainty model is for {:?} → {:?}, the FRFs {:?} → {:?}",
            u.inputs, u.outputs, first.inputs, first.outputs
        )));
    }
    if let Some(dt) = design.sample_time()
        && let Some(bad) = u.freq_hz.iter().find(|&&f| f * dt > 0.5)
    {
        return Err(Error::usage(format!(
            "{source}: line {bad} Hz lies above the Nyquist frequency of the loop rate"
        ))
        .with_field("fs"));
    }
    let controller = CheckedController { design, inputs: &first.inputs, outputs: &first.outputs, source: "" };
    Ok(Some(uncertainty::check(u, source, controller)?))
}

/// The `|T_ij|` grid of the design and every compared controller (Figure 5.11): on the model
/// when there is one (log-spaced from half the lowest measured line to ten times the highest,
/// below the Nyquist frequency of every sampled controller and of a discrete model), else on
/// the first FRF.
fn comparison_figure(
    req: &AnalyseRequest,
    design: &Design,
    model: Option<&StateSpace>,
    frfs: &[Frf],
    compared: &[Compared],
) -> Result<Figure> {
    let (frf, on) = match model {
        Some(m) => {
            let lines = frfs.iter().flat_map(|f| f.freq_hz.iter().copied()).filter(|f| *f > 0.0);
            let (lo, hi) = lines.fold((f64::INFINITY, 0.0f64), |(lo, hi), f| (lo.min(f), hi.max(f)));
            let nyquist = [m.domain.dt(), design.sample_time()]
                .into_iter()
                .chain(compared.iter().map(|c| c.design.sample_time()))
                .flatten()
                .map(|dt| 0.45 / dt)
                .fold(f64::INFINITY, f64::min);
            let (lo, hi) = (lo / 2.0, (hi * 10.0).min(nyquist));
            if !(lo > 0.0 && hi > lo) {
                return Err(Error::data("the FRFs have no positive line to compare the controllers at"));
            }
            let grid = crate::frf::log_grid(lo, hi, COMPARE_POINTS)?;
            let name = req.time_domain.as_ref().map_or("the model".to_string(), |t| file_name(&t.source));
            (Frf::from_model(m, &grid)?, format!("on {name}"))
        }
        None => (frfs[0].clone(), format!("on {}", file_name(&req.frf_names[0]))),
    };
    let mut labels = vec![super::file::compared_label(req.controller.as_deref())];
    let mut closed = vec![design.closed_loop(&frf, req.plant_integrators, req.open_loop_unstable)?];
    for c in compared {
        labels.push(file_name(&c.name));
        closed.push(
            c.design
                .closed_loop(&frf, req.plant_integrators, req.open_loop_unstable)
                .map_err(|e| e.context(&c.name))?,
        );
    }
    let title = format!("Complementary sensitivity T of the controllers {on} (Figure 5.11)");
    Ok(Figure::new("-compare-t.svg", t_grid_svg(&title, &labels, &closed, &frf.outputs)?))
}

/// What the time domain gave.
struct TimeDomain {
    result: TimeDomainResult,
    variants: Vec<(String, StepMatrix)>,
    dt: f64,
    outputs: Vec<String>,
    tuning: Option<(TuningResult, Design)>,
    /// The step figures and the closed loop's largest `|z|` of every compared controller.
    compared: Vec<(Vec<Vec<time::StepMetrics>>, Option<f64>)>,
}

fn time_domain_analysis(
    td: &TimeDomainRequest,
    design: &Design,
    own: &str,
    model: &StateSpace,
    frfs: &[Frf],
    compared: &[Compared],
    notes: &mut Notes,
) -> Result<TimeDomain> {
    let first = &frfs[0];
    if model.inputs != first.inputs || model.outputs != first.outputs {
        return Err(Error::data(format!(
            "{}: the model maps {:?} → {:?}, the FRFs {:?} → {:?}",
            td.source, model.inputs, model.outputs, first.inputs, first.outputs
        )));
    }
    if design.full.is_some() && (td.tuning.is_some() || td.step_gains.is_some()) {
        return Err(Error::usage(
            "gain tuning and {step_gains} scale the loops of a design; a full controller has none",
        ));
    }
    let plant = time::discrete_plant(model, design.sample_time()).map_err(|e| e.context(&td.source))?;
    let Domain::Discrete { dt } = plant.domain else {
        return Err(Error::numerical(format!("{}: the discretised plant is not discrete", td.source)));
    };
    let m = design.discrete.map_or(td.method, |(_, m)| m);
    let cl = time::design_loop(design, &plant, m)?;
    let compared_cl: Vec<time::TimeLoop> = compared
        .iter()
        .map(|c| time::design_loop(&c.design, &plant, m).map_err(|e| e.context(&c.name)))
        .collect::<Result<_>>()?;
    // one horizon for all: the slowest closed loop settles within it
    let horizon =
        compared_cl.iter().map(time::TimeLoop::response_horizon).fold(cl.response_horizon(), f64::max);
    let samples = step_samples(td, dt, horizon)?;
    // the largest pole magnitude while the loop is one state-space model; with long delays the
    // Nyquist count on the unit circle says whether it is stable (no magnitude)
    let radius = |cl: &time::TimeLoop| -> Result<Option<f64>> {
        Ok(match cl.stability()? {
            time::LoopStability::Poles(r) => Some(r),
            time::LoopStability::Nyquist(_) => None,
        })
    };
    let (growth, samples) = stability_cut(&cl, &td.source, samples, notes)?;
    let nominal = cl.step_matrix(samples)?;
    let mut variants: Vec<(String, StepMatrix)> = vec![(own.into(), nominal.clone())];
    let mut compared_metrics = Vec::new();
    for (c, cl) in compared.iter().zip(&compared_cl) {
        let step = cl.step_matrix(samples)?;
        compared_metrics.push((step.metrics.clone(), radius(cl)?));
        variants.push((file_name(&c.name), step));
    }
    if let Some((i, factors)) = &td.step_gains {
        let i = *i;
        if !((1..=design.loops.len()).contains(&i) && design.loops[i - 1].is_some()) {
            return Err(Error::usage(format!("{i} is not a loop with a controller")).with_field("step_gains"));
        }
        for &k in factors {
            let mut g = vec![1.0; design.loops.len()];
            g[i - 1] = k;
            let cl = time::design_loop(&design.scaled(&g)?, &plant, m)?;
            variants.push((format!("C{i} ×{k}"), cl.step_matrix(samples)?));
        }
    }
    let (mut cost, mut tuning) = (None, None);
    if let Some(t) = &td.tuning {
        let (result, tuned, tuned_step) = tune_on_model(t, design, &plant, m, samples, frfs)?;
        cost = Some(result.cost_start);
        variants.push(("tuned (eq. 5.15)".into(), tuned_step));
        tuning = Some((result, tuned));
    }
    let result = TimeDomainResult {
        model: td.source.clone(),
        fs_hz: 1.0 / dt,
        method: m.kind(),
        samples,
        csv: td.csv_name.clone(),
        metrics: nominal.metrics.clone(),
        max_pole_abs: growth,
        cost,
    };
    Ok(TimeDomain {
        result,
        variants,
        dt,
        outputs: plant.outputs.clone(),
        tuning,
        compared: compared_metrics,
    })
}

/// Samples of the step responses: `step_time`, else the slowest loop's settling `horizon`
/// (at most 30 s), within the simulation limit.
fn step_samples(td: &TimeDomainRequest, dt: f64, horizon: f64) -> Result<usize> {
    let samples = match td.step_time {
        Some(t) if t > 0.0 && t.is_finite() => (t / dt).round().max(2.0) as usize,
        Some(t) => {
            return Err(
                Error::usage(format!("the step length {t} s must be positive")).with_field("step_time")
            );
        }
        None => ((horizon.min(30.0)) / dt).round().max(2.0) as usize,
    };
    if samples > crate::sim::MAX_STEP_SAMPLES {
        return Err(Error::usage(format!(
            "a step response of {} s at dt = {dt} s is {samples} samples, beyond the limit of {}: shorten it",
            td.step_time.unwrap_or(0.0),
            crate::sim::MAX_STEP_SAMPLES
        ))
        .with_field("step_time"));
    }
    Ok(samples)
}

/// The closed loop's largest `|z|` (none with delays too long to realise, where the Nyquist
/// count on the unit circle decides) and the step length: an unstable loop's steps end where
/// they have grown by e^10.
fn stability_cut(
    cl: &time::TimeLoop,
    source: &str,
    samples: usize,
    notes: &mut Notes,
) -> Result<(Option<f64>, usize)> {
    let stability = cl.stability()?;
    let growth = match &stability {
        time::LoopStability::Poles(r) => Some(*r),
        time::LoopStability::Nyquist(v) => {
            notes.info(format!(
                "the closed loop on {} has delays too long to realise as states: {} by the Nyquist count on the unit circle",
                file_name(source),
                v.headline()
            ));
            None
        }
    };
    let samples = match (growth, &stability) {
        (Some(g), _) if g >= 1.0 => {
            notes.warn(format!(
                "the closed loop on {} is unstable (|z| = {g:.4}): the step responses diverge; shown until they grow by e^10",
                file_name(source)
            ));
            samples.min((10.0 / g.ln().max(1e-9)).ceil().max(2.0) as usize)
        }
        (None, time::LoopStability::Nyquist(v)) if !v.stable => {
            notes.warn(format!(
                "the closed loop on {} is not shown stable ({}): the step responses are cut where they pass 1e10",
                file_name(source),
                v.headline()
            ));
            samples
        }
        _ => samples,
    };
    Ok((growth, samples))
}

/// The loop gains tuned on the model (eq. 5.15) under the margin constraints on the FRFs: the
/// result, the tuned design and its steps.
fn tune_on_model(
    t: &TuningRequest,
    design: &Design,
    plant: &StateSpace,
    m: Method,
    samples: usize,
    frfs: &[Frf],
) -> Result<(TuningResult, Design, StepMatrix)> {
    let penalty =
        |d: &Design| -> Result<f64> { Ok(violation(&d.analyse_loops(frfs)?, t.min_pm_deg, t.max_ms_db).0) };
    let tuned_gains = time::tune_gains(design, plant, m, &t.weights, samples, &penalty)?;
    let tuned = design.scaled(&tuned_gains.gains)?;
    let tuned_an = tuned.analyse_loops(frfs)?;
    let (_, violations) = violation(&tuned_an, t.min_pm_deg, t.max_ms_db);
    let tuned_step = time::design_loop(&tuned, plant, m)?.step_matrix(samples)?;
    let result = TuningResult {
        weights: t.weights.clone(),
        min_pm_deg: t.min_pm_deg,
        max_ms_db: t.max_ms_db,
        gains: tuned_gains.gains.clone(),
        controllers: tuned.loops.iter().map(|c| c.as_ref().map(|c| c.expr.clone())).collect(),
        cost_start: tuned_gains.cost_start,
        cost: tuned_gains.cost,
        evaluations: tuned_gains.evaluations,
        metrics: tuned_step.metrics.clone(),
        loops: to_results(&tuned, &tuned_an),
        violations,
    };
    Ok((result, tuned, tuned_step))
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

/// The step responses as CSV: `time`, then per variant every `y_i ← r_j`.
fn step_table(variants: &[(String, StepMatrix)], dt: f64) -> String {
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

/// `S`, `T`, `KS`, `SG` per FRF, named by the loop's signals (`r_y`, `e_y`, `d_u`).
fn closed_loop_frfs(closed: &[ClosedLoopAnalysis], frfs: &[Frf]) -> Result<Vec<Vec<(&'static str, Frf)>>> {
    let (ins, outs) = (&frfs[0].inputs, &frfs[0].outputs);
    let r: Vec<String> = outs.iter().map(|o| format!("r_{o}")).collect();
    let e: Vec<String> = outs.iter().map(|o| format!("e_{o}")).collect();
    let du: Vec<String> = ins.iter().map(|u| format!("d_{u}")).collect();
    closed
        .iter()
        .zip(frfs)
        .map(|(c, f)| {
            [("S", &c.s, &r, &e), ("T", &c.t, &r, outs), ("KS", &c.ks, &r, ins), ("SG", &c.sg, &du, outs)]
                .into_iter()
                .map(|(tag, m, i, o)| {
                    let mut g = Frf::from_matrices(i.clone(), o.clone(), c.freq_hz.clone(), m)?;
                    g.operating_point = f.operating_point.clone();
                    Ok((tag, g))
                })
                .collect()
        })
        .collect()
}
