//! The MIMO controller of the thesis' decoupled designs, `K = T_u · diag(C_1 … C_n) · T_y`
//! (§5.2: pre-compensator, diagonal SISO controllers, post-compensator), or any LTI controller
//! (a full state-space `K`, e.g. from `hinf`), evaluated at a frequency.

use super::controller::{Controller, Evaluation};
use crate::C64;
use crate::error::{Error, Result};
use crate::lti::freqresp::FrequencyEvaluator;
use crate::lti::{Domain, StateSpace};
use nalgebra::DMatrix;

/// `K = T_u · diag(C_1 … C_n) · T_y`; a loop without a controller is open (`C_i = 0`).
#[derive(Debug, Clone)]
pub struct MimoController {
    /// Per loop: the controller and how it is evaluated, or `None` (open).
    pub loops: Vec<Option<(Controller, Evaluation)>>,
    /// Pre-compensator, `nu × n`.
    pub tu: DMatrix<f64>,
    /// Post-compensator, `n × ny`.
    pub ty: DMatrix<f64>,
    /// A full LTI controller `e → u` (`nu × ny`) that replaces the structure (`loops` empty).
    pub full: Option<StateSpace>,
    /// The full controller in Hessenberg form (O(n²) per line instead of an LU).
    evaluator: Option<FrequencyEvaluator>,
}

impl MimoController {
    /// A full LTI controller `e → u`.
    pub fn lti(k: StateSpace) -> Self {
        let (nu, ny) = (k.n_outputs(), k.n_inputs());
        MimoController {
            loops: Vec::new(),
            tu: DMatrix::zeros(nu, 0),
            ty: DMatrix::zeros(0, ny),
            evaluator: Some(FrequencyEvaluator::new(&k)),
            full: Some(k),
        }
    }

    /// Check the shapes: `tu` is `nu × n`, `ty` is `n × ny`, `n = loops.len()`.
    ///
    /// # Errors
    /// `tu` or `ty` not of the sizes the loops need.
    pub fn new(
        loops: Vec<Option<(Controller, Evaluation)>>,
        tu: DMatrix<f64>,
        ty: DMatrix<f64>,
    ) -> Result<Self> {
        let n = loops.len();
        if tu.ncols() != n || ty.nrows() != n {
            return Err(Error::usage(format!(
                "controller structure: T_u is {}×{} and T_y {}×{} for {n} loops",
                tu.nrows(),
                tu.ncols(),
                ty.nrows(),
                ty.ncols()
            )));
        }
        Ok(MimoController { loops, tu, ty, full: None, evaluator: None })
    }

    /// `diag(C_i)` at `f_hz`.
    ///
    /// # Errors
    /// A loop controller that cannot be evaluated at `f_hz`.
    pub fn diagonal_at(&self, f_hz: f64) -> Result<Vec<C64>> {
        self.loops
            .iter()
            .map(|l| match l {
                Some((c, ev)) => ev.at(c, f_hz),
                None => Ok(C64::new(0.0, 0.0)),
            })
            .collect()
    }

    /// `K(f)`, `nu × ny`.
    ///
    /// # Errors
    /// A loop controller that cannot be evaluated at `f_hz`.
    pub fn at(&self, f_hz: f64) -> Result<DMatrix<C64>> {
        if let (Some(k), Some(ev)) = (&self.full, &self.evaluator) {
            return ev
                .at(k.domain.point(f_hz))
                .map_err(|e| e.context(format!("the controller at {f_hz} Hz")));
        }
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(self.diagonal_at(f_hz)?));
        Ok(self.tu.map(|v| C64::new(v, 0.0)) * d * self.ty.map(|v| C64::new(v, 0.0)))
    }

    /// Open-loop unstable poles of the controller (`Re s > 0`, or `|z| > 1` for a discrete full
    /// controller; integrators excluded), summed over the loops: the controller's part of the
    /// Nyquist count's `P`.
    pub fn unstable_poles(&self) -> usize {
        if let Some(k) = &self.full {
            return k
                .poles()
                .iter()
                .filter(|p| match k.domain {
                    Domain::Continuous => p.re > 1e-9 * p.norm().max(1.0),
                    Domain::Discrete { .. } => p.norm() > 1.0 + 1e-9,
                })
                .count();
        }
        self.loops.iter().flatten().map(|(c, _)| c.unstable_poles()).sum()
    }

    /// Poles at `s = 0` summed over the loops' controllers (trailing zero coefficients of the
    /// denominators): the `m` of `det(I + L) ~ c/sᵐ` when `G(0)`, `T_u` and `T_y` are regular.
    pub fn integrators(&self) -> usize {
        if let Some(k) = &self.full {
            return k
                .poles()
                .iter()
                .filter(|p| match k.domain {
                    Domain::Continuous => p.norm() <= 1e-9,
                    Domain::Discrete { .. } => (*p - C64::new(1.0, 0.0)).norm() <= 1e-9,
                })
                .count();
        }
        self.loops.iter().flatten().map(|(c, _)| c.integrators()).sum()
    }
}
