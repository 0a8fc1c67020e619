//! `frfkit variator-fit`: the thrust-ratio curve from an equilibrium experiment and the CMM /
//! Shafai transient variator models fitted to FRFs at several operating points (thesis §6.3–6.4,
//! appendix E).

use super::common::{self, Context};
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::{ReadOptions, read_experiment_with};
use frfkit::plot::bode::{Series, Style, bode_svg};
use frfkit::plot::xy::{Curve, XyPanel, panels_svg};
use frfkit::variator::equilibrium::{self, Detection};
use frfkit::variator::file::{
    CmmResult, ElementErrorEntry, EquilibriumPoint, KappaFile, ShafaiResult, VariatorFile,
    VariatorParamsFile, VariatorPoint,
};
use frfkit::variator::fit::{self, Inputs, Kind, Naming, PointData, PointFit};
use frfkit::variator::kappa::KappaCurve;
use frfkit::variator::{Params, geometry};
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

/// Fit the variator models: κ(r_s) from equilibrium data, σ_CMM per operating point and one
/// Shafai damping c_r for all of them.
///
/// The thrust-ratio curve comes from --equilibrium (a record of stepped primary pressure at
/// constant secondary pressure, columns pp, ps [Pa], Np, Ns [rpm]: steady segments are
/// detected and averaged, κ = F_p/F_s by eqs. 2.4–2.5, then ln κ and ∂ln κ/∂r_s by a local
/// cubic regression of half-width --half-width) or from --kappa (a frfkit/kappa@1 file or an
/// earlier frfkit/variator@1). Each FRF (inputs Fp, Fs [N]; outputs xs [m], rs) must carry its
/// operating point: rs, Fs [N] and Np [rpm] or wp [rad/s] (estimate-frf --op-mean rs,Fs,Np).
/// σ_CMM (eq. 6.1, linearised by eqs. 6.6–6.7) is fitted per point on --element by a bounded
/// 1-D minimisation of the complex log error (weighted by the FRF std), then validated on the
/// other three elements; Shafai's c_r (eq. E.1) is fitted once for all points.
///
/// Examples:
///   frfkit variator-fit frf-rs*.json --params params.json --equilibrium eq.csv -o variator.json --plot
///   frfkit variator-fit frf-rs*.json --params params.json --kappa variator.json --element Fs:rs -o v2.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Variator FRFs (frfkit/frf@1), one per operating point
    #[arg(value_name = "FRF", required = true)]
    pub frfs: Vec<PathBuf>,
    /// Variator parameters (frfkit/variator-params@1)
    #[arg(long, value_name = "FILE")]
    pub params: PathBuf,
    /// Equilibrium experiment (.csv, .csv.gz) for the κ curve
    #[arg(long, value_name = "FILE", required_unless_present = "kappa", conflicts_with = "kappa")]
    pub equilibrium: Option<PathBuf>,
    /// κ curve instead: frfkit/kappa@1 or frfkit/variator@1
    #[arg(long, value_name = "FILE")]
    pub kappa: Option<PathBuf>,
    /// Columns of the equilibrium record: pp=NAME,ps=NAME,Np=NAME,Ns=NAME (defaults: the keys);
    /// add Rs=NAME [m] or xs=NAME [m] to use the measured secondary radius instead of the geometry
    #[arg(long, value_name = "SPEC")]
    pub columns: Option<String>,
    /// Take the steps from this column of the equilibrium record (a step counter: a step is a
    /// run of equal values) instead of detecting them
    #[arg(long, value_name = "NAME")]
    pub step_column: Option<String>,
    /// Sample rate of the equilibrium record when it has no `t` column
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Seconds dropped at the start of every step (the ratio transient)
    #[arg(long, value_name = "S", default_value_t = 8.0)]
    pub settle_s: f64,
    /// Seconds of steady data a step needs after that
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    pub min_s: f64,
    /// Relative primary-pressure change that starts a new step
    #[arg(long, value_name = "REL", default_value_t = 1e-4)]
    pub step_tol: f64,
    /// Largest relative ratio drift between the halves of a kept step
    #[arg(long, value_name = "REL", default_value_t = 1e-3)]
    pub drift_tol: f64,
    /// Half-width in r_s of the local cubic regression of ln κ
    #[arg(long, value_name = "H", default_value_t = 0.2)]
    pub half_width: f64,
    /// The FRFs' inputs are the pressures p_p, p_s [Pa] (Figure 6.11) instead of the forces;
    /// the models then include eqs. 2.4–2.5 with the spring and centrifugal feedback
    #[arg(long)]
    pub pressure_inputs: bool,
    /// FRF signal names: Fp=NAME,Fs=NAME,xs=NAME,rs=NAME (pp=,ps= with --pressure-inputs;
    /// defaults: the keys)
    #[arg(long, value_name = "SPEC")]
    pub names: Option<String>,
    /// Element the parameters are fitted on, INPUT:OUTPUT of the model (Fp|Fs):(xs|rs), or
    /// (pp|ps):(xs|rs) with --pressure-inputs
    #[arg(long, value_name = "IN:OUT", default_value = "Fs:xs")]
    pub element: String,
    /// Moving-pulley mass m_r [kg] of the Shafai model (0: the mass term dropped, appendix E)
    #[arg(long, value_name = "KG", default_value_t = 0.0)]
    pub shafai_mass: f64,
    /// Bounds of σ_CMM
    #[arg(long, value_name = "LO:HI", default_value = "1e-5:1")]
    pub sigma_bounds: String,
    /// Bounds of Shafai's c_r [N·s/m]
    #[arg(long, value_name = "LO:HI", default_value = "1e3:1e10")]
    pub cr_bounds: String,
    /// Output (frfkit/variator@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write SVGs beside OUT: -kappa (Fig. 6.3), -sigma (Fig. 6.7), -poles (Fig. 6.4),
    /// -measured (Fig. 6.11) and -rsR per operating point (Figs. 6.6, 6.8–6.10, E.1)
    #[arg(long)]
    pub plot: bool,
}

/// `KEY=NAME,...` over fixed keys.
fn renames(option: &str, spec: Option<&str>, keys: &[&str]) -> Result<Vec<String>> {
    let mut out: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
    let Some(spec) = spec else { return Ok(out) };
    for part in spec.split(',') {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| Error::usage(format!("{option}: '{part}' is not KEY=NAME")))?;
        let i = keys.iter().position(|x| *x == k.trim()).ok_or_else(|| {
            Error::usage(format!("{option}: unknown key '{k}' (keys: {})", keys.join(", ")))
        })?;
        out[i] = v.trim().to_string();
    }
    Ok(out)
}

fn kappa_from_equilibrium(a: &Args, path: &Path, params: &Params, read: &ReadOptions) -> Result<KappaFile> {
    let keys = ["pp", "ps", "Np", "Ns", "Rs", "xs"];
    let cols = renames("--columns", a.columns.as_deref(), &keys)?;
    let given = |k: usize| {
        a.columns
            .as_deref()
            .is_some_and(|c| c.split(',').any(|p| p.trim().starts_with(&format!("{}=", keys[k]))))
    };
    if given(4) && given(5) {
        return Err(Error::usage("--columns: give Rs= or xs=, not both"));
    }
    let e = read_experiment_with(path, a.fs, read)?;
    let get = |i: usize| e.column(&cols[i]);
    let det = Detection {
        step_tol: a.step_tol,
        settle: (a.settle_s * e.fs_hz).round() as usize,
        min_len: ((a.min_s * e.fs_hz).round() as usize).max(2),
        drift_tol: a.drift_tol,
    };
    let rs_m: Option<Vec<f64>> = if given(4) {
        Some(get(4)?.to_vec())
    } else if given(5) {
        Some(get(5)?.iter().map(|&x| geometry::radius_from_sheave(params, x)).collect())
    } else {
        None
    };
    let bounds = a
        .step_column
        .as_ref()
        .map(|c| Ok::<_, Error>(equilibrium::labelled_steps(e.column(c)?)))
        .transpose()?;
    let rec =
        equilibrium::Record { pp: get(0)?, ps: get(1)?, np: get(2)?, ns: get(3)?, rs_m: rs_m.as_deref() };
    let seg = equilibrium::averaged(params, &rec, bounds.as_deref(), &det).map_err(|err| {
        // the library names columns by their roles; name the file's columns too
        let mut msg = err.to_string();
        let shown = |k: usize| if k == 4 && given(5) { &cols[5] } else { &cols[k] };
        for (k, role) in keys.iter().enumerate() {
            let name = shown(k);
            if role != name {
                msg = msg.replace(&format!("column '{role}'"), &format!("column '{name}'"));
            }
        }
        Error::data(format!("{}: {msg}", path.display()))
    })?;
    if seg.len() < 6 {
        return Err(Error::data(format!(
            "{}: only {} steady step(s) found (need 6 or more): check --settle-s, --min-s, --step-tol, --drift-tol",
            path.display(),
            seg.len()
        )));
    }
    let rs: Vec<f64> = seg.iter().map(|s| s.rs).collect();
    let kappa: Vec<f64> = seg.iter().map(|s| s.kappa).collect();
    let curve = KappaCurve::fit(&rs, &kappa, a.half_width).map_err(|err| err.context(path.display()))?;
    Ok(KappaFile {
        description: Some(format!(
            "{} steady steps of {}; ln κ and its slope by local cubic regression, half-width {}",
            seg.len(),
            common::file_name(path),
            a.half_width
        )),
        curve,
        points: seg.iter().map(EquilibriumPoint::of).collect(),
    })
}

fn bounds(option: &str, text: &str) -> Result<(f64, f64)> {
    let (lo, hi) = common::band(option, text)?;
    if !(lo > 0.0 && hi > lo) {
        return Err(Error::usage(format!("{option}: bounds must be positive and increasing")));
    }
    Ok((lo, hi))
}

/// Model element `(output, input)` from `IN:OUT` (`pp`/`ps` stand for `Fp`/`Fs`).
fn element(spec: &str) -> Result<(usize, usize)> {
    let bad = || {
        Error::usage(format!(
            "--element '{spec}': expected Fp:xs, Fs:xs, Fp:rs or Fs:rs (pp, ps for pressures)"
        ))
    };
    let (i, o) = spec.split_once(':').ok_or_else(bad)?;
    let i = [["Fp", "pp"], ["Fs", "ps"]].iter().position(|x| x.contains(&i)).ok_or_else(bad)?;
    let o = ["xs", "rs"].iter().position(|x| *x == o).ok_or_else(bad)?;
    Ok((o, i))
}

fn entry(file: &Path, d: &PointData, f: &PointFit, names: &Naming, el: (usize, usize)) -> VariatorPoint {
    let (ins, outs) = ([&names.fp, &names.fs], [&names.xs, &names.rs]);
    let mut errors = Vec::new();
    for (i, input) in ins.iter().enumerate() {
        for (o, output) in outs.iter().enumerate() {
            let e = f.errors[o][i];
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
        file: file.display().to_string(),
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

/// The measured FRF in model order (inputs Fp, Fs; outputs xs, rs) and a model's response on
/// `freq`, both named like the data.
fn as_frf(d: &PointData, names: &Naming) -> Result<Frf> {
    let response = (0..2).flat_map(|o| (0..2).flat_map(move |i| d.h[o][i].clone())).collect();
    let mut f = Frf::new(
        vec![names.fp.clone(), names.fs.clone()],
        vec![names.xs.clone(), names.rs.clone()],
        d.freq_hz.clone(),
        response,
    )?;
    f.std = d.std.as_ref().map(|s| (0..2).flat_map(|o| (0..2).flat_map(move |i| s[o][i].clone())).collect());
    Ok(f)
}

fn model_frf(p: &Params, d: &PointData, kind: Kind, theta: f64, freq: &[f64], names: &Naming) -> Result<Frf> {
    let mut m = fit::point_model(p, d, kind, theta)?;
    m.inputs = vec![names.fp.clone(), names.fs.clone()];
    m.outputs = vec![names.xs.clone(), names.rs.clone()];
    Frf::from_model(&m, freq)
}

/// A log grid 4× denser than the data's lines from `below`× the lowest line to the highest.
fn dense(freq: &[f64], below: f64) -> Result<Vec<f64>> {
    frfkit::frf::log_grid(freq[0] * below, freq[freq.len() - 1], (4 * freq.len()).max(50))
}

pub fn run(mut a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    a.frfs = common::expand_inputs(&a.frfs)?;
    let params = VariatorParamsFile::read(&a.params)?;
    let mut inputs: Vec<&Path> = vec![&a.params];
    let kappa = match (&a.equilibrium, &a.kappa) {
        (Some(p), None) => {
            inputs.push(p);
            kappa_from_equilibrium(&a, p, &params, &ctx.read)?
        }
        (None, Some(p)) => {
            inputs.push(p);
            KappaFile {
                description: Some(format!("read from {}", common::file_name(p))),
                curve: KappaFile::read_curve(p)?,
                points: Vec::new(),
            }
        }
        _ => return Err(Error::usage("give one of --equilibrium and --kappa").into()),
    };
    let (inputs_kind, keys) = if a.pressure_inputs {
        (Inputs::Pressures, ["pp", "ps", "xs", "rs"])
    } else {
        (Inputs::Forces, ["Fp", "Fs", "xs", "rs"])
    };
    let n = renames("--names", a.names.as_deref(), &keys)?;
    let names = Naming {
        inputs: inputs_kind,
        fp: n[0].clone(),
        fs: n[1].clone(),
        xs: n[2].clone(),
        rs: n[3].clone(),
    };
    let el = element(&a.element)?;
    let shafai_kind = Kind::Shafai { mass_kg: a.shafai_mass };
    let sigma_bounds = bounds("--sigma-bounds", &a.sigma_bounds)?;
    let cr_bounds = bounds("--cr-bounds", &a.cr_bounds)?;
    let mut points = Vec::new();
    for p in &a.frfs {
        let frf = frfkit::frf::Frf::read(p)?;
        points
            .push(fit::point_data(&frf, &names, &kappa.curve, &params).map_err(|e| e.context(p.display()))?);
        inputs.push(p);
    }
    let cmm = fit::fit_points(&params, &points, Kind::Cmm, el, sigma_bounds)?;
    let local = fit::fit_points(&params, &points, shafai_kind, el, cr_bounds)?;
    let (cr, shafai) = fit::fit_joint(&params, &points, shafai_kind, el, cr_bounds)?;
    for (f, d) in cmm.iter().zip(&points) {
        let rel = |b: f64| (f.value / b - 1.0).abs() < 1e-3;
        if rel(sigma_bounds.0) || rel(sigma_bounds.1) {
            ctx.say(format!("frfkit: warning: σ_CMM at r_s = {} lies at a bound of --sigma-bounds", d.op.rs));
        }
    }
    let fitted = |f: &PointFit| f.errors[el.0][el.1].rms_log_error;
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
    let prov = ctx.provenance(&inputs)?;
    let file = VariatorFile {
        params: params.clone(),
        kappa: Envelope::new(kappa, None),
        inputs: inputs_kind,
        fitted_element: [[&names.fp, &names.fs][el.1].clone(), [&names.xs, &names.rs][el.0].clone()],
        cmm: CmmResult {
            points: a
                .frfs
                .iter()
                .zip(&points)
                .zip(&cmm)
                .map(|((p, d), f)| entry(p, d, f, &names, el))
                .collect(),
            sigma_vs_rs: by_rs,
            sigma_vs_fs: by_fs,
        },
        shafai: ShafaiResult {
            cr,
            mass_kg: a.shafai_mass,
            points: a
                .frfs
                .iter()
                .zip(&points)
                .zip(&shafai)
                .map(|((p, d), f)| entry(p, d, f, &names, el))
                .collect(),
            cr_per_point: points.iter().zip(&local).map(|(d, f)| [d.op.rs, f.value]).collect(),
            worst_rs: worst,
        },
    };
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &Envelope::new(file.clone(), Some(prov)))?;
    ctx.say(format!(
        "{:>6} {:>9} {:>10} {:>9} {:>10} {:>10} {:>10}",
        "r_s", "F_s [N]", "σ_CMM", "pole [Hz]", "err fit", "err other", "Shafai"
    ));
    for ((d, f), s) in points.iter().zip(&cmm).zip(&shafai) {
        let other = (0..2)
            .flat_map(|o| (0..2).map(move |i| (o, i)))
            .filter(|&e| e != el)
            .map(|(o, i)| f.errors[o][i].rms_log_error)
            .fold(0.0, f64::max);
        ctx.value(&format!("sigma_cmm.rs={}", d.op.rs), f.value);
        ctx.say(format!(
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
    ctx.value("shafai.cr", cr);
    ctx.value("shafai.worst_rs", worst);
    ctx.say(format!("Shafai: one c_r = {cr:.4e} N·s/m for all points; worst fit at r_s = {worst:.3}"));
    if a.plot {
        write_plots(&a, &params, &file, &points, &cmm, cr, &names, &mut set)?;
    }
    common::commit(ctx, set)?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn write_plots(
    a: &Args,
    params: &Params,
    file: &VariatorFile,
    points: &[PointData],
    cmm: &[PointFit],
    cr: f64,
    names: &Naming,
    set: &mut OutputSet,
) -> Result<()> {
    let stem = common::json_stem(&a.out);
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
    set.write_bytes(&common::with_suffix(&stem, "-kappa.svg"), kappa_svg.as_bytes())?;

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
    set.write_bytes(&common::with_suffix(&stem, "-sigma.svg"), sigma_svg.as_bytes())?;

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
        .map(|(d, f)| model_frf(params, d, Kind::Cmm, f.value, &freq, names))
        .collect::<Result<_>>()?;
    let series: Vec<Series> =
        preds.iter().zip(&labels).map(|(f, l)| Series { label: l, frf: f, style: Style::Line }).collect();
    set.write_bytes(
        &common::with_suffix(&stem, "-poles.svg"),
        bode_svg("Linearised CMM models with the fitted σ_CMM (cf. Figure 6.4)", &series)?.as_bytes(),
    )?;
    // Figure 6.11: every measured FRF
    let measured: Vec<Frf> = points.iter().map(|d| as_frf(d, names)).collect::<Result<_>>()?;
    let op_labels: Vec<String> = points.iter().map(|d| format!("r_s = {:.3}", d.op.rs)).collect();
    let series: Vec<Series> = measured
        .iter()
        .zip(&op_labels)
        .map(|(f, l)| Series { label: l, frf: f, style: Style::Markers })
        .collect();
    set.write_bytes(
        &common::with_suffix(&stem, "-measured.svg"),
        bode_svg("Measured variator FRFs at every operating point (cf. Figure 6.11)", &series)?.as_bytes(),
    )?;
    // Figures 6.6, 6.8–6.10 and E.1: measured against both predictions, per point
    for ((d, f), m) in points.iter().zip(cmm).zip(&measured) {
        let freq = dense(&d.freq_hz, 1.0)?;
        let c = model_frf(params, d, Kind::Cmm, f.value, &freq, names)?;
        let s = model_frf(params, d, Kind::Shafai { mass_kg: a.shafai_mass }, cr, &freq, names)?;
        let (lc, ls) = (format!("CMM, σ = {:.4e}", f.value), format!("Shafai, c_r = {cr:.3e}"));
        let svg = bode_svg(
            &format!("Variator at r_s = {:.3}: measured and predicted (Figures 6.6, 6.8–6.10, E.1)", d.op.rs),
            &[
                Series { label: "measured", frf: m, style: Style::Markers },
                Series { label: &lc, frf: &c, style: Style::Line },
                Series { label: &ls, frf: &s, style: Style::Line },
            ],
        )?;
        set.write_bytes(&common::with_suffix(&stem, &format!("-rs{:.2}.svg", d.op.rs)), svg.as_bytes())?;
    }
    Ok(())
}
