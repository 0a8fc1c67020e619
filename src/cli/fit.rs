//! `frfkit fit`: a parametric (common-denominator rational) model fitted to an FRF.

use super::common::{self, Context};
use super::error::CliResult;
use clap::ValueEnum;
use frfkit::fit::{self, FitOptions, FitRequest, Weighting};
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::lti::Domain;
use frfkit::signal::lines;
use frfkit::{Error, Result};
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
    /// Also fit the lines the estimate marks as weak-input (weak_input in the FRF)
    #[arg(long)]
    pub include_weak: bool,
}

impl Args {
    /// The stage request: the options, the line selection and the band (one conversion step).
    fn request(&self) -> Result<FitRequest> {
        let domain = match (self.domain, self.fs) {
            (DomainChoice::Continuous, None) => Domain::Continuous,
            (DomainChoice::Continuous, Some(_)) => {
                return Err(Error::usage("--fs is for discrete models (add --domain discrete)"));
            }
            (DomainChoice::Discrete, Some(fs)) if fs > 0.0 && fs.is_finite() => {
                Domain::Discrete { dt: 1.0 / fs }
            }
            (DomainChoice::Discrete, Some(fs)) => {
                return Err(Error::usage(format!("--fs {fs} must be a positive sample rate")));
            }
            (DomainChoice::Discrete, None) => return Err(Error::usage("--domain discrete needs --fs")),
        };
        let mut o = FitOptions::new(self.order, domain);
        o.relative_degree = self.relative_degree;
        o.stable = !self.allow_unstable;
        o.weighting = match self.weighting {
            WeightingChoice::Auto => Weighting::Auto,
            WeightingChoice::Std => Weighting::Std,
            WeightingChoice::Relative => Weighting::Relative,
            WeightingChoice::Uniform => Weighting::Uniform,
        };
        for w in &self.weight {
            let (range, x) =
                w.split_once('=').ok_or_else(|| Error::usage(format!("--weight: '{w}' is not F1:F2=X")))?;
            let (lo, hi) = common::band("--weight", range)?;
            let x = common::number("--weight", x).ok().filter(|v| *v >= 0.0).ok_or_else(|| {
                Error::usage(format!("--weight: '{}' is not a non-negative factor", x.trim()))
            })?;
            o.band_weights.push((lo, hi, x));
        }
        o.rank_tol = self.rank_tol;
        o.sk_iterations = self.sk_iterations;
        o.lm_iterations = self.lm_iterations;
        let mut req = FitRequest::new(o, self.frf.display().to_string());
        req.lines = self
            .lines
            .as_deref()
            .map(|l| lines::parse_list(l).map_err(|e| e.context("--lines")))
            .transpose()?;
        req.band = self.band.as_deref().map(|b| common::band("--band", b)).transpose()?;
        req.plot = self.plot;
        req.include_weak = self.include_weak;
        Ok(req)
    }
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    let frf = Frf::read(&a.frf)?;
    let out = fit::fit(&a.request()?, &frf)?;
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &Envelope::new(out.to_file(), Some(ctx.provenance(&[&a.frf])?)))?;
    if let Some(svg) = &out.figure {
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    ctx.values(out.values());
    ctx.notes(&out.notes());
    common::commit(ctx, set)?;
    Ok(())
}
