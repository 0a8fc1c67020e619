//! One controller notion: whatever file holds the controller — a design of loops
//! (`frfkit/controller@1`), any LTI model (`frfkit/model@1`: state space or transfer-function
//! matrix, continuous or discrete, e.g. from `hinf`), or an exported discrete controller
//! (`frfkit/discrete-controller@2` or `@1`: its loops, rebuilt from their expressions and cross-checked, or its full state space) — it becomes a [`Design`]
//! that every analysis takes.
//!
//! A model@1 controller maps the errors `e = r − y` (one input per plant output, named as the
//! plant outputs or `e_<output>`) to the plant inputs (its outputs), for negative feedback.

use super::discrete_file::DiscreteControllerFile;
use super::{ControllerFile, Design};
use crate::C64;
use crate::error::{Error, Result};
use crate::io::envelope::{Envelope, schema_of};
use crate::io::model_file::ModelFile;
use crate::io::model_file::StateSpaceFile;
use crate::lti::{DelayedSs, Domain, Model, StateSpace};
use nalgebra::DMatrix;
use std::path::Path;

/// What the file held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// `T_u · diag(C_i) · T_y` of a controller@1 file.
    Loops,
    /// A full LTI controller of a model@1 file.
    Model,
    /// A discrete-controller file (its loops, or its full state space).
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
    /// Read a controller@1, model@1 or discrete-controller@2 (or @1) file (`-`: standard input).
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
            Some(
                v @ (super::discrete_file::DISCRETE_CONTROLLER_SCHEMA
                | super::discrete_file::DISCRETE_CONTROLLER_SCHEMA_V1),
            ) => {
                let v1 = v == super::discrete_file::DISCRETE_CONTROLLER_SCHEMA_V1;
                let f = if v1 {
                    Envelope::<super::discrete_file::DiscreteControllerFileV1>::parse(&bytes)
                        .map_err(at)?
                        .body
                        .0
                } else {
                    Envelope::<DiscreteControllerFile>::parse(&bytes).map_err(at)?.body
                };
                let design = exported_design(&f, v1).map_err(at)?;
                let outputs = plant_outputs(&f.inputs);
                Ok(AnyController { design, inputs: f.outputs, outputs, kind: ControllerKind::Exported })
            }
            other => Err(at(Error::data(format!(
                "expected a controller (schema frfkit/controller@1, frfkit/model@1 or frfkit/discrete-controller@2), found {}",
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
                return Err(Error::usage(format!("the loop rate {fs} Hz must be positive")).with_field("fs"));
            }
            None => None,
        };
        let mut d = self.design.clone();
        // a discrete controller (exported, or a discrete model) runs at its own rate only
        let own = match (&d.full, d.discrete) {
            (Some(k), _) => k.domain.dt(),
            (None, Some((dt, _))) if self.kind == ControllerKind::Exported => Some(dt),
            _ => None,
        };
        if let (Some(own), Some(dt)) = (own, dt)
            && ((own - dt) / own).abs() > 1e-9
        {
            return Err(Error::usage(format!(
                "{name}: the controller runs at {} Hz, not at the loop rate {} Hz; export or discretise it at that rate",
                1.0 / own,
                1.0 / dt
            ))
            .with_field("fs"));
        }
        match (&mut d.full, dt) {
            (Some(k), Some(dt)) if k.domain == Domain::Continuous => {
                let (inputs, outputs) = (k.inputs.clone(), k.outputs.clone());
                *k = k.c2d(dt, method).map_err(|e| e.context(name))?;
                (k.inputs, k.outputs) = (inputs, outputs);
            }
            (None, Some(dt)) if own.is_none() => d.discrete = Some((dt, method)),
            _ => {}
        }
        d.skew = skew;
        Ok(d)
    }

    /// The whole controller `e → u`, its delays kept as delays (see [`Design::delayed`]).
    ///
    /// # Errors
    /// As [`Design::delayed`].
    pub fn delayed(&self) -> Result<DelayedSs> {
        self.design.delayed(self.outputs.iter().map(|o| format!("e_{o}")).collect(), self.inputs.clone())
    }

    /// The whole controller `e → u` as one state-space model (see [`Design::state_space`]).
    ///
    /// # Errors
    /// As [`Design::state_space`].
    pub fn state_space(&self) -> Result<StateSpace> {
        self.design.state_space(self.outputs.iter().map(|o| format!("e_{o}")).collect(), self.inputs.clone())
    }
}

/// `f` as a discrete model at `dt` (errors name `what`).
fn matrices(f: &StateSpaceFile, dt: f64, what: &str) -> Result<StateSpace> {
    let m = ModelFile {
        domain: crate::io::model_file::ModelDomain::Discrete,
        dt: Some(dt),
        inputs: None,
        outputs: None,
        state_space: Some(f.clone()),
        transfer_function: None,
        description: None,
        fit: None,
        realization: None,
        reduction: None,
        synthesis: None,
    };
    Model::from_file(&m).and_then(|m| m.to_state_space()).map_err(|e| e.context(what))
}

/// Lines at which an exported controller is checked against its expressions: 16 between 0 and
/// the Nyquist frequency (away from both ends, where integrators and Tustin zeros sit).
fn check_lines(dt: f64) -> Vec<f64> {
    (0..16).map(|j| (j as f64 + 0.5) / 16.0 * 0.5 / dt).collect()
}

/// The largest difference of `got` from `want` over the lines, relative to the largest `want`,
/// and where.
fn worst(got: &[DMatrix<C64>], want: &[DMatrix<C64>], lines: &[f64]) -> (f64, f64) {
    let scale = want.iter().map(|w| w.norm()).fold(f64::MIN_POSITIVE, f64::max);
    got.iter()
        .zip(want)
        .zip(lines)
        .map(|((g, w), &f)| ((g - w).norm() / scale, f))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 || b.0.is_nan() { b } else { a })
}

/// Tolerance of the cross-check of an exported controller against its expressions.
pub const EXPORT_CHECK_TOL: f64 = 1e-9;

/// The design an exported controller holds, cross-checked: a design of loops is rebuilt from
/// its expressions, compensators and discretisation, and its sections, loop state spaces,
/// delays and whole controller must respond as the rebuilt ones at 16 lines to
/// [`EXPORT_CHECK_TOL`] (relative to the largest response); a full controller is its state
/// space. `v1`: a `discrete-controller@1` file (delays as states).
fn exported_design(f: &DiscreteControllerFile, v1: bool) -> Result<Design> {
    let (dt, method) = f.discretization.to_method()?;
    if !(f.dt > 0.0 && ((f.dt - dt) / dt).abs() <= 1e-9) {
        return Err(Error::data(format!(
            "dt = {} s disagrees with discretization.fs_hz = {} Hz",
            f.dt, f.discretization.fs_hz
        )));
    }
    let lines = check_lines(dt);
    let z = |fh: f64| Domain::Discrete { dt }.point(fh);
    let fr = |m: &StateSpace| m.frequency_response(&lines);
    let whole = matrices(&f.state_space, dt, "state_space")?;
    let delays = f.output_delays.clone();
    if f.loops.is_empty() {
        let nu = whole.n_outputs();
        if f.ty.iter().any(|r| !r.is_empty()) || f.tu.iter().any(|r| !r.is_empty()) {
            return Err(Error::data("a full controller (no loops) has empty tu and ty"));
        }
        match delays {
            Some(d) if d.len() == nu && d.iter().all(|&k| k == 0) => {}
            None if v1 => {}
            _ => return Err(Error::data(format!("a full controller has output_delays of {nu} zeros"))),
        }
        let k = StateSpace::new(
            whole.a,
            whole.b,
            whole.c,
            whole.d,
            whole.domain,
            f.inputs.clone(),
            f.outputs.clone(),
        )?;
        return Ok(Design::full(k, 0.0));
    }
    let ty = rows(&f.ty, "ty")?;
    let tu = rows(&f.tu, "tu")?;
    let n = ty.nrows();
    if tu.ncols() != n || ty.ncols() != f.inputs.len() || tu.nrows() != f.outputs.len() {
        return Err(Error::data(format!(
            "tu is {}×{} and ty {}×{} for {} inputs and {} outputs",
            tu.nrows(),
            tu.ncols(),
            ty.nrows(),
            ty.ncols(),
            f.inputs.len(),
            f.outputs.len()
        )));
    }
    let mut loops = vec![None; n];
    for l in &f.loops {
        if !(1..=n).contains(&l.index) || loops[l.index - 1].is_some() {
            return Err(Error::data(format!("loop index {} is not one of 1..={n} or repeats", l.index)));
        }
        let c =
            crate::control::Controller::parse(&l.expr).map_err(|e| e.context(format!("loop {}", l.index)))?;
        loops[l.index - 1] = Some(c);
    }
    let design = Design::new(loops, tu, ty, Some((dt, method)), vec![], 0.0)?;
    let dc = super::discrete::DiscreteController::new(&design, dt, method)?;
    for l in &f.loops {
        let at = |what: &str| format!("loop {} ('{}'): {what}", l.index, l.expr);
        let r = dc.loops[l.index - 1].as_ref().expect("a loop with a controller");
        if l.delay_samples != r.delay_samples {
            return Err(Error::data(at(&format!(
                "delay_samples is {}, the expression's delay is {} samples",
                l.delay_samples, r.delay_samples
            ))));
        }
        let delay = |m: Vec<DMatrix<C64>>| -> Vec<DMatrix<C64>> {
            if !v1 {
                return m;
            }
            m.into_iter().zip(&lines).map(|(m, &fh)| m * z(fh).powi(-(r.delay_samples as i32))).collect()
        };
        let sec = |s: &[[f64; 6]]| -> Vec<DMatrix<C64>> {
            lines
                .iter()
                .map(|&fh| DMatrix::from_element(1, 1, super::discrete::sections_at(s, z(fh))))
                .collect()
        };
        let want = delay(sec(&r.sections));
        let (e, fh) = worst(&sec(&l.sections), &want, &lines);
        if e.is_nan() || e > EXPORT_CHECK_TOL {
            return Err(Error::data(at(&format!(
                "its sections differ from the expression's by {} (relative) at {fh} Hz: the file was edited; export it again",
                crate::error::show_rounded(e, 2)
            ))));
        }
        let ss = matrices(&l.state_space, dt, &at("state_space"))?;
        let want = delay(fr(&r.model)?);
        let (e, fh) = worst(&fr(&ss)?, &want, &lines);
        if e.is_nan() || e > EXPORT_CHECK_TOL {
            return Err(Error::data(at(&format!(
                "its state_space differs from the expression's by {} (relative) at {fh} Hz: the file was edited; export it again",
                crate::error::show_rounded(e, 2)
            ))));
        }
    }
    let rebuilt = dc.delayed(f.inputs.clone(), f.outputs.clone())?.frequency_response(&lines)?;
    let got = if v1 {
        fr(&whole)?
    } else {
        let d = delays.ok_or_else(|| Error::data("output_delays is missing"))?;
        DelayedSs::new(whole, d, design.tu.clone(), f.outputs.clone())?.frequency_response(&lines)?
    };
    let (e, fh) = worst(&got, &rebuilt, &lines);
    if e.is_nan() || e > EXPORT_CHECK_TOL {
        return Err(Error::data(format!(
            "the whole controller (state_space{}) differs from its loops by {} (relative) at {fh} Hz: the file was edited; export it again",
            if v1 { "" } else { ", output_delays" },
            crate::error::show_rounded(e, 2)
        )));
    }
    Ok(design)
}

/// Rows of equal length as a matrix (errors name `what`).
fn rows(r: &[Vec<f64>], what: &str) -> Result<DMatrix<f64>> {
    let c = r.first().map_or(0, Vec::len);
    if r.iter().any(|x| x.len() != c) {
        return Err(Error::data(format!("{what}: rows of different lengths")));
    }
    if r.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::data(format!("{what}: a non-finite entry")));
    }
    Ok(DMatrix::from_fn(r.len(), c, |i, j| r[i][j]))
}
