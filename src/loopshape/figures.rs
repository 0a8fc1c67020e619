//! The figures of a loop-shaping analysis: the step matrix (Figure 5.6), per loop the Bode and
//! Nyquist plots of `L` and `|S|`, `|T|`, the `|T_ij|` grid (Figure 5.11) and `det(I + L)`.

use super::design::ClosedLoopAnalysis;
use super::time::StepMatrix;
use crate::C64;
use crate::error::Result;
use crate::frf::Frf;
use crate::plot::bode::{Series, Style, bode_svg};
use crate::plot::time::{Panel, Trace, time_grid_svg};
use crate::plot::xy::{Curve, line_svg, semilogx_panels_svg};
use crate::stage::Figure;

pub(super) fn step_svg(variants: &[(String, StepMatrix)], dt: f64, outputs: &[String]) -> Result<String> {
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

fn curves<'a>(freqs: &[&'a [f64]], vals: &'a [Vec<f64>], labels: &'a [String]) -> Vec<Curve<'a>> {
    vals.iter().zip(freqs).zip(labels).map(|((y, f), l)| Curve { label: l, x: f, y }).collect()
}

pub(super) fn loop_figures(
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

pub(super) fn closed_loop_figures(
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
