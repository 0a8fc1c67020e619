//! The figures of a loop-shaping analysis: the step matrix (Figure 5.6), per loop the Bode and
//! Nyquist plots of `L` and `|S|`, `|T|`, the `|T_ij|` grid (Figure 5.11) and `det(I + L)`.

use super::design::{ClosedLoopAnalysis, LoopAnalysis};
use super::time::StepMatrix;
use crate::error::Result;
use crate::plot::loop_bode::{LoopCurve, loop_bode_svg};
use crate::plot::nyquist::{Locus, nyquist_svg};
use crate::plot::time::{Panel, Trace, time_grid_svg};
use crate::plot::xy::{Curve, semilogx_panels_svg};
use crate::stage::Figure;

pub(super) fn step_svg(
    title: &str,
    variants: &[(String, StepMatrix)],
    dt: f64,
    outputs: &[String],
) -> Result<String> {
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
    time_grid_svg(title, 1.0 / dt, 0.0, (n, n), &panels)
}

fn curves<'a>(freqs: &[&'a [f64]], vals: &'a [Vec<f64>], labels: &'a [String]) -> Vec<Curve<'a>> {
    vals.iter().zip(freqs).zip(labels).map(|((y, f), l)| Curve { label: l, x: f, y }).collect()
}

pub(super) fn loop_figures(
    i: usize,
    gain: &str,
    labels: &[String],
    analysis: &LoopAnalysis,
    notes: &[String],
) -> Result<Vec<Figure>> {
    let (gains, margins) = (&analysis.gains, &analysis.margins);
    let curves_l: Vec<LoopCurve> = gains
        .iter()
        .zip(labels)
        .zip(margins)
        .map(|(((f, l), label), m)| {
            let pos = |c: Option<f64>, all: &[f64]| c.and_then(|v| all.iter().position(|x| *x == v));
            let gfs: Vec<f64> = m.gain_crossings.iter().map(|g| g.f_hz).collect();
            let pfs: Vec<f64> = m.phase_crossings.iter().map(|p| p.f_hz).collect();
            LoopCurve {
                label,
                freq_hz: f,
                l,
                gain_crossings: m.gain_crossings.iter().map(|g| (g.f_hz, g.phase_margin_deg)).collect(),
                phase_crossings: m.phase_crossings.iter().map(|p| (p.f_hz, p.gain_margin_db)).collect(),
                critical: (
                    pos(m.phase_margin.as_ref().map(|p| p.f_hz), &gfs),
                    pos(m.nearest_gain_margin().map(|p| p.f_hz), &pfs),
                ),
            }
        })
        .collect();
    let bode = loop_bode_svg(&format!("Loop {i}: L = {gain}, with its margins"), &curves_l)?;
    let loci: Vec<Locus> =
        gains.iter().zip(labels).map(|((_, l), label)| Locus { label, values: l }).collect();
    let nyquist =
        nyquist_svg(&format!("Nyquist of L{i} (loop {i} alone, Z = P − N)"), "L", &loci, -1.0, notes)?;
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

pub(super) fn closed_loop_figures(
    labels: &[String],
    closed: &[ClosedLoopAnalysis],
    outputs: &[String],
) -> Result<Vec<Figure>> {
    let t =
        t_grid_svg("Complementary sensitivity T = G K (I + G K)⁻¹ (Figure 5.11)", labels, closed, outputs)?;
    let loci: Vec<Locus> =
        closed.iter().zip(labels).map(|(c, label)| Locus { label, values: &c.det }).collect();
    let notes: Vec<String> =
        closed.iter().zip(labels).map(|(c, l)| format!("{l}: {}", c.nyquist.headline())).collect();
    let det = nyquist_svg("Generalised Nyquist: det(I + L) around 0", "det(I + L)", &loci, 0.0, &notes)?;
    Ok(vec![Figure::new("-t.svg", t), Figure::new("-det.svg", det)])
}

/// The `|T_ij|` grid, one curve per closed loop.
pub(super) fn t_grid_svg(
    title: &str,
    labels: &[String],
    closed: &[ClosedLoopAnalysis],
    outputs: &[String],
) -> Result<String> {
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
    semilogx_panels_svg(title, "Magnitude [dB]", &panels, ny)
}
