//! `variator-fit` as library calls: [`kappa_from_equilibrium`] turns an equilibrium record into
//! the thrust-ratio curve (§6.3.2), [`fit`] fits σ_CMM per operating point and one Shafai c_r to
//! FRFs at several operating points (§6.3–6.4, appendix E) and returns the `frfkit/variator@1`
//! body with its figures and summary.

use super::equilibrium::{self, Detection};
use super::figures::figures;
use super::file::{
    CmmResult, ElementErrorEntry, EquilibriumPoint, KappaFile, ShafaiResult, VariatorFile, VariatorPoint,
};
use super::fit::{self, Kind, Naming, PointData, PointFit};
use super::kappa::KappaCurve;
use super::{Params, geometry};
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::io::envelope::Envelope;
use crate::io::experiment::Experiment;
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
    let figures = if req.plot {
        figures((&req.names, req.shafai_mass), params, &file, &points, &cmm, cr)?
    } else {
        Vec::new()
    };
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
