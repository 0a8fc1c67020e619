//! The result formats of loop shaping: the analysis (`frfkit/loopshape@1`), the editable
//! controller (`frfkit/controller@1`) and the exported discrete controller
//! (`frfkit/discrete-controller@1`).

use crate::error::{Error, Result};
use crate::io::envelope::{Body, Envelope};
use crate::io::model_file::StateSpaceFile;
use crate::lti::{Method, MethodKind};
use crate::numerics::linalg::to_rows;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::path::Path;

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

/// Schema tag of the controller file.
pub const CONTROLLER_SCHEMA: &str = "frfkit/controller@1";
/// Schema tag of the exported discrete controller.
pub const DISCRETE_CONTROLLER_SCHEMA: &str = "frfkit/discrete-controller@1";

/// One loop's controller in a controller file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerLoop {
    /// Loop (1-based).
    pub index: usize,
    /// Block expression (the source of truth).
    pub expr: String,
    /// Its rational part: numerator in descending powers of s (informative, checked on read).
    pub num: Vec<f64>,
    /// Denominator.
    pub den: Vec<f64>,
    /// Delay in seconds.
    pub delay_s: f64,
}

/// A discretisation request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscretizationSpec {
    /// The discretisation.
    pub method: MethodKind,
    /// Loop rate.
    pub fs_hz: f64,
    /// Tustin prewarp frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prewarp_hz: Option<f64>,
}

impl DiscretizationSpec {
    /// From a sample time and method.
    pub fn from_method(dt: f64, m: Method) -> DiscretizationSpec {
        DiscretizationSpec {
            method: m.kind(),
            fs_hz: 1.0 / dt,
            prewarp_hz: match m {
                Method::Tustin { prewarp_hz } => prewarp_hz,
                _ => None,
            },
        }
    }
    /// `(dt, method)`.
    pub fn to_method(&self) -> Result<(f64, Method)> {
        if !(self.fs_hz.is_finite() && self.fs_hz > 0.0) {
            return Err(Error::data(format!("fs_hz {} must be positive", self.fs_hz)));
        }
        let m = Method::of_kind(self.method, self.prewarp_hz)
            .map_err(|_| Error::data("prewarp_hz is for the tustin method"))?;
        Ok((1.0 / self.fs_hz, m))
    }
}

/// The body of `frfkit/controller@1`: `K = T_u · diag(C_i) · T_y`, readable and editable (edit `expr`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Plant inputs (the controller's outputs u).
    pub inputs: Vec<String>,
    /// Plant outputs (the controller's inputs e = r − y).
    pub outputs: Vec<String>,
    /// The loops with a controller (the others are open).
    pub loops: Vec<ControllerLoop>,
    /// `T_u` rows, `nu × n`.
    pub tu: Vec<Vec<f64>>,
    /// `T_y` rows, `n × ny`.
    pub ty: Vec<Vec<f64>>,
    /// Sequential closing order (1-based).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub close: Vec<usize>,
    /// How the controller runs on the target (absent: continuous).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discretization: Option<DiscretizationSpec>,
}

fn matrix_of(name: &str, r: &[Vec<f64>]) -> Result<DMatrix<f64>> {
    let cols = r.first().map_or(0, Vec::len);
    if r.is_empty() || cols == 0 || r.iter().any(|row| row.len() != cols) {
        return Err(Error::data(format!("{name}: rows must be non-empty and of equal length")));
    }
    if r.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::data(format!("{name} has a non-finite entry")));
    }
    Ok(crate::numerics::linalg::from_rows(r))
}

impl ControllerFile {
    /// The file form of `design` for a plant with `inputs`, `outputs`.
    pub fn from_design(
        d: &super::design::Design,
        inputs: Vec<String>,
        outputs: Vec<String>,
    ) -> ControllerFile {
        ControllerFile {
            inputs,
            outputs,
            loops: d
                .loops
                .iter()
                .enumerate()
                .filter_map(|(i, c)| {
                    c.as_ref().map(|c| ControllerLoop {
                        index: i + 1,
                        expr: c.expr.clone(),
                        num: c.tf.num.clone(),
                        den: c.tf.den.clone(),
                        delay_s: c.delay_s,
                    })
                })
                .collect(),
            tu: to_rows(&d.tu),
            ty: to_rows(&d.ty),
            close: d.close.iter().map(|c| c + 1).collect(),
            discretization: d.discrete.map(|(dt, m)| DiscretizationSpec::from_method(dt, m)),
        }
    }

    /// The design it describes (disk skew 0), checked: shapes, loop indices, and that `num`,
    /// `den`, `delay_s` are those of `expr`.
    pub fn to_design(&self) -> Result<super::design::Design> {
        use crate::control::Controller;
        let tu = matrix_of("tu", &self.tu)?;
        let ty = matrix_of("ty", &self.ty)?;
        let n = tu.ncols();
        if tu.nrows() != self.inputs.len() || ty.ncols() != self.outputs.len() || ty.nrows() != n {
            return Err(Error::data(format!(
                "tu is {}×{} and ty {}×{}, for {} inputs and {} outputs",
                tu.nrows(),
                tu.ncols(),
                ty.nrows(),
                ty.ncols(),
                self.inputs.len(),
                self.outputs.len()
            )));
        }
        let mut loops: Vec<Option<Controller>> = vec![None; n];
        for l in &self.loops {
            if l.index == 0 || l.index > n {
                return Err(Error::data(format!("loop {}: the structure has loops 1..{n}", l.index)));
            }
            if loops[l.index - 1].is_some() {
                return Err(Error::data(format!("loop {} is given twice", l.index)));
            }
            let c = Controller::parse(&l.expr).map_err(|e| e.context(format!("loop {}", l.index)))?;
            let close = |a: &[f64], b: &[f64]| {
                let scale = b.iter().map(|v| v.abs()).fold(0.0, f64::max);
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * scale)
            };
            if !close(&l.num, &c.tf.num) || !close(&l.den, &c.tf.den) || (l.delay_s - c.delay_s).abs() > 1e-15
            {
                return Err(Error::data(format!(
                    "loop {}: num/den/delay_s are not those of expr '{}' (edit expr; the coefficients are informative)",
                    l.index, l.expr
                )));
            }
            loops[l.index - 1] = Some(c);
        }
        let discrete = self.discretization.as_ref().map(DiscretizationSpec::to_method).transpose()?;
        let close = self
            .close
            .iter()
            .map(|&c| if c >= 1 { Ok(c - 1) } else { Err(Error::data("close: loops are 1-based")) })
            .collect::<Result<_>>()?;
        super::design::Design::new(loops, tu, ty, discrete, close, 0.0)
    }

    /// Read and check a controller file.
    pub fn read(path: &Path) -> Result<ControllerFile> {
        let f = Envelope::<ControllerFile>::read(path)?.body;
        f.to_design().map_err(|e| e.context(path.display()))?;
        Ok(f)
    }
}

/// One loop of an exported discrete controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteLoopFile {
    /// Loop (1-based).
    pub index: usize,
    /// The continuous expression.
    pub expr: String,
    /// Delay in samples (inside `sections` and `state_space`).
    pub delay_samples: usize,
    /// Cascade of sections `[b0, b1, b2, a0, a1, a2]` (`a0 = 1`), transposed direct form II.
    pub sections: Vec<[f64; 6]>,
    /// The loop's SISO discrete model `e_i → c_i`.
    pub state_space: StateSpaceFile,
}

/// The body of `frfkit/discrete-controller@1`: the controller for a real-time target.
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
    /// The whole MIMO controller `e → u` as one discrete model.
    pub state_space: StateSpaceFile,
    /// The C files written beside.
    pub c_files: Vec<String>,
}

impl DiscreteControllerFile {
    /// The file form of `dc`.
    pub fn new(
        dc: &super::export::DiscreteController,
        inputs: Vec<String>,
        outputs: Vec<String>,
        c_files: Vec<String>,
    ) -> Result<DiscreteControllerFile> {
        let whole = dc.state_space(inputs.clone(), outputs.clone())?;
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
            state_space: whole.matrices_file(),
            c_files,
        })
    }
}

impl Body for LoopshapeFile {
    const SCHEMA: &'static str = LOOPSHAPE_SCHEMA;
}

impl Body for ControllerFile {
    const SCHEMA: &'static str = CONTROLLER_SCHEMA;
}

impl Body for DiscreteControllerFile {
    const SCHEMA: &'static str = DISCRETE_CONTROLLER_SCHEMA;
}
