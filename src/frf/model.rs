//! `model bode` as one library call: the frequency response of a model as an FRF, on given
//! lines or a log-spaced grid.

use super::{Frf, log_grid};
use crate::error::{Error, Result};
use crate::lti::{Domain, StateSpace};

/// Where to evaluate a model.
#[derive(Debug, Clone, PartialEq)]
pub enum Frequencies {
    /// These frequencies in Hz (sorted before use).
    Lines(Vec<f64>),
    /// `points` log-spaced frequencies from `lo` to `hi` Hz.
    Log {
        /// Lowest frequency.
        lo: f64,
        /// Highest frequency.
        hi: f64,
        /// Number of points.
        points: usize,
    },
}

/// Most points a log grid may have.
pub const MAX_POINTS: usize = 10_000_000;

/// What to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeRequest {
    /// The frequencies.
    pub frequencies: Frequencies,
    /// Draw the Bode plot.
    pub plot: bool,
    /// The model's name (its file), for messages and the title.
    pub source: String,
}

/// The response and its plot.
#[derive(Debug, Clone)]
pub struct BodeOutput {
    /// The model's response at the frequencies.
    pub frf: Frf,
    /// The Bode plot, when asked for.
    pub figure: Option<String>,
}

/// The frequency response of `model` as an FRF (frfkit/frf@1), e.g. to overlay on a
/// measurement.
///
/// # Errors
/// An invalid grid, a frequency above the Nyquist frequency of a discrete model, a model that
/// cannot be evaluated there (a pole on the axis).
pub fn bode(req: &BodeRequest, model: &StateSpace) -> Result<BodeOutput> {
    let freq = match &req.frequencies {
        Frequencies::Lines(f) => {
            let mut f = f.clone();
            f.sort_by(f64::total_cmp);
            f
        }
        Frequencies::Log { points, .. } if *points > MAX_POINTS => {
            return Err(Error::usage(format!("{points} points exceed the limit of {MAX_POINTS}"))
                .with_field("points"));
        }
        Frequencies::Log { lo, hi, points } => {
            log_grid(*lo, *hi, *points).map_err(|e| e.with_field("fmin"))?
        }
    };
    if let Domain::Discrete { dt } = model.domain
        && let Some(f) = freq.iter().find(|&&f| f * dt > 0.5 * (1.0 + 1e-12))
    {
        return Err(Error::usage(format!(
            "{f} Hz lies above the Nyquist frequency {} Hz of {}",
            0.5 / dt,
            req.source
        )));
    }
    let frf = Frf::from_model(model, &freq).map_err(|e| e.context(&req.source))?;
    let figure = req.plot.then(|| super::figures::model(&frf, &req.source)).transpose()?;
    Ok(BodeOutput { frf, figure })
}
