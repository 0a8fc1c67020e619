//! `estimate-frf --method h1 | h1-indirect`: random excitation, Welch-averaged cross-spectra.

use super::{Args, MethodChoice, method_name, names, operating_point, to_frf, write_plots};
use crate::cli::common::{self, Context};
use frfkit::frf::flatten_matrices;
use frfkit::frf::welch::{WelchCollector, h1};
use frfkit::io::OutputSet;
use frfkit::io::experiment::open_experiment_with;
use frfkit::signal::lines::show;
use frfkit::spectral::Window;
use frfkit::{Error, Result};

pub(super) fn run(a: &Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let l = a.segment_samples.ok_or_else(|| Error::usage("--method h1 needs --segment-samples"))?;
    if a.experiments.len() != 1 {
        return Err(Error::usage(
            "H1 estimates from one experiment in which every excitation is independent random noise",
        )
        .into());
    }
    if a.signal.is_some() || a.lines.is_some() || a.period_samples.is_some() {
        return Err(Error::usage(
            "H1 works on random excitation: --signal, --lines and --period-samples do not apply",
        )
        .into());
    }
    let window = Window::parse(&a.window)?;
    let outputs = names(&a.outputs);
    let inputs = a.inputs.as_deref().map(names).unwrap_or_default();
    let references = a.references.as_deref().map(names).unwrap_or_default();
    if outputs.is_empty() || inputs.is_empty() {
        return Err(Error::usage("H1 needs --outputs and --inputs").into());
    }
    let indirect = a.method == MethodChoice::H1Indirect;
    if indirect && references.is_empty() {
        return Err(Error::usage("--method h1-indirect needs --references").into());
    }
    let mut columns: Vec<String> = outputs.iter().chain(&inputs).cloned().collect();
    if indirect {
        columns.extend(references.iter().cloned());
    }
    let path = &a.experiments[0];
    let mut src = open_experiment_with(path, &ctx.read)?;
    let idx: Vec<usize> = columns.iter().map(|c| src.column_index(c)).collect::<Result<_>>()?;
    let all_bins: Vec<usize> = (1..l.div_ceil(2)).collect();
    let mut collector = WelchCollector::new(l, a.overlap, window, &all_bins, idx.len())?;
    let timing = src.stream(&idx, a.fs, &mut |row| {
        collector.push(row);
        Ok(())
    })?;
    let fs = timing.fs_hz;
    let cs = collector.finish(a.daniell).map_err(|e| e.context(path.display()))?;
    let (lo, hi) = match &a.band {
        Some(b) => common::band("--band", b)?,
        None => (0.0, fs / 2.0),
    };
    // keep the bins inside the band (and strictly between 0 and fs/2)
    let keep: Vec<usize> = all_bins
        .iter()
        .enumerate()
        .filter(|(_, k)| {
            let f = **k as f64 * fs / l as f64;
            f >= lo && f <= hi
        })
        .map(|(i, _)| i)
        .collect();
    if keep.is_empty() {
        return Err(
            Error::usage(format!("no bin of fs/L = {} Hz lies in the band", show(fs / l as f64))).into()
        );
    }
    let mut selected = cs.clone();
    selected.s = keep.iter().map(|&i| cs.s[i].clone()).collect();
    let nr = if indirect { references.len() } else { 0 };
    let est = h1(&selected, outputs.len(), inputs.len(), nr, a.confidence)
        .map_err(|e| e.context(path.display()))?;
    let freq: Vec<f64> = keep.iter().map(|&i| all_bins[i] as f64 * fs / l as f64).collect();
    let mut g = to_frf(&est.g, &inputs, &outputs, &freq, a.confidence)?;
    g.dof = Some(est.g.dof[0][(0, 0)]);
    if !indirect {
        g.coherence = Some(flatten_matrices(&est.coherence, outputs.len(), inputs.len()));
    }
    g.operating_point.extend(operating_point(a)?);
    let prov = ctx.provenance_hashed(&[(path.as_path(), Some(src.sha256_hex()?))])?;
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &g.to_envelope(prov))?;
    write_plots(a, &mut set, &g, a.method)?;
    let worst_mc = est.multiple_coherence.iter().flatten().cloned().fold(1.0, f64::min);
    ctx.say(format!(
        "{} method: {} segments of {l} samples ({} window, {:.0} % overlap, {:.1} equivalent averages), {} bins from {} to {} Hz; lowest multiple coherence {:.3}",
        method_name(a.method),
        cs.segments,
        a.window,
        100.0 * a.overlap,
        cs.n_eff,
        freq.len(),
        show(freq[0]),
        show(*freq.last().expect("a bin")),
        worst_mc
    ));
    common::commit(ctx, set)?;
    Ok(())
}
