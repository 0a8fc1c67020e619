//! `frfkit realize`: Kung's realisation of a discrete model from impulse or step experiments.

use super::common::{self, Context};
use clap::ValueEnum;
use frfkit::fit::kung::{self, OrderRule, Response, ResponseRecord};
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::{ReadOptions, read_experiment_with};
use frfkit::plot::xy::{Curve, line_svg};
use frfkit::{Error, Result};
use nalgebra::DMatrix;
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

fn names(text: &str) -> Vec<String> {
    text.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()
}

/// One experiment file reduced to its unit response.
fn read_one(
    path: &Path,
    a: &Args,
    inputs: &[String],
    outputs: &[String],
    read: &ReadOptions,
) -> Result<(ResponseRecord, f64)> {
    let exp = read_experiment_with(path, a.fs, read)?;
    let u: Vec<(&str, &[f64])> =
        inputs.iter().map(|n| Ok((n.as_str(), exp.column(n)?))).collect::<Result<_>>()?;
    let y: Vec<(&str, &[f64])> =
        outputs.iter().map(|n| Ok((n.as_str(), exp.column(n)?))).collect::<Result<_>>()?;
    let want = match a.response {
        ResponseChoice::Auto => None,
        ResponseChoice::Impulse => Some(Response::Impulse),
        ResponseChoice::Step => Some(Response::Step),
    };
    let rec = kung::extract_response(&u, &y, a.pretrigger, want).map_err(|e| e.context(path.display()))?;
    Ok((rec, exp.fs_hz))
}

pub fn run(mut a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    a.experiments = common::expand_inputs(&a.experiments)?;
    let (inputs, outputs) = (names(&a.inputs), names(&a.outputs));
    if inputs.is_empty() || outputs.is_empty() {
        return Err(Error::usage("--inputs and --outputs need at least one column each").into());
    }
    let mut records = Vec::with_capacity(a.experiments.len());
    for path in &a.experiments {
        records.push((path, read_one(path, &a, &inputs, &outputs, &ctx.read)?));
    }
    let (first_path, (first, fs)) = (&records[0].0, &records[0].1);
    for (path, (r, f)) in &records[1..] {
        if r.response != first.response {
            return Err(Error::data(format!(
                "{}: a {} response, but {} holds a {} response: realize one kind at a time",
                path.display(),
                r.response.name(),
                first_path.display(),
                first.response.name()
            ))
            .into());
        }
        if ((f - fs) / fs).abs() > 1e-9 {
            return Err(Error::data(format!(
                "{}: sampled at {f} Hz, but {} at {fs} Hz",
                path.display(),
                first_path.display()
            ))
            .into());
        }
    }
    // common length, then the M-run average per input
    let len = records.iter().map(|(_, (r, _))| r.outputs[0].len()).min().unwrap_or(0);
    let mut per_input: Vec<Vec<Vec<DMatrix<f64>>>> = vec![Vec::new(); inputs.len()];
    for (_, (r, _)) in &records {
        let run: Vec<DMatrix<f64>> =
            (0..len).map(|n| DMatrix::from_fn(outputs.len(), 1, |o, _| r.outputs[o][n])).collect();
        per_input[r.input].push(run);
    }
    if let Some(i) = per_input.iter().position(Vec::is_empty) {
        return Err(Error::usage(format!("no experiment excites input '{}'", inputs[i])).into());
    }
    let averaged: Vec<Vec<DMatrix<f64>>> =
        per_input.iter().map(|runs| kung::average(runs)).collect::<Result<_>>()?;
    let data: Vec<DMatrix<f64>> = (0..len)
        .map(|n| DMatrix::from_fn(outputs.len(), inputs.len(), |o, i| averaged[i][n][(o, 0)]))
        .collect();
    let default = (len.saturating_sub(1) / 2).clamp(1, 20);
    let rows = a.rows.unwrap_or(default);
    let cols = a.cols.unwrap_or(rows);
    let rule = match (a.order, a.threshold) {
        (Some(n), _) => OrderRule::Fixed(n),
        (None, Some(eps)) if eps > 0.0 && eps.is_finite() => OrderRule::Threshold(eps),
        (None, Some(eps)) => return Err(Error::usage(format!("--threshold {eps} must be positive")).into()),
        (None, None) => OrderRule::Gap,
    };
    let mut real =
        kung::realize(first.response, &data, 1.0 / fs, rows, cols, rule, inputs.clone(), outputs.clone())
            .map_err(|e| e.context(format!("{} experiment(s) of {len} samples", records.len())))?;
    real.report.runs = per_input.iter().map(Vec::len).collect();
    let rep = &real.report;
    ctx.say(format!(
        "realize: {} responses, {} runs per input ({}), {len} samples at {fs} Hz, Hankel {}×{} blocks: order {} ({})",
        rep.response,
        rep.runs.iter().map(usize::to_string).collect::<Vec<_>>().join("/"),
        inputs.join(", "),
        rep.hankel_block_rows,
        rep.hankel_block_cols,
        rep.order,
        rep.order_rule
    ));
    let shown: Vec<String> =
        rep.singular_values.iter().take(rep.order + 3).map(|s| format!("{s:.4e}")).collect();
    ctx.say(format!("  singular values: {} …", shown.join(", ")));
    let description =
        format!("Kung realisation (order {}) of {} {} response(s)", rep.order, records.len(), rep.response);
    let inputs_read: Vec<&Path> = a.experiments.iter().map(PathBuf::as_path).collect();
    let file = Envelope::new(real.to_file(Some(description)), Some(ctx.provenance(&inputs_read)?));
    let mut set = OutputSet::new();
    common::write_json(&mut set, &a.out, &file)?;
    if a.plot {
        let x: Vec<f64> = (1..=rep.singular_values.len()).map(|i| i as f64).collect();
        let floor = rep.singular_values[0] * 1e-16;
        let y: Vec<f64> = rep.singular_values.iter().map(|s| s.max(floor).log10()).collect();
        let (lo, hi) = y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
        let cut = [rep.order as f64 + 0.5; 2];
        let svg = line_svg(
            &format!("Hankel singular values (M = {} run(s) per input)", rep.runs.iter().min().unwrap_or(&0)),
            "index i",
            "log10 σ_i",
            &[
                Curve { label: "σ_i", x: &x, y: &y },
                Curve { label: &format!("order {}", rep.order), x: &cut, y: &[lo, hi] },
            ],
        )?;
        set.write_bytes(&common::svg_beside(&a.out), svg.as_bytes())?;
    }
    common::commit(ctx, set)?;
    Ok(())
}
