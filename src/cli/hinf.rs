//! `frfkit hinf`: H∞ controller synthesis on a nominal model (thesis §5.3).

use super::common::{self, Context};
use super::error::CliResult;
use clap::ValueEnum;
use frfkit::Result;
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::lti::StateSpace;
use frfkit::synth::{Problem, SynthRequest, synthesize_on};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProblemChoice {
    /// ‖[W_S·S; W_KS·KS; W_T·T]‖∞ (--ws, --wks, --wt; any subset)
    Mixsyn,
    /// the thesis' J = ‖W·T(G, C)·V‖∞, eqs. (5.16–5.17) (--wy, --wu, --v1, --v2; default identity)
    FourBlock,
    /// Glover–McFarlane robust stabilisation of W2·G·W1 (--w1, --w2, --factor)
    LoopShaping,
}

/// Design an H∞ controller for a nominal model (thesis §5.3).
///
/// Weights are written in the controller block language (see `loopshape --help`), one
/// expression for every channel or the flag repeated once per channel (a diagonal weight).
/// The controller is for negative feedback u = K(r − y) and is written as frfkit/model@1
/// (state space, the order of the generalised plant unless --order reduces it by balanced
/// truncation); `simulate --controller` and `model bode` read it.
///
/// γ is found by bisection to --tolerance (relative); the controller is computed at the
/// smallest feasible γ found and its closed loop checked (stable, ‖T_zw‖∞ ≤ γ). A discrete
/// model is designed through Tustin's transform (--prewarp) and the controller mapped back.
/// When an assumption of the H∞ problem fails, the error names it and what to change.
///
/// Examples:
///   frfkit hinf g.json --ws "tf(0.667, 10; 1, 0.001)" --wks 1 -o k.json
///   frfkit hinf hyd.json --problem four-block --wy "lp1(7)" --wu 0.01 --frf r1.json --frf r2.json -o k.json
///   frfkit hinf g.json --problem loop-shaping --w1 "pi(2)" -o k.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// The nominal model (frfkit/model@1, continuous or discrete; e.g. `fit` output)
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// The design problem
    #[arg(long, value_enum, default_value = "mixsyn")]
    pub problem: ProblemChoice,
    /// Weight on the sensitivity S (mixsyn)
    #[arg(long, value_name = "EXPR")]
    pub ws: Vec<String>,
    /// Weight on the control sensitivity KS (mixsyn)
    #[arg(long, value_name = "EXPR")]
    pub wks: Vec<String>,
    /// Weight on the complementary sensitivity T (mixsyn)
    #[arg(long, value_name = "EXPR")]
    pub wt: Vec<String>,
    /// Output weight W_y (four-block)
    #[arg(long, value_name = "EXPR")]
    pub wy: Vec<String>,
    /// Input weight W_u (four-block)
    #[arg(long, value_name = "EXPR")]
    pub wu: Vec<String>,
    /// Reference-side weight V_1 (four-block)
    #[arg(long, value_name = "EXPR")]
    pub v1: Vec<String>,
    /// Input-disturbance weight V_2 (four-block)
    #[arg(long, value_name = "EXPR")]
    pub v2: Vec<String>,
    /// Pre-compensator W_1 (loop shaping)
    #[arg(long, value_name = "EXPR")]
    pub w1: Vec<String>,
    /// Post-compensator W_2 (loop shaping)
    #[arg(long, value_name = "EXPR")]
    pub w2: Vec<String>,
    /// γ = FACTOR·γ_min (loop shaping)
    #[arg(long, value_name = "FACTOR", default_value_t = 1.1)]
    pub factor: f64,
    /// Relative tolerance of the γ bisection
    #[arg(long, value_name = "REL", default_value_t = 1e-4)]
    pub tolerance: f64,
    /// Search γ in LO:HI only
    #[arg(long, value_name = "LO:HI")]
    pub gamma_range: Option<String>,
    /// Tustin prewarp frequency for a discrete model
    #[arg(long, value_name = "HZ")]
    pub prewarp: Option<f64>,
    /// Reduce the controller to N states (balanced truncation; a stable controller)
    #[arg(long, value_name = "N")]
    pub order: Option<usize>,
    /// Measured FRFs (frfkit/frf@1, repeatable; e.g. every operating point): the criterion with
    /// the controller on each, at its lines (mixsyn, four-block)
    #[arg(long, value_name = "FRF")]
    pub frf: Vec<PathBuf>,
    /// Controller to write (frfkit/model@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
}

fn opt(v: &[String]) -> Option<Vec<String>> {
    (!v.is_empty()).then(|| v.to_vec())
}

impl Args {
    fn request(&self) -> Result<SynthRequest> {
        let problem = match self.problem {
            ProblemChoice::Mixsyn => {
                Problem::MixedSensitivity { s: opt(&self.ws), ks: opt(&self.wks), t: opt(&self.wt) }
            }
            ProblemChoice::FourBlock => Problem::FourBlock {
                wy: opt(&self.wy),
                wu: opt(&self.wu),
                v1: opt(&self.v1),
                v2: opt(&self.v2),
            },
            ProblemChoice::LoopShaping => {
                Problem::LoopShaping { w1: opt(&self.w1), w2: opt(&self.w2), factor: self.factor }
            }
        };
        let gamma_range =
            self.gamma_range.as_deref().map(|t| common::band("--gamma-range", t)).transpose()?;
        Ok(SynthRequest {
            problem,
            tolerance: self.tolerance,
            gamma_range,
            prewarp_hz: self.prewarp,
            order: self.order,
        })
    }
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    let req = a.request()?;
    let model = StateSpace::read(&a.model)?;
    let frfs: Vec<Frf> = a.frf.iter().map(|p| Frf::read(p)).collect::<Result<_>>()?;
    let names: Vec<String> = a.frf.iter().map(|p| p.display().to_string()).collect();
    let on: Vec<(&Frf, &str)> = frfs.iter().zip(&names).map(|(f, n)| (f, n.as_str())).collect();
    let out = synthesize_on(&req, &model, &on).map_err(|e| e.context(a.model.display()))?;
    ctx.notes(&out.notes);
    let what = match a.problem {
        ProblemChoice::Mixsyn => "mixed-sensitivity",
        ProblemChoice::FourBlock => "four-block",
        ProblemChoice::LoopShaping => "Glover–McFarlane",
    };
    let description = format!(
        "H∞ {what} controller for {} (negative feedback u = K(r − y)): γ = {}, achieved {}",
        a.model.display(),
        out.gamma,
        out.achieved
    );
    let synthesis = out.synthesis_file(&req.problem, req.tolerance, &names);
    ctx.values(synthesis.values());
    let mut inputs: Vec<&Path> = vec![&a.model];
    inputs.extend(a.frf.iter().map(PathBuf::as_path));
    let mut set = OutputSet::new();
    common::write_json(
        &mut set,
        &a.out,
        &Envelope::new(
            {
                let mut file = out.controller.to_file(Some(description));
                file.reduction =
                    out.reduction.as_ref().map(serde_json::to_value).transpose().map_err(|e| {
                        frfkit::Error::numerical(format!("the reduction block does not serialise: {e}"))
                    })?;
                file.synthesis = Some(serde_json::to_value(&synthesis).map_err(|e| {
                    frfkit::Error::numerical(format!("the synthesis block does not serialise: {e}"))
                })?);
                file
            },
            Some(ctx.provenance(&inputs)?),
        ),
    )?;
    common::commit(ctx, set)?;
    Ok(())
}
