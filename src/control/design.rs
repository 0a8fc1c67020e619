//! A controller design of the thesis' structure: `K = T_u · diag(C_i) · T_y` (§5.2), the
//! discretisation it runs with and the order in which its loops are closed (sequential loop
//! closing, §5.2.5) — or any LTI controller `K` (state space, continuous or discrete, e.g. an
//! H∞ design), which has no loops of its own ([`Design::full`]). Loop shaping analyses it on
//! measured FRFs (`loopshape::design`); an uncertainty check tests it for robust stability.

use super::{Controller, Evaluation, MimoController};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::lti::{DelayedSs, Domain, Method, StateSpace};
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
    /// A full LTI controller `e → u` (`nu × ny`, negative feedback `u = K(r − y)`); then
    /// `loops` is empty and `T_u`, `T_y` have no columns / rows.
    pub full: Option<StateSpace>,
    /// Names of the FRFs it is analysed on, for messages (empty: `FRF 1`, `FRF 2`, …).
    pub frf_names: Vec<String>,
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
        Ok(Design { loops, tu, ty, discrete, close, skew, full: None, frf_names: Vec::new() })
    }

    /// A design of one full LTI controller `e → u` (its own domain: a discrete K is evaluated
    /// at `z = e^{j2πf·dt}`).
    pub fn full(k: StateSpace, skew: f64) -> Design {
        let (nu, ny) = (k.n_outputs(), k.n_inputs());
        Design {
            loops: Vec::new(),
            tu: DMatrix::zeros(nu, 0),
            ty: DMatrix::zeros(0, ny),
            discrete: None,
            close: Vec::new(),
            skew,
            full: Some(k),
            frf_names: Vec::new(),
        }
    }

    /// How messages name FRF `k` (0-based) of an analysis: its file, or `FRF k+1`.
    pub fn frf_label(&self, k: usize) -> String {
        self.frf_names.get(k).cloned().unwrap_or_else(|| format!("FRF {}", k + 1))
    }

    /// The controller's sample time, if it runs discrete.
    pub fn sample_time(&self) -> Option<f64> {
        match &self.full {
            Some(k) => k.domain.dt(),
            None => self.discrete.map(|(dt, _)| dt),
        }
    }

    /// The whole controller `e → u` with its delays kept as delays: the full K, or
    /// `T_u · blockdiag(z^{−k_i} C_i) · T_y` of the loops' realisations (open loops are zero),
    /// continuous, or discretised as the design says ([`DelayedSs`]).
    ///
    /// # Errors
    /// A loop with a delay in a continuous design (give the design a loop rate), a delay that is
    /// not a whole number of samples, or a realisation or discretisation that fails.
    pub fn delayed(&self, inputs: Vec<String>, outputs: Vec<String>) -> Result<DelayedSs> {
        if let Some(k) = &self.full {
            let mut k = k.clone();
            (k.inputs, k.outputs) = (inputs, outputs);
            return Ok(DelayedSs::from_state_space(k));
        }
        let domain = match self.discrete {
            Some((dt, _)) => Domain::Discrete { dt },
            None => Domain::Continuous,
        };
        if self.loops.iter().all(Option::is_none) {
            return Err(Error::usage("the design has no loops"));
        }
        let mut parts = Vec::with_capacity(self.loops.len());
        for (i, c) in self.loops.iter().enumerate() {
            parts.push(match c {
                None => None,
                Some(c) if c.delay_s != 0.0 && self.discrete.is_none() => {
                    return Err(Error::usage(format!(
                        "loop {}: a delay has no continuous state-space model (give the design a loop rate)",
                        i + 1
                    )));
                }
                Some(c) => {
                    let s = c.state_space()?;
                    Some(match self.discrete {
                        None => (s, 0),
                        Some((dt, m)) => (s.c2d(dt, m)?, c.delay_samples(dt, i)?),
                    })
                }
            });
        }
        let loops: Vec<(Option<&StateSpace>, usize)> =
            parts.iter().map(|p| p.as_ref().map_or((None, 0), |(s, d)| (Some(s), *d))).collect();
        DelayedSs::of_loops(&loops, &self.ty, &self.tu, domain, inputs, outputs)
    }

    /// The whole controller `e → u` as one state-space model ([`Design::delayed`] with the
    /// delays realised as shift registers, up to [`crate::lti::delayed::DENSE_DELAY_LIMIT`]
    /// samples).
    ///
    /// # Errors
    /// As [`Design::delayed`], and longer delays.
    pub fn state_space(&self, inputs: Vec<String>, outputs: Vec<String>) -> Result<StateSpace> {
        self.delayed(inputs, outputs)?.to_dense()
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
        if let Some(k) = &self.full {
            return Ok(MimoController::lti(k.clone()));
        }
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
        if let Some(k) = &self.full {
            if k.n_outputs() != nu || k.n_inputs() != ny {
                return Err(Error::data(format!(
                    "the FRF is {ny}×{nu}, the controller maps {} errors to {} inputs",
                    k.n_inputs(),
                    k.n_outputs()
                )));
            }
            if let Some(dt) = k.domain.dt()
                && let Some(bad) = frf.freq_hz.iter().find(|&&f| f * dt > 0.5)
            {
                return Err(Error::usage(format!(
                    "line {bad} Hz lies above the Nyquist frequency of the controller's sample rate"
                )));
            }
            return Ok(());
        }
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
        if self.full.is_some() {
            return Err(Error::usage("loop gains apply to a design of loops, not to a full controller"));
        }
        let loops = self
            .loops
            .iter()
            .zip(gains)
            .map(|(c, &k)| c.as_ref().map(|c| c.scaled(k)).transpose())
            .collect::<Result<_>>()?;
        Ok(Design { loops, ..self.clone() })
    }
}
