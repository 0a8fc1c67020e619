//! `simulate` as one library call: [`run`] discretises the plant (and controller) at the
//! reference's rate, simulates the experiment ([`super::simulate`]), and returns the logged
//! columns, the plant's exact FRF at the excited lines and the figures.

use super::figures::figure;
use super::{SimConfig, Start, simulate_delayed};
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::io::experiment::Experiment;
use crate::lti::{DelayedSs, StateSpace};
use crate::plot::bode::{Series, Style, bode_svg};
use crate::stage::Notes;

/// The excitation the reference came from (its `frfkit/signal@1` file).
#[derive(Debug, Clone, PartialEq)]
pub struct SignalInfo {
    /// Sample rate of the design in Hz (must be the reference's).
    pub fs_hz: f64,
    /// Samples per period.
    pub samples_per_period: usize,
    /// The excited lines in Hz.
    pub lines_hz: Vec<f64>,
    /// Its name (file), for messages.
    pub source: String,
}

/// How the experiment starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartAt {
    /// All states zero: the record begins with a transient.
    Zero,
    /// The periodic steady state of the signal's period: no transient.
    Periodic,
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRequest {
    /// Noise, offsets, nonlinearity and seed, per channel (its `start` is set from [`SimRequest::start`]).
    pub config: SimConfig,
    /// How the experiment starts.
    pub start: StartAt,
    /// The excitation (for the periodic start and the true FRF).
    pub signal: Option<SignalInfo>,
    /// Also return the plant's exact FRF at the signal's lines.
    pub true_frf: bool,
    /// Draw the time series (and the true FRF's Bode plot).
    pub plot: bool,
    /// Names (files) of the plant and the reference, for messages and titles.
    pub plant_source: String,
    /// The controller's name (file), for messages.
    pub controller_source: String,
    /// The reference's name.
    pub reference_source: String,
}

/// The simulated experiment.
#[derive(Debug, Clone)]
pub struct SimReport {
    /// Column names: the reference's, the plant inputs, the plant outputs.
    pub names: Vec<String>,
    /// The columns, in that order.
    pub columns: Vec<Vec<f64>>,
    /// Sample rate in Hz and time of the first sample in s (the reference's).
    pub fs_hz: f64,
    /// Time of the first sample.
    pub t0: f64,
    /// The plant's FRF at the signal's lines, with the operating point.
    pub true_frf: Option<Frf>,
    /// The time series: each set-point with its output (closed loop) or each reference with the
    /// input it drives (open loop), then the other signals.
    pub figure: Option<String>,
    /// The Bode plot of the true FRF.
    pub true_frf_figure: Option<String>,
    /// The summary.
    pub notes: Notes,
}

/// Simulate `plant` (continuous models are discretised by zero-order hold at the reference's
/// rate) on `reference`, in open loop or closed by `controller`.
///
/// # Errors
/// A signal at another rate, a periodic start or a true FRF without the signal, duplicate
/// column names, a simulated sample beyond the sample range ±[`crate::limits::SAMPLE_MAX`]
/// (or not finite), and what [`super::simulate_delayed`] refuses (wrong channel counts, algebraic loops,
/// unstable periodic start).
pub fn run(
    req: &SimRequest,
    plant: &StateSpace,
    controller: Option<&DelayedSs>,
    reference: &Experiment,
) -> Result<SimReport> {
    if let Some(s) = &req.signal
        && ((s.fs_hz - reference.fs_hz) / s.fs_hz).abs() > 1e-9
    {
        return Err(Error::data(format!(
            "{}: fs_hz = {} Hz but {} is sampled at {} Hz",
            s.source, s.fs_hz, req.reference_source, reference.fs_hz
        )));
    }
    let dt = 1.0 / reference.fs_hz;
    let plant = plant.c2d_zoh(dt).map_err(|e| e.context(&req.plant_source))?;
    let ctrl = controller
        .map(|c| c.map_rational(|r| r.c2d_zoh(dt)).map_err(|e| e.context(&req.controller_source)))
        .transpose()?;
    let mut cfg = req.config.clone();
    if req.start == StartAt::Periodic {
        let s = req.signal.as_ref().ok_or_else(|| {
            Error::usage("a periodic start needs the signal (for the period)").with_field("signal")
        })?;
        cfg.start = Start::Periodic { period: s.samples_per_period };
    }
    let loop_kind = if ctrl.is_some() { "closed loop" } else { "open loop" };
    let out = simulate_delayed(&plant, ctrl.as_ref(), &reference.columns, &cfg)
        .map_err(|e| e.context(format!("{} ({loop_kind})", req.reference_source)))?;
    let names: Vec<String> =
        reference.names.iter().chain(&plant.inputs).chain(&plant.outputs).cloned().collect();
    // the experiment written must be one frfkit reads: every sample finite and inside the
    // sample range (a diverging closed loop, or a plant gain of 1e200, is named here, not as
    // an unreadable file in the next stage)
    for (name, column) in names[reference.names.len()..].iter().zip(out.u.iter().chain(&out.y)) {
        if let Some(k) = column.iter().position(|&v| crate::limits::sample_fault(v).is_some()) {
            return Err(Error::data(format!(
                "{} ({loop_kind}): the simulated '{name}' reaches {:e} at t = {} s, beyond the sample range ±{:e}",
                req.plant_source,
                column[k],
                crate::error::show_short(reference.t0 + k as f64 / reference.fs_hz),
                crate::limits::SAMPLE_MAX
            )));
        }
    }
    if let Some((_, n)) = names.iter().enumerate().find(|(i, n)| names[..*i].contains(n)) {
        return Err(Error::usage(format!(
            "column name '{n}' would appear twice in the experiment: rename the reference columns or the model's signals"
        )));
    }
    let true_frf = if req.true_frf {
        let s = req.signal.as_ref().ok_or_else(|| {
            Error::usage("the true FRF needs the signal (for the lines)").with_field("signal")
        })?;
        let mut frf = Frf::from_model(&plant, &s.lines_hz)?;
        for (n, v) in plant.inputs.iter().zip(&cfg.u_offset).chain(plant.outputs.iter().zip(&cfg.y_offset)) {
            frf.operating_point.insert(n.clone(), *v);
        }
        Some(frf)
    } else {
        None
    };
    let (figure, true_frf_figure) = if req.plot {
        let closed = ctrl.is_some();
        let f = figure(&req.plant_source, &plant, reference, &out, closed)?;
        let t = true_frf
            .as_ref()
            .map(|frf| {
                bode_svg(
                    &format!("True plant FRF ({})", req.plant_source),
                    &[Series { label: "plant", data: frf.plot_data(), style: Style::Markers }],
                )
            })
            .transpose()?;
        (Some(f), t)
    } else {
        (None, None)
    };
    let mut notes = Notes::new();
    notes.info(format!(
        "{} loop: {} samples at {} Hz, {} input(s), {} output(s)",
        if ctrl.is_some() { "closed" } else { "open" },
        reference.len(),
        reference.fs_hz,
        plant.n_inputs(),
        plant.n_outputs()
    ));
    let columns = reference.columns.iter().cloned().chain(out.u).chain(out.y).collect();
    Ok(SimReport {
        names,
        columns,
        fs_hz: reference.fs_hz,
        t0: reference.t0,
        true_frf,
        figure,
        true_frf_figure,
        notes,
    })
}
