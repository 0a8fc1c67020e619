//! The file form of an exported discrete controller (`frfkit/discrete-controller@2`, and
//! version 1 still read): what `loopshape export` writes beside its C code and every stage that
//! takes a controller reads back ([`super::AnyController`]).

use super::file::DiscretizationSpec;
use crate::error::Result;
use crate::io::envelope::Body;
use crate::io::model_file::StateSpaceFile;
use crate::numerics::linalg::to_rows;
use serde::{Deserialize, Serialize};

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
    /// [`super::discrete::DiscreteController::delayed`]).
    pub fn new(
        dc: &super::discrete::DiscreteController,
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
