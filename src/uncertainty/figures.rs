//! The figures of the stage: the radius and its bounds (Figure 4.15) and the set with its discs around the nominal (Figure 3.12).

use super::file::Model;
use super::{Structure, weight};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::{Frf, line_index};
use crate::io::names::distinct_labels;
use crate::plot::nyquist::{Disc, Locus, disc_nyquist_svg};
use crate::plot::xy::{Curve, semilogx_panels_svg};
use crate::stage::Figure;
use nalgebra::DMatrix;

pub(super) fn figures(
    discs: Option<&[f64]>,
    f: &Model,
    set: &[Frf],
    nominal: &[DMatrix<C64>],
) -> Result<Vec<Figure>> {
    let mut out = Vec::new();
    let freq = &f.freq_hz;
    let db = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| 20.0 * x.max(1e-300).log10()).collect() };
    let dense = weight::dense_radius(freq, f.bounded_radius());
    let df: Vec<f64> = dense.iter().map(|p| p.0).collect();
    let wv: Vec<f64> = df.iter().map(|&x| f.weight.weight.at(x).norm()).collect();
    let (raw, stat, wdb) = (db(&f.radius), db(&vec![f.static_bound; freq.len()]), db(&wv));
    let mut curves = vec![Curve { label: "radius", x: freq, y: &raw }];
    let corrected = f.noise.as_ref().map(|n| db(&n.radius));
    if let Some(c) = &corrected {
        curves.push(Curve { label: "radius without noise", x: freq, y: c });
    }
    let given = f.given_nominal.as_ref().map(|g| db(&g.radius));
    if let Some(g) = &given {
        curves.push(Curve { label: "radius (given nominal)", x: freq, y: g });
    }
    curves.push(Curve { label: "static bound γ", x: freq, y: &stat });
    let wl = format!("|w| (order {})", f.weight.order);
    curves.push(Curve { label: &wl, x: &df, y: &wdb });
    let svg = semilogx_panels_svg(
        &format!("{} uncertainty: radius and bounds (Figure 4.15)", f.structure.name()),
        "Magnitude [dB]",
        &[("σ̄ radius per line".into(), curves)],
        1,
    )?;
    out.push(Figure::new("-radius.svg", svg));
    // Nyquist with discs (element-wise additive radii around the nominal element)
    let lines: Vec<usize> = match discs {
        Some(hz) => hz
            .iter()
            .map(|&hz| {
                line_index(freq, hz).ok_or_else(|| {
                    Error::usage(format!("{hz} Hz is not a line of the set")).with_field("discs")
                })
            })
            .collect::<Result<_>>()?,
        None => (0..5).map(|k| k * (freq.len() - 1) / 4).collect(),
    };
    let (ny, nu, _) = set[0].shape();
    let labels: Vec<String> = distinct_labels(&f.set);
    for o in 0..ny {
        for i in 0..nu {
            let members: Vec<Vec<C64>> = set.iter().map(|s| s.element(o, i).to_vec()).collect();
            let nominal_l: Vec<C64> = nominal.iter().map(|m| m[(o, i)]).collect();
            let mut loci: Vec<Locus> =
                members.iter().zip(&labels).map(|(v, l)| Locus { label: l, values: v }).collect();
            loci.push(Locus { label: "nominal", values: &nominal_l });
            // the element's radius: the additive element-wise one (the σ̄ one bounds it)
            let discs: Vec<Disc> = lines
                .iter()
                .map(|&l| {
                    let r = if f.structure == Structure::Additive {
                        f.elementwise_radius[o][i][l]
                    } else {
                        // multiplicative: the plant-side radius |G_n|·r (SISO exact, MIMO indicative)
                        f.elementwise_radius[o][i][l] * nominal[l][(o, i)].norm()
                    };
                    Disc { center: nominal[l][(o, i)], radius: r, label: format!("{} Hz", freq[l]) }
                })
                .collect();
            let svg = disc_nyquist_svg(
                &format!(
                    "Nyquist of {} ← {} with uncertainty discs (Figure 3.12)",
                    f.outputs[o], f.inputs[i]
                ),
                "G",
                &loci,
                loci.len() - 1,
                &discs,
            )?;
            out.push(Figure::new(format!("-nyquist-y{}-u{}.svg", o + 1, i + 1), svg));
        }
    }
    Ok(out)
}
