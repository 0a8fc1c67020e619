//! Time domain on a nominal model (thesis §5.2.5, Figure 5.6, eq. 5.15): the closed loop
//! `r → y` of a discrete plant and a discrete controller, its step-response matrix with rise
//! time, overshoot and interaction per element, and the gain tuning of eq. (5.15).
//!
//! The loop itself is [`StateSpace::feedback`].

use crate::control::Design;
use crate::control::DiscreteController;
use crate::error::{Error, Result};
use crate::lti::delayed::DENSE_DELAY_LIMIT;
use crate::lti::{DelayedRun, DelayedSs, Domain, Method, StateSpace};
use crate::numerics::optim::nelder_mead;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Step-response figures of one element `y_i` for a unit step on `r_j`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepMetrics {
    /// Value at the end of the horizon.
    pub final_value: f64,
    /// Largest `|y|` and when.
    pub peak: f64,
    /// Time of the peak in s.
    pub peak_time_s: f64,
    /// Diagonal: 10 % → 90 % of the final value, in s (absent if not reached).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rise_time_s: Option<f64>,
    /// Diagonal: `(max y − y_final)/y_final` in %.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overshoot_pct: Option<f64>,
    /// Diagonal: last time outside ±2 % of the final value, in s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling_time_s: Option<f64>,
    /// `‖e‖₂ = (Σ e² T)^½` with `e = δ_ij − y` (eq. 5.15's 2-norm).
    pub error_2norm: f64,
    /// `‖e‖∞ = max |δ_ij − y|`.
    pub error_inf: f64,
}

/// The closed-loop step-response matrix.
#[derive(Debug, Clone)]
pub struct StepMatrix {
    /// Sample time in s.
    pub dt: f64,
    /// `y[i][j][k]`: output `i` at sample `k` for a unit step on reference `j`.
    pub y: Vec<Vec<Vec<f64>>>,
    /// Figures per element `[i][j]`.
    pub metrics: Vec<Vec<StepMetrics>>,
}

fn metrics(y: &[f64], dt: f64, diagonal: bool) -> StepMetrics {
    let target = if diagonal { 1.0 } else { 0.0 };
    let final_value = *y.last().expect("samples");
    let (kp, peak) =
        y.iter().map(|v| v.abs()).enumerate().fold((0, 0.0), |a, (k, v)| if v > a.1 { (k, v) } else { a });
    let e2 = (y.iter().map(|v| (target - v).powi(2)).sum::<f64>() * dt).sqrt();
    let einf = y.iter().map(|v| (target - v).abs()).fold(0.0, f64::max);
    let (mut rise, mut over, mut settle) = (None, None, None);
    if diagonal && final_value.abs() > 0.0 {
        let cross = |level: f64| y.iter().position(|v| v / final_value >= level);
        if let (Some(a), Some(b)) = (cross(0.1), cross(0.9)) {
            // linear interpolation between samples for both crossings
            let at = |k: usize, level: f64| {
                if k == 0 {
                    0.0
                } else {
                    let (y0, y1) = (y[k - 1] / final_value, y[k] / final_value);
                    ((k - 1) as f64 + (level - y0) / (y1 - y0)) * dt
                }
            };
            rise = Some(at(b, 0.9) - at(a, 0.1));
        }
        let max = y.iter().copied().fold(f64::MIN, f64::max) / final_value;
        over = Some(((max - 1.0) * 100.0).max(0.0));
        settle = Some(
            y.iter().rposition(|v| (v / final_value - 1.0).abs() > 0.02).map_or(0.0, |k| (k + 1) as f64 * dt),
        );
    }
    StepMetrics {
        final_value,
        peak,
        peak_time_s: kp as f64 * dt,
        rise_time_s: rise,
        overshoot_pct: over,
        settling_time_s: settle,
        error_2norm: e2,
        error_inf: einf,
    }
}

/// The step-response matrix of the closed loop `cl` over `samples` samples.
///
/// # Errors
/// A continuous closed loop, or fewer than 2 samples.
pub fn step_matrix(cl: &StateSpace, samples: usize) -> Result<StepMatrix> {
    let Domain::Discrete { dt } = cl.domain else {
        return Err(Error::usage("the step-response matrix needs a discrete closed loop"));
    };
    if samples < 2 {
        return Err(Error::usage("the step response needs two or more samples"));
    }
    let s = cl.step_response(samples);
    let (ny, nr) = (cl.n_outputs(), cl.n_inputs());
    let y: Vec<Vec<Vec<f64>>> =
        (0..ny).map(|i| (0..nr).map(|j| s.iter().map(|m| m[(i, j)]).collect()).collect()).collect();
    let metrics = (0..ny).map(|i| (0..nr).map(|j| metrics(&y[i][j], dt, i == j)).collect()).collect();
    Ok(StepMatrix { dt, y, metrics })
}

/// Eq. (5.15) generalised to `n × n`: `Σ_ij w_ij·‖e_ij‖`, the 2-norm on the diagonal (speed and
/// overshoot together) and the ∞-norm off it (the worst interaction); `w` row-major, `n²` long.
pub fn tuning_cost(m: &StepMatrix, w: &[f64]) -> f64 {
    let n = m.metrics.len();
    let mut j = 0.0;
    for (i, row) in m.metrics.iter().enumerate() {
        for (k, e) in row.iter().enumerate() {
            j += w[i * n + k] * if i == k { e.error_2norm } else { e.error_inf };
        }
    }
    j
}

/// The discrete plant for the time domain: `model` itself if discrete (its sample time must
/// equal `dt` when given), else its ZOH discretisation at `dt`.
///
/// # Errors
/// A model whose sample time differs from the loop's, or a continuous one without a loop rate.
pub fn discrete_plant(model: &StateSpace, dt: Option<f64>) -> Result<StateSpace> {
    match (model.domain, dt) {
        (Domain::Discrete { dt: m }, Some(d)) if ((m - d) / m).abs() > 1e-9 => Err(Error::usage(format!(
            "the model is sampled at {} Hz but the loop rate is {} Hz",
            1.0 / m,
            1.0 / d
        ))),
        (Domain::Discrete { .. }, _) => Ok(model.clone()),
        (Domain::Continuous, Some(d)) => model.c2d_zoh(d),
        (Domain::Continuous, None) => {
            Err(Error::usage("a continuous model needs a loop rate for the time domain").with_field("fs"))
        }
    }
}

/// The closed loop `r → y` of a discrete plant and a controller whose delays stay delays: one
/// state-space model while the delays are short ([`DENSE_DELAY_LIMIT`] samples; the shift
/// register realised, eigenvalues available), else the plant and the controller stepped side by
/// side with ring buffers, stability from the Nyquist count on the unit circle
/// ([`crate::control::nyquist::discrete_loop_verdict`]).
#[derive(Debug, Clone)]
pub struct TimeLoop {
    plant: StateSpace,
    ctrl: DelayedSs,
    dense: Option<StateSpace>,
}

/// Where [`TimeLoop::stability`] gets its answer.
#[derive(Debug, Clone)]
pub enum LoopStability {
    /// The largest closed-loop pole magnitude.
    Poles(f64),
    /// The Nyquist count (delays too long to realise).
    Nyquist(crate::control::nyquist::NyquistVerdict),
}

impl LoopStability {
    /// `true` unless shown stable.
    pub fn unstable(&self) -> bool {
        match self {
            LoopStability::Poles(r) => *r >= 1.0,
            LoopStability::Nyquist(v) => !v.stable,
        }
    }
}

impl TimeLoop {
    /// Close the loop `u = K(r − y)`.
    ///
    /// # Errors
    /// A continuous plant; as [`StateSpace::feedback`].
    pub fn new(plant: &StateSpace, ctrl: DelayedSs) -> Result<TimeLoop> {
        if !matches!(plant.domain, Domain::Discrete { .. }) {
            return Err(Error::usage("the time-domain loop needs a discrete plant and controller"));
        }
        let dense = if ctrl.total_delay() <= DENSE_DELAY_LIMIT {
            Some(plant.feedback(&ctrl.to_dense()?)?)
        } else {
            // the checks of the feedback on the rational part (no delays): rates, channels,
            // and the algebraic loop through the undelayed feed-through
            let mut undelayed = ctrl.clone();
            undelayed.delays.iter_mut().for_each(|d| *d = 0);
            let mut r = undelayed.rational.clone();
            for (i, &d) in ctrl.delays.iter().enumerate() {
                if d > 0 {
                    r.d.row_mut(i).fill(0.0);
                }
            }
            undelayed.rational = r;
            plant.feedback(&undelayed.to_dense()?)?;
            None
        };
        Ok(TimeLoop { plant: plant.clone(), ctrl, dense })
    }

    /// The single state-space model, while the delays are short.
    pub fn dense(&self) -> Option<&StateSpace> {
        self.dense.as_ref()
    }

    /// Sample time.
    pub fn dt(&self) -> f64 {
        self.plant.domain.dt().unwrap_or(0.0)
    }

    /// Closed-loop stability: the largest pole magnitude, or the Nyquist count.
    ///
    /// # Errors
    /// Poles that cannot be computed, a count that cannot be made.
    pub fn stability(&self) -> Result<LoopStability> {
        match &self.dense {
            Some(cl) => {
                Ok(LoopStability::Poles(cl.try_poles()?.iter().map(|p| p.norm()).fold(0.0, f64::max)))
            }
            None => Ok(LoopStability::Nyquist(crate::control::nyquist::discrete_loop_verdict(
                &self.plant,
                &self.ctrl,
            )?)),
        }
    }

    /// A horizon over which the step responses settle (s): the closed loop's own, or with long
    /// delays the plant's and the controller's horizons plus ten times the longest delay.
    pub fn response_horizon(&self) -> f64 {
        match &self.dense {
            Some(cl) => cl.response_horizon(),
            None => {
                let d = self.ctrl.delays.iter().copied().max().unwrap_or(0) as f64 * self.dt();
                self.plant.response_horizon() + self.ctrl.rational.response_horizon() + 10.0 * d
            }
        }
    }

    /// The step-response matrix over `samples` samples (an unstable loop with long delays is
    /// cut where a response passes 1e10).
    ///
    /// # Errors
    /// Fewer than 2 samples.
    pub fn step_matrix(&self, samples: usize) -> Result<StepMatrix> {
        if let Some(cl) = &self.dense {
            return step_matrix(cl, samples);
        }
        if samples < 2 {
            return Err(Error::usage("the step response needs two or more samples"));
        }
        let (p, k) = (&self.plant, &self.ctrl);
        let (ny, nu) = (p.n_outputs(), p.n_inputs());
        let kff = k.feedthrough();
        let n = (DMatrix::<f64>::identity(nu, nu) + &kff * &p.d)
            .try_inverse()
            .ok_or_else(|| Error::numerical("I + D_k D_p is singular: the algebraic loop has no solution"))?;
        let mut y = vec![vec![Vec::with_capacity(samples); ny]; ny];
        let mut kept = samples;
        #[allow(clippy::needless_range_loop)] // j indexes the reference and the columns of y
        for j in 0..ny {
            let mut run = DelayedRun::new(k);
            let mut xp = DVector::zeros(p.n_states());
            let (mut u0, mut e) = (DVector::zeros(nu), DVector::zeros(ny));
            let r = DVector::from_fn(ny, |i, _| if i == j { 1.0 } else { 0.0 });
            for step in 0..kept {
                // u = N (u₀ + K_ff (r − C_p x_p)), u₀ the output for e = 0
                run.output(k, &DVector::zeros(ny), &mut u0);
                let yx = &p.c * &xp;
                let u = &n * (&u0 + &kff * (&r - &yx));
                let yk = yx + &p.d * &u;
                e.copy_from(&(&r - &yk));
                if yk.iter().any(|v| v.is_nan() || v.abs() > 1e10) {
                    kept = step.max(2);
                    break;
                }
                for i in 0..ny {
                    y[i][j].push(yk[i]);
                }
                run.advance(k, &e);
                xp = &p.a * &xp + &p.b * &u;
            }
        }
        for row in &mut y {
            for col in row.iter_mut() {
                col.truncate(kept);
            }
        }
        let dt = self.dt();
        let metrics = (0..ny).map(|i| (0..ny).map(|j| metrics(&y[i][j], dt, i == j)).collect()).collect();
        Ok(StepMatrix { dt, y, metrics })
    }
}

/// The closed loop of `design` (controllers discretised by `method`) on the discrete `plant`.
///
/// # Errors
/// A continuous plant, a controller that cannot be discretised, or an algebraic loop.
pub fn design_loop(design: &Design, plant: &StateSpace, method: Method) -> Result<TimeLoop> {
    let Domain::Discrete { dt } = plant.domain else {
        return Err(Error::usage("the plant must be discrete"));
    };
    let names = (plant.outputs.iter().map(|o| format!("e_{o}")).collect(), plant.inputs.clone());
    let k = match &design.full {
        // a full controller: its own discrete model, or a continuous one discretised at the
        // plant's rate
        Some(k) => {
            let k = match k.domain {
                Domain::Continuous => k.c2d(dt, method)?,
                Domain::Discrete { .. } => k.clone(),
            };
            DelayedSs::from_state_space(StateSpace { inputs: names.0, outputs: names.1, ..k })
        }
        None => DiscreteController::new(design, dt, method)?.delayed(names.0, names.1)?,
    };
    TimeLoop::new(plant, k)
}

/// Result of [`tune_gains`].
#[derive(Debug, Clone)]
pub struct Tuned {
    /// Factor per loop on its controller (1 for loops without one).
    pub gains: Vec<f64>,
    /// Cost at the start (all factors 1).
    pub cost_start: f64,
    /// Cost at the optimum (eq. 5.15, without the constraint penalty).
    pub cost: f64,
    /// Cost evaluations used.
    pub evaluations: usize,
}

/// Minimise eq. (5.15) over the loops' gain factors (Nelder–Mead in `ln k`, the controller
/// structure fixed as in the thesis), with an unstable closed loop at infinite cost and
/// `penalty(design)` (≥ 0, e.g. margin violations on the FRFs) added in units of the start cost.
///
/// # Errors
/// Not `n²` finite non-negative weights, and what the closed loops and `penalty` refuse.
pub fn tune_gains(
    design: &Design,
    plant: &StateSpace,
    method: Method,
    weights: &[f64],
    samples: usize,
    penalty: &dyn Fn(&Design) -> Result<f64>,
) -> Result<Tuned> {
    let n = design.loops.len();
    if weights.len() != n * n || weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
        return Err(Error::usage(format!(
            "gain tuning needs {} non-negative weights (row-major over the {n}×{n} step matrix)",
            n * n
        ))
        .with_field("tune_gains"));
    }
    let free: Vec<usize> = (0..n).filter(|i| design.loops[*i].is_some()).collect();
    let cost_of = |x: &[f64]| -> Result<(f64, f64)> {
        let mut g = vec![1.0; n];
        for (k, &i) in free.iter().enumerate() {
            g[i] = x[k].exp();
        }
        let d = design.scaled(&g)?;
        let cl = design_loop(&d, plant, method)?;
        if cl.stability()?.unstable() {
            return Ok((f64::INFINITY, f64::INFINITY));
        }
        let j = tuning_cost(&cl.step_matrix(samples)?, weights);
        Ok((j, penalty(&d)?))
    };
    let x0 = vec![0.0; free.len()];
    let (j0, _) = cost_of(&x0)?;
    if !j0.is_finite() {
        return Err(Error::numerical(
            "the closed loop of the given controllers is unstable on the model: nothing to tune from",
        ));
    }
    let mut failure = None;
    let best = nelder_mead(
        |x| match cost_of(x) {
            Ok((j, p)) => j + j0 * p,
            Err(e) => {
                failure.get_or_insert(e);
                f64::INFINITY
            }
        },
        &x0,
        0.5,
        (1e-6, 1e-4),
        400,
    );
    if let Some(e) = failure {
        return Err(e);
    }
    let mut gains = vec![1.0; n];
    for (k, &i) in free.iter().enumerate() {
        gains[i] = best.x[k].exp();
    }
    let (cost, _) = cost_of(&best.x)?;
    Ok(Tuned { gains, cost_start: j0, cost, evaluations: best.evaluations })
}
