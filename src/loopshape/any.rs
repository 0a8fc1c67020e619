//! One controller notion: whatever file holds the controller — a design of loops
//! (`frfkit/controller@1`), any LTI model (`frfkit/model@1`: state space or transfer-function
//! matrix, continuous or discrete, e.g. from `hinf`), or an exported discrete controller
//! (`frfkit/discrete-controller@1`, its whole MIMO state space) — it becomes a [`Design`]
//! that every analysis takes.
//!
//! A model@1 controller maps the errors `e = r − y` (one input per plant output, named as the
//! plant outputs or `e_<output>`) to the plant inputs (its outputs), for negative feedback.

use super::file::DiscreteControllerFile;
use crate::control::{ControllerFile, Design};
use crate::error::{Error, Result};
use crate::io::envelope::{Envelope, schema_of};
use crate::io::model_file::ModelFile;
use crate::lti::{Domain, Model, StateSpace};
use std::path::Path;

/// What the file held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// `T_u · diag(C_i) · T_y` of a controller@1 file.
    Loops,
    /// A full LTI controller of a model@1 file.
    Model,
    /// The whole state space of a discrete-controller@1 file.
    Exported,
}

/// A controller read from any of its files.
#[derive(Debug, Clone)]
pub struct AnyController {
    /// The design every analysis takes.
    pub design: Design,
    /// The plant inputs it drives.
    pub inputs: Vec<String>,
    /// The plant outputs it sees.
    pub outputs: Vec<String>,
    /// Which file it came from.
    pub kind: ControllerKind,
}

/// Plant output names from controller input names (`e_y` → `y`).
fn plant_outputs(names: &[String]) -> Vec<String> {
    if names.iter().all(|n| n.starts_with("e_") && n.len() > 2) {
        names.iter().map(|n| n[2..].to_string()).collect()
    } else {
        names.to_vec()
    }
}

impl AnyController {
    /// Read a controller@1, model@1 or discrete-controller@1 file (`-`: standard input).
    ///
    /// # Errors
    /// An unreadable file, another schema (the message lists the three accepted), or a body
    /// that is not a valid controller; errors name the file.
    pub fn read(path: &Path) -> Result<AnyController> {
        let bytes = crate::io::read_bytes(path)?;
        let at = |e: Error| e.context(path.display());
        match schema_of(&bytes).as_deref() {
            Some(crate::control::file::CONTROLLER_SCHEMA) => {
                let f = Envelope::<ControllerFile>::parse(&bytes).map_err(at)?.body;
                let design = f.to_design().map_err(at)?;
                Ok(AnyController {
                    design,
                    inputs: f.inputs,
                    outputs: f.outputs,
                    kind: ControllerKind::Loops,
                })
            }
            Some(crate::io::model_file::MODEL_SCHEMA) => {
                let f = Envelope::<ModelFile>::parse(&bytes).map_err(at)?.body;
                let k = Model::from_file(&f).and_then(|m| m.to_state_space()).map_err(at)?;
                let (inputs, outputs) = (k.outputs.clone(), plant_outputs(&k.inputs));
                Ok(AnyController {
                    design: Design::full(k, 0.0),
                    inputs,
                    outputs,
                    kind: ControllerKind::Model,
                })
            }
            Some(super::file::DISCRETE_CONTROLLER_SCHEMA) => {
                let f = Envelope::<DiscreteControllerFile>::parse(&bytes).map_err(at)?.body;
                let m = ModelFile {
                    domain: crate::io::model_file::ModelDomain::Discrete,
                    dt: Some(f.dt),
                    inputs: Some(f.inputs.clone()),
                    outputs: Some(f.outputs.clone()),
                    state_space: Some(f.state_space.clone()),
                    transfer_function: None,
                    description: None,
                    fit: None,
                    realization: None,
                    reduction: None,
                };
                let k = Model::from_file(&m).and_then(|m| m.to_state_space()).map_err(at)?;
                if k.domain != (Domain::Discrete { dt: f.dt }) {
                    return Err(at(Error::data("the exported controller is not discrete")));
                }
                let outputs = plant_outputs(&f.inputs);
                Ok(AnyController {
                    design: Design::full(k, 0.0),
                    inputs: f.outputs,
                    outputs,
                    kind: ControllerKind::Exported,
                })
            }
            other => Err(at(Error::data(format!(
                "expected a controller (schema frfkit/controller@1, frfkit/model@1 or frfkit/discrete-controller@1), found {}",
                other.map_or_else(|| "no schema tag".to_string(), |s| format!("schema {s}"))
            )))),
        }
    }

    /// The design for a plant with these channels, evaluated at loop rate `fs` when given: a
    /// design of loops is discretised by `method` at `fs`, a continuous full controller is mapped
    /// to discrete time by `method` at `fs` (a discrete one keeps its own rate); `skew` is the
    /// disk margins' skew. `name` names the file in errors.
    ///
    /// # Errors
    /// A controller for other channels, a non-positive `fs`, and what the discretisation refuses.
    pub fn design_on(
        &self,
        name: &str,
        inputs: &[String],
        outputs: &[String],
        fs: Option<f64>,
        method: crate::lti::Method,
        skew: f64,
    ) -> Result<Design> {
        if self.inputs != inputs || self.outputs != outputs {
            return Err(Error::data(format!(
                "{name}: the controller is for inputs {:?} and outputs {:?}, the FRFs have {inputs:?} and {outputs:?}",
                self.inputs, self.outputs
            )));
        }
        let dt = match fs {
            Some(fs) if fs > 0.0 && fs.is_finite() => Some(1.0 / fs),
            Some(fs) => {
                return Err(Error::usage(format!("--fs {fs} must be a positive loop rate")).with_field("fs"));
            }
            None => None,
        };
        let mut d = self.design.clone();
        match (&mut d.full, dt) {
            (Some(k), Some(dt)) if k.domain == Domain::Continuous => {
                let (inputs, outputs) = (k.inputs.clone(), k.outputs.clone());
                *k = k.c2d(dt, method).map_err(|e| e.context(name))?;
                (k.inputs, k.outputs) = (inputs, outputs);
            }
            (None, Some(dt)) => d.discrete = Some((dt, method)),
            _ => {}
        }
        d.skew = skew;
        Ok(d)
    }

    /// The whole controller `e → u` as one state-space model (see [`Design::state_space`]).
    ///
    /// # Errors
    /// As [`Design::state_space`].
    pub fn state_space(&self) -> Result<StateSpace> {
        self.design.state_space(self.outputs.iter().map(|o| format!("e_{o}")).collect(), self.inputs.clone())
    }
}
