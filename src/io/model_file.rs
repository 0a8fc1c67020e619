//! `frfkit/model@1`: an LTI model as state space, transfer function(s), or both — the
//! interchange format of `fit`, `realize`, `model`, `simulate` and controllers. The body is plain
//! data here; `lti::Model` converts from it and `lti::StateSpace::to_file` to it.

use super::envelope::Body;
use serde::{Deserialize, Serialize};

/// Schema tag of the model format.
pub const MODEL_SCHEMA: &str = "frfkit/model@1";

/// Time domain of a model file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelDomain {
    /// `s`: continuous time (no `dt`).
    Continuous,
    /// `z` with sample time `dt`.
    Discrete,
}

/// The body of `frfkit/model@1`: `state_space`, `transfer_function`, or both (then the state
/// space is the model and the transfer function must agree with it; `fit` writes both for SISO
/// models). `fit` and `realization` carry the diagnostics of the stage that produced the model
/// (`fit::FitReport`, `fit::kung::RealizationReport`), kept here as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// `continuous` or `discrete`.
    pub domain: ModelDomain,
    /// Sample time in seconds (discrete only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Input names (default `u1..`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Output names (default `y1..`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// State-space matrices.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_space: Option<StateSpaceFile>,
    /// Transfer function(s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transfer_function: Option<TransferFunctionFile>,
    /// Diagnostics of `fit` (`fit::FitReport`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<serde_json::Value>,
    /// Diagnostics of `realize` (`fit::kung::RealizationReport`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realization: Option<serde_json::Value>,
    /// How the model was reduced, when it was (`lti::reduce::ReductionFile`: the method, the
    /// orders, the Hankel singular values and the error bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reduction: Option<serde_json::Value>,
    /// How a controller was synthesised (`hinf`: `synth::SynthesisFile` — the problem, γ and
    /// its bracket, the achieved norm, the orders, the truncation bound, the criterion on
    /// measured FRFs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub synthesis: Option<serde_json::Value>,
}

impl Body for ModelFile {
    const SCHEMA: &'static str = MODEL_SCHEMA;
}

/// Matrices as arrays of rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateSpaceFile {
    /// `A`, `n × n`.
    pub a: Vec<Vec<f64>>,
    /// `B`, `n × nu`.
    pub b: Vec<Vec<f64>>,
    /// `C`, `ny × n`.
    pub c: Vec<Vec<f64>>,
    /// `D`, `ny × nu`.
    pub d: Vec<Vec<f64>>,
}

/// Numerator and denominator coefficients in descending powers, either one SISO pair or
/// matrices `[output][input][coefficient]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferFunctionFile {
    /// Numerator(s).
    pub num: Coefficients,
    /// Denominator(s).
    pub den: Coefficients,
}

/// SISO coefficients or a matrix of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Coefficients {
    /// One polynomial.
    Siso(Vec<f64>),
    /// `[output][input][coefficient]`.
    Matrix(Vec<Vec<Vec<f64>>>),
}
