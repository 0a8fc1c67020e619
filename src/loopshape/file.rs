//! The result format of loop shaping: the analysis (`frfkit/loopshape@1`). The editable
//! controller (`frfkit/controller@1`) is [`crate::control::file`], the exported discrete
//! controller (`frfkit/discrete-controller@2`) [`crate::control::discrete_file`].

use crate::io::envelope::Body;
use crate::lti::{Method, MethodKind};
use serde::{Deserialize, Serialize};

/// How a design's controllers were evaluated on the FRFs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EvaluationKind {
    /// `C(s)` at `s = jω`.
    Continuous,
    /// Zero-order-hold equivalent at `z = e^{jωT}`.
    Zoh,
    /// First-order-hold equivalent.
    Foh,
    /// Tustin (bilinear) equivalent.
    Tustin,
}

impl EvaluationKind {
    /// Continuous, or the kind of the discretisation.
    pub fn of(discrete: Option<(f64, Method)>) -> EvaluationKind {
        match discrete.map(|(_, m)| m.kind()) {
            None => EvaluationKind::Continuous,
            Some(MethodKind::Zoh) => EvaluationKind::Zoh,
            Some(MethodKind::Foh) => EvaluationKind::Foh,
            Some(MethodKind::Tustin) => EvaluationKind::Tustin,
        }
    }
}

/// Schema tag of the loop-shaping analysis file.
pub const LOOPSHAPE_SCHEMA: &str = "frfkit/loopshape@1";

/// The body of `frfkit/loopshape@1`: margins of every loop on every FRF and the worst case, the loop-at-a-time
/// and full closed-loop analysis, and optionally the time domain on a model and the gain tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopshapeFile {
    /// The FRF files, in order.
    pub frfs: Vec<String>,
    /// The decoupling file whose `T_u`, `T_y` surround the diagonal controller, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decoupling: Option<String>,
    /// The controller file the design was read from, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
    /// How the controllers were evaluated: continuous, or discretised at `fs_hz`.
    pub evaluation: EvaluationKind,
    /// Loop rate of a discrete evaluation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fs_hz: Option<f64>,
    /// Skew σ of the disk margins.
    pub skew: f64,
    /// One entry per loop with a controller, in closing order (sequential loop closing).
    pub loops: Vec<LoopResult>,
    /// n > 1: every loop broken with all other loops closed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loop_at_a_time: Vec<LoopResult>,
    /// The full closed loop per FRF.
    pub closed_loop: Vec<ClosedLoopResult>,
    /// Step responses on the nominal model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_domain: Option<TimeDomainResult>,
    /// Gain tuning (eq. 5.15).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tuning: Option<TuningResult>,
    /// With `--uncertainty`: robust stability of the design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<crate::uncertainty::file::RobustCheck>,
    /// With `--compare`: every other controller analysed on the same FRFs, model and
    /// uncertainty (thesis §5.4).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub compared: Vec<ComparedResult>,
}

/// How the design is named beside `--compare` controllers (tables, figures, step CSV columns):
/// its controller file's name, or `design` when it was given as loops.
pub fn compared_label(controller: Option<&str>) -> String {
    controller.map_or("design".to_string(), crate::io::names::file_name)
}

/// Another controller analysed beside the design (`--compare`, thesis §5.4): the analyses
/// that do not depend on how the controller was built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparedResult {
    /// The controller file.
    pub controller: String,
    /// Its loops' margins: per loop of a design of loops (in its closing order), at the plant
    /// inputs for a full controller.
    pub loops: Vec<LoopResult>,
    /// The full closed loop per FRF.
    pub closed_loop: Vec<ClosedLoopResult>,
    /// With a model: the step-response figures `[output][reference]` (the responses are in the
    /// design's step CSV, labelled by the file name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_metrics: Option<Vec<Vec<super::time::StepMetrics>>>,
    /// With a model: the largest `|z|` of its closed loop's poles on it (`< 1`: stable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pole_abs: Option<f64>,
    /// With an uncertainty model: its robust stability.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<crate::uncertainty::file::RobustCheck>,
}

/// One loop: its controller, the margins per FRF and the worst case over them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopResult {
    /// Loop index (1-based): the diagonal element of `T_y·G·T_u` it closes.
    pub index: usize,
    /// The controller expression.
    pub controller: String,
    /// Loops closed while this one is analysed: the loop sees the equivalent plant of
    /// eq. (5.13) with these closed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub closed_before: Vec<usize>,
    /// Margins per FRF, in the order of `frfs`.
    pub per_frf: Vec<super::margins::Margins>,
    /// The worst case over the FRFs.
    pub worst: super::margins::WorstCase,
    /// With `--intervals`: per FRF, the margins' intervals from its std (null without std).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub intervals: Vec<Option<super::design::MarginIntervals>>,
}

/// The closed loop with every loop closed, on one FRF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosedLoopResult {
    /// The FRF file.
    pub frf: String,
    /// Generalised Nyquist verdict.
    pub nyquist: crate::control::nyquist::NyquistVerdict,
    /// Peak singular values of S, T, KS, SG.
    pub peaks: super::design::ClosedLoopPeaks,
    /// Peak `|T_ij|` per element, `[output][reference]`.
    pub t_peaks: Vec<Vec<super::margins::Peak>>,
}

/// The closed-loop step-response matrix on a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeDomainResult {
    /// The model file.
    pub model: String,
    /// Sample rate of the simulation (the model's, or `fs_hz`).
    pub fs_hz: f64,
    /// Discretisation of the controllers.
    pub method: MethodKind,
    /// Samples per step.
    pub samples: usize,
    /// The step responses (CSV) written beside.
    pub csv: String,
    /// Figures per element `[output][reference]`.
    pub metrics: Vec<Vec<super::time::StepMetrics>>,
    /// Largest `|z|` of the closed loop's poles on the model (`< 1`: stable; absent in files
    /// written before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pole_abs: Option<f64>,
    /// Eq. (5.15) with the given weights, when tuning.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
}

/// Gain tuning by eq. (5.15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuningResult {
    /// Weights, row-major over the step matrix (diagonal: 2-norm, off-diagonal: ∞-norm).
    pub weights: Vec<f64>,
    /// Required worst-case phase margin in degrees (constraint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_pm_deg: Option<f64>,
    /// Allowed worst-case ‖S‖∞ in dB (constraint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_ms_db: Option<f64>,
    /// Factor per loop on the given controller.
    pub gains: Vec<f64>,
    /// The tuned controllers.
    pub controllers: Vec<Option<String>>,
    /// Cost of the given controllers.
    pub cost_start: f64,
    /// Cost of the tuned ones.
    pub cost: f64,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Step figures of the tuned loop.
    pub metrics: Vec<Vec<super::time::StepMetrics>>,
    /// Margins of the tuned loops at every operating point.
    pub loops: Vec<LoopResult>,
    /// Margin requirements the optimum violates, per loop and FRF.
    pub violations: Vec<String>,
}

impl Body for LoopshapeFile {
    const SCHEMA: &'static str = LOOPSHAPE_SCHEMA;
}
