//! `loopshape` and `loopshape export` as library calls: [`analyse`] runs every analysis of a
//! [`Design`] on measured FRFs — margins per loop with sequential loop closing, intervals,
//! loop-at-a-time margins, the full closed loop, step responses and gain tuning on a model, the
//! robust-stability check against an uncertainty model — and returns the `frfkit/loopshape@1`
//! body with the figures, the closed-loop FRFs and the summary; [`export`] discretises a design
//! for a real-time target.

use super::design::{ClosedLoopAnalysis, LoopAnalysis};
use super::export::DiscreteController;
use super::file::{
    ClosedLoopResult, DiscreteControllerFile, EvaluationKind, LoopResult, LoopshapeFile, TimeDomainResult,
    TuningResult,
};
use super::time::{self, StepMatrix, StepMetrics};
use crate::C64;
use crate::control::{ControllerFile, Design};
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::lti::{Domain, Method, StateSpace};
use crate::plot::bode::{Series, Style, bode_svg};
use crate::plot::time::{Panel, Trace, time_grid_svg};
use crate::plot::xy::{Curve, line_svg, semilogx_panels_svg};
use crate::stage::{Figure, Notes};
use crate::uncertainty::{self, CheckedController};
use std::path::Path;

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
    /// Samples of each FRF's confidence region.
    pub samples: usize,
    /// Two-sided level.
    pub level: f64,
    /// Seed of the sampling.
    pub seed: u64,
}

/// Gain tuning by eq. (5.15).
#[derive(Debug, Clone, PartialEq)]
pub struct TuningRequest {
    /// `n²` weights, row-major over the step matrix.
    pub weights: Vec<f64>,
    /// Constraint: worst-case phase margin over all FRFs at least this [°].
    pub min_pm_deg: Option<f64>,
    /// Constraint: worst-case `‖S‖∞` over all FRFs at most this [dB].
    pub max_ms_db: Option<f64>,
}

/// The time domain on a nominal model.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeDomainRequest {
    /// The model's name (file).
    pub source: String,
    /// Discretisation of a continuous design's controllers.
    pub method: Method,
    /// Length of the step responses [s] (default: the closed loop's settling horizon, ≤ 30 s).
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

fn file_name(path: &str) -> String {
    Path::new(path).file_name().map_or(path.to_string(), |n| n.to_string_lossy().into_owned())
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

/// Analyse `design` on `frfs` (the same channels; module doc). `model` is the nominal of the
/// time domain; `uncertainty` an uncertainty model (and its name) to check robust stability
/// against.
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
) -> Result<AnalyseReport> {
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
    }
    let labels: Vec<String> = names.iter().map(|p| file_name(p)).collect();
    let mut notes = Notes::new();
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
        }
    }
    let n_with = design.loops.iter().flatten().count();
    let lat = if design.loops.len() > 1 && n_with > 1 {
        to_results(design, &design.loop_at_a_time(frfs)?)
    } else {
        Vec::new()
    };
    let closed: Vec<ClosedLoopAnalysis> = frfs
        .iter()
        .zip(names)
        .map(|(f, p)| {
            design.closed_loop(f, req.plant_integrators, req.open_loop_unstable).map_err(|e| e.context(p))
        })
        .collect::<Result<_>>()?;
    let closed_results: Vec<ClosedLoopResult> = closed
        .iter()
        .zip(names)
        .map(|(c, p)| ClosedLoopResult {
            frf: p.clone(),
            nyquist: c.nyquist.clone(),
            peaks: c.peaks.clone(),
            t_peaks: c.t_elements.clone(),
        })
        .collect();
    let mut figures = Vec::new();
    let mut saved = design.clone();
    let (mut time_domain, mut tuning, mut step_csv) = (None, None, None);
    if let (Some(td), Some(model)) = (&req.time_domain, model) {
        let out = time_domain_analysis(td, design, model, frfs, &mut notes)?;
        if req.plot {
            figures.push(Figure::new("-step.svg", step_svg(&out.variants, out.dt, &out.outputs)?));
        }
        step_csv = Some(step_table(&out.variants, out.dt));
        time_domain = Some(out.result);
        if let Some((t, tuned)) = out.tuning {
            tuning = Some(t);
            saved = tuned;
        }
    }
    if req.plot {
        for (an, r) in analyses.iter().zip(&loops) {
            let i = r.index;
            let plant =
                match (an.closed_before.is_empty(), req.decoupling.is_some() || req.controller.is_some()) {
                    (false, _) => format!("G_eq (loops {:?} closed)", r.closed_before),
                    (true, true) => format!("(T_y·G·T_u)_{i}{i}"),
                    (true, false) => format!("G_{i}{i}"),
                };
            figures.extend(loop_figures(i, &plant, &labels, &an.gains)?);
        }
        figures.extend(closed_loop_figures(&labels, &closed, &first.outputs)?);
    }
    let closed_loop_frfs = if req.closed_loop_frfs { closed_loop_frfs(&closed, frfs)? } else { Vec::new() };
    let robust = match uncertainty {
        Some((u, source)) => {
            if u.inputs != first.inputs || u.outputs != first.outputs {
                return Err(Error::data(format!(
                    "{source}: the uncertainty model is for {:?} → {:?}, the FRFs {:?} → {:?}",
                    u.inputs, u.outputs, first.inputs, first.outputs
                )));
            }
            if let Some((dt, _)) = design.discrete
                && let Some(bad) = u.freq_hz.iter().find(|&&f| f * dt > 0.5)
            {
                return Err(Error::usage(format!(
                    "{source}: line {bad} Hz lies above the Nyquist frequency of the loop rate"
                ))
                .with_field("fs"));
            }
            let controller =
                CheckedController { design, inputs: &first.inputs, outputs: &first.outputs, source: "" };
            Some(uncertainty::check(u, source, controller)?)
        }
        None => None,
    };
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
    };
    notes.extend(file.notes(&labels));
    Ok(AnalyseReport { file, saved, step_csv, closed_loop_frfs, figures, notes })
}

/// What the time domain gave.
struct TimeDomain {
    result: TimeDomainResult,
    variants: Vec<(String, StepMatrix)>,
    dt: f64,
    outputs: Vec<String>,
    tuning: Option<(TuningResult, Design)>,
}

fn time_domain_analysis(
    td: &TimeDomainRequest,
    design: &Design,
    model: &StateSpace,
    frfs: &[Frf],
    notes: &mut Notes,
) -> Result<TimeDomain> {
    let first = &frfs[0];
    if model.inputs != first.inputs || model.outputs != first.outputs {
        return Err(Error::data(format!(
            "{}: the model maps {:?} → {:?}, the FRFs {:?} → {:?}",
            td.source, model.inputs, model.outputs, first.inputs, first.outputs
        )));
    }
    let plant =
        time::discrete_plant(model, design.discrete.map(|(dt, _)| dt)).map_err(|e| e.context(&td.source))?;
    let Domain::Discrete { dt } = plant.domain else { unreachable!("discrete_plant") };
    let m = design.discrete.map_or(td.method, |(_, m)| m);
    let cl = time::design_loop(design, &plant, m)?;
    let samples = match td.step_time {
        Some(t) if t > 0.0 && t.is_finite() => (t / dt).round().max(2.0) as usize,
        Some(t) => {
            return Err(
                Error::usage(format!("the step length {t} s must be positive")).with_field("step_time")
            );
        }
        None => ((cl.response_horizon().min(30.0)) / dt).round().max(2.0) as usize,
    };
    let growth = cl.poles().iter().map(|p| p.norm()).fold(0.0, f64::max);
    let samples = if growth >= 1.0 {
        notes.warn(format!(
            "the closed loop on {} is unstable (|z| = {growth:.4}): the step responses diverge; shown until they grow by e^10",
            file_name(&td.source)
        ));
        samples.min((10.0 / growth.ln().max(1e-9)).ceil().max(2.0) as usize)
    } else {
        samples
    };
    let nominal = time::step_matrix(&cl, samples)?;
    let mut variants: Vec<(String, StepMatrix)> = vec![("design".into(), nominal.clone())];
    if let Some((i, factors)) = &td.step_gains {
        let i = *i;
        if !((1..=design.loops.len()).contains(&i) && design.loops[i - 1].is_some()) {
            return Err(Error::usage(format!("{i} is not a loop with a controller")).with_field("step_gains"));
        }
        for &k in factors {
            let mut g = vec![1.0; design.loops.len()];
            g[i - 1] = k;
            let cl = time::design_loop(&design.scaled(&g)?, &plant, m)?;
            variants.push((format!("C{i} ×{k}"), time::step_matrix(&cl, samples)?));
        }
    }
    let mut cost = None;
    let mut tuning = None;
    if let Some(t) = &td.tuning {
        let penalty = |d: &Design| -> Result<f64> {
            Ok(violation(&d.analyse_loops(frfs)?, t.min_pm_deg, t.max_ms_db).0)
        };
        let tuned_gains = time::tune_gains(design, &plant, m, &t.weights, samples, &penalty)?;
        cost = Some(tuned_gains.cost_start);
        let tuned = design.scaled(&tuned_gains.gains)?;
        let tuned_an = tuned.analyse_loops(frfs)?;
        let (_, violations) = violation(&tuned_an, t.min_pm_deg, t.max_ms_db);
        let tuned_step = time::step_matrix(&time::design_loop(&tuned, &plant, m)?, samples)?;
        variants.push(("tuned (eq. 5.15)".into(), tuned_step.clone()));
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
        tuning = Some((result, tuned));
    }
    let result = TimeDomainResult {
        model: td.source.clone(),
        fs_hz: 1.0 / dt,
        method: m.kind(),
        samples,
        csv: td.csv_name.clone(),
        metrics: nominal.metrics.clone(),
        cost,
    };
    Ok(TimeDomain { result, variants, dt, outputs: plant.outputs.clone(), tuning })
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

fn curves<'a>(freqs: &[&'a [f64]], vals: &'a [Vec<f64>], labels: &'a [String]) -> Vec<Curve<'a>> {
    vals.iter().zip(freqs).zip(labels).map(|((y, f), l)| Curve { label: l, x: f, y }).collect()
}

fn loop_figures(
    i: usize,
    plant: &str,
    labels: &[String],
    gains: &[(Vec<f64>, Vec<C64>)],
) -> Result<Vec<Figure>> {
    let frfs: Vec<Frf> = gains
        .iter()
        .map(|(f, l)| Frf::new(vec!["e".into()], vec![format!("L{i}")], f.clone(), l.clone()))
        .collect::<Result<_>>()?;
    let series: Vec<Series> =
        frfs.iter().zip(labels).map(|(f, l)| Series { label: l, frf: f, style: Style::Line }).collect();
    let bode = bode_svg(&format!("Loop {i}: L = {plant}·C{i}"), &series)?;
    let values: Vec<Vec<C64>> = gains.iter().map(|(_, l)| l.clone()).collect();
    let nyquist = nyquist_svg(&format!("Nyquist of L{i} (|Re|, |Im| ≤ 5)"), "L", &values, labels, -1.0)?;
    let s_db: Vec<Vec<f64>> =
        gains.iter().map(|(_, l)| l.iter().map(|v| -20.0 * (1.0 + v).norm().log10()).collect()).collect();
    let t_db: Vec<Vec<f64>> = gains
        .iter()
        .map(|(_, l)| l.iter().map(|v| 20.0 * (v / (1.0 + v)).norm().log10()).collect())
        .collect();
    let freqs: Vec<&[f64]> = gains.iter().map(|(f, _)| f.as_slice()).collect();
    let st = semilogx_panels_svg(
        &format!("Sensitivity and complementary sensitivity of loop {i}"),
        "Magnitude [dB]",
        &[
            ("|S| = |1/(1 + L)|".into(), curves(&freqs, &s_db, labels)),
            ("|T| = |L/(1 + L)|".into(), curves(&freqs, &t_db, labels)),
        ],
        2,
    )?;
    Ok(vec![
        Figure::new(format!("-loop{i}.svg"), bode),
        Figure::new(format!("-loop{i}-nyquist.svg"), nyquist),
        Figure::new(format!("-loop{i}-st.svg"), st),
    ])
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

fn closed_loop_figures(
    labels: &[String],
    closed: &[ClosedLoopAnalysis],
    outputs: &[String],
) -> Result<Vec<Figure>> {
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
    let t = semilogx_panels_svg(
        "Complementary sensitivity T = G K (I + G K)⁻¹ (Figure 5.11)",
        "Magnitude [dB]",
        &panels,
        ny,
    )?;
    let dets: Vec<Vec<C64>> = closed.iter().map(|c| c.det.clone()).collect();
    let det =
        nyquist_svg("Generalised Nyquist: det(I + L) (|Re|, |Im| ≤ 5)", "det(I + L)", &dets, labels, 0.0)?;
    Ok(vec![Figure::new("-t.svg", t), Figure::new("-det.svg", det)])
}

impl LoopshapeFile {
    /// The summary in the order of Tables 4.1/5.1: every loop's worst case, the loop-at-a-time
    /// margins, the closed loop per FRF, the step figures, the robust check and the tuning;
    /// `labels` name the FRFs.
    pub fn notes(&self, labels: &[String]) -> Notes {
        let mut n = Notes::new();
        for r in &self.loops {
            loop_table(&mut n, r, labels, "");
        }
        if !self.loop_at_a_time.is_empty() {
            n.info("loop-at-a-time (each loop broken, all others closed):");
            for r in &self.loop_at_a_time {
                let w = &r.worst;
                let pm = w
                    .phase_margin
                    .as_ref()
                    .map_or("—".into(), |p| format!("{:.1}°", p.value.phase_margin_deg));
                let gm = w
                    .gain_margin
                    .as_ref()
                    .map_or("—".into(), |g| format!("{:.2} dB", g.value.gain_margin_db));
                let disk = r.per_frf.iter().map(|m| m.disk.alpha).fold(f64::INFINITY, f64::min);
                n.info(format!(
                    "  loop {}: PM {pm}, GM {gm}, ‖S‖∞ {:.2} dB, disk α {disk:.3} (worst over FRFs)",
                    r.index, w.ms.value.db
                ));
            }
        }
        n.info("closed loop K = T_u·diag(C_i)·T_y, generalised Nyquist on det(I + L):");
        for (c, l) in self.closed_loop.iter().zip(labels) {
            let v = &c.nyquist;
            let verdict = if v.stable {
                "stable".to_string()
            } else {
                format!("UNSTABLE ({} closed-loop pole(s) in the RHP)", v.closed_loop_unstable)
            };
            n.info(format!(
                "  {l}: {verdict}; N = {}, P = {}, m = {}; σ̄(S) {:.2} dB @ {:.3} Hz, σ̄(T) {:.2} dB @ {:.3} Hz",
                v.encirclements, v.open_loop_unstable, v.integrators, c.peaks.s.db, c.peaks.s.f_hz, c.peaks.t.db, c.peaks.t.f_hz
            ));
            for w in &v.warnings {
                n.warn(format!("{l}: {w}"));
            }
        }
        if let Some(t) = &self.time_domain {
            n.info(format!("step responses on {} at {} Hz ({}):", t.model, t.fs_hz, t.method));
            step_lines(&mut n, &t.metrics);
        }
        if let Some(r) = &self.robust {
            n.extend(r.notes());
        }
        if let Some(t) = &self.tuning {
            n.info(format!(
                "gain tuning (eq. 5.15, weights {:?}): cost {:.4} → {:.4} in {} evaluations, gains ×{:?}",
                t.weights, t.cost_start, t.cost, t.evaluations, t.gains
            ));
            step_lines(&mut n, &t.metrics);
            for r in &t.loops {
                loop_table(&mut n, r, labels, "tuned ");
            }
            for v in &t.violations {
                n.warn(format!("the tuned design violates {v}"));
            }
        }
        n
    }
}

fn step_lines(n: &mut Notes, m: &[Vec<StepMetrics>]) {
    for (i, row) in m.iter().enumerate() {
        for (j, e) in row.iter().enumerate() {
            if i == j {
                n.info(format!(
                    "  y{0}←r{0}: rise {1}, overshoot {2}, settling {3}, final {4:.4}",
                    i + 1,
                    e.rise_time_s.map_or("—".into(), |t| format!("{:.4} s", t)),
                    e.overshoot_pct.map_or("—".into(), |o| format!("{o:.1} %")),
                    e.settling_time_s.map_or("—".into(), |t| format!("{t:.3} s")),
                    e.final_value
                ));
            } else {
                n.info(format!(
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

fn loop_table(n: &mut Notes, r: &LoopResult, labels: &[String], prefix: &str) {
    let closed = if r.closed_before.is_empty() {
        String::new()
    } else {
        format!(" on the equivalent plant with loop(s) {:?} closed (eq. 5.13)", r.closed_before)
    };
    n.info(format!(
        "{prefix}loop {}: C = {}{closed}; worst case over {} FRF(s):",
        r.index,
        r.controller,
        r.per_frf.len()
    ));
    let w = &r.worst;
    match &w.gain_margin {
        Some(g) => n.info(format!(
            "  GM      {:>8.2} dB  @ {:>8.3} Hz  ({})",
            g.value.gain_margin_db, g.value.f_hz, labels[g.frf]
        )),
        None => n.info("  GM      no phase crossover in the data"),
    }
    match &w.phase_margin {
        Some(p) => n.info(format!(
            "  PM      {:>8.2} °   @ {:>8.3} Hz  ({})",
            p.value.phase_margin_deg, p.value.f_hz, labels[p.frf]
        )),
        None => n.info("  PM      no gain crossover in the data"),
    }
    n.info(format!(
        "  ‖S‖∞    {:>8.2} dB  @ {:>8.3} Hz  ({})",
        w.ms.value.db, w.ms.value.f_hz, labels[w.ms.frf]
    ));
    n.info(format!(
        "  ‖T‖∞    {:>8.2} dB  @ {:>8.3} Hz  ({})",
        w.mt.value.db, w.mt.value.f_hz, labels[w.mt.frf]
    ));
    let disk = r.per_frf.iter().zip(labels).min_by(|a, b| a.0.disk.alpha.total_cmp(&b.0.disk.alpha));
    if let Some((m, l)) = disk {
        let upper = m.disk.gain_upper.map_or("∞".to_string(), |g| format!("{:.2} dB", 20.0 * g.log10()));
        n.info(format!(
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
            n.info(format!(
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
            n.warn(format!("loop {} on {l} is conditionally stable (a lower gain margin exists)", r.index));
        }
        for wmsg in &m.warnings {
            n.warn(format!("loop {} on {l}: {wmsg}", r.index));
        }
    }
}

/// What to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportRequest {
    /// Loop sample time [s] and discretisation.
    pub dt: f64,
    /// The discretisation.
    pub method: Method,
    /// C identifier prefix.
    pub c_name: String,
    /// The C header's file name (the source includes it).
    pub header_file: String,
    /// The C files' names, recorded in the document.
    pub c_files: Vec<String>,
}

/// The exported controller.
#[derive(Debug, Clone)]
pub struct ExportReport {
    /// The body of `frfkit/discrete-controller@1`.
    pub file: DiscreteControllerFile,
    /// The C header.
    pub header: String,
    /// The C source.
    pub source: String,
    /// The summary.
    pub notes: Notes,
}

/// The discrete controller of `controller` (a `frfkit/controller@1` file, `name` for messages)
/// for a real-time target: per loop the discrete state space and second-order sections, the
/// whole MIMO controller as one state space, and a dependency-free C99 implementation.
///
/// # Errors
/// A loop rate that is not positive, a controller that cannot be discretised (a delay that is
/// not a whole number of samples, ...).
pub fn export(req: &ExportRequest, controller: &ControllerFile, name: &str) -> Result<ExportReport> {
    if !(req.dt > 0.0 && req.dt.is_finite()) {
        return Err(
            Error::usage(format!("the loop rate {} Hz must be positive", 1.0 / req.dt)).with_field("fs")
        );
    }
    let design = controller.to_design().map_err(|e| e.context(name))?;
    let dc = DiscreteController::new(&design, req.dt, req.method).map_err(|e| e.context(name))?;
    let (header, source) = dc.c_source(&req.c_name, &req.header_file)?;
    let file = DiscreteControllerFile::new(
        &dc,
        controller.outputs.iter().map(|o| format!("e_{o}")).collect(),
        controller.inputs.clone(),
        req.c_files.clone(),
    )?;
    let mut notes = Notes::new();
    notes.info(format!(
        "{} loop(s) at {} Hz ({}), {} section(s), {} states",
        file.loops.len(),
        1.0 / req.dt,
        req.method.name(),
        file.loops.iter().map(|l| l.sections.len()).sum::<usize>(),
        file.state_space.a.len()
    ));
    Ok(ExportReport { file, header, source, notes })
}
