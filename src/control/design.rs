//! A controller design of the thesis' structure: `K = T_u · diag(C_i) · T_y` (§5.2), the
//! discretisation it runs with and the order in which its loops are closed (sequential loop
//! closing, §5.2.5). Loop shaping analyses it on measured FRFs (`loopshape::design`); an
//! uncertainty check tests it for robust stability.

use super::{Controller, Evaluation, MimoController};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::lti::Method;
use nalgebra::DMatrix;

/// The structure and controllers of a design.
#[derive(Debug, Clone)]
pub struct Design {
    /// Per loop (0-based): its controller, or `None` (open).
    pub loops: Vec<Option<Controller>>,
    /// Pre-compensator `T_u`, `nu × n`.
    pub tu: DMatrix<f64>,
    /// Post-compensator `T_y`, `n × ny`.
    pub ty: DMatrix<f64>,
    /// Loop sample time and discretisation; `None`: continuous evaluation.
    pub discrete: Option<(f64, Method)>,
    /// Sequential closing order (0-based loop indices).
    pub close: Vec<usize>,
    /// Skew of the disk margins.
    pub skew: f64,
}

impl Design {
    /// Check the structure: `tu` is `nu × n`, `ty` is `n × ny`, the closing order names loops
    /// with controllers, once each.
    ///
    /// # Errors
    /// Compensators that do not fit the number of loops, a closing order naming a loop twice or a
    /// loop without a controller, a non-finite skew.
    pub fn new(
        loops: Vec<Option<Controller>>,
        tu: DMatrix<f64>,
        ty: DMatrix<f64>,
        discrete: Option<(f64, Method)>,
        close: Vec<usize>,
        skew: f64,
    ) -> Result<Design> {
        let n = loops.len();
        if tu.ncols() != n || ty.nrows() != n {
            return Err(Error::usage(format!(
                "T_u is {}×{} and T_y {}×{}, but there are {n} loops",
                tu.nrows(),
                tu.ncols(),
                ty.nrows(),
                ty.ncols()
            )));
        }
        for (k, &c) in close.iter().enumerate() {
            if close[..k].contains(&c) {
                return Err(
                    Error::usage(format!("loop {} is twice in the closing order", c + 1)).with_field("close")
                );
            }
            if loops.get(c).is_none_or(Option::is_none) {
                return Err(Error::usage(format!("closing order: loop {} has no controller", c + 1))
                    .with_field("close"));
            }
        }
        if !skew.is_finite() {
            return Err(Error::usage(format!("disk-margin skew {skew} must be finite")));
        }
        Ok(Design { loops, tu, ty, discrete, close, skew })
    }

    /// The loops in analysis order: the closing order, then the other loops with controllers.
    pub fn order(&self) -> Vec<usize> {
        let mut o = self.close.clone();
        o.extend((0..self.loops.len()).filter(|i| self.loops[*i].is_some() && !self.close.contains(i)));
        o
    }

    /// The loops closed while loop `i` is shaped: those before it in the closing order, or all
    /// of the closing order for a loop not in it.
    pub fn closed_before(&self, i: usize) -> Vec<usize> {
        match self.close.iter().position(|&c| c == i) {
            Some(p) => self.close[..p].to_vec(),
            None => self.close.clone(),
        }
    }

    /// The controller with its evaluation (discretised when asked).
    ///
    /// # Errors
    /// A loop controller that cannot be evaluated as asked (see [`Evaluation::new`]).
    pub fn controller(&self) -> Result<MimoController> {
        let loops = self
            .loops
            .iter()
            .enumerate()
            .map(|(i, c)| match c {
                Some(c) => Evaluation::new(c, self.discrete)
                    .map(|e| Some((c.clone(), e)))
                    .map_err(|e| e.context(format!("loop {}", i + 1))),
                None => Ok(None),
            })
            .collect::<Result<_>>()?;
        MimoController::new(loops, self.tu.clone(), self.ty.clone())
    }

    /// Check that `frf` fits the structure and its lines lie below the loop's Nyquist frequency.
    ///
    /// # Errors
    /// An FRF of other dimensions than the structure, or a line above the loop's Nyquist frequency.
    pub fn check(&self, frf: &Frf) -> Result<()> {
        let (ny, nu, _) = frf.shape();
        if self.tu.nrows() != nu || self.ty.ncols() != ny {
            return Err(Error::data(format!(
                "the FRF is {ny}×{nu}, the controller structure needs {}×{}",
                self.ty.ncols(),
                self.tu.nrows()
            )));
        }
        if let Some((dt, _)) = self.discrete
            && let Some(bad) = frf.freq_hz.iter().find(|&&f| f * dt > 0.5)
        {
            return Err(Error::usage(format!(
                "line {bad} Hz lies above the Nyquist frequency of the loop rate"
            )));
        }
        Ok(())
    }

    /// `G_d = T_y G T_u` at line `l` of `frf`.
    pub fn decoupled(&self, frf: &Frf, l: usize) -> DMatrix<C64> {
        let (ny, nu, _) = frf.shape();
        let g = DMatrix::from_fn(ny, nu, |o, j| frf.at(o, j, l));
        self.ty.map(|v| C64::new(v, 0.0)) * g * self.tu.map(|v| C64::new(v, 0.0))
    }

    /// The design with loop `i`'s controller multiplied by `gains[i]` (loops without a
    /// controller ignore their factor).
    ///
    /// # Errors
    /// A non-finite factor.
    pub fn scaled(&self, gains: &[f64]) -> Result<Design> {
        let loops = self
            .loops
            .iter()
            .zip(gains)
            .map(|(c, &k)| c.as_ref().map(|c| c.scaled(k)).transpose())
            .collect::<Result<_>>()?;
        Ok(Design { loops, ..self.clone() })
    }
}
