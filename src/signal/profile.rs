//! Per-line amplitude profiles of a multisine, before scaling to the requested peak.

use crate::error::{Error, Result};
use crate::signal::lines::show;

/// Relative amplitude as a function of line frequency.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// Equal amplitudes.
    Flat,
    /// Amplitude proportional to frequency (§4.3.1: compensates a −1 slope).
    PropF,
    /// Piecewise factors: every line strictly above `f` Hz is multiplied by `x`, for each
    /// `(f, x)` pair (§3.9.1 uses ×3 above 2 Hz: `gain:2=3`).
    Gain(Vec<(f64, f64)>),
    /// Table of `(freq_hz, amplitude)` points, linearly interpolated; lines outside the table
    /// range are an error.
    Table(Vec<(f64, f64)>),
}

impl Profile {
    /// Parse `flat`, `prop-f` or `gain:F=X[,F=X...]` (a table comes from a CSV file instead).
    ///
    /// # Errors
    /// An unknown profile name, or a `gain:` item that is not `F=X` with a finite frequency and
    /// positive factor.
    pub fn parse(text: &str) -> Result<Profile> {
        match text {
            "flat" => Ok(Profile::Flat),
            "prop-f" => Ok(Profile::PropF),
            _ => {
                let Some(spec) = text.strip_prefix("gain:") else {
                    return Err(Error::usage(format!(
                        "unknown amplitude profile '{text}' (expected flat, prop-f or gain:F=X[,F=X...])"
                    )));
                };
                let pairs =
                    spec.split(',')
                        .map(|p| {
                            let (f, x) = p
                                .split_once('=')
                                .ok_or_else(|| Error::usage(format!("profile item '{p}' is not F=X")))?;
                            let f: f64 = f.trim().parse().map_err(|_| {
                                Error::usage(format!("profile frequency '{f}' is not a number"))
                            })?;
                            let x: f64 = x
                                .trim()
                                .parse()
                                .map_err(|_| Error::usage(format!("profile factor '{x}' is not a number")))?;
                            if !(f.is_finite() && x.is_finite() && x > 0.0) {
                                return Err(Error::usage(format!(
                                    "profile item '{p}' needs a finite frequency and a positive factor"
                                )));
                            }
                            Ok((f, x))
                        })
                        .collect::<Result<Vec<_>>>()?;
                Ok(Profile::Gain(pairs))
            }
        }
    }

    /// Relative amplitudes at the given line frequencies.
    ///
    /// # Errors
    /// A frequency outside the range of a table profile.
    pub fn amplitudes(&self, freqs_hz: &[f64]) -> Result<Vec<f64>> {
        match self {
            Profile::Flat => Ok(vec![1.0; freqs_hz.len()]),
            Profile::PropF => Ok(freqs_hz.to_vec()),
            Profile::Gain(pairs) => Ok(freqs_hz
                .iter()
                .map(|&f| pairs.iter().filter(|(fb, _)| f > *fb).map(|(_, x)| x).product())
                .collect()),
            Profile::Table(points) => freqs_hz.iter().map(|&f| interpolate(points, f)).collect(),
        }
    }
}

fn interpolate(points: &[(f64, f64)], f: f64) -> Result<f64> {
    let (lo, hi) = (points[0].0, points[points.len() - 1].0);
    if f < lo || f > hi {
        return Err(Error::usage(format!(
            "line {} Hz lies outside the amplitude table ({} .. {} Hz)",
            show(f),
            show(lo),
            show(hi)
        )));
    }
    let i = points.partition_point(|p| p.0 < f);
    if i < points.len() && points[i].0 == f {
        return Ok(points[i].1);
    }
    let (f0, a0) = points[i - 1];
    let (f1, a1) = points[i];
    Ok(a0 + (a1 - a0) * (f - f0) / (f1 - f0))
}
