//! `frfkit simulate --variator`: the nonlinear CMM variator (library `variator::simulate`) on
//! pressure deviations around an operating point, or an equilibrium experiment.

use super::common::{self, Context};
use super::simulate::{Args, StartChoice};
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::experiment::read_experiment_with;
use frfkit::io::signal_file::SignalFile;
use frfkit::plot::time::{Panel, Trace, time_series_svg};
use frfkit::variator::file::{KappaFile, VariatorParamsFile};
use frfkit::variator::simulate::{Cmm, Record, SigmaCurve, stepped_primary_pressure};
use frfkit::{Error, Result};

/// `--sigma`: `R=SIGMA,...` (increasing ratios) or one value.
fn sigma_curve(spec: &str) -> Result<SigmaCurve> {
    let num = |s: &str| -> Result<f64> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| Error::usage(format!("--sigma: '{s}' is not a positive number")))
    };
    if !spec.contains('=') {
        return Ok(SigmaCurve { rs: vec![1.0], sigma: vec![num(spec)?] });
    }
    let (mut rs, mut sigma) = (Vec::new(), Vec::new());
    for part in spec.split(',') {
        let (r, s) =
            part.split_once('=').ok_or_else(|| Error::usage(format!("--sigma: '{part}' is not R=SIGMA")))?;
        let r = num(r)?;
        if rs.last().is_some_and(|&last| r <= last) {
            return Err(Error::usage("--sigma: the ratios must increase"));
        }
        rs.push(r);
        sigma.push(num(s)?);
    }
    Ok(SigmaCurve { rs, sigma })
}

/// `--equilibrium R1:R2:N`.
fn ratios(spec: &str) -> Result<Vec<f64>> {
    let bad = || Error::usage(format!("--equilibrium: '{spec}' is not R1:R2:N (N ≥ 2 ratios from R1 to R2)"));
    let parts: Vec<&str> = spec.split(':').collect();
    let [r1, r2, n] = parts[..] else { return Err(bad()) };
    let (r1, r2): (f64, f64) = (r1.parse().map_err(|_| bad())?, r2.parse().map_err(|_| bad())?);
    let n: usize = n.parse().map_err(|_| bad())?;
    if n < 2 || !(r1 > 0.0 && r2 > r1) {
        return Err(bad());
    }
    Ok((0..n).map(|k| r1 + (r2 - r1) * k as f64 / (n - 1) as f64).collect())
}

/// Simulate and log the record, with a progress bar over the samples.
fn record(
    ctx: &Context,
    cmm: &Cmm,
    rs0: f64,
    (pp, ps): (&[f64], &[f64]),
    step: (f64, usize),
) -> Result<Record> {
    let bar = ctx.progress(pp.len() as u64, "samples");
    let rec = cmm.record_with_progress(rs0, pp, ps, step, &|k| bar.set_position(k as u64));
    bar.finish_and_clear();
    rec
}

fn need<T: Copy>(v: Option<T>, what: &str) -> Result<T> {
    v.ok_or_else(|| Error::usage(format!("simulate --variator needs {what}")))
}

pub fn run(a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let params_path = a.variator.clone().expect("variator mode");
    let params = VariatorParamsFile::read(&params_path)?;
    let kappa_path = a.kappa.clone().ok_or_else(|| Error::usage("simulate --variator needs --kappa FILE"))?;
    let kappa = KappaFile::read_curve(&kappa_path)?;
    let sigma =
        sigma_curve(a.sigma.as_deref().ok_or_else(|| Error::usage("simulate --variator needs --sigma"))?)?;
    let np = need(a.np, "--np RPM")?;
    if !(np.is_finite() && np > 0.0) {
        return Err(Error::usage(format!("--np {np}: the primary speed must be positive")).into());
    }
    let cmm = Cmm { params: &params, kappa: &kappa, sigma: &sigma, np_rpm: np };
    let (fs_hz, t0, ref_names, ref_cols, mut rec) = if let Some(spec) = &a.equilibrium {
        let fs_hz = need(a.fs, "--fs HZ for an equilibrium experiment")?;
        let ps0 = need(a.ps, "--ps PA (the constant secondary pressure)")?;
        let hold = (a.hold_s * fs_hz).round() as usize;
        if hold < 2 {
            return Err(Error::usage("--hold-s × --fs must give two or more samples per step").into());
        }
        let r = ratios(spec)?;
        let pp = stepped_primary_pressure(&cmm, &r, ps0, hold)?;
        let ps = vec![ps0; pp.len()];
        let rec = record(ctx, &cmm, r[0], (&pp, &ps), (1.0 / fs_hz, a.substeps))?;
        ctx.say(format!("equilibrium experiment: {} steps of {} samples at p_s = {ps0} Pa", r.len(), hold));
        (fs_hz, 0.0, Vec::new(), Vec::new(), rec)
    } else {
        let ref_path =
            a.reference.clone().ok_or_else(|| Error::usage("simulate --variator needs --reference"))?;
        let reference = read_experiment_with(&ref_path, a.fs, &ctx.read)?;
        let rs0 = need(a.rs, "--rs R (the operating point)")?;
        let (pp0, ps0) = match (a.pp, a.ps) {
            (Some(pp), None) => (pp, cmm.equilibrium_ps(rs0, pp)?),
            (None, Some(ps)) => (cmm.equilibrium_pp(rs0, ps)?, ps),
            _ => {
                return Err(Error::usage(
                    "simulate --variator needs one of --pp and --ps (the other is solved for)",
                )
                .into());
            }
        };
        let n = reference.len();
        let (mut pp, mut ps) = (vec![pp0; n], vec![ps0; n]);
        for (name, col) in reference.names.iter().zip(&reference.columns) {
            let target = match name.as_str() {
                "dpp" => &mut pp,
                "dps" => &mut ps,
                other => {
                    return Err(Error::usage(format!(
                        "{}: reference column '{other}' is neither dpp nor dps (pressure deviations in Pa)",
                        ref_path.display()
                    ))
                    .into());
                }
            };
            for (p, d) in target.iter_mut().zip(col) {
                *p += d;
            }
        }
        let dt = 1.0 / reference.fs_hz;
        let start = match a.start {
            StartChoice::Zero => rs0,
            StartChoice::Periodic => {
                let sig = a
                    .signal
                    .as_ref()
                    .ok_or_else(|| Error::usage("--start periodic needs --signal (for the period)"))?;
                let m = SignalFile::read(sig)?.samples_per_period;
                if m > n {
                    return Err(Error::data(format!(
                        "{}: {n} samples, shorter than one period of {m}",
                        ref_path.display()
                    ))
                    .into());
                }
                cmm.periodic_start(rs0, &pp[..m], &ps[..m], dt, a.substeps)?
            }
        };
        let rec = record(ctx, &cmm, start, (&pp, &ps), (dt, a.substeps))
            .map_err(|e| e.context(ref_path.display()))?;
        let fs_n = rec.fp[0] / kappa.at(rs0)?.0.exp();
        ctx.say(format!(
            "variator at r_s = {rs0}: p_p = {pp0} Pa, p_s = {ps0} Pa, F_s ≈ {fs_n:.0} N, N_p = {np} rpm"
        ));
        (reference.fs_hz, reference.t0, reference.names.clone(), reference.columns.clone(), rec)
    };
    if let Some(spec) = &a.noise {
        let names: Vec<String> = Record::NAMES.iter().map(|s| s.to_string()).collect();
        let sd = common::assignments("--noise", spec, &names, 0.0)?;
        rec.add_noise(&sd.try_into().expect("one per column"), a.seed);
    }
    let names: Vec<String> =
        ref_names.iter().cloned().chain(Record::NAMES.iter().map(|s| s.to_string())).collect();
    let cols: Vec<&[f64]> = ref_cols.iter().map(Vec::as_slice).chain(rec.columns()).collect();
    let mut set = OutputSet::new();
    write_experiment(&mut set, &a.out, fs_hz, t0, &names, &cols)?;
    if a.plot {
        let panels: Vec<Panel> = [(0, "pp [Pa]"), (1, "ps [Pa]"), (6, "xs [m]"), (7, "rs [-]")]
            .iter()
            .map(|&(i, desc)| Panel {
                y_desc: desc.to_string(),
                traces: vec![Trace { label: Record::NAMES[i], values: rec.columns()[i] }],
            })
            .collect();
        let title = format!("CMM variator simulation ({})", params_path.display());
        let svg = time_series_svg(&title, fs_hz, t0, &panels)?;
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    common::commit(ctx, set)?;
    Ok(())
}
