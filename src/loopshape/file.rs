//! The result formats of loop shaping: the analysis (`frfkit/loopshape@1`) and the exported
//! discrete controller (`frfkit/discrete-controller@2`); the editable controller
//! (`frfkit/controller@1`) is [`crate::control::file`].

use crate::control::file::DiscretizationSpec;
use crate::error::Result;
use crate::io::envelope::Body;
use crate::io::model_file::StateSpaceFile;
use crate::lti::{Method, MethodKind};
use crate::numerics::linalg::to_rows;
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
    pub nyquist: super::mimo::NyquistVerdict,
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

/// Schema tag of the exported discrete controller.
pub const DISCRETE_CONTROLLER_SCHEMA: &str = "frfkit/discrete-controller@2";

/// Schema tag of the first version (delays as shift registers inside `state_space` and
/// `sections`), still read.
pub const DISCRETE_CONTROLLER_SCHEMA_V1: &str = "frfkit/discrete-controller@1";

/// One loop of an exported discrete controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteLoopFile {
    /// Loop (1-based).
    pub index: usize,
    /// The continuous expression.
    pub expr: String,
    /// Delay in samples, after the rational part (in version 1: inside `sections` and
    /// `state_space`).
    pub delay_samples: usize,
    /// Cascade of sections `[b0, b1, b2, a0, a1, a2]` (`a0 = 1`), transposed direct form II:
    /// the rational part.
    pub sections: Vec<[f64; 6]>,
    /// The loop's SISO discrete model of the rational part.
    pub state_space: StateSpaceFile,
}

/// The body of `frfkit/discrete-controller@2`: the controller for a real-time target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteControllerFile {
    /// Discretisation and rate.
    pub discretization: DiscretizationSpec,
    /// Sample time in seconds.
    pub dt: f64,
    /// Controller inputs (error signals, one per plant output).
    pub inputs: Vec<String>,
    /// Controller outputs (plant inputs).
    pub outputs: Vec<String>,
    /// `T_u` rows.
    pub tu: Vec<Vec<f64>>,
    /// `T_y` rows.
    pub ty: Vec<Vec<f64>>,
    /// The loops with a controller.
    pub loops: Vec<DiscreteLoopFile>,
    /// The rational part of the whole controller, `e → c`: `blockdiag(C_i)·T_y` for a design of
    /// loops (one output per loop), the controller itself for a full one (version 1: the whole
    /// controller `e → u` with the delays as states).
    pub state_space: StateSpaceFile,
    /// The delay of each output `c` in samples (absent in version 1); then `u = T_u·w` for a
    /// design of loops, `u = w` for a full controller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_delays: Option<Vec<usize>>,
    /// The C files written beside.
    pub c_files: Vec<String>,
}

impl DiscreteControllerFile {
    /// The file form of `dc`.
    ///
    /// # Errors
    /// A whole-controller state space that cannot be formed (see
    /// [`super::export::DiscreteController::delayed`]).
    pub fn new(
        dc: &super::export::DiscreteController,
        inputs: Vec<String>,
        outputs: Vec<String>,
        c_files: Vec<String>,
    ) -> Result<DiscreteControllerFile> {
        let whole = dc.delayed(inputs.clone(), outputs.clone())?;
        Ok(DiscreteControllerFile {
            discretization: DiscretizationSpec::from_method(dc.dt, dc.method),
            dt: dc.dt,
            inputs,
            outputs,
            tu: to_rows(&dc.tu),
            ty: to_rows(&dc.ty),
            loops: dc
                .loops
                .iter()
                .flatten()
                .map(|l| DiscreteLoopFile {
                    index: l.index + 1,
                    expr: l.expr.clone(),
                    delay_samples: l.delay_samples,
                    sections: l.sections.clone(),
                    state_space: l.model.matrices_file(),
                })
                .collect(),
            state_space: whole.rational.matrices_file(),
            output_delays: Some(whole.delays),
            c_files,
        })
    }
}

impl Body for LoopshapeFile {
    const SCHEMA: &'static str = LOOPSHAPE_SCHEMA;
}

impl Body for DiscreteControllerFile {
    const SCHEMA: &'static str = DISCRETE_CONTROLLER_SCHEMA;
}

/// A `frfkit/discrete-controller@1` file, read as [`DiscreteControllerFile`] (no
/// `output_delays`; delays inside the state spaces and sections).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct DiscreteControllerFileV1(pub DiscreteControllerFile);

impl Body for DiscreteControllerFileV1 {
    const SCHEMA: &'static str = DISCRETE_CONTROLLER_SCHEMA_V1;
}
