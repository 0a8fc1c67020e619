//! The periodic pipeline of [`super::estimate`]: records streamed into period spectra at the
//! lines, zippered line groups, transient removal, the periodic estimators, the robust method,
//! the exact discs of appendix C.3, the operating point, the measurement report.

use super::measurement::{self, Collected};
use super::transient::{TransientCheck, transient_check, transient_removable};
use super::{
    EstimateReport, EstimateRequest, Excitation, PeriodicMethod, PeriodicRequest, WEAK_SNR_DB, mark_weak,
    plots, to_frf,
};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::InputLevel;
use crate::frf::exact::{RelativeNoise, radius};
use crate::frf::periodic::{self, Channels, Method, NoiseEstimate, Options, PeriodCollector, PeriodSpectra};
use crate::frf::report::{ReportFile, RobustReport, Role};
use crate::frf::{Frf, flatten_matrices};
use crate::io::experiment::ExperimentSource;
use crate::io::layout::nest;
use crate::signal::lines::show;
use crate::stage::{Notes, Progress, ProgressStep};
use nalgebra::DMatrix;

/// The estimator as named in messages.
pub(super) fn method_name(m: PeriodicMethod) -> &'static str {
    match m {
        PeriodicMethod::Auto => "auto",
        PeriodicMethod::Direct => "direct",
        PeriodicMethod::Indirect => "indirect",
        PeriodicMethod::DirectElementwise => "element-wise direct",
        PeriodicMethod::Controller => "known-controller",
    }
}

/// Harmonics left after the exclusions, and those dropped.
fn exclusions(p: &PeriodicRequest) -> Result<(Vec<usize>, Vec<usize>)> {
    let (grid, harmonics) = (&p.excitation.grid, &p.excitation.harmonics);
    let mut drop: Vec<usize> = Vec::new();
    for &f in &p.exclude_hz {
        let k = grid.harmonic(f).map_err(|e| e.with_field("exclude_hz"))?;
        if !harmonics.contains(&k) {
            return Err(
                Error::usage(format!("{} Hz is not an excited line", show(f))).with_field("exclude_hz")
            );
        }
        drop.push(k);
    }
    if let Some((f0, n)) = p.exclude_harmonics {
        if !(f0.is_finite() && f0 > 0.0) {
            return Err(Error::usage(format!("the base frequency {f0} must be positive"))
                .with_field("exclude_harmonics"));
        }
        let half = 0.5 * grid.resolution_hz();
        for &k in harmonics {
            let f = grid.freq_hz(k);
            let m = (f / f0).round();
            if m >= 1.0 && n.is_none_or(|n| m <= n as f64) && (f - m * f0).abs() <= half {
                drop.push(k);
            }
        }
    }
    let kept: Vec<usize> = harmonics.iter().copied().filter(|k| !drop.contains(k)).collect();
    if kept.is_empty() {
        return Err(Error::usage("every line is excluded"));
    }
    drop.sort_unstable();
    drop.dedup();
    Ok((kept, drop))
}

/// Non-excited bins of the period DFT next to the lines: where a one-period record's noise
/// comes from, and where the transient check looks. Bins `1..N/2` (DC and Nyquist left out)
/// that no channel excites — only the even ones when every excited line is odd, since the odd
/// non-excited bins of an odd design carry the odd nonlinear distortion (Pintelon & Schoukens
/// 2012, §4.3) — or the user's set; for each line its `per_line` nearest, merged.
///
/// # Errors
/// A user-chosen bin that is excited or out of range.
fn noise_candidates(
    ex: &Excitation,
    ks: &[usize],
    per_line: usize,
    user: Option<&[usize]>,
) -> Result<Vec<usize>> {
    let n = ex.grid.samples_per_period;
    let top = (n - 1) / 2;
    let pool: Vec<usize> = match user {
        Some(list) => {
            for &k in list {
                if ex.harmonics.contains(&k) || k == 0 || k > top {
                    return Err(Error::usage(format!(
                        "noise line {} Hz (bin {k}) is {}",
                        show(ex.grid.freq_hz(k)),
                        if k == 0 || k > top { "DC, Nyquist or beyond" } else { "an excited line" }
                    ))
                    .with_field("noise_lines"));
                }
            }
            let mut v = list.to_vec();
            v.sort_unstable();
            v.dedup();
            v
        }
        None => {
            let odd = ex.harmonics.iter().all(|k| k % 2 == 1);
            (1..=top).filter(|k| !(ex.harmonics.contains(k) || (odd && k % 2 == 1))).collect()
        }
    };
    let mut out: Vec<usize> = Vec::new();
    for &k in ks {
        let mut near = pool.clone();
        near.sort_by_key(|&j| (j.abs_diff(k), j));
        out.extend(near.into_iter().take(per_line));
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Stream one record into period spectra of `columns` at the lines `ks` (and the report's
/// `extra` bins).
fn collect(
    src: &mut dyn ExperimentSource,
    columns: &[String],
    ex: &Excitation,
    ks: &[usize],
    extra: &[usize],
    p: &PeriodicRequest,
    fs: Option<f64>,
) -> Result<Collected> {
    let name = src.path().display().to_string();
    let idx: Vec<usize> = columns.iter().map(|c| src.column_index(c)).collect::<Result<_>>()?;
    let n = ex.grid.samples_per_period;
    crate::limits::check_samples("a period", n, "period_samples")?;
    let noise_bins = match p.noise {
        NoiseEstimate::Bins => p.noise_bins,
        NoiseEstimate::Periods => 0,
    };
    // the lines, then the non-excited bins next to them (one-period noise, transient check)
    let aux_bins = noise_candidates(ex, ks, 2 * p.noise_bins, p.noise_lines.as_deref())?;
    let all_bins: Vec<usize> = ks.iter().chain(&aux_bins).copied().collect();
    let hint = "; with one period, discard none (the noise is then taken between the lines)";
    // the noise bins weight each period by its position in the record, so the number of
    // periods is needed before the first is complete: known without reading (a plain CSV's last
    // time stamp, an index), else guessed from the design's periods and checked as the record
    // is read — a wrong guess costs a second pass with the count the first one gave (a
    // compressed record is read once when the guess holds, not counted first)
    let fs_run = Some(fs.unwrap_or(ex.grid.fs_hz));
    let mut rows_known: Option<usize> = None;
    if noise_bins > 0 {
        rows_known = src.rows_without_reading(&idx, fs_run).or_else(|| {
            let periods = ex.periods.filter(|&periods| periods > p.transient_periods)?;
            periods.checked_mul(n)
        });
        if rows_known.is_none() {
            rows_known = Some(src.count_rows(&idx, fs_run)?);
        }
    }
    // the operating-point columns ride along after the estimator's columns
    let mut all_idx = idx.clone();
    for c in &p.op_mean {
        all_idx.push(src.column_index(c)?);
    }
    let skip_rows = p.transient_periods * n;
    let mut second_pass = false;
    let (collector, extra_collector, timing, row_no, op_sums) = loop {
        let mut collector = PeriodCollector::new(n, &all_bins, idx.len(), p.transient_periods, noise_bins);
        if let Some(rows) = rows_known {
            collector.set_kept_periods((rows / n).saturating_sub(p.transient_periods).max(1));
        }
        let mut extra_collector =
            (!extra.is_empty()).then(|| PeriodCollector::new(n, extra, idx.len(), p.transient_periods, 0));
        let (mut row_no, mut op_sums) = (0usize, vec![0.0; p.op_mean.len()]);
        let mut peaks = crate::limits::Peaks::new(idx.len());
        let timing = src.stream(&all_idx, fs_run, &mut |row| {
            let (signals, op_values) = row.split_at(idx.len());
            peaks.push(signals);
            collector.push(signals);
            if let Some(x) = extra_collector.as_mut() {
                x.push(signals);
            }
            if row_no >= skip_rows {
                for (s, v) in op_sums.iter_mut().zip(op_values) {
                    *s += v;
                }
            }
            row_no += 1;
            Ok(())
        })?;
        if let Some((c, peak)) = peaks.too_small() {
            return Err(crate::limits::Peaks::error(&name, &src.names()[idx[c]], peak));
        }
        // the record's length as read (after the stream: a dropped sample or a timing error
        // is named as such, not as a length); without noise bins the collector checks it
        if rows_known.is_some() && row_no % n != 0 {
            return Err(Error::data(format!(
                "{name}: {row_no} rows are not a whole number of periods of {n} samples ({} periods and {} samples); trim the record or check the period",
                row_no / n,
                row_no % n
            )));
        }
        if rows_known.is_some() && row_no / n <= p.transient_periods {
            return Err(Error::data(format!(
                "{name}: {} period(s) of {n} samples and {} transient period(s) to discard: none remains{}",
                row_no / n,
                p.transient_periods,
                if row_no / n == 1 { hint } else { "" }
            ))
            .with_field("transient_periods"));
        }
        match rows_known {
            Some(guess) if guess != row_no && !second_pass => {
                src.restart()?;
                rows_known = Some(row_no);
                second_pass = true;
            }
            _ => break (collector, extra_collector, timing, row_no, op_sums),
        }
    };
    if ((timing.fs_hz - ex.grid.fs_hz) / ex.grid.fs_hz).abs() > 1e-6 {
        return Err(Error::data(format!(
            "{name}: sampled at {} Hz but the excitation is at {} Hz",
            timing.fs_hz, ex.grid.fs_hz
        )));
    }
    let all = collector.finish().map_err(|e| e.context(&name))?;
    let nk = ks.len();
    let aux = all.select(&(nk..all.lines).collect::<Vec<_>>());
    let mut spectra = all.select(&(0..nk).collect::<Vec<_>>());
    if spectra.periods == 1 {
        if p.noise == NoiseEstimate::Periods {
            return Err(Error::data(format!(
                "{name}: 1 period of {n} samples after {} transient period(s): the spread over periods needs at least 2; take the noise from the non-excited bins",
                p.transient_periods
            ))
            .with_field("noise"));
        }
        spectra = spectra
            .with_neighbour_noise(ks, &aux, &aux_bins, 2 * p.noise_bins)
            .map_err(|e| e.context(&name))?;
    }
    let transient = transient_check(&spectra, &aux);
    let extra = extra_collector.map(|x| x.finish()).transpose().map_err(|e| e.context(&name))?;
    let used = row_no.saturating_sub(skip_rows).max(1) as f64;
    let op_means = p.op_mean.iter().cloned().zip(op_sums).map(|(k, s)| (k, s / used, used)).collect();
    Ok(Collected { spectra, extra, sha256: src.sha256_hex()?, op_means, transient })
}

/// Groups of one line per input of a zippered design (each group a virtual experiment).
fn zipper_groups(ex: &Excitation, ks: &[usize]) -> Result<(usize, Vec<Vec<usize>>)> {
    let owners_of = ex
        .zipper_owners
        .as_ref()
        .ok_or_else(|| Error::usage(format!("{}: not a zippered design", ex.source)).with_field("zipper"))?;
    let owners: Vec<usize> = ks
        .iter()
        .map(|k| {
            let l = ex.harmonics.iter().position(|x| x == k).expect("lines come from this signal");
            owners_of[l]
                .ok_or_else(|| Error::data(format!("{}: line k = {k} is excited by no channel", ex.source)))
        })
        .collect::<Result<_>>()?;
    let n_in = owners.iter().copied().max().map_or(0, |m| m + 1);
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut current: Vec<Option<usize>> = vec![None; n_in];
    for (l, &o) in owners.iter().enumerate() {
        current[o] = Some(l);
        if current.iter().all(Option::is_some) {
            groups.push(current.iter().map(|c| c.expect("all set")).collect());
            current = vec![None; n_in];
        }
    }
    if groups.is_empty() {
        return Err(
            Error::usage("zippered excitation: no group holds a line of every input").with_field("zipper")
        );
    }
    Ok((n_in, groups))
}

/// Replace the discs by the exact ones of appendix C.3 (SISO, one experiment): per line the
/// relative noise levels `σ_y = sqrt(C_YY)/|Ȳ|`, `σ_u = sqrt(C_UU)/|Ū|` and the correlation
/// `ρ = C_YU/(Ȳ conj(Ū) σ_y σ_u)` of the means, then `R = r·|Ĝ|` with `g(r) = p`.
fn exact_radii(
    mut est: periodic::Estimate,
    exps: &[PeriodSpectra],
    ch: Channels,
    method: &Method,
    how: NoiseEstimate,
    p: f64,
    robust: bool,
) -> Result<periodic::Estimate> {
    if ch.ny != 1 || ch.nu != 1 || exps.len() != 1 || robust || !matches!(method, Method::Direct) {
        return Err(Error::usage(
            "exact discs apply to one SISO experiment with the direct method (the pdf of appendix C.3 is for Y/U)",
        )
        .with_field("confidence_method"));
    }
    for (idx, &l) in est.kept.iter().enumerate() {
        let (c, _) = periodic::mean_covariance(&exps[0], l, 0, 2, how);
        let (y, u) = (exps[0].mean(0, l), exps[0].mean(1, l));
        let (cyy, cuu) = (c[(0, 0)].re.max(0.0), c[(1, 1)].re.max(0.0));
        if cuu == 0.0 {
            continue; // a noise-free input: the F disc already is exact (Gaussian output noise)
        }
        let (sy, su) = (cyy.sqrt() / y.norm(), cuu.sqrt() / u.norm());
        let rho = if cyy > 0.0 { c[(0, 1)] / (y * u.conj() * sy * su) } else { C64::new(0.0, 0.0) };
        let r = radius(&RelativeNoise { sigma_y: sy, sigma_u: su, rho }, p)?;
        est.g.radius[idx][(0, 0)] = r * est.g.value[idx][(0, 0)].norm();
    }
    Ok(est)
}

/// `[output][input][frequency]` nesting of one matrix per frequency.
fn nest_matrices(m: &[DMatrix<f64>]) -> Vec<Vec<Vec<f64>>> {
    let (rows, cols) = m[0].shape();
    nest(&flatten_matrices(m, rows, cols), rows, cols, m.len())
}

/// The periodic estimate as named steps: the request checked ([`PeriodicRequest::validate`]),
/// the lines, method and columns fixed ([`plan`]), every record streamed into period spectra
/// ([`collect_records`]), zipper groups and transient removal ([`prepare_noise`]), the
/// estimate at the lines with its confidence ([`estimate_lines`]), the FRFs ([`frfs`]) and the
/// measurement report ([`measurement_report`]).
pub(super) fn estimate(
    req: &EstimateRequest,
    p: &PeriodicRequest,
    sources: &mut [Box<dyn ExperimentSource>],
    progress: &Progress<'_>,
) -> Result<EstimateReport> {
    p.validate(req, sources.len())?;
    let mut notes = Notes::new();
    let mut plan = plan(req, p, sources, &mut notes)?;
    let mut recs = collect_records(req, p, &plan, sources, progress, &mut notes)?;
    prepare_noise(p, &mut plan, &mut recs, &mut notes)?;
    let (est, robust) = estimate_lines(req, p, &plan, &recs)?;
    estimate_notes(&plan, &est, &mut notes);
    let freq_kept: Vec<f64> = est.kept.iter().map(|&l| plan.freq[l]).collect();
    let (mut g, t, cs) = frfs(req, p, &plan, &recs, &est, &freq_kept)?;
    mark_excitation(req, p, &plan, &recs, &est, &mut g, &mut notes);
    let name = method_name(plan.method);
    let (plot, coherence_plot) = plots(req, &g, name)?;
    if let Some((r, _)) = &robust {
        robust_note(p, r, &mut notes);
    }
    let (report, distortion_plot) =
        measurement_report(p, &plan, &recs, &est, robust.as_ref().map(|(r, _)| r), &freq_kept, &mut notes)?;
    let convergence = p
        .convergence
        .then(|| measurement::convergence(&recs.names, &recs.exps, &plan.roles()))
        .transpose()?;
    let worst = est
        .g
        .std
        .iter()
        .zip(&est.g.value)
        .map(|(s, v)| s.max() / v.norm().max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max);
    let max_condition = est.condition.iter().cloned().fold(0.0, f64::max);
    let removal = match p.transient_degree {
        Some(d) => format!(
            " with the transient removed at every line (a degree-{d} polynomial over the {} non-excited bins next to it: the local polynomial method on periodic data)",
            recs.exps.first().map_or(0, |e| e.noise_bins())
        ),
        None => String::new(),
    };
    notes.info(format!(
        "{name} method{removal}: {} line(s) from {} to {} Hz, {} experiment(s); largest std/|G| {:.2e}; largest excitation condition number {:.3e}",
        freq_kept.len(),
        show(freq_kept[0]),
        show(*freq_kept.last().expect("at least one line")),
        recs.exps.len(),
        worst,
        max_condition
    ));
    Ok(EstimateReport {
        g,
        t,
        cs,
        report,
        convergence,
        lpm: None,
        plot,
        coherence_plot,
        distortion_plot,
        sha256: recs.hashes,
        method: name,
        lines: freq_kept.len(),
        experiments: recs.exps.len(),
        max_relative_std: Some(worst),
        max_condition: Some(max_condition),
        periods: recs.exps.iter().map(|e| e.periods).min(),
        notes,
    })
}

/// What the request and the records' columns fix before any sample is read.
struct Plan {
    /// Harmonics of the lines (after the exclusions).
    ks: Vec<usize>,
    /// Line frequencies in Hz (zipper groups: their mean, after [`prepare_noise`]).
    freq: Vec<f64>,
    /// Lines as named in messages.
    line_names: Vec<String>,
    /// The method, `Auto` resolved.
    method: PeriodicMethod,
    /// The estimator of [`crate::frf::periodic`].
    lib_method: Method,
    /// Output, input and reference columns.
    outputs: Vec<String>,
    inputs: Vec<String>,
    references: Vec<String>,
    /// Whether the inputs and the references are read.
    use_inputs: bool,
    use_refs: bool,
    /// Every column read, in that order.
    columns: Vec<String>,
    /// The report's bins beside the lines.
    extra: Vec<usize>,
}

impl Plan {
    fn channels(&self) -> Channels {
        Channels {
            ny: self.outputs.len(),
            nu: if self.use_inputs { self.inputs.len() } else { 0 },
            nr: if self.use_refs { self.references.len() } else { 0 },
        }
    }
    fn roles(&self) -> Vec<(String, Role)> {
        self.outputs
            .iter()
            .map(|n| (n.clone(), Role::Output))
            .chain(self.inputs.iter().filter(|_| self.use_inputs).map(|n| (n.clone(), Role::Input)))
            .chain(self.references.iter().filter(|_| self.use_refs).map(|n| (n.clone(), Role::Reference)))
            .collect()
    }
}

/// The `plan` step: lines after the exclusions, the references (the signal's channels when
/// every record has them), the method (`Auto`: indirect with references and inputs, else
/// direct), the known controller's response at the lines, the columns and the report's bins.
fn plan(
    req: &EstimateRequest,
    p: &PeriodicRequest,
    sources: &[Box<dyn ExperimentSource>],
    notes: &mut Notes,
) -> Result<Plan> {
    let ex = &p.excitation;
    let (ks, dropped_by_user) = exclusions(p)?;
    for k in &dropped_by_user {
        notes.info(format!("excluded line {} Hz", show(ex.grid.freq_hz(*k))));
    }
    let (outputs, inputs) = (req.outputs.clone(), req.inputs.clone());
    let references = match &req.references {
        Some(r) => r.clone(),
        None => {
            // the signal's channels are the references when every record has those columns
            let all_have = !ex.channels.is_empty()
                && sources.iter().all(|s| ex.channels.iter().all(|r| s.names().contains(r)));
            if all_have { ex.channels.clone() } else { Vec::new() }
        }
    };
    let method = match p.method {
        PeriodicMethod::Auto if !references.is_empty() && !inputs.is_empty() => PeriodicMethod::Indirect,
        PeriodicMethod::Auto => PeriodicMethod::Direct,
        m => m,
    };
    let freq: Vec<f64> = ks.iter().map(|&k| ex.grid.freq_hz(k)).collect();
    let line_names: Vec<String> = freq.iter().map(|f| format!("{} Hz", show(*f))).collect();
    let lib_method = match method {
        PeriodicMethod::Controller => {
            let (c, name) = p.controller.as_ref().ok_or_else(|| {
                Error::usage("the known-controller method needs the controller").with_field("controller")
            })?;
            let c = c.c2d_zoh(1.0 / ex.grid.fs_hz).map_err(|e| e.context(name))?;
            Method::Controller(c.frequency_response(&freq).map_err(|e| e.context(name))?)
        }
        PeriodicMethod::Direct => Method::Direct,
        PeriodicMethod::Indirect => Method::Indirect,
        _ => Method::DirectElementwise,
    };
    let use_inputs = method != PeriodicMethod::Controller;
    // references are read whenever available: the direct methods use them to tell closed-loop
    // data (and warn), the indirect ones to estimate
    let use_refs = !references.is_empty();
    if matches!(method, PeriodicMethod::Indirect | PeriodicMethod::Controller) && references.is_empty() {
        return Err(Error::usage("this method needs the reference columns").with_field("references"));
    }
    if use_inputs && inputs.is_empty() {
        return Err(Error::usage("this method needs the plant input columns").with_field("inputs"));
    }
    let mut columns = outputs.clone();
    if use_inputs {
        columns.extend(inputs.iter().cloned());
    }
    if use_refs {
        columns.extend(references.iter().cloned());
    }
    // bins the report looks at besides the lines: non-excited bins up to the highest line and
    // the detection lines of an odd / random-odd design
    let extra: Vec<usize> = if p.report {
        let n = ex.grid.samples_per_period;
        let k_max = ex.harmonics.iter().copied().max().unwrap_or(0);
        let top = ex.harmonics.iter().chain(&ex.detection).copied().max().unwrap_or(0);
        let top = top.max((p.detect_harmonic * k_max).min((n - 1) / 2));
        (1..=top).filter(|k| !ex.harmonics.contains(k)).collect()
    } else {
        Vec::new()
    };
    Ok(Plan {
        ks,
        freq,
        line_names,
        method,
        lib_method,
        outputs,
        inputs,
        references,
        use_inputs,
        use_refs,
        columns,
        extra,
    })
}

/// What the records gave.
struct Records {
    /// The files, as named in messages.
    names: Vec<String>,
    /// Period spectra at the lines, per record.
    exps: Vec<PeriodSpectra>,
    /// SHA-256 per record.
    hashes: Vec<String>,
    /// The report's bins, per record (with a report).
    extras: Vec<Option<PeriodSpectra>>,
    /// Operating-point means `(key, mean, weight)` over the records.
    op_means: Vec<(String, f64, f64)>,
    /// The steady-state check per record.
    transients: Vec<Option<TransientCheck>>,
}

/// The `collect` step: every record streamed into period spectra, with its hash, operating
/// point and steady-state check (and its note).
fn collect_records(
    req: &EstimateRequest,
    p: &PeriodicRequest,
    plan: &Plan,
    sources: &mut [Box<dyn ExperimentSource>],
    progress: &Progress<'_>,
    notes: &mut Notes,
) -> Result<Records> {
    let ex = &p.excitation;
    let names: Vec<String> = sources.iter().map(|s| s.path().display().to_string()).collect();
    let mut recs = Records {
        names: names.clone(),
        exps: Vec::new(),
        hashes: Vec::new(),
        extras: Vec::new(),
        op_means: Vec::new(),
        transients: Vec::new(),
    };
    let total = sources.len() as u64;
    for (k, src) in sources.iter_mut().enumerate() {
        progress(ProgressStep { done: k as u64, total, item: &names[k] });
        let got = collect(src.as_mut(), &plan.columns, ex, &plan.ks, &plan.extra, p, req.fs_hz)?;
        recs.hashes.push(got.sha256);
        if recs.op_means.is_empty() {
            recs.op_means = got.op_means;
        } else {
            for (acc, (_, m, w)) in recs.op_means.iter_mut().zip(got.op_means) {
                acc.1 = (acc.1 * acc.2 + m * w) / (acc.2 + w);
                acc.2 += w;
            }
        }
        recs.extras.push(got.extra);
        recs.transients.push(got.transient);
        if let Some(t) = got.transient {
            transient_note(p, &t, &plan.columns[t.channel], &names[k], &got.spectra, &plan.freq, notes);
        }
        let spectra = got.spectra;
        notes.info(format!(
            "{}: {} period(s) of {} samples after {} transient period(s)",
            names[k], spectra.periods, ex.grid.samples_per_period, p.transient_periods
        ));
        recs.exps.push(spectra);
    }
    progress(ProgressStep { done: total, total, item: "" });
    Ok(recs)
}

/// The note (or warning) of one record's steady-state check on channel `what`.
fn transient_note(
    p: &PeriodicRequest,
    t: &TransientCheck,
    what: &str,
    name: &str,
    spectra: &PeriodSpectra,
    freq: &[f64],
    notes: &mut Notes,
) {
    if t.one_period {
        let msg = if t.ratio > 1.0 {
            format!(
                "{}: one period — a smooth (transient) component in the non-excited bins next to the lines of '{what}' at {:.1} dB relative to the noise, {:.0} dB relative to the lines (F = {:.2}, noise alone stays below {:.2})",
                name,
                t.level_db(),
                t.relative_db,
                t.ratio,
                t.critical
            )
        } else {
            format!(
                "{}: one period — no smooth (transient) component above the noise in the non-excited bins next to the lines of '{what}' (F = {:.2} ≤ 1)",
                name, t.ratio
            )
        };
        if t.failed() && p.transient_degree.is_none() {
            // recommend the removal only where the design supports it
            let advice = match transient_removable(spectra, 1, freq) {
                Ok(_) => "remove the transient ({transient_degree} 1) or measure more periods".to_string(),
                Err(_) => "measure two or more periods and discard the first (the design leaves no non-excited bins near the lines to remove a transient from)".to_string(),
            };
            notes.warn(format!("{msg}: the record is not in steady state; {advice}"));
        } else if t.failed() {
            notes.info(format!(
                "{msg}: removed at every line (transient degree {})",
                p.transient_degree.unwrap_or(0)
            ));
        } else {
            notes.info(msg);
        }
    } else {
        let excess = if t.ratio > 1.0 {
            format!("its excess {:.0} dB relative to the lines", t.relative_db)
        } else {
            "no excess".to_string()
        };
        let msg = format!(
            "{}: the first kept period's level at the non-excited bins of '{what}' is {:+.1} dB relative to the later periods' (steady state: 0 dB; noise alone stays below {:+.1} dB), {excess}",
            name,
            t.level_db(),
            10.0 * t.critical.log10(),
        );
        if t.failed() {
            notes.warn(format!("{msg}: the record is not in steady state at its start; discard more transient periods ({{transient_periods}}) or remove the transient ({{transient_degree}} 1)"));
        } else {
            notes.info(msg);
        }
    }
}

/// The `noise` step: a zippered record regrouped into virtual experiments of one line per
/// input, and the transient removed at every line by a local polynomial over the noise bins.
fn prepare_noise(p: &PeriodicRequest, plan: &mut Plan, recs: &mut Records, notes: &mut Notes) -> Result<()> {
    if p.zipper {
        let (n_in, groups) = zipper_groups(&p.excitation, &plan.ks)?;
        recs.exps = periodic::zipper_regroup(&recs.exps[0], &groups)?;
        plan.freq =
            groups.iter().map(|g| g.iter().map(|&l| plan.freq[l]).sum::<f64>() / g.len() as f64).collect();
        plan.line_names = plan.freq.iter().map(|f| format!("{} Hz (zipper group)", show(*f))).collect();
        notes.info(format!("zipper: {} groups of {n_in} interleaved lines", groups.len()));
    }
    if let Some(deg) = p.transient_degree {
        for (e, n) in recs.exps.iter().zip(&recs.names) {
            match transient_removable(e, deg, &plan.freq) {
                Ok(0) => {}
                Ok(k) => notes.warn(format!(
                    "{n}: {k} line(s) at the edge of the band have non-excited bins on one side only: their transient is extrapolated by a degree-{deg} polynomial (less accurate there)"
                )),
                Err(why) => return Err(Error::data(why).context(n).with_field("transient_degree")),
            }
        }
        recs.exps = recs
            .exps
            .iter()
            .zip(&recs.names)
            .map(|(e, n)| e.with_transient_removed(deg).map_err(|err| err.context(n)))
            .collect::<Result<_>>()?;
    }
    Ok(())
}

/// The estimator options of the request.
fn options(req: &EstimateRequest, p: &PeriodicRequest) -> Options {
    Options {
        noise: p.noise,
        confidence: req.confidence,
        max_condition: p.max_condition,
        drop_singular: p.drop_singular,
    }
}

/// The `estimate` and `confidence` steps: the estimate at the lines (the robust method over
/// realisations when asked for, with its first realisation's estimate), then the exact discs
/// of appendix C.3 when asked for.
fn estimate_lines(
    req: &EstimateRequest,
    p: &PeriodicRequest,
    plan: &Plan,
    recs: &Records,
) -> Result<(periodic::Estimate, Option<(periodic::Robust, periodic::Estimate)>)> {
    let (ch, opts, exps) = (plan.channels(), options(req, p), &recs.exps);
    let robust = if p.realisations > 1 {
        let m = p.realisations;
        if exps.len() % m != 0 {
            return Err(Error::usage(format!(
                "{} files cannot form {m} realisations of equally many experiments",
                exps.len()
            ))
            .with_field("realisations"));
        }
        let per = exps.len() / m;
        let parts = exps
            .chunks(per)
            .map(|group| periodic::estimate(group, ch, &plan.lib_method, &plan.line_names, &opts))
            .collect::<Result<Vec<_>>>()?;
        Some((periodic::robust(&parts, req.confidence)?, parts.into_iter().next().expect("two or more")))
    } else {
        None
    };
    let est = match &robust {
        Some((r, first)) => {
            periodic::Estimate { g: r.bla.clone(), t: None, cs: None, coherence: None, ..first.clone() }
        }
        None => periodic::estimate(exps, ch, &plan.lib_method, &plan.line_names, &opts)?,
    };
    let est = if p.exact_discs {
        exact_radii(est, exps, ch, &plan.lib_method, opts.noise, req.confidence, robust.is_some())?
    } else {
        est
    };
    Ok((est, robust))
}

/// Warnings about what the estimate dropped and about a method biased on these data.
fn estimate_notes(plan: &Plan, est: &periodic::Estimate, notes: &mut Notes) {
    for (_, why) in &est.dropped {
        notes.warn(format!("dropped {why}"));
    }
    if plan.method == PeriodicMethod::Direct && est.closed_loop == Some(true) {
        notes.warn(
            "closed-loop data (CS varies over frequency): the noise fed back into the input biases the direct method at low SNR, not the indirect one",
        );
    }
    if let Some(r) = est.cross_input_ratio.filter(|r| *r > 1e-6) {
        notes.warn(format!(
            "the element-wise direct method ignores the cross inputs, here up to {:.1} % of the excited input: the estimate is biased by the interaction (thesis eqs. 4.9–4.10)",
            100.0 * r
        ));
    }
}

/// The plant FRF, and T and CS when asked for, at the kept lines, with the operating point (given
/// values and the records' means) and the noise's degrees of freedom.
fn frfs(
    req: &EstimateRequest,
    p: &PeriodicRequest,
    plan: &Plan,
    recs: &Records,
    est: &periodic::Estimate,
    freq_kept: &[f64],
) -> Result<(Frf, Option<Frf>, Option<Frf>)> {
    let mut op = req.op.clone();
    for (k, m, _) in &recs.op_means {
        if op.iter().any(|(o, _)| o == k) {
            return Err(Error::usage(format!(
                "operating-point key '{k}' is given both as a value and as a mean"
            ))
            .with_field("op_mean"));
        }
        op.push((k.clone(), *m));
    }
    let noise_dof = recs
        .exps
        .iter()
        .map(|e| match p.noise {
            NoiseEstimate::Bins => e.noise_dof(),
            NoiseEstimate::Periods => (e.periods - 1) as f64,
        })
        .fold(f64::INFINITY, f64::min);
    let finish = |mut frf: Frf| {
        frf.dof = Some(noise_dof);
        frf.operating_point.extend(op.iter().cloned());
        frf
    };
    let (outputs, inputs, references) = (&plan.outputs, &plan.inputs, &plan.references);
    let g_inputs =
        if plan.use_inputs { inputs.clone() } else { crate::lti::default_names("u", outputs.len()) };
    let mut g = finish(to_frf(&est.g, &g_inputs, outputs, freq_kept, req.confidence)?);
    if let Some(coh) = &est.coherence
        && g.inputs.len() == coh[0].ncols()
    {
        g.coherence = Some(flatten_matrices(coh, outputs.len(), g.inputs.len()));
    }
    let t = if req.t {
        let t = est
            .t
            .as_ref()
            .ok_or_else(|| Error::usage("T needs the indirect or controller method").with_field("t_out"))?;
        Some(finish(to_frf(t, references, outputs, freq_kept, req.confidence)?))
    } else {
        None
    };
    let cs = if req.cs {
        let cs = est
            .cs
            .as_ref()
            .ok_or_else(|| Error::usage("CS needs the indirect method").with_field("cs_out"))?;
        Some(finish(to_frf(cs, references, inputs, freq_kept, req.confidence)?))
    } else {
        None
    };
    Ok((g, t, cs))
}

/// The excitation's SNR at each kept line — the plant inputs, or the references (controller
/// method), summed over the experiments — marking the weak lines of `g`.
fn mark_excitation(
    req: &EstimateRequest,
    p: &PeriodicRequest,
    plan: &Plan,
    recs: &Records,
    est: &periodic::Estimate,
    g: &mut Frf,
    notes: &mut Notes,
) {
    let ch = plan.channels();
    let noise_kind = p.noise;
    let (x0, nx) = if plan.use_inputs { (ch.ny, ch.nu) } else { (ch.ny + ch.nu, ch.nr) };
    let (mut power, mut noise) = (vec![Vec::new(); nx], vec![Vec::new(); nx]);
    for &l in &est.kept {
        for j in 0..nx {
            let (mut pw, mut nv) = (0.0, 0.0);
            for e in &recs.exps {
                pw += e.mean(x0 + j, l).norm_sqr();
                let cov_ok = noise_kind == NoiseEstimate::Periods && e.periods >= 2 || e.noise_bins() > 0;
                if cov_ok {
                    nv += periodic::mean_covariance(e, l, x0 + j, 1, noise_kind).0[(0, 0)].re.max(0.0);
                }
            }
            power[j].push(pw);
            noise[j].push(nv);
        }
    }
    if g.inputs.len() == nx {
        mark_weak(g, InputLevel::snr(&power, &noise, req.weak_input_db.unwrap_or(WEAK_SNR_DB)), notes);
    }
}

/// The robust method's summary: the nonlinear-distortion std over the noise std of the BLA.
fn robust_note(p: &PeriodicRequest, r: &periodic::Robust, notes: &mut Notes) {
    let mut ratio: Vec<f64> = r
        .nonlinear_std
        .iter()
        .zip(&r.noise_std)
        .flat_map(|(nl, n)| nl.iter().zip(n.iter()).map(|(a, b)| a / b).collect::<Vec<_>>())
        .collect();
    ratio.sort_by(f64::total_cmp);
    notes.info(format!(
        "robust method: {} realisations; nonlinear-distortion std / noise std of the BLA: median {:.2}, max {:.2}",
        p.realisations,
        ratio[ratio.len() / 2],
        ratio[ratio.len() - 1]
    ));
}

/// The `report` step: the measurement report (with the normality tests and the robust
/// method's stds when asked for) and the nonlinear-distortion plot.
fn measurement_report(
    p: &PeriodicRequest,
    plan: &Plan,
    recs: &Records,
    est: &periodic::Estimate,
    robust: Option<&periodic::Robust>,
    freq_kept: &[f64],
    notes: &mut Notes,
) -> Result<(Option<ReportFile>, Option<String>)> {
    if !p.report {
        return Ok((None, None));
    }
    let normality = if p.normality {
        let nr = measurement::normality(
            &recs.exps,
            plan.channels(),
            &plan.lib_method,
            &est.kept,
            &plan.freq,
            0.05,
        )?;
        notes.info(format!(
            "normality (Lilliefors, α = 0.05): rejected in {} of {} (line, element) cases",
            nr.rejected, nr.tested
        ));
        Some(nr)
    } else {
        None
    };
    let (mut rep, panels) = measurement::report(
        p,
        &recs.names,
        (&plan.ks, &plan.freq),
        &recs.exps,
        (&recs.extras, &plan.extra),
        &plan.roles(),
        &recs.transients,
        normality,
    );
    for e in &rep.experiments {
        for d in &e.distortion {
            notes.info(format!(
                "{}: '{}' {} — {}",
                e.file,
                d.channel,
                measurement::verdict_text(d.verdict),
                d.reason
            ));
        }
    }
    let mut distortion_plot = None;
    if p.distortion_plot {
        if panels.is_empty() {
            return Err(Error::usage(
                "the distortion plot needs an odd or random-odd design (every excited line odd) and outputs",
            )
            .with_field("distortion_plot"));
        }
        distortion_plot = Some(crate::plot::spectrum::distortion_svg(
            "Nonlinear distortion: output at the excited, odd and even bins",
            &panels,
        )?);
    }
    rep.robust = robust.map(|r| RobustReport {
        realisations: p.realisations,
        freq_hz: freq_kept.to_vec(),
        noise_std: nest_matrices(&r.noise_std),
        nonlinear_std: nest_matrices(&r.nonlinear_std),
    });
    Ok((Some(rep), distortion_plot))
}
