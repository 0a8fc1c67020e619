//! `frfkit/controller@1`: a controller design `K = T_u · diag(C_i) · T_y`, readable and
//! editable (edit a loop's `expr`), as `loopshape --save-controller` writes it and every stage
//! that takes a controller reads it.

use crate::error::{Error, Result};
use crate::io::envelope::{Body, Envelope};
use crate::lti::{Method, MethodKind};
use crate::numerics::linalg::to_rows;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema tag of the controller file.
pub const CONTROLLER_SCHEMA: &str = "frfkit/controller@1";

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
    ///
    /// # Errors
    /// A non-positive rate, or a prewarp frequency for a hold equivalent.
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
    pub fn from_design(d: &super::Design, inputs: Vec<String>, outputs: Vec<String>) -> ControllerFile {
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
    ///
    /// # Errors
    /// Compensator rows that are empty, of unequal length or non-finite, a shape that does not fit
    /// the channels, a loop index outside the structure or given twice, an expression that does not
    /// parse or whose coefficients differ from `num`/`den`/`delay_s`, a bad discretisation or
    /// closing order.
    pub fn to_design(&self) -> Result<super::Design> {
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
            let c =
                Controller::parse(&l.expr).map_err(|e| e.in_file().context(format!("loop {}", l.index)))?;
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
        super::Design::new(loops, tu, ty, discrete, close, 0.0)
    }

    /// Read and check a controller file.
    ///
    /// # Errors
    /// A file that cannot be read, is not `frfkit/controller@1` or describes no valid design
    /// ([`ControllerFile::to_design`]).
    pub fn read(path: &Path) -> Result<ControllerFile> {
        let f = Envelope::<ControllerFile>::read(path)?.body;
        f.to_design().map_err(|e| e.context(path.display()))?;
        Ok(f)
    }
}

impl Body for ControllerFile {
    const SCHEMA: &'static str = CONTROLLER_SCHEMA;
}
