//! `frfkit variator-fit`: the thrust-ratio curve from an equilibrium experiment and the CMM /
//! Shafai transient variator models fitted to FRFs at several operating points (thesis §6.3–6.4,
//! appendix E).

use super::common::{self, Context};
use super::error::CliResult;
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::read_experiment_with;
use frfkit::variator::file::{KappaFile, VariatorParamsFile};
use frfkit::variator::fit::{Inputs, Naming};
use frfkit::variator::{self, EquilibriumRequest, RadiusSource, VariatorFitRequest};
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

/// Fit the variator models: κ(r_s) from equilibrium data, σ_CMM per operating point and one
/// Shafai damping c_r for all of them.
///
/// The thrust-ratio curve comes from --equilibrium (a record of stepped primary pressure at
/// constant secondary pressure, columns pp, ps \[Pa\], Np, Ns \[rpm\]: steady segments are
/// detected and averaged, κ = F_p/F_s by eqs. 2.4–2.5, then ln κ and ∂ln κ/∂r_s by a local
/// cubic regression of half-width --half-width) or from --kappa (a frfkit/kappa@1 file or an
/// earlier frfkit/variator@1). Each FRF (inputs Fp, Fs \[N\]; outputs xs \[m\], rs) must carry its
/// operating point: rs, Fs \[N\] and Np \[rpm\] or wp \[rad/s\] (estimate-frf --op-mean rs,Fs,Np).
/// σ_CMM (eq. 6.1, linearised by eqs. 6.6–6.7) is fitted per point on --element by a bounded
/// 1-D minimisation of the complex log error (weighted by the FRF std), then validated on the
/// other three elements; Shafai's c_r (eq. E.1) is fitted once for all points.
///
/// Examples:
///   frfkit variator-fit frf-rs*.json --params params.json --equilibrium eq.csv -o variator.json --plot
///   frfkit variator-fit frf-rs*.json --params params.json --kappa variator.json --element Fs:rs -o v2.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Variator FRFs (frfkit/frf@1), one per operating point
    #[arg(value_name = "FRF", required = true)]
    pub frfs: Vec<PathBuf>,
    /// Variator parameters (frfkit/variator-params@1)
    #[arg(long, value_name = "FILE")]
    pub params: PathBuf,
    /// Equilibrium experiment (.csv, .csv.gz) for the κ curve
    #[arg(long, value_name = "FILE", required_unless_present = "kappa", conflicts_with = "kappa")]
    pub equilibrium: Option<PathBuf>,
    /// κ curve instead: frfkit/kappa@1 or frfkit/variator@1
    #[arg(long, value_name = "FILE")]
    pub kappa: Option<PathBuf>,
    /// Columns of the equilibrium record: pp=NAME,ps=NAME,Np=NAME,Ns=NAME (defaults: the keys);
    /// add Rs=NAME \[m\] or xs=NAME \[m\] to use the measured secondary radius instead of the geometry
    #[arg(long, value_name = "SPEC")]
    pub columns: Option<String>,
    /// Take the steps from this column of the equilibrium record (a step counter: a step is a
    /// run of equal values) instead of detecting them
    #[arg(long, value_name = "NAME")]
    pub step_column: Option<String>,
    /// Sample rate of the equilibrium record when it has no `t` column
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Seconds dropped at the start of every step (the ratio transient)
    #[arg(long, value_name = "S", default_value_t = 8.0)]
    pub settle_s: f64,
    /// Seconds of steady data a step needs after that
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    pub min_s: f64,
    /// Relative primary-pressure change that starts a new step
    #[arg(long, value_name = "REL", default_value_t = 1e-4)]
    pub step_tol: f64,
    /// Largest relative ratio drift between the halves of a kept step
    #[arg(long, value_name = "REL", default_value_t = 1e-3)]
    pub drift_tol: f64,
    /// Half-width in r_s of the local cubic regression of ln κ (default: chosen at every point
    /// by local cross-validation)
    #[arg(long, value_name = "H")]
    pub half_width: Option<f64>,
    /// The FRFs' inputs are the pressures p_p, p_s \[Pa\] (Figure 6.11) instead of the forces;
    /// the models then include eqs. 2.4–2.5 with the spring and centrifugal feedback
    #[arg(long)]
    pub pressure_inputs: bool,
    /// FRF signal names: Fp=NAME,Fs=NAME,xs=NAME,rs=NAME (pp=,ps= with --pressure-inputs;
    /// defaults: the keys)
    #[arg(long, value_name = "SPEC")]
    pub names: Option<String>,
    /// Element the parameters are fitted on, INPUT:OUTPUT of the model (Fp|Fs):(xs|rs), or
    /// (pp|ps):(xs|rs) with --pressure-inputs
    #[arg(long, value_name = "IN:OUT", default_value = "Fs:xs")]
    pub element: String,
    /// Moving-pulley mass m_r \[kg\] of the Shafai model (0: the mass term dropped, appendix E)
    #[arg(long, value_name = "KG", default_value_t = 0.0)]
    pub shafai_mass: f64,
    /// Bounds of σ_CMM
    #[arg(long, value_name = "LO:HI", default_value = "1e-5:1")]
    pub sigma_bounds: String,
    /// Bounds of Shafai's c_r \[N·s/m\]
    #[arg(long, value_name = "LO:HI", default_value = "1e3:1e10")]
    pub cr_bounds: String,
    /// Output (frfkit/variator@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write SVGs beside OUT: -kappa (Fig. 6.3), -sigma (Fig. 6.7), -poles (Fig. 6.4),
    /// -measured (Fig. 6.11) and -rsR per operating point (Figs. 6.6, 6.8–6.10, E.1)
    #[arg(long)]
    pub plot: bool,
}

/// `KEY=NAME,...` over fixed keys.
fn renames(option: &str, spec: Option<&str>, keys: &[&str]) -> Result<Vec<String>> {
    let mut out: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
    let Some(spec) = spec else { return Ok(out) };
    for part in spec.split(',') {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| Error::usage(format!("{option}: '{part}' is not KEY=NAME")))?;
        let i = keys.iter().position(|x| *x == k.trim()).ok_or_else(|| {
            Error::usage(format!("{option}: unknown key '{k}' (keys: {})", keys.join(", ")))
        })?;
        out[i] = v.trim().to_string();
    }
    Ok(out)
}

impl Args {
    /// How to read the equilibrium record.
    fn equilibrium_request(&self, source: &Path) -> Result<EquilibriumRequest> {
        let keys = ["pp", "ps", "Np", "Ns", "Rs", "xs"];
        let cols = renames("--columns", self.columns.as_deref(), &keys)?;
        let given = |k: usize| {
            self.columns
                .as_deref()
                .is_some_and(|c| c.split(',').any(|p| p.trim().starts_with(&format!("{}=", keys[k]))))
        };
        let radius = match (given(4), given(5)) {
            (true, true) => return Err(Error::usage("--columns: give Rs= or xs=, not both")),
            (true, false) => RadiusSource::Radius(cols[4].clone()),
            (false, true) => RadiusSource::Sheave(cols[5].clone()),
            (false, false) => RadiusSource::Geometry,
        };
        Ok(EquilibriumRequest {
            columns: [cols[0].clone(), cols[1].clone(), cols[2].clone(), cols[3].clone()],
            radius,
            step_column: self.step_column.clone(),
            settle_s: self.settle_s,
            min_s: self.min_s,
            step_tol: self.step_tol,
            drift_tol: self.drift_tol,
            half_width: self.half_width,
            source: source.display().to_string(),
        })
    }

    /// The fit request.
    fn request(&self) -> Result<VariatorFitRequest> {
        let (inputs, keys) = if self.pressure_inputs {
            (Inputs::Pressures, ["pp", "ps", "xs", "rs"])
        } else {
            (Inputs::Forces, ["Fp", "Fs", "xs", "rs"])
        };
        let n = renames("--names", self.names.as_deref(), &keys)?;
        Ok(VariatorFitRequest {
            names: Naming { inputs, fp: n[0].clone(), fs: n[1].clone(), xs: n[2].clone(), rs: n[3].clone() },
            element: element(&self.element)?,
            shafai_mass: self.shafai_mass,
            sigma_bounds: common::band("--sigma-bounds", &self.sigma_bounds)?,
            cr_bounds: common::band("--cr-bounds", &self.cr_bounds)?,
            sources: self.frfs.iter().map(|p| p.display().to_string()).collect(),
            plot: self.plot,
        })
    }
}

/// Model element `(output, input)` from `IN:OUT` (`pp`/`ps` stand for `Fp`/`Fs`).
fn element(spec: &str) -> Result<(usize, usize)> {
    let bad = || {
        Error::usage(format!(
            "--element '{spec}': expected Fp:xs, Fs:xs, Fp:rs or Fs:rs (pp, ps for pressures)"
        ))
    };
    let (i, o) = spec.split_once(':').ok_or_else(bad)?;
    let i = [["Fp", "pp"], ["Fs", "ps"]].iter().position(|x| x.contains(&i)).ok_or_else(bad)?;
    let o = ["xs", "rs"].iter().position(|x| *x == o).ok_or_else(bad)?;
    Ok((o, i))
}

pub fn run(mut a: Args, ctx: &Context) -> CliResult<()> {
    a.frfs = common::expand_inputs(&a.frfs)?;
    let params = VariatorParamsFile::read(&a.params)?;
    let req = a.request()?;
    let mut inputs: Vec<&Path> = vec![&a.params];
    let kappa = match (&a.equilibrium, &a.kappa) {
        (Some(p), None) => {
            inputs.push(p);
            let record = read_experiment_with(p, a.fs, &ctx.read)?;
            let (kappa, notes) =
                variator::kappa_from_equilibrium(&a.equilibrium_request(p)?, &record, &params)?;
            ctx.notes(&notes);
            kappa
        }
        (None, Some(p)) => {
            inputs.push(p);
            KappaFile {
                description: Some(format!("read from {}", common::file_name(p))),
                curve: KappaFile::read_curve(p)?,
                points: Vec::new(),
            }
        }
        _ => return Err(Error::usage("give one of --equilibrium and --kappa").into()),
    };
    let frfs: Vec<Frf> = a.frfs.iter().map(|p| Frf::read(p)).collect::<Result<_>>()?;
    inputs.extend(a.frfs.iter().map(PathBuf::as_path));
    let rep = variator::fit_models(&req, &params, kappa, &frfs)?;
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &Envelope::new(rep.file.clone(), Some(ctx.provenance(&inputs)?)))?;
    common::write_figures(&mut set, &common::json_stem(&a.out), &rep.figures)?;
    ctx.notes(&rep.notes);
    ctx.values(rep.values());
    common::commit(ctx, set)?;
    Ok(())
}
