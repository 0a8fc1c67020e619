//! `frfkit simulate --variator`: the nonlinear CMM variator (library `variator::simulate`) on
//! pressure deviations around an operating point, or an equilibrium experiment.

use super::common::{self, Context};
use super::error::CliResult;
use super::simulate::{Args, StartChoice};
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::experiment::read_experiment_with;
use frfkit::io::signal_file::SignalFile;
use frfkit::variator::file::{KappaFile, VariatorParamsFile};
use frfkit::variator::simulate::{Record, SigmaCurve};
use frfkit::variator::{self, GivenPressure, VariatorExperiment, VariatorSimRequest};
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

fn need<T: Copy>(v: Option<T>, what: &str) -> Result<T> {
    v.ok_or_else(|| Error::usage(format!("simulate --variator needs {what}")))
}

/// The experiment the flags describe.
fn experiment(a: &Args) -> Result<VariatorExperiment> {
    if let Some(spec) = &a.equilibrium {
        return Ok(VariatorExperiment::Equilibrium {
            fs_hz: need(a.fs, "--fs HZ for an equilibrium experiment")?,
            ps_pa: need(a.ps, "--ps PA (the constant secondary pressure)")?,
            ratios: ratios(spec)?,
            hold_s: a.hold_s,
        });
    }
    let rs = need(a.rs, "--rs R (the operating point)")?;
    let pressure = match (a.pp, a.ps) {
        (Some(pp), None) => GivenPressure::Primary(pp),
        (None, Some(ps)) => GivenPressure::Secondary(ps),
        _ => {
            return Err(Error::usage(
                "simulate --variator needs one of --pp and --ps (the other is solved for)",
            ));
        }
    };
    let periodic_period = match a.start {
        StartChoice::Zero => None,
        StartChoice::Periodic => {
            let sig = a
                .signal
                .as_ref()
                .ok_or_else(|| Error::usage("--start periodic needs --signal (for the period)"))?;
            Some(SignalFile::read(sig)?.samples_per_period)
        }
    };
    Ok(VariatorExperiment::OperatingPoint { rs, pressure, periodic_period })
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    let params_path = a.variator.clone().expect("variator mode");
    let params = VariatorParamsFile::read(&params_path)?;
    let kappa_path = a.kappa.clone().ok_or_else(|| Error::usage("simulate --variator needs --kappa FILE"))?;
    let kappa = KappaFile::read_curve(&kappa_path)?;
    let sigma =
        sigma_curve(a.sigma.as_deref().ok_or_else(|| Error::usage("simulate --variator needs --sigma"))?)?;
    let np_rpm = need(a.np, "--np RPM")?;
    let experiment = experiment(&a)?;
    let reference = match (&experiment, &a.reference) {
        (VariatorExperiment::OperatingPoint { .. }, None) => {
            return Err(Error::usage("simulate --variator needs --reference").into());
        }
        (VariatorExperiment::OperatingPoint { .. }, Some(p)) => {
            Some(read_experiment_with(p, a.fs, &ctx.read)?)
        }
        (VariatorExperiment::Equilibrium { .. }, _) => None,
    };
    let names: Vec<String> = Record::NAMES.iter().map(|s| s.to_string()).collect();
    let noise = match &a.noise {
        Some(spec) => common::assignments("--noise", spec, &names, 0.0)?.try_into().expect("one per column"),
        None => [0.0; 8],
    };
    let req = VariatorSimRequest {
        experiment,
        np_rpm,
        substeps: a.substeps,
        noise,
        seed: a.seed,
        plot: a.plot,
        params_source: params_path.display().to_string(),
        reference_source: a.reference.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
    };
    let bar = ctx.progress(0, "samples");
    let out = variator::simulate_experiment(&req, &params, &kappa, &sigma, reference.as_ref(), &|p| {
        bar.set_length(p.total);
        bar.set_position(p.done);
    });
    bar.finish_and_clear();
    let out = out?;
    ctx.notes(&out.notes);
    ctx.values(frfkit::stage::series_values(&out.names, &out.columns));
    let mut set = OutputSet::new();
    let cols: Vec<&[f64]> = out.columns.iter().map(Vec::as_slice).collect();
    write_experiment(&mut set, &a.out, out.fs_hz, out.t0, &out.names, &cols, ctx.gzip_level)?;
    if let Some(svg) = &out.figure {
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    common::commit(ctx, set)?;
    Ok(())
}
