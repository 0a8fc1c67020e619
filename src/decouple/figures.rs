//! The figures of the stage: µ per method (Figure 5.2), the decoupled FRFs (Figure 5.3) and the S_d against S error (Figure 5.4).

use super::align::Compensators;
use super::file::DecouplingFile;
use super::{PlantSet, from_rows};
use crate::error::Result;
use crate::frf::Frf;
use crate::io::names::{distinct_labels, file_name};
use crate::plot::bode::{Style, bode_svg};
use crate::plot::xy::{Curve, semilogx_panels_svg};
use crate::stage::Figure;

pub(super) fn figures(
    names: &[String],
    set: &PlantSet,
    file: &DecouplingFile,
    decoupled: &[Frf],
) -> Result<Vec<Figure>> {
    let labels: Vec<String> = distinct_labels(names);
    let mut out = Vec::new();
    // µ(E(ω)) per FRF for each method (Figure 5.2 a–e), the plant without decoupling first
    let mut mus: Vec<(String, Vec<Vec<f64>>)> =
        vec![("no decoupling".into(), file.frfs.iter().map(|f| f.mu_before.clone()).collect())];
    for r in &file.ranking {
        let t = Compensators { tu: from_rows(&r.tu), ty: from_rows(&r.ty) };
        mus.push((format!("{} (criterion {:.3e})", r.method, r.criterion), set.mu(&t)));
    }
    let panels: Vec<(String, Vec<Curve>)> = mus
        .iter()
        .map(|(caption, per)| {
            let curves =
                per.iter().zip(&labels).map(|(y, l)| Curve { label: l, x: &set.freq_hz, y }).collect();
            (caption.clone(), curves)
        })
        .collect();
    out.push(Figure::new(
        "-mu.svg",
        semilogx_panels_svg("µ-interaction µ(E(ω)) per method", "µ(E)", &panels, 2)?,
    ));
    let series = crate::frf::figures::labelled(decoupled, &labels, Style::Line);
    out.push(Figure::new(
        "-decoupled.svg",
        bode_svg(&format!("Decoupled plants ({})", file.method), &series)?,
    ));
    if let Some(s) = &file.sensitivity {
        let curves: Vec<Curve> = s
            .s11_relative_error
            .iter()
            .zip(&labels)
            .map(|(y, l)| Curve { label: l, x: &set.freq_hz, y })
            .collect();
        let svg = semilogx_panels_svg(
            "Relative error of |S_d(1,1)| against |S(1,1)|",
            "| |S_d(1,1)| − |S(1,1)| | / |S(1,1)|",
            &[(format!("controller {}", file_name(&s.controller)), curves)],
            1,
        )?;
        out.push(Figure::new("-sensitivity.svg", svg));
    }
    Ok(out)
}
