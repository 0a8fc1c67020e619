//! `frfkit uncertainty`: a nominal and the uncertainty that covers a set of FRFs (thesis §3.8.1,
//! §4.7, appendix C.2), and `frfkit uncertainty check`: robust stability of a controller.

use super::common::{self, Context};
use clap::{Subcommand, ValueEnum};
use frfkit::control::ControllerFile;
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::plot::xy::{Curve, line_svg, semilogx_panels_svg};
use frfkit::uncertainty::file::{
    BoundOn, GivenNominal, NoiseCorrection, NominalKind, NominalSource, RobustCheckFile, UncertaintyFile,
};
use frfkit::uncertainty::{self, Structure, weight};
use frfkit::{C64, Error, Result};
use nalgebra::DMatrix;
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
    /// Controller (frfkit/controller@1, e.g. from loopshape --save-controller)
    #[arg(long, value_name = "FILE")]
    pub controller: PathBuf,
    /// Also write the check (frfkit/robust-check@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn run(a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    match a.command {
        Some(UncertaintyCommand::Check(c)) => check(c, ctx),
        None => build(a.build, ctx),
    }
}

/// A nominal file (FRF or model) on the lines of `like`, and which kind it was (`frf`, `model`).
fn read_nominal(p: &Path, like: &Frf) -> Result<(Frf, NominalKind)> {
    let text = frfkit::io::read_bytes(p)?;
    let v: serde_json::Value =
        serde_json::from_slice(&text).map_err(|e| Error::data(format!("{}: not JSON ({e})", p.display())))?;
    let (nominal, kind) = match v.get("schema").and_then(|s| s.as_str()) {
        Some(s) if s.starts_with("frfkit/model@") => {
            let m = frfkit::lti::StateSpace::read(p)?;
            (Frf::from_model(&m, &like.freq_hz).map_err(|e| e.context(p.display()))?, NominalKind::Model)
        }
        _ => (frfkit::frf::Frf::read(p)?, NominalKind::Frf),
    };
    if nominal.inputs != like.inputs || nominal.outputs != like.outputs {
        return Err(Error::data(format!(
            "{}: the nominal maps {:?} → {:?}, the set {:?} → {:?}",
            p.display(),
            nominal.inputs,
            nominal.outputs,
            like.inputs,
            like.outputs
        )));
    }
    uncertainty::check_set(&[like, &nominal], &["the set".into(), p.display().to_string()])?;
    Ok((nominal, kind))
}

fn matrices(f: &Frf) -> Vec<DMatrix<C64>> {
    (0..f.freq_hz.len()).map(|l| uncertainty::at_line(f, l)).collect()
}

fn nested(m: &[DMatrix<C64>], part: impl Fn(C64) -> f64) -> Vec<Vec<Vec<f64>>> {
    let (ny, nu) = (m[0].nrows(), m[0].ncols());
    (0..ny).map(|o| (0..nu).map(|i| m.iter().map(|x| part(x[(o, i)])).collect()).collect()).collect()
}

fn build(mut a: BuildArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    a.frfs = common::expand_inputs(&a.frfs)?;
    let out = a.out.clone().ok_or_else(|| Error::usage("uncertainty needs -o FILE"))?;
    let nominal_arg = a.nominal.clone().ok_or_else(|| Error::usage("uncertainty needs --nominal"))?;
    let set: Vec<Frf> = a.frfs.iter().map(|p| frfkit::frf::Frf::read(p)).collect::<Result<_>>()?;
    let names: Vec<String> = a.frfs.iter().map(|p| p.display().to_string()).collect();
    uncertainty::check_set(&set.iter().collect::<Vec<_>>(), &names)?;
    let structure = a.structure.structure();
    let center = nominal_arg == "center";
    if a.given.is_some() && !center {
        return Err(Error::usage(
            "--given is for --nominal center (it names the nominal to compare against)",
        )
        .into());
    }
    let (nominal, source) = if center {
        (uncertainty::center_nominal(&set), NominalSource { kind: NominalKind::Center, file: None })
    } else {
        let (n, kind) = read_nominal(Path::new(&nominal_arg), &set[0])?;
        (matrices(&n), NominalSource { kind, file: Some(nominal_arg.clone()) })
    };
    if center && structure != Structure::Additive {
        ctx.say("note: the centre nominal minimises additive radii; for a multiplicative structure it is a heuristic");
    }
    let rad = uncertainty::radii(structure, &nominal, &set, a.noise_p)?;
    if a.noise_p.is_some() && rad.corrected.is_none() {
        ctx.say("warning: --noise-p: no FRF of the set carries std; the radius is not corrected");
    }
    let noise = rad.corrected.as_ref().map(|(r, e)| NoiseCorrection {
        p: a.noise_p.expect("corrected only with p"),
        radius: r.clone(),
        elementwise_radius: e.clone(),
    });
    let (bound_on, bounded) = match &noise {
        Some(n) => (BoundOn::NoiseCorrected, n.radius.clone()),
        None => (BoundOn::Raw, rad.radius.clone()),
    };
    let freq = &set[0].freq_hz;
    if freq.iter().any(|f| *f <= 0.0) {
        return Err(Error::data(
            "the set has a 0 Hz line: the rational bound needs positive lines (select lines first)",
        )
        .into());
    }
    let static_bound = bounded.iter().copied().fold(0.0, f64::max);
    let fit = weight::overbound(freq, &bounded, a.order)?;
    let given_nominal = match &a.given {
        Some(g) => {
            let (n, _) = read_nominal(g, &set[0])?;
            let r = uncertainty::radii(structure, &matrices(&n), &set, a.noise_p)?;
            let rg = r.corrected.map_or(r.radius.clone(), |c| c.0);
            let sg = rg.iter().copied().fold(0.0, f64::max);
            let ratios: Vec<f64> =
                bounded.iter().zip(&rg).filter(|(_, g)| **g > 0.0).map(|(c, g)| c / g).collect();
            let mean = if ratios.is_empty() { 1.0 } else { ratios.iter().sum::<f64>() / ratios.len() as f64 };
            Some(GivenNominal {
                file: g.display().to_string(),
                radius: r.radius,
                static_bound: sg,
                static_reduction_pct: if sg > 0.0 { 100.0 * (1.0 - static_bound / sg) } else { 0.0 },
                mean_reduction_pct: 100.0 * (1.0 - mean),
            })
        }
        None => None,
    };
    let mut inputs: Vec<&Path> = a.frfs.iter().map(PathBuf::as_path).collect();
    let np = PathBuf::from(&nominal_arg);
    if !center {
        inputs.push(&np);
    }
    inputs.extend(a.given.as_deref());
    let file = UncertaintyFile {
        structure,
        inputs: set[0].inputs.clone(),
        outputs: set[0].outputs.clone(),
        freq_hz: freq.clone(),
        nominal: source,
        nominal_re: nested(&nominal, |c| c.re),
        nominal_im: nested(&nominal, |c| c.im),
        set: names,
        radius: rad.radius.clone(),
        worst_frf: rad.worst.clone(),
        elementwise_radius: rad.elementwise.clone(),
        noise,
        given_nominal,
        bound_on,
        static_bound,
        weight: fit,
    };
    let mut set_out = OutputSet::new();
    common::write_json(&mut set_out, &out, &Envelope::new(file.clone(), Some(ctx.provenance(&inputs)?)))?;
    if a.plot {
        plot(&a, &out, &file, &set, &nominal, &mut set_out)?;
    }
    report(ctx, &file);
    common::commit(ctx, set_out)?;
    Ok(())
}

fn report(ctx: &Context, f: &UncertaintyFile) {
    let (kmax, rmax) =
        f.radius.iter().enumerate().fold((0, 0.0), |a, (k, &r)| if r > a.1 { (k, r) } else { a });
    ctx.say(format!(
        "{} uncertainty of {} FRF(s) around the {} nominal: largest radius {rmax:.4e} at {} Hz ({})",
        f.structure.name(),
        f.set.len(),
        f.nominal.kind.name(),
        f.freq_hz[kmax],
        common::file_name(Path::new(&f.set[f.worst_frf[kmax]]))
    ));
    if let Some(n) = &f.noise {
        let m = n.radius.iter().copied().fold(0.0, f64::max);
        ctx.say(format!("  without what noise explains (p = {}): largest radius {m:.4e}", n.p));
    }
    if let Some(g) = &f.given_nominal {
        ctx.say(format!(
            "  versus the given nominal {}: static bound {:.4e} → {:.4e} ({:.1} % less conservative; {:.1} % on average over the lines)",
            g.file, g.static_bound, f.static_bound, g.static_reduction_pct, g.mean_reduction_pct
        ));
    }
    let w = &f.weight;
    ctx.say(format!(
        "  static bound γ = {:.4e}; rational weight of order {}: gain {:.4e}, zeros {:?} Hz, poles {:?} Hz, mean excess {:.2} dB (certified on {} points)",
        f.static_bound, w.order, w.weight.gain, w.weight.zeros_hz, w.weight.poles_hz, w.mean_excess_db, w.certified_points
    ));
}

fn plot(
    a: &BuildArgs,
    out: &Path,
    f: &UncertaintyFile,
    set: &[Frf],
    nominal: &[DMatrix<C64>],
    outs: &mut OutputSet,
) -> Result<()> {
    let stem = common::json_stem(out);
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
    outs.write_bytes(&common::with_suffix(&stem, "-radius.svg"), svg.as_bytes())?;
    // Nyquist with discs (element-wise additive radii around the nominal element)
    let lines: Vec<usize> = match &a.discs {
        Some(s) => common::numbers("--discs", s)?
            .iter()
            .map(|&hz| {
                frfkit::frf::line_index(freq, hz)
                    .ok_or_else(|| Error::usage(format!("--discs: {hz} Hz is not a line of the set")))
            })
            .collect::<Result<_>>()?,
        None => (0..5).map(|k| k * (freq.len() - 1) / 4).collect(),
    };
    let (ny, nu, _) = set[0].shape();
    for o in 0..ny {
        for i in 0..nu {
            let re: Vec<Vec<f64>> =
                set.iter().map(|s| s.element(o, i).iter().map(|v| v.re).collect()).collect();
            let im: Vec<Vec<f64>> =
                set.iter().map(|s| s.element(o, i).iter().map(|v| v.im).collect()).collect();
            let nre: Vec<f64> = nominal.iter().map(|m| m[(o, i)].re).collect();
            let nim: Vec<f64> = nominal.iter().map(|m| m[(o, i)].im).collect();
            let labels: Vec<String> = f.set.iter().map(|p| common::file_name(Path::new(p))).collect();
            let mut cs: Vec<Curve> =
                re.iter().zip(&im).zip(&labels).map(|((x, y), l)| Curve { label: l, x, y }).collect();
            cs.push(Curve { label: "nominal", x: &nre, y: &nim });
            // the element's radius: the additive element-wise one (the σ̄ one bounds it)
            let discs: Vec<(String, Vec<f64>, Vec<f64>)> = lines
                .iter()
                .map(|&l| {
                    let r = if f.structure == Structure::Additive {
                        f.elementwise_radius[o][i][l]
                    } else {
                        // multiplicative: the plant-side radius |G_n|·r (SISO exact, MIMO indicative)
                        f.elementwise_radius[o][i][l] * nominal[l][(o, i)].norm()
                    };
                    let c = nominal[l][(o, i)];
                    let x = (0..=60)
                        .map(|k| c.re + r * (std::f64::consts::TAU * k as f64 / 60.0).cos())
                        .collect();
                    let y = (0..=60)
                        .map(|k| c.im + r * (std::f64::consts::TAU * k as f64 / 60.0).sin())
                        .collect();
                    (format!("disc @ {} Hz", freq[l]), x, y)
                })
                .collect();
            for (l, x, y) in &discs {
                cs.push(Curve { label: l, x, y });
            }
            let svg = line_svg(
                &format!(
                    "Nyquist of {} ← {} with uncertainty discs (Figure 3.12)",
                    f.outputs[o], f.inputs[i]
                ),
                "Re",
                "Im",
                &cs,
            )?;
            outs.write_bytes(
                &common::with_suffix(&stem, &format!("-nyquist-y{}-u{}.svg", o + 1, i + 1)),
                svg.as_bytes(),
            )?;
        }
    }
    Ok(())
}

fn check(a: CheckArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let u = UncertaintyFile::read(&a.uncertainty)?;
    let cf = ControllerFile::read(&a.controller)?;
    if cf.inputs != u.inputs || cf.outputs != u.outputs {
        return Err(Error::data(format!(
            "{}: the controller is for {:?} → {:?}, the uncertainty model for {:?} → {:?}",
            a.controller.display(),
            cf.outputs,
            cf.inputs,
            u.outputs,
            u.inputs
        ))
        .into());
    }
    let design = cf.to_design().map_err(|e| e.context(a.controller.display()))?;
    if let Some((dt, _)) = design.discrete
        && let Some(bad) = u.freq_hz.iter().find(|&&f| f * dt > 0.5)
    {
        return Err(Error::usage(format!(
            "{}: line {bad} Hz lies above the controller's Nyquist frequency",
            a.uncertainty.display()
        ))
        .into());
    }
    let mc = design.controller()?;
    let c = uncertainty::check(&u, &mc, &a.uncertainty.display().to_string())?;
    say_check(ctx, &c);
    if let Some(out) = &a.out {
        let file = RobustCheckFile { controller: a.controller.display().to_string(), check: c };
        let prov = ctx.provenance(&[&a.uncertainty, &a.controller])?;
        let mut set = OutputSet::new();
        common::write_json(&mut set, out, &Envelope::new(file, Some(prov)))?;
        common::commit(ctx, set)?;
    }
    Ok(())
}

/// Print a robust-stability check (also used by `loopshape --uncertainty`).
pub fn say_check(ctx: &Context, c: &frfkit::uncertainty::file::RobustCheck) {
    ctx.say(format!("robust stability ({} uncertainty, {} < 1):", c.structure.name(), c.test));
    for (what, p) in
        [("radius at the lines", &c.lines), ("static bound", &c.static_bound), ("rational weight", &c.weight)]
    {
        let key = what.replace(' ', "_");
        ctx.value(&format!("{key}.peak"), p.peak);
        ctx.value(&format!("{key}.f_hz"), p.f_hz);
        if let Some(m) = p.margin {
            ctx.value(&format!("{key}.margin"), m);
        }
        ctx.value(&format!("{key}.robustly_stable"), p.robustly_stable);
        ctx.say(format!(
            "  {what:<20} peak {:.4} @ {:.3} Hz, margin {} — {}",
            p.peak,
            p.f_hz,
            p.margin.map_or("unbounded (zero weight)".to_string(), |m| format!("{m:.3}")),
            if p.robustly_stable { "robustly stable" } else { "NOT robustly stable" }
        ));
    }
}
