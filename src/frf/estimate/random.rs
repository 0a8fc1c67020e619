//! The estimators for random excitation of [`super::estimate`]: Welch H1 on averaged
//! cross-spectra (eq. 3.22) and the local polynomial method on the whole record.

use super::{
    EstimateReport, EstimateRequest, H1Request, LpmRequest, WEAK_RELATIVE_DB, mark_weak, plots, to_frf,
};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::InputLevel;
use crate::frf::flatten_matrices;
use crate::frf::lpm::{LpmOptions, lpm as local_polynomial};
use crate::frf::report::LpmFile;
use crate::frf::welch::{WelchCollector, h1 as welch_h1};
use crate::io::experiment::ExperimentSource;
use crate::signal::lines::show;
use crate::spectral::dft;
use crate::stage::Notes;

/// The one record of a random-excitation estimate, with the inputs and outputs it needs.
fn one_record<'a>(
    req: &EstimateRequest,
    sources: &'a mut [Box<dyn ExperimentSource>],
    why: &str,
) -> Result<&'a mut Box<dyn ExperimentSource>> {
    if sources.len() != 1 {
        return Err(Error::usage(why.to_string()));
    }
    if req.inputs.is_empty() {
        return Err(Error::usage("random excitation needs the plant input columns").with_field("inputs"));
    }
    Ok(&mut sources[0])
}

/// The bins of `all` (bin `k` at `k·fs/l` Hz) that lie in `band` (default: everything).
fn in_band(all: &[usize], fs: f64, l: usize, band: Option<(f64, f64)>) -> Vec<usize> {
    let (lo, hi) = band.unwrap_or((0.0, fs / 2.0));
    all.iter()
        .enumerate()
        .filter(|(_, k)| {
            let f = **k as f64 * fs / l as f64;
            f >= lo && f <= hi
        })
        .map(|(i, _)| i)
        .collect()
}

pub(super) fn h1(
    req: &EstimateRequest,
    h: &H1Request,
    sources: &mut [Box<dyn ExperimentSource>],
) -> Result<EstimateReport> {
    let src = one_record(
        req,
        sources,
        "H1 estimates from one experiment in which every excitation is independent random noise",
    )?;
    let (outputs, inputs) = (&req.outputs, &req.inputs);
    let references = req.references.clone().unwrap_or_default();
    if h.indirect && references.is_empty() {
        return Err(Error::usage("the indirect H1 method needs the references").with_field("references"));
    }
    let mut columns: Vec<String> = outputs.iter().chain(inputs).cloned().collect();
    if h.indirect {
        columns.extend(references.iter().cloned());
    }
    let name = src.path().display().to_string();
    let idx: Vec<usize> = columns.iter().map(|c| src.column_index(c)).collect::<Result<_>>()?;
    let l = h.segment_samples;
    crate::limits::check_samples("a segment", l, "segment_samples")?;
    let all_bins: Vec<usize> = (1..l.div_ceil(2)).collect();
    let mut collector =
        WelchCollector::new(l, h.overlap, h.window, &all_bins, idx.len())?.with_detrend(h.detrend);
    let mut peaks = crate::limits::Peaks::new(idx.len());
    let timing = src.stream(&idx, req.fs_hz, &mut |row| {
        peaks.push(row);
        collector.push(row);
        Ok(())
    })?;
    if let Some((c, peak)) = peaks.too_small() {
        return Err(crate::limits::Peaks::error(&name, &columns[c], peak));
    }
    let fs = timing.fs_hz;
    let cs = collector.finish(h.daniell).map_err(|e| e.context(&name))?;
    // keep the bins inside the band (and strictly between 0 and fs/2)
    let keep = in_band(&all_bins, fs, l, h.band);
    if keep.is_empty() {
        return Err(Error::usage(format!("no bin of fs/L = {} Hz lies in the band", show(fs / l as f64)))
            .with_field("band"));
    }
    let mut selected = cs.clone();
    selected.s = keep.iter().map(|&i| cs.s[i].clone()).collect();
    let nr = if h.indirect { references.len() } else { 0 };
    let est =
        welch_h1(&selected, outputs.len(), inputs.len(), nr, req.confidence).map_err(|e| e.context(&name))?;
    let freq: Vec<f64> = keep.iter().map(|&i| all_bins[i] as f64 * fs / l as f64).collect();
    let mut g = to_frf(&est.g, inputs, outputs, &freq, req.confidence)?;
    g.dof = Some(est.g.dof[0][(0, 0)]);
    if !h.indirect {
        g.coherence = Some(flatten_matrices(&est.coherence, outputs.len(), inputs.len()));
    }
    g.operating_point.extend(req.op.iter().cloned());
    let mut notes = Notes::new();
    // the excitation's auto-power per bin (the inputs, or the references of the indirect form)
    let (x0, nx) =
        if h.indirect { (outputs.len() + inputs.len(), nr) } else { (outputs.len(), inputs.len()) };
    let power: Vec<Vec<f64>> =
        (0..nx).map(|j| selected.s.iter().map(|m| m[(x0 + j, x0 + j)].re.max(0.0)).collect()).collect();
    mark_weak(
        &mut g,
        InputLevel::relative(&power, req.weak_input_db.unwrap_or(WEAK_RELATIVE_DB)),
        &mut notes,
    );
    let method = if h.indirect { "indirect H1" } else { "H1" };
    let (plot, coherence_plot) = plots(req, &g, method)?;
    let worst_mc = est.multiple_coherence.iter().flatten().cloned().fold(1.0, f64::min);
    notes.info(format!(
        "{method} method: {} segments of {l} samples ({} window, {:.0} % overlap, {:.1} equivalent averages), {} bins from {} to {} Hz; lowest multiple coherence {:.3}",
        cs.segments,
        h.window.name(),
        100.0 * h.overlap,
        cs.n_eff,
        freq.len(),
        show(freq[0]),
        show(*freq.last().expect("a bin")),
        worst_mc
    ));
    Ok(EstimateReport {
        lines: freq.len(),
        g,
        t: None,
        cs: None,
        report: None,
        convergence: None,
        lpm: None,
        plot,
        coherence_plot,
        distortion_plot: None,
        sha256: vec![src.sha256_hex()?],
        method,
        experiments: 1,
        max_relative_std: None,
        max_condition: None,
        periods: None,
        notes,
    })
}

pub(super) fn lpm(
    req: &EstimateRequest,
    r: &LpmRequest,
    sources: &mut [Box<dyn ExperimentSource>],
) -> Result<EstimateReport> {
    let src = one_record(
        req,
        sources,
        "the LPM estimates from one record in which the inputs are excited together",
    )?;
    let (outputs, inputs) = (&req.outputs, &req.inputs);
    let name = src.path().display().to_string();
    let columns: Vec<String> = outputs.iter().chain(inputs).cloned().collect();
    let idx: Vec<usize> = columns.iter().map(|c| src.column_index(c)).collect::<Result<_>>()?;
    // the whole record of the selected columns is needed for its DFT
    let mut record: Vec<Vec<f64>> = vec![Vec::new(); idx.len()];
    let mut peaks = crate::limits::Peaks::new(idx.len());
    let timing = src.stream(&idx, req.fs_hz, &mut |row| {
        peaks.push(row);
        for (c, v) in record.iter_mut().zip(row) {
            c.push(*v);
        }
        Ok(())
    })?;
    if let Some((c, peak)) = peaks.too_small() {
        return Err(crate::limits::Peaks::error(&name, &columns[c], peak));
    }
    let sha = src.sha256_hex()?;
    let (n, fs) = (timing.rows, timing.fs_hz);
    let spectra: Vec<Vec<C64>> = record.iter().map(|c| dft(c)).collect();
    let (lo, hi) = r.band.unwrap_or((0.0, fs / 2.0));
    let (bins, freq): (Vec<usize>, Vec<f64>) = (1..n.div_ceil(2))
        .map(|k| (k, k as f64 * fs / n as f64))
        .filter(|(_, f)| *f >= lo && *f <= hi)
        .unzip();
    if bins.is_empty() {
        return Err(Error::usage("no bin of the record lies in the band").with_field("band"));
    }
    let opts = match r.half_width {
        Some(w) => LpmOptions { degree: r.degree, half_width: w },
        None => LpmOptions::default_for(inputs.len(), r.degree),
    };
    let (ys, us) = spectra.split_at(outputs.len());
    let est = local_polynomial(ys, us, &bins, opts, req.confidence).map_err(|e| e.context(&name))?;
    let mut g = to_frf(&est.g, inputs, outputs, &freq, req.confidence)?;
    let dof = est.g.dof[0][(0, 0)];
    g.dof = Some(dof);
    g.operating_point.extend(req.op.iter().cloned());
    let side = r.side_output.then(|| LpmFile {
        outputs: outputs.clone(),
        freq_hz: freq.clone(),
        transient_re: (0..outputs.len()).map(|i| est.transient.iter().map(|t| t[i].re).collect()).collect(),
        transient_im: (0..outputs.len()).map(|i| est.transient.iter().map(|t| t[i].im).collect()).collect(),
        noise_std: (0..outputs.len())
            .map(|i| est.noise.iter().map(|c| c[(i, i)].re.max(0.0).sqrt()).collect())
            .collect(),
        degree: opts.degree,
        half_width: opts.half_width,
        dof,
    });
    // each input's power over the local window (the data the local regression rests on)
    let mut notes = Notes::new();
    let w = opts.half_width;
    let power: Vec<Vec<f64>> = us
        .iter()
        .map(|u| {
            bins.iter()
                .map(|&k| {
                    let (a, b) = (k.saturating_sub(w).max(1), (k + w).min(u.len() - 1));
                    (a..=b).map(|j| u[j].norm_sqr()).sum::<f64>() / (b + 1 - a) as f64
                })
                .collect()
        })
        .collect();
    mark_weak(
        &mut g,
        InputLevel::relative(&power, req.weak_input_db.unwrap_or(WEAK_RELATIVE_DB)),
        &mut notes,
    );
    let method = "local polynomial";
    let (plot, coherence_plot) = plots(req, &g, method)?;
    notes.info(format!(
        "local polynomial method: degree {}, {} bins per window, {} noise dof; {} bins from {} to {} Hz",
        opts.degree,
        2 * opts.half_width + 1,
        dof,
        freq.len(),
        show(freq[0]),
        show(*freq.last().expect("a bin"))
    ));
    Ok(EstimateReport {
        lines: freq.len(),
        g,
        t: None,
        cs: None,
        report: None,
        convergence: None,
        lpm: side,
        plot,
        coherence_plot,
        distortion_plot: None,
        sha256: vec![sha],
        method,
        experiments: 1,
        max_relative_std: None,
        max_condition: None,
        periods: None,
        notes,
    })
}
