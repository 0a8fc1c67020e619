//! `frfkit fit`: a parametric (common-denominator rational) model fitted to an FRF.

use super::common::{self, Context};
use clap::ValueEnum;
use frfkit::fit::{self, FitOptions, FitReport, Weighting};
use frfkit::frf::{Frf, log_grid};
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::lti::{Domain, StateSpace};
use frfkit::plot::bode::{Series, Style, bode_with_residual_svg};
use frfkit::{C64, Error, Result};
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DomainChoice {
    /// a model in s (frequency scaled internally by 2π·f_max)
    Continuous,
    /// a model in z with sample time 1/--fs
    Discrete,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WeightingChoice {
    /// std when the FRF has it, else relative
    Auto,
    /// 1/σ at every line (needs the FRF's std; 2V/ν ≈ 1 then means "fitted to the noise")
    Std,
    /// 1/|H|: relative error, every decade of magnitude counts alike
    Relative,
    /// 1: absolute error
    Uniform,
}

/// Fit a rational model with one common denominator to every element of an FRF.
///
/// The denominator has degree --order; the model is continuous or discrete (--domain) and is
/// written as its minimal state-space realisation. The fit starts with Levy's linearised least
/// squares and Sanathanan–Koerner iterations in a partial-fraction basis (§3.2.1, eqs.
/// 3.3–3.6; relocated poles as in vector fitting), then minimises the weighted output error
/// Σ|w(H − Ĥ)|² over the poles by Levenberg–Marquardt with the residues eliminated (variable
/// projection). Unstable poles are reflected unless --allow-unstable. The model file holds the
/// state space (Gilbert's realisation, minimal by the residue ranks), the transfer function for
/// SISO fits, and a `fit` block: poles with natural frequency, damping and their standard
/// deviations, every mode's F-test, per-element errors and zeros, the normalised cost 2V/ν and
/// the condition numbers. Warnings (order probably too high, ill-conditioning, no convergence,
/// nearly rank-deficient residues) are printed and kept in the file.
///
/// Examples:
///   frfkit fit g.frf.json --order 2 -o g.model.json --plot
///   frfkit fit hyd.frf.json --order 4 --domain discrete --fs 1000 -o hyd.model.json
///   frfkit fit g.frf.json --order 6 --band 0.5:200 --weight 40:60=0.1 -o g6.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// FRF to fit (frfkit/frf@1)
    #[arg(value_name = "FRF")]
    pub frf: PathBuf,
    /// Degree n of the common denominator (number of poles)
    #[arg(long, value_name = "N")]
    pub order: usize,
    /// Model domain
    #[arg(long, value_enum, default_value = "continuous")]
    pub domain: DomainChoice,
    /// Sample rate in Hz of a discrete model
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Relative degree n − deg(numerator) of every element (0 allows a feed-through)
    #[arg(long, value_name = "R", default_value_t = 1)]
    pub relative_degree: usize,
    /// Let poles leave the stability region (default: unstable poles are reflected)
    #[arg(long)]
    pub allow_unstable: bool,
    /// Line weighting
    #[arg(long, value_enum, default_value = "auto")]
    pub weighting: WeightingChoice,
    /// Fit only the lines in F1:F2 Hz
    #[arg(long, value_name = "F1:F2")]
    pub band: Option<String>,
    /// Fit only these lines of the FRF (e.g. 0.1:0.1:1.5,2:15)
    #[arg(long, value_name = "LIST")]
    pub lines: Option<String>,
    /// Multiply the weight of the lines in F1:F2 Hz by X (0 drops them); repeatable
    #[arg(long, value_name = "F1:F2=X")]
    pub weight: Vec<String>,
    /// Relative singular-value threshold of the residue matrices (realisation rank)
    #[arg(long, value_name = "TOL", default_value_t = 1e-8)]
    pub rank_tol: f64,
    /// Maximum Sanathanan–Koerner iterations
    #[arg(long, value_name = "N", default_value_t = 50)]
    pub sk_iterations: usize,
    /// Maximum Levenberg–Marquardt steps (0: SK only)
    #[arg(long, value_name = "N", default_value_t = 200)]
    pub lm_iterations: usize,
    /// Model to write (frfkit/model@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the plot beside OUT (.svg): Bode of data and model, and |H − Ĥ| against σ
    #[arg(long)]
    pub plot: bool,
}

fn options(a: &Args) -> Result<FitOptions> {
    let domain = match (a.domain, a.fs) {
        (DomainChoice::Continuous, None) => Domain::Continuous,
        (DomainChoice::Continuous, Some(_)) => {
            return Err(Error::usage("--fs is for discrete models (add --domain discrete)"));
        }
        (DomainChoice::Discrete, Some(fs)) if fs > 0.0 && fs.is_finite() => Domain::Discrete { dt: 1.0 / fs },
        (DomainChoice::Discrete, Some(fs)) => {
            return Err(Error::usage(format!("--fs {fs} must be a positive sample rate")));
        }
        (DomainChoice::Discrete, None) => return Err(Error::usage("--domain discrete needs --fs")),
    };
    let mut o = FitOptions::new(a.order, domain);
    o.relative_degree = a.relative_degree;
    o.stable = !a.allow_unstable;
    o.weighting = match a.weighting {
        WeightingChoice::Auto => Weighting::Auto,
        WeightingChoice::Std => Weighting::Std,
        WeightingChoice::Relative => Weighting::Relative,
        WeightingChoice::Uniform => Weighting::Uniform,
    };
    if let Some(b) = &a.band {
        let (lo, hi) = common::band("--band", b)?;
        o.band_weights.extend([(0.0, lo * (1.0 - 1e-12), 0.0), (hi * (1.0 + 1e-12), f64::INFINITY, 0.0)]);
    }
    for w in &a.weight {
        let (range, x) =
            w.split_once('=').ok_or_else(|| Error::usage(format!("--weight: '{w}' is not F1:F2=X")))?;
        let (lo, hi) = common::band("--weight", range)?;
        let x: f64 = x
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| Error::usage(format!("--weight: '{x}' is not a non-negative factor")))?;
        o.band_weights.push((lo, hi, x));
    }
    o.rank_tol = a.rank_tol;
    o.sk_iterations = a.sk_iterations;
    o.lm_iterations = a.lm_iterations;
    Ok(o)
}

/// The summary printed on stderr.
pub fn summary(r: &FitReport) -> Vec<String> {
    let mut out = vec![format!(
        "fit: order {}, {} states, {} lines {}–{} Hz, {} weighting: 2V/ν = {:.4} (ν = {}{}), SK {} iterations{}, LM {} steps",
        r.order,
        r.states,
        r.lines,
        r.freq_range_hz[0],
        r.freq_range_hz[1],
        r.weighting,
        r.normalised_cost,
        r.dof,
        r.expected_normalised_cost.map_or(String::new(), |e| format!("; ≈ {e:.3} for a model without error")),
        r.sk_iterations,
        if r.sk_converged { "" } else { " (not converged)" },
        r.lm_iterations
    )];
    for m in &r.modes {
        let std = match (m.f_hz_std, m.zeta_std) {
            (Some(a), Some(b)) if b > 0.0 => format!(" (± {a:.3e} Hz, ± {b:.3e})"),
            (Some(a), _) => format!(" (± {a:.3e} Hz)"),
            _ => String::new(),
        };
        let test = match m.p_value {
            Some(p) => format!(", F-test p = {p:.2e}"),
            None => String::new(),
        };
        // MIMO: how far the residue matrix is from lower rank (its states = rank, ×2 for a pair)
        let sv = &m.residue_singular_values;
        let rank = match sv.first() {
            Some(&s1) if sv.len() > 1 && s1 > 0.0 => {
                let ratios: Vec<String> = sv[1..].iter().map(|s| format!("{:.2e}", s / s1)).collect();
                format!(", residue σ_i/σ_1 = {}", ratios.join(", "))
            }
            _ => String::new(),
        };
        out.push(format!("  mode {:.6} Hz, ζ = {:.5}{std}{test}{rank}", m.f_hz, m.zeta));
    }
    for e in &r.elements {
        // conjugate zeros are listed once, as re ± im·j
        let zeros: Vec<String> =
            e.zeros
                .iter()
                .filter(|z| z.im >= 0.0)
                .map(|z| {
                    if z.im > 0.0 {
                        format!("{:.5e} ± {:.5e}j", z.re, z.im)
                    } else {
                        format!("{:.5e}", z.re)
                    }
                })
                .collect();
        let zeros = if zeros.is_empty() { String::new() } else { format!("; zeros {}", zeros.join(", ")) };
        out.push(format!(
            "  {} ← {}: rms error {:.3e} ({:.3} dB, {:.3}°), max {:.3e} ({:.3} dB, {:.3}°){zeros}",
            e.output, e.input, e.rms_rel, e.rms_db, e.rms_deg, e.max_rel, e.max_db, e.max_deg
        ));
    }
    out.extend(r.warnings.iter().map(|w| format!("warning: {w}")));
    out
}

/// Bode overlay of the data (markers) and the model on a dense log grid (line), with a residual
/// panel: `|H − Ĥ|` at the lines (markers) against the data's σ (line, when present).
fn fit_plot(title: &str, frf: &Frf, model: &StateSpace) -> Result<String> {
    let fmax = frf.freq_hz.last().copied().unwrap_or(1.0);
    let fmin = frf.freq_hz.iter().copied().find(|&f| f > 0.0).unwrap_or(fmax / 1e3);
    let hi = match model.domain {
        Domain::Discrete { dt } => (fmax * 1.25).min(0.5 / dt),
        Domain::Continuous => fmax * 1.25,
    };
    let lo = fmin / 1.25;
    let grid = if hi > lo { log_grid(lo, hi, 600)? } else { frf.freq_hz.clone() };
    let dense = Frf::from_model(model, &grid)?;
    let r = fit::residual(frf, model)?;
    let sigma = r
        .std
        .as_ref()
        .map(|s| {
            let values = s.iter().map(|&v| C64::new(v, 0.0)).collect();
            Frf::new(r.inputs.clone(), r.outputs.clone(), r.freq_hz.clone(), values)
        })
        .transpose()?;
    let mut residual = vec![Series { label: "|H − Ĥ|", frf: &r, style: Style::Markers }];
    if let Some(s) = &sigma {
        residual.push(Series { label: "σ of H", frf: s, style: Style::Line });
    }
    bode_with_residual_svg(
        title,
        &[
            Series { label: "data", frf, style: Style::Markers },
            Series { label: "model", frf: &dense, style: Style::Line },
        ],
        &residual,
    )
}

pub fn run(a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let mut frf = frfkit::frf::Frf::read(&a.frf)?;
    if let Some(list) = &a.lines {
        let wanted = frfkit::signal::lines::parse_list(list).map_err(|e| e.context("--lines"))?;
        frf = frf.select_lines(&wanted).map_err(|e| e.context(format!("--lines ({})", a.frf.display())))?;
    }
    let opts = options(&a)?;
    let fitted = fit::fit_frf(&frf, &opts).map_err(|e| e.context(a.frf.display()))?;
    let prov = ctx.provenance(&[&a.frf])?;
    let description = format!(
        "order-{} {} fit of {}",
        a.order,
        if matches!(opts.domain, Domain::Continuous) { "continuous" } else { "discrete" },
        a.frf.display()
    );
    let file = Envelope::new(fitted.to_file(Some(description)), Some(prov));
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &file)?;
    if a.plot {
        let title = format!("Order-{} fit of {}", a.order, common::file_name(&a.frf));
        let svg = fit_plot(&title, &frf, &fitted.model)?;
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    let r = &fitted.report;
    ctx.value("order", r.order);
    ctx.value("states", r.states);
    ctx.value("stable", r.stable);
    ctx.value("cost", r.cost);
    ctx.value("normalised_cost", r.normalised_cost);
    for line in summary(r) {
        ctx.say(line);
    }
    common::commit(ctx, set)?;
    Ok(())
}
