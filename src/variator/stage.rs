//! `variator-fit` as library calls: [`kappa_from_equilibrium`] turns an equilibrium record into
//! the thrust-ratio curve (§6.3.2), [`fit`] fits σ_CMM per operating point and one Shafai c_r to
//! FRFs at several operating points (§6.3–6.4, appendix E) and returns the `frfkit/variator@1`
//! body with its figures and summary.

use super::equilibrium::{self, Detection};
use super::file::{
    CmmResult, ElementErrorEntry, EquilibriumPoint, KappaFile, ShafaiResult, VariatorFile, VariatorPoint,
};
use super::fit::{self, Kind, Naming, PointData, PointFit};
use super::kappa::KappaCurve;
use super::{Params, geometry};
use crate::error::{Error, Result};
use crate::frf::{Frf, log_grid};
use crate::io::envelope::Envelope;
use crate::io::experiment::Experiment;
use crate::plot::bode::{Series, Style, bode_svg};
use crate::plot::xy::{Curve, XyPanel, panels_svg};
use crate::stage::{Figure, Notes};
use std::path::Path;

/// Where the secondary radius of an equilibrium record comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RadiusSource {
    /// The geometry at the speed ratio (no slip).
    Geometry,
    /// A measured radius column `R_s` \[m\].
    Radius(String),
    /// A measured sheave-position column `x_s` \[m\].
    Sheave(String),
}

/// How to read an equilibrium record.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumRequest {
    /// Columns of `p_p`, `p_s` \[Pa\], `N_p`, `N_s` \[rpm\].
    pub columns: [String; 4],
    /// The secondary radius.
    pub radius: RadiusSource,
    /// Take the steps from this column (a step counter) instead of detecting them.
    pub step_column: Option<String>,
    /// Seconds dropped at the start of every step.
    pub settle_s: f64,
    /// Seconds of steady data a step needs after that.
    pub min_s: f64,
    /// Relative primary-pressure change that starts a new step.
    pub step_tol: f64,
    /// Largest relative ratio drift between the halves of a kept step.
    pub drift_tol: f64,
    /// Half-width in `r_s` of the local cubic regression of `ln κ`; `None`: chosen at every
    /// point by local cross-validation ([`KappaCurve::fit_adaptive`]).
    pub half_width: Option<f64>,
    /// The record's name (file), for messages and the description.
    pub source: String,
}

/// The thrust-ratio curve from an equilibrium record: steady segments detected (or labelled)
/// and averaged, `κ = F_p/F_s` by eqs. (2.4)–(2.5), then `ln κ` and its slope by local cubic
/// regression.
///
/// # Errors
/// A missing column, fewer than six steady steps, and what the regression refuses.
pub fn kappa_from_equilibrium(
    req: &EquilibriumRequest,
    e: &Experiment,
    params: &Params,
) -> Result<(KappaFile, Notes)> {
    let get = |name: &str| e.column(name);
    let det = Detection {
        step_tol: req.step_tol,
        settle: (req.settle_s * e.fs_hz).round() as usize,
        min_len: ((req.min_s * e.fs_hz).round() as usize).max(2),
        drift_tol: req.drift_tol,
    };
    let rs_m: Option<Vec<f64>> = match &req.radius {
        RadiusSource::Geometry => None,
        RadiusSource::Radius(c) => Some(get(c)?.to_vec()),
        RadiusSource::Sheave(c) => {
            Some(get(c)?.iter().map(|&x| geometry::radius_from_sheave(params, x)).collect())
        }
    };
    let bounds =
        req.step_column.as_ref().map(|c| Ok::<_, Error>(equilibrium::labelled_steps(get(c)?))).transpose()?;
    let [pp, ps, np, ns] = &req.columns;
    let rec =
        equilibrium::Record { pp: get(pp)?, ps: get(ps)?, np: get(np)?, ns: get(ns)?, rs_m: rs_m.as_deref() };
    let (seg, rej) =
        equilibrium::averaged_with_rejections(params, &rec, bounds.as_deref(), &det).map_err(|err| {
            // the numerics name columns by their roles; name the file's columns
            let mut msg = err.to_string();
            let radius = match &req.radius {
                RadiusSource::Radius(c) | RadiusSource::Sheave(c) => c.as_str(),
                RadiusSource::Geometry => "Rs",
            };
            for (role, name) in ["pp", "ps", "Np", "Ns", "Rs"]
                .iter()
                .zip([pp, ps, np, ns].map(String::as_str).into_iter().chain([radius]))
            {
                if role != &name {
                    msg = msg.replace(&format!("column '{role}'"), &format!("column '{name}'"));
                }
            }
            Error::data(format!("{}: {msg}", req.source))
        })?;
    if seg.len() < 6 {
        return Err(Error::data(format!(
            "{}: only {} steady step(s) found (need 6 or more): check the settling time, the minimum step length and the step and drift tolerances",
            req.source,
            seg.len()
        ))
        .with_field("settle_s"));
    }
    let rs: Vec<f64> = seg.iter().map(|s| s.rs).collect();
    let kappa: Vec<f64> = seg.iter().map(|s| s.kappa).collect();
    let mut notes = Notes::new();
    notes.info(format!(
        "{}: {} steady step(s); rejected {} too short (< settle + minimum length) and {} drifting (worst ratio drift {:.2e}); pressure noise {:.3} Pa (the step detector's tolerance follows it)",
        req.source,
        seg.len(),
        rej.short,
        rej.drifting,
        rej.worst_drift,
        rej.pressure_noise
    ));
    let name = Path::new(&req.source).file_name().map_or(req.source.clone(), |n| n.to_string_lossy().into());
    let (curve, how) = match req.half_width {
        Some(h) => (
            KappaCurve::fit(&rs, &kappa, h).map_err(|err| err.context(&req.source))?,
            format!("half-width {h}"),
        ),
        None => {
            let (curve, info) =
                KappaCurve::fit_adaptive(&rs, &kappa).map_err(|err| err.context(&req.source))?;
            let ends: Vec<f64> =
                curve.rs.iter().zip(&info.one_sided).filter(|(_, o)| **o).map(|(r, _)| *r).collect();
            if !ends.is_empty() {
                let std = curve.dln_kappa_std.as_deref().unwrap_or(&[]);
                let worst = curve
                    .rs
                    .iter()
                    .zip(std)
                    .zip(&info.one_sided)
                    .filter(|(_, o)| **o)
                    .map(|((_, s), _)| *s)
                    .fold(0.0, f64::max);
                let lo: Vec<f64> =
                    ends.iter().copied().filter(|r| *r < curve.rs[curve.rs.len() / 2]).collect();
                let hi: Vec<f64> =
                    ends.iter().copied().filter(|r| *r >= curve.rs[curve.rs.len() / 2]).collect();
                notes.warn(format!(
                    "{}: ∂ln κ/∂r_s at the curve's ends rests on one-sided windows ({}{}{}; slope std up to {worst:.3}): operating points there get the least certain CMM pole",
                    req.source,
                    lo.last().map_or(String::new(), |r| format!("r_s ≤ {r:.3}")),
                    if !lo.is_empty() && !hi.is_empty() { ", " } else { "" },
                    hi.first().map_or(String::new(), |r| format!("r_s ≥ {r:.3}"))
                ));
            }
            (curve, format!("bandwidth by local cross-validation (ln κ noise {:.2e})", info.noise))
        }
    };
    Ok((
        KappaFile {
            description: Some(format!(
                "{} steady steps of {name}; ln κ and its slope by local cubic regression, {how}",
                seg.len()
            )),
            curve,
            points: seg.iter().map(EquilibriumPoint::of).collect(),
        },
        notes,
    ))
}

/// What to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct VariatorFitRequest {
    /// The FRFs' signal names and what their inputs are.
    pub names: Naming,
    /// The model element `(output, input)` the parameters are fitted on.
    pub element: (usize, usize),
    /// Moving-pulley mass of the Shafai model \[kg\] (0: the mass term dropped).
    pub shafai_mass: f64,
    /// Bounds of σ_CMM.
    pub sigma_bounds: (f64, f64),
    /// Bounds of Shafai's c_r \[N·s/m\].
    pub cr_bounds: (f64, f64),
    /// Names of the FRFs (their files).
    pub sources: Vec<String>,
    /// Draw the figures.
    pub plot: bool,
}

/// What [`fit()`] found.
#[derive(Debug, Clone)]
pub struct VariatorFitReport {
    /// The body of `frfkit/variator@1`.
    pub file: VariatorFile,
    /// The κ curve (Figure 6.3), σ_CMM (6.7), the CMM poles (6.4), the measured FRFs (6.11)
    /// and measured against predicted per point (6.6, 6.8–6.10, E.1), when asked for.
    pub figures: Vec<Figure>,
    /// The table per operating point and the Shafai result, with warnings.
    pub notes: Notes,
}

impl VariatorFitReport {
    /// The headline numbers (docs/cli.md, `variator-fit`): σ_CMM per operating point
    /// (`sigma_cmm.rs={RS}`), the Shafai `shafai.cr` and its worst point `shafai.worst_rs`.
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        for p in &self.file.cmm.points {
            v.insert(format!("sigma_cmm.rs={}", p.rs), p.value.into());
        }
        v.insert("shafai.cr".into(), self.file.shafai.cr.into());
        v.insert("shafai.worst_rs".into(), self.file.shafai.worst_rs.into());
        v
    }
}

/// Fit the CMM's σ per operating point and one Shafai c_r for all of them to `frfs` (each with
/// its operating point), with the parameters `params` and the curve `kappa`.
///
/// # Errors
/// An FRF without its operating point or with other signals, bounds that are not positive and
/// increasing, and what the 1-D minimisations refuse.
///
/// # Panics
/// Never: an empty set of points is an error before.
pub fn fit(
    req: &VariatorFitRequest,
    params: &Params,
    kappa: KappaFile,
    frfs: &[Frf],
) -> Result<VariatorFitReport> {
    for (what, field, (lo, hi)) in
        [("σ_CMM", "sigma_bounds", req.sigma_bounds), ("c_r", "cr_bounds", req.cr_bounds)]
    {
        if !(lo > 0.0 && hi > lo && hi.is_finite()) {
            return Err(Error::usage(format!("the bounds of {what} must be positive and increasing"))
                .with_field(field));
        }
    }
    let el = req.element;
    let names = &req.names;
    let points: Vec<PointData> = frfs
        .iter()
        .zip(&req.sources)
        .map(|(f, p)| fit::point_data(f, names, &kappa.curve, params).map_err(|e| e.context(p)))
        .collect::<Result<_>>()?;
    if points.is_empty() {
        return Err(Error::usage("no FRF to fit"));
    }
    // only the fitted element is required; the others validate where the FRFs have them
    for (d, src) in points.iter().zip(&req.sources) {
        d.element(el, names).map_err(|e| e.context(src))?;
    }
    let shafai_kind = Kind::Shafai { mass_kg: req.shafai_mass };
    let cmm = fit::fit_points(params, &points, Kind::Cmm, el, req.sigma_bounds)?;
    let local = fit::fit_points(params, &points, shafai_kind, el, req.cr_bounds)?;
    let (cr, shafai) = fit::fit_joint(params, &points, shafai_kind, el, req.cr_bounds)?;
    let mut notes = Notes::new();
    for (f, d) in cmm.iter().zip(&points) {
        let rel = |b: f64| (f.value / b - 1.0).abs() < 1e-3;
        if rel(req.sigma_bounds.0) || rel(req.sigma_bounds.1) {
            notes.warn(format!("σ_CMM at r_s = {} lies at a bound of its search interval", d.op.rs));
        }
    }
    let fitted = |f: &PointFit| f.errors[el.0][el.1].map_or(f64::NAN, |e| e.rms_log_error);
    let worst = shafai
        .iter()
        .zip(&points)
        .max_by(|x, y| fitted(x.0).total_cmp(&fitted(y.0)))
        .map(|(_, d)| d.op.rs)
        .expect("one point or more");
    let mut by_rs: Vec<[f64; 2]> = points.iter().zip(&cmm).map(|(d, f)| [d.op.rs, f.value]).collect();
    by_rs.sort_by(|x, y| x[0].total_cmp(&y[0]));
    let mut by_fs: Vec<[f64; 2]> = points.iter().zip(&cmm).map(|(d, f)| [d.op.fs_n, f.value]).collect();
    by_fs.sort_by(|x, y| x[0].total_cmp(&y[0]));
    let entries = |fits: &[PointFit]| -> Vec<VariatorPoint> {
        req.sources.iter().zip(&points).zip(fits).map(|((p, d), f)| entry(p, d, f, names, el)).collect()
    };
    let file = VariatorFile {
        params: params.clone(),
        kappa: Envelope::new(kappa, None),
        inputs: names.inputs,
        fitted_element: [[&names.fp, &names.fs][el.1].clone(), [&names.xs, &names.rs][el.0].clone()],
        cmm: CmmResult { points: entries(&cmm), sigma_vs_rs: by_rs, sigma_vs_fs: by_fs },
        shafai: ShafaiResult {
            cr,
            mass_kg: req.shafai_mass,
            points: entries(&shafai),
            cr_per_point: points.iter().zip(&local).map(|(d, f)| [d.op.rs, f.value]).collect(),
            worst_rs: worst,
        },
    };
    notes.info(format!(
        "{:>6} {:>9} {:>10} {:>9} {:>10} {:>10} {:>10}",
        "r_s", "F_s [N]", "σ_CMM", "pole [Hz]", "err fit", "err other", "Shafai"
    ));
    for ((d, f), s) in points.iter().zip(&cmm).zip(&shafai) {
        let other = (0..2)
            .flat_map(|o| (0..2).map(move |i| (o, i)))
            .filter(|&e| e != el)
            .filter_map(|(o, i)| f.errors[o][i].map(|e| e.rms_log_error))
            .fold(0.0, f64::max);
        notes.info(format!(
            "{:>6.3} {:>9.0} {:>10.4e} {:>9.4} {:>10.3e} {:>10.3e} {:>10.3e}",
            d.op.rs,
            d.op.fs_n,
            f.value,
            f.pole_hz,
            fitted(f),
            other,
            fitted(s)
        ));
    }
    notes.info(format!("Shafai: one c_r = {cr:.4e} N·s/m for all points; worst fit at r_s = {worst:.3}"));
    let figures = if req.plot { figures(req, params, &file, &points, &cmm, cr)? } else { Vec::new() };
    Ok(VariatorFitReport { file, figures, notes })
}

fn entry(file: &str, d: &PointData, f: &PointFit, names: &Naming, el: (usize, usize)) -> VariatorPoint {
    let (ins, outs) = ([&names.fp, &names.fs], [&names.xs, &names.rs]);
    let mut errors = Vec::new();
    for (i, input) in ins.iter().enumerate() {
        for (o, output) in outs.iter().enumerate() {
            let Some(e) = f.errors[o][i] else { continue };
            errors.push(ElementErrorEntry {
                input: (*input).clone(),
                output: (*output).clone(),
                fitted: (o, i) == el,
                rms_log_error: e.rms_log_error,
                mag_db_rms: e.mag_db_rms,
                phase_deg_rms: e.phase_deg_rms,
            });
        }
    }
    VariatorPoint {
        file: file.to_string(),
        rs: d.op.rs,
        fs_n: d.op.fs_n,
        fp_n: d.op.fp_n(),
        omega_p: d.op.omega_p,
        ln_kappa: d.op.ln_kappa,
        dln_kappa: d.op.dln_kappa,
        value: f.value,
        pole_hz: f.pole_hz,
        errors,
    }
}

/// The elements of `points` every one of them has: model outputs and inputs.
fn common_elements(points: &[PointData]) -> (Vec<usize>, Vec<usize>) {
    let (mut outs, mut ins) = points.first().map(PointData::present).unwrap_or_default();
    for d in points {
        let (o, i) = d.present();
        outs.retain(|x| o.contains(x));
        ins.retain(|x| i.contains(x));
    }
    (outs, ins)
}

/// The measured FRF in model order (inputs Fp, Fs; outputs xs, rs) over the model outputs and
/// inputs `(outs, ins)`, named like the data.
fn as_frf(d: &PointData, names: &Naming, (outs, ins): (&[usize], &[usize])) -> Result<Frf> {
    let pick = |o: usize, i: usize| d.h[o][i].clone().expect("a present element");
    let response = outs.iter().flat_map(|&o| ins.iter().flat_map(move |&i| pick(o, i))).collect();
    let mut f = Frf::new(
        ins.iter().map(|&i| [&names.fp, &names.fs][i].clone()).collect(),
        outs.iter().map(|&o| [&names.xs, &names.rs][o].clone()).collect(),
        d.freq_hz.clone(),
        response,
    )?;
    let all_std = outs.iter().all(|&o| ins.iter().all(|&i| d.std[o][i].is_some()));
    f.std = all_std.then(|| {
        outs.iter()
            .flat_map(|&o| ins.iter().flat_map(move |&i| d.std[o][i].clone().expect("checked")))
            .collect()
    });
    Ok(f)
}

/// A model's response on `freq` over the model outputs and inputs `(outs, ins)`, named like the
/// data.
fn model_frf(
    p: &Params,
    d: &PointData,
    (kind, theta): (Kind, f64),
    freq: &[f64],
    names: &Naming,
    (outs, ins): (&[usize], &[usize]),
) -> Result<Frf> {
    let m = fit::point_model(p, d, kind, theta)?;
    let g = m.frequency_response(freq)?;
    let sub: Vec<nalgebra::DMatrix<crate::C64>> = g
        .iter()
        .map(|x| nalgebra::DMatrix::from_fn(outs.len(), ins.len(), |r, c| x[(outs[r], ins[c])]))
        .collect();
    Frf::from_matrices(
        ins.iter().map(|&i| [&names.fp, &names.fs][i].clone()).collect(),
        outs.iter().map(|&o| [&names.xs, &names.rs][o].clone()).collect(),
        freq.to_vec(),
        &sub,
    )
}

/// A log grid 4× denser than the data's lines from `below`× the lowest line to the highest.
fn dense(freq: &[f64], below: f64) -> Result<Vec<f64>> {
    log_grid(freq[0] * below, freq[freq.len() - 1], (4 * freq.len()).max(50))
}

fn figures(
    req: &VariatorFitRequest,
    params: &Params,
    file: &VariatorFile,
    points: &[PointData],
    cmm: &[PointFit],
    cr: f64,
) -> Result<Vec<Figure>> {
    let names = &req.names;
    let mut out = Vec::new();
    let c = &file.kappa.body.curve;
    let ln_rs: Vec<f64> = c.rs.iter().map(|r| r.ln()).collect();
    let pts = &file.kappa.body.points;
    let (p_lnrs, p_lnk): (Vec<f64>, Vec<f64>) = pts.iter().map(|p| (p.rs.ln(), p.kappa.ln())).unzip();
    let (p_rs_mid, p_diff): (Vec<f64>, Vec<f64>) = pts
        .windows(2)
        .filter(|w| w[1].rs > w[0].rs)
        .map(|w| {
            ((0.5 * (w[0].rs + w[1].rs)).ln(), (w[1].kappa.ln() - w[0].kappa.ln()) / (w[1].rs - w[0].rs))
        })
        .unzip();
    let ops_lnrs: Vec<f64> = points.iter().map(|d| d.op.rs.ln()).collect();
    let ops_lnk: Vec<f64> = points.iter().map(|d| d.op.ln_kappa).collect();
    let ops_d: Vec<f64> = points.iter().map(|d| d.op.dln_kappa).collect();
    let mut eq_points = vec![];
    let mut diff_points = vec![];
    if !pts.is_empty() {
        eq_points.push(Curve { label: "equilibrium steps", x: &p_lnrs, y: &p_lnk });
        diff_points.push(Curve { label: "differences of the steps", x: &p_rs_mid, y: &p_diff });
    }
    eq_points.push(Curve { label: "operating points", x: &ops_lnrs, y: &ops_lnk });
    diff_points.push(Curve { label: "operating points", x: &ops_lnrs, y: &ops_d });
    let kappa_svg = panels_svg(
        "Thrust ratio from equilibrium experiments (Figure 6.3)",
        &[
            XyPanel {
                caption: "(a) ln κ against ln r_s".into(),
                x_desc: "ln r_s [-]".into(),
                y_desc: "ln κ [-]".into(),
                lines: vec![Curve { label: "local cubic fit", x: &ln_rs, y: &c.ln_kappa }],
                points: eq_points,
            },
            XyPanel {
                caption: "(b) ∂ln κ/∂r_s against ln r_s".into(),
                x_desc: "ln r_s [-]".into(),
                y_desc: "∂ln κ/∂r_s [-]".into(),
                lines: vec![Curve { label: "slope of the local fit", x: &ln_rs, y: &c.dln_kappa }],
                points: diff_points,
            },
        ],
        2,
    )?;
    out.push(Figure::new("-kappa.svg", kappa_svg));
    let (s_rs, s_rs_v): (Vec<f64>, Vec<f64>) = file.cmm.sigma_vs_rs.iter().map(|p| (p[0], p[1])).unzip();
    let (s_fs, s_fs_v): (Vec<f64>, Vec<f64>) = file.cmm.sigma_vs_fs.iter().map(|p| (p[0], p[1])).unzip();
    let sigma_svg = panels_svg(
        "Fitted σ_CMM per operating point (Figure 6.7)",
        &[
            XyPanel {
                caption: "(a) σ_CMM against r_s".into(),
                x_desc: "r_s [-]".into(),
                y_desc: "σ_CMM [-]".into(),
                lines: vec![Curve { label: "linear between points", x: &s_rs, y: &s_rs_v }],
                points: vec![Curve { label: "fitted", x: &s_rs, y: &s_rs_v }],
            },
            XyPanel {
                caption: "(b) σ_CMM against F_s".into(),
                x_desc: "F_s [N]".into(),
                y_desc: "σ_CMM [-]".into(),
                lines: vec![],
                points: vec![Curve { label: "fitted", x: &s_fs, y: &s_fs_v }],
            },
        ],
        2,
    )?;
    out.push(Figure::new("-sigma.svg", sigma_svg));
    // Figure 6.4: the fitted CMM predictions of the fitted element at every point
    let freq = dense(&points[0].freq_hz, 0.1)?;
    let labels: Vec<String> = points
        .iter()
        .zip(cmm)
        .map(|(d, f)| format!("r_s = {:.3} (pole {:.3} Hz)", d.op.rs, f.pole_hz))
        .collect();
    let preds: Vec<Frf> = points
        .iter()
        .zip(cmm)
        .map(|(d, f)| model_frf(params, d, (Kind::Cmm, f.value), &freq, names, (&[0, 1], &[0, 1])))
        .collect::<Result<_>>()?;
    let series: Vec<Series> =
        preds.iter().zip(&labels).map(|(f, l)| Series { label: l, frf: f, style: Style::Line }).collect();
    out.push(Figure::new(
        "-poles.svg",
        bode_svg("Linearised CMM models with the fitted σ_CMM (cf. Figure 6.4)", &series)?,
    ));
    // Figure 6.11: every measured FRF (the elements all of them have)
    let (outs, ins) = common_elements(points);
    let measured: Vec<Frf> = points.iter().map(|d| as_frf(d, names, (&outs, &ins))).collect::<Result<_>>()?;
    let op_labels: Vec<String> = points.iter().map(|d| format!("r_s = {:.3}", d.op.rs)).collect();
    let series: Vec<Series> = measured
        .iter()
        .zip(&op_labels)
        .map(|(f, l)| Series { label: l, frf: f, style: Style::Markers })
        .collect();
    out.push(Figure::new(
        "-measured.svg",
        bode_svg("Measured variator FRFs at every operating point (cf. Figure 6.11)", &series)?,
    ));
    // Figures 6.6, 6.8–6.10 and E.1: measured against both predictions, per point
    for (d, f) in points.iter().zip(cmm) {
        let freq = dense(&d.freq_hz, 1.0)?;
        let (outs, ins) = d.present();
        let sub = (outs.as_slice(), ins.as_slice());
        let m = &as_frf(d, names, sub)?;
        let c = model_frf(params, d, (Kind::Cmm, f.value), &freq, names, sub)?;
        let s = model_frf(params, d, (Kind::Shafai { mass_kg: req.shafai_mass }, cr), &freq, names, sub)?;
        let (lc, ls) = (format!("CMM, σ = {:.4e}", f.value), format!("Shafai, c_r = {cr:.3e}"));
        let svg = bode_svg(
            &format!("Variator at r_s = {:.3}: measured and predicted (Figures 6.6, 6.8–6.10, E.1)", d.op.rs),
            &[
                Series { label: "measured", frf: m, style: Style::Markers },
                Series { label: &lc, frf: &c, style: Style::Line },
                Series { label: &ls, frf: &s, style: Style::Line },
            ],
        )?;
        out.push(Figure::new(format!("-rs{:.2}.svg", d.op.rs), svg));
    }
    Ok(out)
}
