//! The figures of the stage: the κ curve (Figure 6.3), σ_CMM (6.7), the CMM poles (6.4), the measured FRFs (6.11) and measured against predicted per point (6.6, 6.8–6.10, E.1).

use super::Params;
use super::file::VariatorFile;
use super::fit::{self, Kind, Naming, PointData, PointFit};
use super::simulate::Record;
use crate::error::Result;
use crate::frf::{Frf, log_grid};
use crate::plot::bode::{Series, Style, bode_svg};
use crate::plot::time::{Panel, Trace, time_series_svg};
use crate::plot::xy::{Curve, XyPanel, panels_svg};
use crate::stage::Figure;

pub(super) fn figures(
    (names, shafai_mass): (&Naming, f64),
    params: &Params,
    file: &VariatorFile,
    points: &[PointData],
    cmm: &[PointFit],
    cr: f64,
) -> Result<Vec<Figure>> {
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
    let series = crate::frf::figures::labelled(&preds, &labels, Style::Line);
    out.push(Figure::new(
        "-poles.svg",
        bode_svg("Linearised CMM models with the fitted σ_CMM (cf. Figure 6.4)", &series)?,
    ));
    // Figure 6.11: every measured FRF (the elements all of them have)
    let (outs, ins) = common_elements(points);
    let measured: Vec<Frf> = points.iter().map(|d| as_frf(d, names, (&outs, &ins))).collect::<Result<_>>()?;
    let op_labels: Vec<String> = points.iter().map(|d| format!("r_s = {:.3}", d.op.rs)).collect();
    let series = crate::frf::figures::labelled(&measured, &op_labels, Style::Markers);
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
        let s = model_frf(params, d, (Kind::Shafai { mass_kg: shafai_mass }, cr), &freq, names, sub)?;
        let (lc, ls) = (format!("CMM, σ = {:.4e}", f.value), format!("Shafai, c_r = {cr:.3e}"));
        let svg = bode_svg(
            &format!("Variator at r_s = {:.3}: measured and predicted (Figures 6.6, 6.8–6.10, E.1)", d.op.rs),
            &[
                Series { label: "measured", data: m.plot_data(), style: Style::Markers },
                Series { label: &lc, data: c.plot_data(), style: Style::Line },
                Series { label: &ls, data: s.plot_data(), style: Style::Line },
            ],
        )?;
        out.push(Figure::new(format!("-rs{:.2}.svg", d.op.rs), svg));
    }
    Ok(out)
}

/// A log grid 4× denser than the data's lines from `below`× the lowest line to the highest.
fn dense(freq: &[f64], below: f64) -> Result<Vec<f64>> {
    log_grid(freq[0] * below, freq[freq.len() - 1], (4 * freq.len()).max(50))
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

/// The simulated pressures, position and ratio of a CMM run with the parameters of `params_source`.
pub(super) fn simulation(params_source: &str, rec: &Record, fs_hz: f64, t0: f64) -> Result<String> {
    let cols = rec.columns();
    let panels: Vec<Panel> = [(0, "pp [Pa]"), (1, "ps [Pa]"), (6, "xs [m]"), (7, "rs [-]")]
        .iter()
        .map(|&(i, desc)| Panel {
            y_desc: desc.to_string(),
            traces: vec![Trace { label: Record::NAMES[i], values: cols[i] }],
        })
        .collect();
    let title = format!("CMM variator simulation ({})", params_source);
    time_series_svg(&title, fs_hz, t0, &panels)
}
