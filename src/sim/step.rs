//! `model step` as one library call: the unit-step responses of a model, sampled.

use crate::error::{Error, Result};
use crate::lti::{Domain, Method, StateSpace};
use crate::plot::time::{Panel, Trace, time_grid_svg};
use std::path::Path;

/// Most samples a step response may have.
pub const MAX_STEP_SAMPLES: usize = 10_000_000;

/// What to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRequest {
    /// Length of the response in seconds (default: 8 times the slowest time constant,
    /// [`StateSpace::response_horizon`]).
    pub t_end: Option<f64>,
    /// Sample rate of a continuous model in Hz (default: 1000 samples over the span); a
    /// discrete model steps at its own rate.
    pub fs_hz: Option<f64>,
    /// Draw the grid of responses.
    pub plot: bool,
    /// The model's name (its file), for messages and the title.
    pub source: String,
}

/// The step responses.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput {
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// One name per column, `OUTPUT/INPUT`.
    pub names: Vec<String>,
    /// One column per output/input pair (outputs outer), from `t = 0`.
    pub columns: Vec<Vec<f64>>,
    /// A panel per pair (rows outputs, columns inputs), when asked for.
    pub figure: Option<String>,
}

fn positive(field: &'static str, what: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::usage(format!("{what} {v} must be positive")).with_field(field))
    }
}

/// Unit-step responses of `model`: a discrete model at its sample time, a continuous one sampled
/// exactly (zero-order hold of the step) at `fs_hz`.
///
/// # Errors
/// A non-positive length or rate, a rate for a discrete model, more than [`MAX_STEP_SAMPLES`]
/// samples, a model that cannot be discretised.
pub fn step(req: &StepRequest, model: &StateSpace) -> Result<StepOutput> {
    let t_end = match req.t_end {
        Some(t) => positive("t_end", "the length", t)?,
        None => model.response_horizon(),
    };
    let (discrete, fs) = match (model.domain, req.fs_hz) {
        (Domain::Discrete { .. }, Some(_)) => {
            return Err(Error::usage(
                "a sample rate is for continuous models (a discrete model steps at its own rate)",
            )
            .with_field("fs"));
        }
        (Domain::Discrete { dt }, None) => (model.clone(), 1.0 / dt),
        (Domain::Continuous, fs) => {
            let fs = match fs {
                Some(f) => positive("fs", "the sample rate", f)?,
                None => 1000.0 / t_end,
            };
            (model.c2d(1.0 / fs, Method::Zoh).map_err(|e| e.context(&req.source))?, fs)
        }
    };
    // the count as a float first: a huge `t_end·fs` saturates the cast (and `+ 1` would wrap)
    let samples = (t_end * fs).round() + 1.0;
    let count = if samples <= MAX_STEP_SAMPLES as f64 { samples as usize } else { usize::MAX };
    if count > MAX_STEP_SAMPLES {
        return Err(Error::usage(format!(
            "{samples:e} samples ({t_end:e} s at {fs:e} Hz) exceed the limit of {MAX_STEP_SAMPLES}: shorten the response"
        ))
        .with_field("t_end"));
    }
    let s = discrete.step_response(count);
    let (ny, nu) = (model.n_outputs(), model.n_inputs());
    let mut names = Vec::with_capacity(ny * nu);
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(ny * nu);
    for o in 0..ny {
        for i in 0..nu {
            names.push(format!("{}/{}", model.outputs[o], model.inputs[i]));
            columns.push(s.iter().map(|m| m[(o, i)]).collect());
        }
    }
    let figure = if req.plot {
        let panels: Vec<(String, Panel)> = (0..ny * nu)
            .map(|k| {
                let (o, i) = (k / nu, k % nu);
                let caption = format!("from {} to {}", model.inputs[i], model.outputs[o]);
                let traces = vec![Trace { label: &names[k], values: &columns[k] }];
                (caption, Panel { y_desc: model.outputs[o].clone(), traces })
            })
            .collect();
        let name =
            Path::new(&req.source).file_name().map_or(req.source.clone(), |n| n.to_string_lossy().into());
        Some(time_grid_svg(&format!("Step response of {name}"), fs, 0.0, (ny, nu), &panels)?)
    } else {
        None
    };
    Ok(StepOutput { fs_hz: fs, names, columns, figure })
}
