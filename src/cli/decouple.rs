//! `frfkit decouple`: static decoupling of measured square MIMO FRFs (thesis §5.2).

use super::common::{self, Context};
use super::error::CliResult;
use clap::ValueEnum;
use frfkit::decouple::{self, CandidateLines, ComparisonController, DecoupleRequest, Method};
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::read_table;
use frfkit::lti::StateSpace;
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodChoice {
    /// minimise sup µ(E(ω))·W(ω) over T_u and T_y (eq. 5.6), worst case over the FRFs
    Optimal,
    /// ALIGN on the eigenvectors of G at the chosen line: T_y ≈ W⁻¹, T_u ≈ W
    AlignEig,
    /// ALIGN on the singular vectors: T_y ≈ Uᴴ, T_u ≈ V
    Svd,
    /// ALIGN on G itself: T_u ≈ G⁻¹, T_y = I
    AlignDirect,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TyChoice {
    /// a free post-compensator
    Free,
    /// T_y = I (pre-compensator only, §5.2.2; with --method optimal)
    Identity,
}

/// Static decoupling of a square plant measured at several operating points (§5.2).
///
/// Computes real constant compensators with G_d = T_y·G·T_u nearly diagonal for every FRF, by
/// the five methods of §5.2.1–5.2.3 — optimal (eq. 5.6), optimal with T_y = I, ALIGN on the
/// eigenvectors, on the singular vectors, and on G directly — and ranks them by the criterion
/// of eq. (5.9): the 2-norm over the lines of the worst µ-interaction across the FRFs. The
/// ALIGN methods take their candidate from the (FRF, line) pair that scores best (eq. 5.9 steps
/// 1–5) among --at-hz / --band; the optimal ones start from those and from seeded random
/// points. The chosen method's T_u, T_y, the ranking, µ and one-way interaction before and
/// after, the RGA and condition number per line go to OUT (frfkit/decoupling@1); the decoupled
/// FRFs to --decoupled-dir, one per input FRF, ready for loop shaping.
///
/// µ-interaction: µ of E = (G − Ĝ)Ĝ⁻¹, Ĝ = diag(G) (eq. 5.5), for a diagonal complex Δ —
/// exact for 2×2, the D-scaling upper bound for larger plants (with the lower bound in the file).
///
/// Examples:
///   frfkit decouple rs*.frf.json -o dec.json --plot
///   frfkit decouple rs*.frf.json --method optimal --ty identity --band 0.1:10 -o dec-pre.json
///   frfkit decouple hyd.frf.json --method align-eig --at-hz 5 --controller pi.json -o dec.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// FRFs of the same square plant at different operating points (frfkit/frf@1)
    #[arg(value_name = "FRF", required = true)]
    pub frfs: Vec<PathBuf>,
    /// Method whose compensators are written (all five are ranked)
    #[arg(long, value_enum, default_value = "optimal")]
    pub method: MethodChoice,
    /// Post-compensator of --method optimal
    #[arg(long, value_enum, default_value = "free")]
    pub ty: TyChoice,
    /// Compute the ALIGN candidates at this line only (Hz, one of the FRFs' lines)
    #[arg(long, value_name = "HZ", conflicts_with = "band")]
    pub at_hz: Option<f64>,
    /// Compute the ALIGN candidates at the lines in F1:F2 Hz [default: every line]
    #[arg(long, value_name = "F1:F2")]
    pub band: Option<String>,
    /// W(ω) table: CSV with two columns, frequency in Hz and weight (linear in log f between rows)
    #[arg(long, value_name = "FILE")]
    pub weight: Option<PathBuf>,
    /// Weight ε of the one-way interaction in the optimal objective (tie-break; 0: pure µ)
    #[arg(long, value_name = "EPS", default_value_t = 1e-3)]
    pub one_way_weight: f64,
    /// Random starts of the optimal search besides the ALIGN solutions and the identity
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub starts: usize,
    /// Seed of the random starts
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    pub seed: u64,
    /// Diagonal controller (frfkit/model@1, n×n) to compare S_d(1,1) with S(1,1) (eqs. 5.7–5.8)
    #[arg(long, value_name = "FILE")]
    pub controller: Option<PathBuf>,
    /// Decoupling file to write (frfkit/decoupling@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Directory of the decoupled FRFs [default: OUT without .json, plus "-frfs"]
    #[arg(long, value_name = "DIR")]
    pub decoupled_dir: Option<PathBuf>,
    /// Also write SVGs beside OUT: µ per method (Figure 5.2), decoupled FRFs (Figure 5.3), and
    /// with --controller the S_d vs S error (Figure 5.4)
    #[arg(long)]
    pub plot: bool,
}

impl Args {
    /// The stage request; `decoupled_names` are where the decoupled FRFs go.
    fn request(&self, decoupled_names: Vec<String>) -> Result<DecoupleRequest> {
        let method = match (self.method, self.ty) {
            (MethodChoice::Optimal, TyChoice::Free) => Method::Optimal,
            (MethodChoice::Optimal, TyChoice::Identity) => Method::OptimalPre,
            (m, TyChoice::Identity) => {
                return Err(Error::usage(format!(
                    "--ty identity is for --method optimal ({} fixes T_y itself)",
                    m.to_possible_value().map_or("?".into(), |v| v.get_name().to_string())
                )));
            }
            (MethodChoice::AlignEig, _) => Method::AlignEig,
            (MethodChoice::Svd, _) => Method::Svd,
            (MethodChoice::AlignDirect, _) => Method::AlignDirect,
        };
        let lines = match (self.at_hz, &self.band) {
            (Some(f), _) => CandidateLines::At(f),
            (None, Some(b)) => {
                let (lo, hi) = common::band("--band", b)?;
                CandidateLines::Band(lo, hi)
            }
            (None, None) => CandidateLines::All,
        };
        let weight = self.weight.as_deref().map(weight_table).transpose()?;
        Ok(DecoupleRequest {
            method,
            lines,
            weight,
            one_way_weight: self.one_way_weight,
            starts: self.starts,
            seed: self.seed,
            names: self.frfs.iter().map(|p| p.display().to_string()).collect(),
            decoupled_names,
            plot: self.plot,
        })
    }
}

/// `W(ω)` from a CSV with two columns, frequency in Hz and weight.
fn weight_table(path: &Path) -> Result<(Vec<(f64, f64)>, String)> {
    let t = read_table(path)?;
    if t.columns.len() < 2 {
        return Err(Error::data(format!(
            "{}: the weight table needs two columns (frequency, weight)",
            path.display()
        )));
    }
    let table = t.columns[0].iter().copied().zip(t.columns[1].iter().copied()).collect();
    Ok((table, path.display().to_string()))
}

pub fn run(mut a: Args, ctx: &Context) -> CliResult<()> {
    a.frfs = common::expand_inputs(&a.frfs)?;
    let dir =
        a.decoupled_dir.clone().unwrap_or_else(|| common::with_suffix(&common::json_stem(&a.out), "-frfs"));
    let out_paths = common::unique_names_in(&dir, &a.frfs, "decoupled FRFs")?;
    let req = a.request(out_paths.iter().map(|p| p.display().to_string()).collect())?;
    let frfs: Vec<Frf> = a.frfs.iter().map(|p| Frf::read(p)).collect::<Result<_>>()?;
    let controller = a.controller.as_deref().map(StateSpace::read).transpose()?;
    let source = a.controller.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
    let comparison = controller.as_ref().map(|model| ComparisonController { model, source: &source });
    let rep = decouple::decouple(&req, &frfs, comparison)?;
    let mut set = OutputSet::new();
    for ((d, path), out) in rep.decoupled.iter().zip(&a.frfs).zip(&out_paths) {
        common::write_json(&mut set, out, &d.to_envelope(ctx.provenance(&[path])?))?;
    }
    let mut inputs: Vec<&Path> = a.frfs.iter().map(PathBuf::as_path).collect();
    inputs.extend(a.weight.as_deref());
    inputs.extend(a.controller.as_deref());
    common::write_json(&mut set, &a.out, &Envelope::new(rep.file.clone(), Some(ctx.provenance(&inputs)?)))?;
    common::write_figures(&mut set, &common::json_stem(&a.out), &rep.figures)?;
    ctx.notes(&rep.notes);
    ctx.values(rep.values());
    common::commit(ctx, set)?;
    Ok(())
}
