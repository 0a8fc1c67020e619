//! `frfkit uncertainty`: a nominal and the uncertainty that covers a set of FRFs (thesis §3.8.1,
//! §4.7, appendix C.2), and `frfkit uncertainty check`: robust stability of a controller.

use super::common::{self, Context};
use super::error::CliResult;
use clap::{Subcommand, ValueEnum};
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::{Envelope, schema_of};
use frfkit::lti::StateSpace;
use frfkit::uncertainty::file::{RobustCheck, RobustCheckFile};
use frfkit::uncertainty::{self, BuildRequest, CheckedController, Model, Nominal, Structure};
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StructureChoice {
    /// G_p = G_n + w·Δ (eq. 3.40)
    Additive,
    /// G_p = G_n·(I + w·Δ)
    InputMultiplicative,
    /// G_p = (I + w·Δ)·G_n
    OutputMultiplicative,
    /// G_p = (I − w·Δ)⁻¹·G_n
    InverseOutputMultiplicative,
}

impl StructureChoice {
    fn structure(self) -> Structure {
        match self {
            StructureChoice::Additive => Structure::Additive,
            StructureChoice::InputMultiplicative => Structure::InputMultiplicative,
            StructureChoice::OutputMultiplicative => Structure::OutputMultiplicative,
            StructureChoice::InverseOutputMultiplicative => Structure::InverseOutputMultiplicative,
        }
    }
}

/// The uncertainty that covers a set of FRFs around a nominal, and its bounds.
///
/// Per line, every FRF of the set is written as the nominal perturbed in --structure; the
/// radius is the largest σ̄ of the perturbations (|·| for SISO; element-wise radii too). With
/// --nominal center the nominal is, per element and line, the centre of the minimal enclosing
/// circle of the set (Welzl), which minimises the covering radius (§3.8.1); with --given it is
/// compared against a given nominal. With --noise-p the part of the spread that the FRFs' own
/// noise explains at that confidence is not counted (appendix C.2, simplified). Bounds: the
/// static overbound (Figure 4.15's γ) and a stable, minimum-phase rational weight of --order
/// pole–zero pairs that bounds the radius at every line and on a 10× denser grid.
///
/// Examples:
///   frfkit uncertainty rs*.frf.json --nominal nominal.frf.json -o unc.json --plot
///   frfkit uncertainty rs*.frf.json --nominal center --given model.json \
///       --structure output-multiplicative --noise-p 0.95 --order 3 -o unc.json --plot
///   frfkit uncertainty check unc.json --controller k.json -o rs.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment, args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<UncertaintyCommand>,
    #[command(flatten)]
    pub build: BuildArgs,
}

#[derive(Subcommand, Debug)]
pub enum UncertaintyCommand {
    /// Robust stability of a controller against an uncertainty model
    Check(CheckArgs),
}

#[derive(clap::Args, Debug)]
pub struct BuildArgs {
    /// FRFs of the set (frfkit/frf@1): other operating points or repeated experiments
    #[arg(value_name = "FRF", required = true)]
    pub frfs: Vec<PathBuf>,
    /// The nominal: an FRF file, a model file (evaluated at the lines) or `center`
    #[arg(long, value_name = "FILE|center", required = true)]
    pub nominal: Option<String>,
    /// With --nominal center: a given nominal (FRF or model file) to compare against
    #[arg(long, value_name = "FILE")]
    pub given: Option<PathBuf>,
    /// Perturbation structure
    #[arg(long, value_enum, default_value = "additive")]
    pub structure: StructureChoice,
    /// Do not count the spread the FRFs' noise explains at this confidence (needs std)
    #[arg(long, value_name = "P")]
    pub noise_p: Option<f64>,
    /// Pole–zero pairs of the rational overbound (0: a constant)
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub order: usize,
    /// Lines (Hz) at which the Nyquist plot draws the uncertainty discs (default: five spread)
    #[arg(long, value_name = "HZ,…")]
    pub discs: Option<String>,
    /// Uncertainty model to write (frfkit/uncertainty@1)
    #[arg(short, long, value_name = "FILE", required = true)]
    pub out: Option<PathBuf>,
    /// Also write OUT-radius.svg (radius and bounds, Figure 4.15) and OUT-nyquist-yI-uJ.svg
    /// (the set with discs around the nominal, Figure 3.12)
    #[arg(long)]
    pub plot: bool,
}

/// Robust stability of a controller against an uncertainty model: the structure's test
/// (additive ‖w·K·S‖∞, input-multiplicative ‖w·T_I‖∞, output-multiplicative ‖w·T‖∞, inverse
/// ‖w·S‖∞, all < 1 for robust stability of a nominally stable loop) with the radius at the lines,
/// the static bound and the rational weight, evaluated on the nominal at every line.
///
/// Example:
///   frfkit uncertainty check unc.json --controller k.json -o rs.json
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct CheckArgs {
    /// Uncertainty model (frfkit/uncertainty@1)
    #[arg(value_name = "UNCERTAINTY")]
    pub uncertainty: PathBuf,
    /// Controller (frfkit/controller@1, model@1 or discrete-controller@2)
    #[arg(long, value_name = "FILE")]
    pub controller: PathBuf,
    /// Also write the check (frfkit/robust-check@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    match a.command {
        Some(UncertaintyCommand::Check(c)) => check(c, ctx),
        None => build(a.build, ctx),
    }
}

/// A nominal file: an FRF, or a model (evaluated at the set's lines by the stage).
fn read_nominal(p: &Path) -> Result<Nominal> {
    let bytes = frfkit::io::read_bytes(p)?;
    let name = p.display().to_string();
    Ok(match schema_of(&bytes) {
        Some(s) if s.starts_with("frfkit/model@") => Nominal::Model(StateSpace::read(p)?, name),
        _ => Nominal::Frf(Frf::read(p)?, name),
    })
}

impl BuildArgs {
    fn request(&self) -> Result<BuildRequest> {
        let nominal = match self.nominal.as_deref() {
            Some("center") => Nominal::Center,
            Some(p) => read_nominal(Path::new(p))?,
            None => return Err(Error::usage("uncertainty needs --nominal")),
        };
        if self.given.is_some() && !matches!(nominal, Nominal::Center) {
            return Err(Error::usage(
                "--given is for --nominal center (it names the nominal to compare against)",
            ));
        }
        Ok(BuildRequest {
            structure: self.structure.structure(),
            nominal,
            given: self.given.as_deref().map(read_nominal).transpose()?,
            noise_p: self.noise_p,
            order: self.order,
            discs: self.discs.as_deref().map(|s| common::numbers("--discs", s)).transpose()?,
            names: self.frfs.iter().map(|p| p.display().to_string()).collect(),
            plot: self.plot,
        })
    }
}

fn build(mut a: BuildArgs, ctx: &Context) -> CliResult<()> {
    a.frfs = common::expand_inputs(&a.frfs)?;
    let out = a.out.clone().ok_or_else(|| Error::usage("uncertainty needs -o FILE"))?;
    let set: Vec<Frf> = a.frfs.iter().map(|p| Frf::read(p)).collect::<Result<_>>()?;
    let rep = uncertainty::build(&a.request()?, &set)?;
    let mut inputs: Vec<&Path> = a.frfs.iter().map(PathBuf::as_path).collect();
    let nominal = a.nominal.as_deref().filter(|n| *n != "center").map(Path::new);
    inputs.extend(nominal);
    inputs.extend(a.given.as_deref());
    let mut files = OutputSet::new();
    common::write_json(&mut files, &out, &Envelope::new(rep.model.clone(), Some(ctx.provenance(&inputs)?)))?;
    common::write_figures(&mut files, &common::json_stem(&out), &rep.figures)?;
    ctx.notes(&rep.notes);
    ctx.values(rep.values());
    common::commit(ctx, files)?;
    Ok(())
}

fn check(a: CheckArgs, ctx: &Context) -> CliResult<()> {
    let model = Model::read(&a.uncertainty)?;
    let cf = frfkit::control::AnyController::read(&a.controller)?;
    let source = a.controller.display().to_string();
    let controller =
        CheckedController { design: &cf.design, inputs: &cf.inputs, outputs: &cf.outputs, source: &source };
    let c = uncertainty::check(&model, &a.uncertainty.display().to_string(), controller)?;
    say_check(ctx, &c);
    if let Some(out) = &a.out {
        let file = RobustCheckFile { controller: source.clone(), check: c };
        let prov = ctx.provenance(&[&a.uncertainty, &a.controller])?;
        let mut set = OutputSet::new();
        common::write_json(&mut set, out, &Envelope::new(file, Some(prov)))?;
        common::commit(ctx, set)?;
    }
    Ok(())
}

/// Print a robust-stability check and record its numbers.
fn say_check(ctx: &Context, c: &RobustCheck) {
    ctx.notes(&c.notes());
    ctx.values(c.values());
}
