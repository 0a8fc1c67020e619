//! `frfkit realize`: Kung's realisation of a discrete model from impulse or step experiments.

use super::common::{self, Context};
use super::error::CliResult;
use clap::ValueEnum;
use frfkit::Result;
use frfkit::fit::kung::{OrderRule, Response};
use frfkit::fit::{self, RealizationRequest};
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::read_experiment_with;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ResponseChoice {
    /// recognise impulse or step from the excited input
    Auto,
    /// a single pulse (Markov parameters, eqs. 3.14–3.16)
    Impulse,
    /// a step (modified Hankel matrix, eq. 3.20)
    Step,
}

/// Realise a discrete state-space model from impulse or step experiments (Kung, §3.4).
///
/// Kung's algorithm (§3.4.1–3.4.2): block Hankel matrix, SVD, order, A, B, C, D.
///
/// Each experiment CSV excites one input (listed in --inputs) with a pulse or a step at the
/// end of the pre-trigger; the other inputs stay at their baseline. Responses are divided by
/// the pulse height or step size; repeated experiments of the same input are averaged sample by
/// sample (M runs, §3.9.1) before the realisation, which lowers the noise floor of the singular
/// values (Figure 3.14). Every input needs at least one experiment; all must be of one kind.
///
/// The order is the largest gap σ_i/σ_{i+1} among the upper half of the singular values,
/// unless --order or --threshold is given.
///
/// Examples:
///   frfkit realize imp-u.csv --inputs u --outputs y --order 2 -o g.json
///   frfkit realize step-up-*.csv step-us-*.csv --inputs up,us --outputs pp,ps \
///       --pretrigger 100 --rows 30 -o hyd.json --plot
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Experiment CSVs (one excited input each; repeat an input to average runs)
    #[arg(value_name = "EXPERIMENT", required = true)]
    pub experiments: Vec<PathBuf>,
    /// Input columns, comma separated (the model's inputs, in this order)
    #[arg(long, value_name = "NAMES")]
    pub inputs: String,
    /// Output columns, comma separated
    #[arg(long, value_name = "NAMES")]
    pub outputs: String,
    /// Sample rate in Hz when the files have no `t` column
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Kind of excitation
    #[arg(long, value_enum, default_value = "auto")]
    pub response: ResponseChoice,
    /// Samples before the excitation; their mean is the baseline removed from every signal
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub pretrigger: usize,
    /// Block rows n_r of the Hankel matrix [default: min((N − 1)/2, 20) for N samples]
    #[arg(long, value_name = "N")]
    pub rows: Option<usize>,
    /// Block columns n_c [default: as rows]
    #[arg(long, value_name = "N")]
    pub cols: Option<usize>,
    /// Model order (default: the largest singular-value gap)
    #[arg(long, value_name = "N", conflicts_with = "threshold")]
    pub order: Option<usize>,
    /// Order = number of singular values above this value
    #[arg(long, value_name = "EPS")]
    pub threshold: Option<f64>,
    /// Model to write (frfkit/model@1, discrete)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the singular values beside OUT (.svg, Figure 3.14)
    #[arg(long)]
    pub plot: bool,
}

impl Args {
    /// The stage request.
    fn request(&self) -> Result<RealizationRequest> {
        Ok(RealizationRequest {
            inputs: common::names(&self.inputs),
            outputs: common::names(&self.outputs),
            response: match self.response {
                ResponseChoice::Auto => None,
                ResponseChoice::Impulse => Some(Response::Impulse),
                ResponseChoice::Step => Some(Response::Step),
            },
            pretrigger: self.pretrigger,
            rows: self.rows,
            cols: self.cols,
            order: match (self.order, self.threshold) {
                (Some(n), _) => OrderRule::Fixed(n),
                (None, Some(eps)) => OrderRule::Threshold(eps),
                (None, None) => OrderRule::Gap,
            },
            plot: self.plot,
        })
    }
}

pub fn run(mut a: Args, ctx: &Context) -> CliResult<()> {
    a.experiments = common::expand_inputs(&a.experiments)?;
    let req = a.request()?;
    let experiments: Vec<_> =
        a.experiments.iter().map(|p| read_experiment_with(p, a.fs, &ctx.read)).collect::<Result<_>>()?;
    let names: Vec<String> = a.experiments.iter().map(|p| p.display().to_string()).collect();
    let out = fit::realization(&req, &experiments, &names)?;
    ctx.notes(&out.notes(&req.inputs));
    ctx.values(out.values());
    let inputs: Vec<&Path> = a.experiments.iter().map(PathBuf::as_path).collect();
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &Envelope::new(out.to_file(), Some(ctx.provenance(&inputs)?)))?;
    if let Some(svg) = &out.figure {
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    common::commit(ctx, set)?;
    Ok(())
}
