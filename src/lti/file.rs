//! Models in and out of their interchange format `frfkit/model@1` ([`crate::io::model_file`]).

use super::{Domain, Rational, StateSpace, TransferFunction, default_names};
use crate::C64;
use crate::error::{Error, Result};
use crate::io::envelope::Envelope;
use crate::io::model_file::{Coefficients, ModelDomain, ModelFile, StateSpaceFile, TransferFunctionFile};
use crate::numerics::linalg::to_rows;
use nalgebra::DMatrix;
use std::path::Path;

/// A model as read: either representation.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    /// State space.
    StateSpace(StateSpace),
    /// Transfer-function matrix.
    TransferFunction(TransferFunction),
}

impl Model {
    /// State-space form (transfer functions are realised, see
    /// [`TransferFunction::to_state_space`]).
    ///
    /// # Errors
    /// When a transfer function cannot be realised.
    pub fn to_state_space(&self) -> Result<StateSpace> {
        match self {
            Model::StateSpace(s) => Ok(s.clone()),
            Model::TransferFunction(t) => t.to_state_space(),
        }
    }

    /// The model a file describes, checked: domain and `dt`, matrix shapes, and — when both
    /// representations are given — that they agree.
    ///
    /// # Errors
    /// Invalid data naming the field at fault.
    pub fn from_file(f: &ModelFile) -> Result<Model> {
        let domain = match (f.domain, f.dt) {
            (ModelDomain::Continuous, None) => Domain::Continuous,
            (ModelDomain::Continuous, Some(_)) => return Err(Error::data("a continuous model has no 'dt'")),
            (ModelDomain::Discrete, Some(dt)) if dt.is_finite() && dt > 0.0 => Domain::Discrete { dt },
            (ModelDomain::Discrete, _) => {
                return Err(Error::data("a discrete model needs a positive 'dt' in seconds"));
            }
        };
        let tf = f.transfer_function.as_ref().map(|tf| transfer_function(f, tf, domain)).transpose()?;
        match (&f.state_space, tf) {
            (Some(ss), tf) => {
                let n = ss.a.len();
                let d = matrix("d", &ss.d, ss.d.len(), None)?;
                let (ny, nu) = (d.nrows(), d.ncols());
                let a = matrix("a", &ss.a, n, Some(n))?;
                let b = matrix("b", &ss.b, n, Some(nu))?;
                let c = matrix("c", &ss.c, ny, Some(n))?;
                let inputs = f.inputs.clone().unwrap_or_else(|| default_names("u", nu));
                let outputs = f.outputs.clone().unwrap_or_else(|| default_names("y", ny));
                let ss = StateSpace::new(a, b, c, d, domain, inputs, outputs)?;
                if let Some(tf) = tf {
                    check_agree(&ss, &tf)?;
                }
                Ok(Model::StateSpace(ss))
            }
            (None, Some(tf)) => Ok(Model::TransferFunction(tf)),
            (None, None) => Err(Error::data("a model needs 'state_space' or 'transfer_function'")),
        }
    }

    /// Read a model file (`-`: standard input); errors name the file.
    ///
    /// # Errors
    /// When the file cannot be read, is not `frfkit/model@1` or describes no valid model.
    pub fn read(path: &Path) -> Result<Model> {
        let f = Envelope::<ModelFile>::read(path)?;
        Model::from_file(&f.body).map_err(|e| e.context(path.display()))
    }
}

impl StateSpace {
    /// Read a model file as state space (transfer functions realised); errors name the file.
    ///
    /// # Errors
    /// As [`Model::read`], and when the transfer function cannot be realised.
    pub fn read(path: &Path) -> Result<StateSpace> {
        Model::read(path)?.to_state_space().map_err(|e| e.context(path.display()))
    }

    /// The matrices as rows.
    pub fn matrices_file(&self) -> StateSpaceFile {
        StateSpaceFile { a: to_rows(&self.a), b: to_rows(&self.b), c: to_rows(&self.c), d: to_rows(&self.d) }
    }

    /// The model as a MATLAB MAT-file (`A`, `B`, `C`, `D`, `Ts`, names; see
    /// [`crate::io::mat::write_state_space_mat`]), for `ss(A, B, C, D, Ts)`.
    ///
    /// # Errors
    /// Names that are not ASCII.
    pub fn to_mat(&self) -> Result<Vec<u8>> {
        crate::io::mat::write_state_space_mat(
            &self.matrices_file(),
            self.domain.dt(),
            &self.inputs,
            &self.outputs,
        )
    }

    /// The file form of the model, with an optional description.
    pub fn to_file(&self, description: Option<String>) -> ModelFile {
        ModelFile {
            domain: match self.domain {
                Domain::Continuous => ModelDomain::Continuous,
                Domain::Discrete { .. } => ModelDomain::Discrete,
            },
            dt: self.domain.dt(),
            inputs: Some(self.inputs.clone()),
            outputs: Some(self.outputs.clone()),
            description,
            state_space: Some(self.matrices_file()),
            transfer_function: None,
            fit: None,
            realization: None,
            reduction: None,
            synthesis: None,
        }
    }
}

impl Rational {
    /// The SISO transfer function `num/den` in file form.
    pub fn to_file(&self) -> TransferFunctionFile {
        TransferFunctionFile {
            num: Coefficients::Siso(self.num.clone()),
            den: Coefficients::Siso(self.den.clone()),
        }
    }
}

/// A state space and a transfer function given for the same model must agree: compared at six
/// points off the stability boundary (`|p| = ω`, angles 15°–165° for s; `|z| = 1.5`) within
/// 1e-6 relative (ample for coefficient round-off, far below any edit).
fn check_agree(ss: &StateSpace, tf: &TransferFunction) -> Result<()> {
    let (ny, nu) = tf.shape();
    if ny != ss.n_outputs() || nu != ss.n_inputs() {
        return Err(Error::data(format!(
            "transfer_function is {ny}×{nu} but state_space is {}×{}",
            ss.n_outputs(),
            ss.n_inputs()
        )));
    }
    let poles = ss.poles();
    let radius = match ss.domain {
        Domain::Continuous => poles.iter().map(|p| p.norm()).fold(1.0, f64::max),
        Domain::Discrete { .. } => 1.5,
    };
    for k in 0..6 {
        let angle = (15.0 + 30.0 * k as f64).to_radians();
        let p = C64::from_polar(radius, angle);
        let a = ss.eval_at(p).ok();
        let b = tf.eval_at(p);
        if let Some(a) = a {
            for (x, y) in a.iter().zip(b.iter()) {
                if !(x.re.is_finite() && x.im.is_finite() && y.re.is_finite() && y.im.is_finite()) {
                    continue;
                }
                if (x - y).norm() > 1e-6 * x.norm().max(y.norm()).max(1e-300) {
                    return Err(Error::data(format!(
                        "transfer_function and state_space describe different models (at p = {p:.3}: {y:.6e} vs {x:.6e})"
                    )));
                }
            }
        }
    }
    Ok(())
}

pub fn matrix(what: &str, rows: &[Vec<f64>], nrows: usize, ncols: Option<usize>) -> Result<DMatrix<f64>> {
    if rows.len() != nrows {
        return Err(Error::data(format!("state_space.{what} has {} rows, expected {nrows}", rows.len())));
    }
    let ncols = ncols.or_else(|| rows.first().map(Vec::len)).unwrap_or(0);
    if let Some(i) = rows.iter().position(|r| r.len() != ncols) {
        return Err(Error::data(format!(
            "state_space.{what}: row {} has {} entries, expected {ncols}",
            i + 1,
            rows[i].len()
        )));
    }
    Ok(DMatrix::from_fn(nrows, ncols, |i, j| rows[i][j]))
}

fn transfer_function(f: &ModelFile, tf: &TransferFunctionFile, domain: Domain) -> Result<TransferFunction> {
    let (num, den) = match (&tf.num, &tf.den) {
        (Coefficients::Siso(n), Coefficients::Siso(d)) => (vec![vec![n.clone()]], vec![vec![d.clone()]]),
        (Coefficients::Matrix(n), Coefficients::Matrix(d)) => (n.clone(), d.clone()),
        _ => {
            return Err(Error::data(
                "transfer_function num and den must both be SISO lists or both matrices",
            ));
        }
    };
    let ny = num.len();
    let nu = num.first().map_or(0, Vec::len);
    if ny == 0 || nu == 0 || den.len() != ny || num.iter().chain(&den).any(|r| r.len() != nu) {
        return Err(Error::data(
            "transfer_function num and den must be matrices of the same shape [output][input]",
        ));
    }
    let elements = (0..ny)
        .map(|i| {
            (0..nu)
                .map(|j| {
                    let empty = if num[i][j].is_empty() { Some("numerator") } else { None };
                    let empty = empty.or(den[i][j].is_empty().then_some("denominator"));
                    let checked = match empty {
                        Some(what) => Err(Error::data(format!(
                            "transfer-function {what} has no coefficient (a zero transfer function is num [0])"
                        ))),
                        None => Rational::new(num[i][j].clone(), den[i][j].clone()),
                    };
                    checked.map_err(|e| {
                        if ny * nu > 1 {
                            e.context(format!("transfer_function element [{}][{}]", i + 1, j + 1))
                        } else {
                            e
                        }
                    })
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<Vec<_>>>()?;
    let inputs = f.inputs.clone().unwrap_or_else(|| default_names("u", nu));
    let outputs = f.outputs.clone().unwrap_or_else(|| default_names("y", ny));
    let tf = TransferFunction { elements, domain, inputs, outputs };
    // validates names and dimensions
    tf.to_state_space()?;
    Ok(tf)
}
