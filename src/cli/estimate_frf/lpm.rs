//! `estimate-frf --method lpm`: the local polynomial method on the whole record.

use super::{Args, excitation, names, operating_point, to_frf, write_plots};
use crate::cli::common::{self, Context};
use frfkit::frf::lpm::{LpmOptions, lpm};
use frfkit::frf::report::LpmFile;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::{collect, open_experiment_with};
use frfkit::signal::lines::show;
use frfkit::spectral::dft;
use frfkit::{Error, Result};

pub(super) fn run(a: &Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    if a.experiments.len() != 1 {
        return Err(Error::usage(
            "the LPM estimates from one record in which the inputs are excited together",
        )
        .into());
    }
    let outputs = names(&a.outputs);
    let inputs = a.inputs.as_deref().map(names).unwrap_or_default();
    if outputs.is_empty() || inputs.is_empty() {
        return Err(Error::usage("the LPM needs --outputs and --inputs").into());
    }
    let path = &a.experiments[0];
    let src = open_experiment_with(path, &ctx.read)?;
    let columns: Vec<String> = outputs.iter().chain(&inputs).cloned().collect();
    for c in &columns {
        src.column_index(c)?;
    }
    let periodic = a.signal.is_some() || a.lines.is_some();
    let fs_hint = if periodic { Some(excitation(a)?.grid.fs_hz) } else { a.fs };
    // the whole record of the selected columns is needed for its DFT
    let record = collect(src, fs_hint)?;
    let sha = frfkit::io::sha256_file(path)?;
    let n = record.len();
    let fs = record.fs_hz;
    let spectra: Vec<Vec<frfkit::C64>> =
        columns.iter().map(|c| record.column(c).map(dft)).collect::<Result<_>>()?;
    let (bins, freq): (Vec<usize>, Vec<f64>) = if periodic {
        let ex = excitation(a)?;
        let per = ex.grid.samples_per_period;
        if n % per != 0 {
            return Err(Error::data(format!(
                "{}: {n} rows are not a whole number of periods of {per} samples",
                path.display()
            ))
            .into());
        }
        let p = n / per;
        ex.harmonics.iter().map(|&k| (k * p, ex.grid.freq_hz(k))).unzip()
    } else {
        let (lo, hi) = match &a.band {
            Some(b) => common::band("--band", b)?,
            None => (0.0, fs / 2.0),
        };
        (1..n.div_ceil(2))
            .map(|k| (k, k as f64 * fs / n as f64))
            .filter(|(_, f)| *f >= lo && *f <= hi)
            .unzip()
    };
    if bins.is_empty() {
        return Err(Error::usage("no bin of the record lies in the band").into());
    }
    let opts = match a.lpm_half_width {
        Some(r) => LpmOptions { degree: a.lpm_degree, half_width: r },
        None => LpmOptions::default_for(inputs.len(), a.lpm_degree),
    };
    let (ys, us) = spectra.split_at(outputs.len());
    let est = lpm(ys, us, &bins, opts, a.confidence).map_err(|e| e.context(path.display()))?;
    let mut g = to_frf(&est.g, &inputs, &outputs, &freq, a.confidence)?;
    g.dof = Some(est.g.dof[0][(0, 0)]);
    g.operating_point.extend(operating_point(a)?);
    let prov = ctx.provenance_hashed(&[(path.as_path(), Some(sha))])?;
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &g.to_envelope(prov.clone()))?;
    if let Some(p) = &a.lpm_out {
        let file = LpmFile {
            outputs: outputs.clone(),
            freq_hz: freq.clone(),
            transient_re: (0..outputs.len())
                .map(|i| est.transient.iter().map(|t| t[i].re).collect())
                .collect(),
            transient_im: (0..outputs.len())
                .map(|i| est.transient.iter().map(|t| t[i].im).collect())
                .collect(),
            noise_std: (0..outputs.len())
                .map(|i| est.noise.iter().map(|c| c[(i, i)].re.max(0.0).sqrt()).collect())
                .collect(),
            degree: opts.degree,
            half_width: opts.half_width,
            dof: est.g.dof[0][(0, 0)],
        };
        common::write_json(&mut set, p, &Envelope::new(file, Some(prov)))?;
    }
    write_plots(a, &mut set, &g, a.method)?;
    ctx.say(format!(
        "local polynomial method: degree {}, {} bins per window, {} noise dof; {} bins from {} to {} Hz",
        opts.degree,
        2 * opts.half_width + 1,
        est.g.dof[0][(0, 0)],
        freq.len(),
        show(freq[0]),
        show(*freq.last().expect("a bin"))
    ));
    common::commit(ctx, set)?;
    Ok(())
}
