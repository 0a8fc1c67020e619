//! `realize` as one library call: [`realization`] reduces impulse or step experiments to unit
//! responses, averages repeated runs per input (M-run averaging, §3.9.1), and realises a
//! discrete model by Kung's algorithm ([`super::kung`], §3.4).

use super::kung::{self, OrderRule, Realization, Response, ResponseRecord};
use crate::error::{Error, Result};
use crate::io::experiment::Experiment;
use crate::io::model_file::ModelFile;
use crate::stage::Notes;
use nalgebra::DMatrix;

/// What to realise.
#[derive(Debug, Clone, PartialEq)]
pub struct RealizationRequest {
    /// Input columns: the model's inputs, in this order.
    pub inputs: Vec<String>,
    /// Output columns.
    pub outputs: Vec<String>,
    /// The kind of excitation (`None`: recognised from the excited input).
    pub response: Option<Response>,
    /// Samples before the excitation; their mean is the baseline removed from every signal.
    pub pretrigger: usize,
    /// Block rows `n_r` of the Hankel matrix (default `min((N − 1)/2, 20)` for `N` samples).
    pub rows: Option<usize>,
    /// Block columns `n_c` (default: as rows).
    pub cols: Option<usize>,
    /// How the order is chosen.
    pub order: OrderRule,
    /// Draw the singular values (Figure 3.14).
    pub plot: bool,
}

/// What [`realization`] found.
#[derive(Debug, Clone)]
pub struct RealizationOutput {
    /// The model and its diagnostics.
    pub realization: Realization,
    /// Sample rate of the experiments in Hz.
    pub fs_hz: f64,
    /// Samples per response used.
    pub samples: usize,
    /// The Hankel singular values with the chosen order, when asked for.
    pub figure: Option<String>,
}

impl RealizationOutput {
    /// The model file (discrete state space, diagnostics, description).
    pub fn to_file(&self) -> ModelFile {
        let r = &self.realization.report;
        let runs: usize = r.runs.iter().sum();
        let description =
            format!("Kung realisation (order {}) of {runs} {} response(s)", r.order, r.response);
        self.realization.to_file(Some(description))
    }

    /// The headline numbers (docs/cli.md, `realize`): `order`, `samples`, `hankel_block_rows`,
    /// `hankel_block_cols`, `runs` (total), the leading and the first dropped singular value
    /// (`sigma_first`, `sigma_next`, when there is one) and the model's `stable`.
    pub fn values(&self) -> crate::stage::Values {
        let r = &self.realization.report;
        let mut v = crate::stage::Values::new();
        v.insert("order".into(), r.order.into());
        v.insert("samples".into(), self.samples.into());
        v.insert("hankel_block_rows".into(), r.hankel_block_rows.into());
        v.insert("hankel_block_cols".into(), r.hankel_block_cols.into());
        v.insert("runs".into(), r.runs.iter().sum::<usize>().into());
        if let Some(&s) = r.singular_values.first() {
            v.insert("sigma_first".into(), s.into());
        }
        if let Some(&s) = r.singular_values.get(r.order) {
            v.insert("sigma_next".into(), s.into());
        }
        v.insert("stable".into(), self.realization.model.is_stable().into());
        v
    }

    /// The summary: responses, runs, Hankel size, order and the leading singular values.
    pub fn notes(&self, inputs: &[String]) -> Notes {
        let rep = &self.realization.report;
        let mut n = Notes::new();
        n.info(format!(
            "realize: {} responses, {} runs per input ({}), {} samples at {} Hz, Hankel {}×{} blocks: order {} ({})",
            rep.response,
            rep.runs.iter().map(usize::to_string).collect::<Vec<_>>().join("/"),
            inputs.join(", "),
            self.samples,
            self.fs_hz,
            rep.hankel_block_rows,
            rep.hankel_block_cols,
            rep.order,
            rep.order_rule
        ));
        let shown: Vec<String> =
            rep.singular_values.iter().take(rep.order + 3).map(|s| format!("{s:.4e}")).collect();
        n.info(format!("  singular values: {} …", shown.join(", ")));
        n
    }
}

/// Realise a discrete model from `experiments` (`names[k]` labels experiment `k` in errors):
/// each must excite one input of `req.inputs` with a pulse or a step at the end of the
/// pre-trigger; all must be of one kind and one sample rate; every input needs one or more.
///
/// # Errors
/// Missing columns, an experiment that excites no or several inputs or neither a pulse nor a
/// step, mixed kinds or rates, an input without an experiment, and what Kung's algorithm
/// refuses (a Hankel matrix larger than the record, an order above its rank).
pub fn realization(
    req: &RealizationRequest,
    experiments: &[Experiment],
    names: &[String],
) -> Result<RealizationOutput> {
    if req.inputs.is_empty() || req.outputs.is_empty() {
        return Err(
            Error::usage("realisation needs at least one input and one output column").with_field("inputs")
        );
    }
    if experiments.is_empty() {
        return Err(Error::usage("no experiment to realise"));
    }
    let records: Vec<ResponseRecord> =
        experiments.iter().zip(names).map(|(e, name)| unit_response(req, e, name)).collect::<Result<_>>()?;
    let (first, fs) = (&records[0], experiments[0].fs_hz);
    for ((r, e), name) in records.iter().zip(experiments).zip(names).skip(1) {
        if r.response != first.response {
            return Err(Error::data(format!(
                "{name}: a {} response, but {} holds a {} response: realize one kind at a time",
                r.response, names[0], first.response
            )));
        }
        if ((e.fs_hz - fs) / fs).abs() > 1e-9 {
            return Err(Error::data(format!(
                "{name}: sampled at {} Hz, but {} at {fs} Hz",
                e.fs_hz, names[0]
            )));
        }
    }
    // common length, then the M-run average per input
    let (ny, nu) = (req.outputs.len(), req.inputs.len());
    let len = records.iter().map(|r| r.outputs[0].len()).min().unwrap_or(0);
    let mut per_input: Vec<Vec<Vec<DMatrix<f64>>>> = vec![Vec::new(); nu];
    for r in &records {
        let run: Vec<DMatrix<f64>> =
            (0..len).map(|n| DMatrix::from_fn(ny, 1, |o, _| r.outputs[o][n])).collect();
        per_input[r.input].push(run);
    }
    if let Some(i) = per_input.iter().position(Vec::is_empty) {
        return Err(Error::usage(format!("no experiment excites input '{}'", req.inputs[i])));
    }
    let averaged: Vec<Vec<DMatrix<f64>>> =
        per_input.iter().map(|runs| kung::average(runs)).collect::<Result<_>>()?;
    let data: Vec<DMatrix<f64>> =
        (0..len).map(|n| DMatrix::from_fn(ny, nu, |o, i| averaged[i][n][(o, 0)])).collect();
    let rows = req.rows.unwrap_or((len.saturating_sub(1) / 2).clamp(1, 20));
    let cols = req.cols.unwrap_or(rows);
    if let OrderRule::Threshold(eps) = req.order
        && !(eps > 0.0 && eps.is_finite())
    {
        return Err(Error::usage(format!("the singular-value threshold {eps} must be positive"))
            .with_field("threshold"));
    }
    let mut realization = kung::realize(
        first.response,
        &data,
        1.0 / fs,
        rows,
        cols,
        req.order,
        req.inputs.clone(),
        req.outputs.clone(),
    )
    .map_err(|e| e.context(format!("{} experiment(s) of {len} samples", records.len())))?;
    realization.report.runs = per_input.iter().map(Vec::len).collect();
    let figure = req.plot.then(|| super::figures::hankel(&realization)).transpose()?;
    Ok(RealizationOutput { realization, fs_hz: fs, samples: len, figure })
}

/// One experiment reduced to its unit response.
fn unit_response(req: &RealizationRequest, e: &Experiment, name: &str) -> Result<ResponseRecord> {
    fn pick<'a>(e: &'a Experiment, names: &'a [String]) -> Result<Vec<(&'a str, &'a [f64])>> {
        names.iter().map(|n| Ok((n.as_str(), e.column(n)?))).collect()
    }
    kung::extract_response(&pick(e, &req.inputs)?, &pick(e, &req.outputs)?, req.pretrigger, req.response)
        .map_err(|err| err.context(name))
}
