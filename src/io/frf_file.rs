//! `frfkit/frf@1`: a frequency response with optional std, coherence and confidence discs —
//! the interchange format every stage reads and writes FRFs in. The body is plain data here;
//! `frf::Frf` converts to and from it (`Frf::to_file`, `Frf::from_file`).

use super::envelope::Body;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Schema tag of the FRF format.
pub const FRF_SCHEMA: &str = "frfkit/frf@1";

/// The body of `frfkit/frf@1`. Response-shaped arrays are `[output][input][frequency]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrfFile {
    /// Input names.
    pub inputs: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Frequencies in Hz.
    pub freq_hz: Vec<f64>,
    /// Real part `[output][input][frequency]`.
    pub re: Vec<Vec<Vec<f64>>>,
    /// Imaginary part, same shape.
    pub im: Vec<Vec<Vec<f64>>>,
    /// Complex standard deviation of the estimate, same shape.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<Vec<Vec<Vec<f64>>>>,
    /// Coherence, same shape.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coherence: Option<Vec<Vec<Vec<f64>>>>,
    /// Degrees of freedom of the noise estimate behind `std`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dof: Option<f64>,
    /// Confidence discs around the response.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confidence: Option<ConfidenceFile>,
    /// Excitation level per input and line with the weak-input mask.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_level: Option<InputLevelFile>,
    /// Operating point.
    #[serde(default)]
    pub operating_point: BTreeMap<String, f64>,
}

impl Body for FrfFile {
    const SCHEMA: &'static str = FRF_SCHEMA;
}

impl FrfFile {
    /// A response alone (`re`, `im` as `outputs × inputs × freq_hz`): no std, coherence,
    /// confidence, excitation level or operating point — an FRF measured elsewhere.
    pub fn response(
        inputs: Vec<String>,
        outputs: Vec<String>,
        freq_hz: Vec<f64>,
        re: Vec<Vec<Vec<f64>>>,
        im: Vec<Vec<Vec<f64>>>,
    ) -> FrfFile {
        FrfFile {
            inputs,
            outputs,
            freq_hz,
            re,
            im,
            std: None,
            coherence: None,
            dof: None,
            confidence: None,
            input_level: None,
            operating_point: BTreeMap::new(),
        }
    }

    /// `re`, `im` and, where present, `std` and `coherence` are `outputs × inputs × freq_hz`
    /// in shape (the writers of other forms check this before indexing).
    ///
    /// # Errors
    /// Any of them of another shape.
    pub fn check_shape(&self) -> crate::error::Result<()> {
        let (ny, nu, nf) = (self.outputs.len(), self.inputs.len(), self.freq_hz.len());
        let shaped = |a: &Vec<Vec<Vec<f64>>>| {
            a.len() == ny && a.iter().all(|r| r.len() == nu && r.iter().all(|c| c.len() == nf))
        };
        let extras = [self.std.as_ref(), self.coherence.as_ref()];
        if !shaped(&self.re) || !shaped(&self.im) || extras.iter().flatten().any(|a| !shaped(a)) {
            return Err(crate::error::Error::data(
                "the FRF's arrays do not have the shape its names and frequencies give",
            ));
        }
        Ok(())
    }
}

/// Excitation level per input and line: `basis` (`strongest`: power relative to the input's
/// strongest bin; `snr`: the input's signal-to-noise ratio), `level_db` and `weak`
/// `[input][frequency]`, and the `threshold_db` below which a line is weak.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputLevelFile {
    /// `strongest` or `snr`.
    pub basis: String,
    /// Threshold in dB.
    pub threshold_db: f64,
    /// Level in dB, `[input][frequency]`.
    pub level_db: Vec<Vec<f64>>,
    /// Weak lines, `[input][frequency]`.
    pub weak: Vec<Vec<bool>>,
}

/// Confidence discs: level and radius `[output][input][frequency]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfidenceFile {
    /// Confidence level in (0, 1).
    pub p: f64,
    /// Disc radius around each response value.
    pub radius: Vec<Vec<Vec<f64>>>,
}
