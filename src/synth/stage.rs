//! The `hinf` stage: a controller for a nominal model from weights in the controller block
//! language ([`crate::control::Controller`]); request in, report out.
//!
//! A discrete model is mapped to continuous time by Tustin's bilinear transform (prewarped at
//! `prewarp_hz` when given), the controller designed there with the continuous weights and
//! mapped back by the same transform: the bilinear map is exact on the loop, so the discrete
//! closed loop has the same H∞ norm as the continuous design, with the weights' frequencies
//! warped by `f_c = tan(πf·dt)/(π·dt)` (none at the prewarp frequency).

use super::file::{OnFrfFile, SynthesisFile};
use super::hinf::{HinfRequest, hinfsyn};
use super::ncf::ncfsyn;
use super::plant::{four_block, mixed_sensitivity};
use crate::C64;
use crate::control::{Controller, closed_loop};
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::lti::reduce::balanced_truncation;
use crate::lti::{Domain, Method, StateSpace};
use crate::numerics::linalg::sigma_max;
use crate::stage::Notes;
use nalgebra::DMatrix;

/// Weights per channel: one expression for every channel, or one per channel.
pub type Weights = Vec<String>;

/// The design problem.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// `‖[W_S S; W_KS KS; W_T T]‖∞` (any non-empty subset).
    MixedSensitivity {
        /// Weight on S.
        s: Option<Weights>,
        /// Weight on KS.
        ks: Option<Weights>,
        /// Weight on T.
        t: Option<Weights>,
    },
    /// The thesis' `‖W T(G, C) V‖∞` (eqs. 5.16–5.17), diagonal W = diag(W_y, W_u),
    /// V = diag(V₁, V₂); `None`: identity.
    FourBlock {
        /// W_y.
        wy: Option<Weights>,
        /// W_u.
        wu: Option<Weights>,
        /// V₁.
        v1: Option<Weights>,
        /// V₂.
        v2: Option<Weights>,
    },
    /// Glover–McFarlane loop shaping of `W₂GW₁` at `factor·γ_min`.
    LoopShaping {
        /// Pre-compensator W₁ (on the plant inputs).
        w1: Option<Weights>,
        /// Post-compensator W₂ (on the plant outputs).
        w2: Option<Weights>,
        /// γ = factor·γ_min.
        factor: f64,
    },
}

/// What to design.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthRequest {
    /// The problem and its weights.
    pub problem: Problem,
    /// Relative tolerance of the γ bisection.
    pub tolerance: f64,
    /// Search range for γ.
    pub gamma_range: Option<(f64, f64)>,
    /// Tustin prewarp frequency for a discrete model.
    pub prewarp_hz: Option<f64>,
    /// Reduce the controller to this order by balanced truncation (a stable controller).
    pub order: Option<usize>,
}

/// The design.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthReport {
    /// The controller for negative feedback `u = K(r − y)`, in the model's domain.
    pub controller: StateSpace,
    /// γ the controller was computed at (H∞ problems) or `factor·γ_min` (loop shaping).
    pub gamma: f64,
    /// Largest γ found infeasible (H∞ problems) or γ_min (loop shaping).
    pub gamma_lower: f64,
    /// ‖T_zw‖∞ achieved by the full-order controller (H∞), or its margin ε (loop shaping).
    pub achieved: f64,
    /// How the controller was reduced, when it was (Hankel singular values, bound).
    pub reduction: Option<crate::lti::reduce::ReductionFile>,
    /// The design criterion on each measured FRF given: `(peak, frequency of the peak in Hz)`
    /// of `σ̄` of the weighted closed loop at the lines (mixed sensitivity, four-block).
    pub on_frfs: Vec<(f64, f64)>,
    /// Bisection steps of the γ iteration (0 for loop shaping).
    pub steps: usize,
    /// States of the controller before any reduction.
    pub full_order: usize,
    /// What a user wants to read.
    pub notes: Notes,
}

impl SynthReport {
    /// The `synthesis` block of the controller file; `frf_names` name [`SynthReport::on_frfs`]
    /// in order.
    pub fn synthesis_file(&self, problem: &Problem, tolerance: f64, frf_names: &[String]) -> SynthesisFile {
        let problem = match problem {
            Problem::MixedSensitivity { .. } => "mixed-sensitivity",
            Problem::FourBlock { .. } => "four-block",
            Problem::LoopShaping { .. } => "loop-shaping",
        };
        SynthesisFile {
            problem: problem.to_string(),
            gamma: self.gamma,
            gamma_bracket: [self.gamma_lower, self.gamma],
            achieved: self.achieved,
            tolerance,
            steps: self.steps,
            full_order: self.full_order,
            order: self.controller.n_states(),
            truncation_bound: self.reduction.as_ref().map(|r| r.bound),
            on_frfs: self
                .on_frfs
                .iter()
                .zip(frf_names)
                .map(|(&(peak, f_hz), n)| OnFrfFile { frf: n.clone(), peak, f_hz })
                .collect(),
        }
    }
}

fn diag(w: &Weights, n: usize, what: &str) -> Result<StateSpace> {
    let exprs: Vec<&String> = match w.len() {
        1 => std::iter::repeat_n(&w[0], n).collect(),
        k if k == n => w.iter().collect(),
        k => {
            return Err(Error::usage(format!(
                "{what}: {k} expressions for {n} channels (give one for all or one per channel)"
            )));
        }
    };
    let mut out: Option<StateSpace> = None;
    for e in exprs {
        let c = Controller::parse(e).map_err(|err| err.context(what))?;
        if c.delay_s != 0.0 {
            return Err(Error::usage(format!("{what}: a weight cannot hold a delay")));
        }
        let s = c.state_space().map_err(|err| err.context(what))?;
        out = Some(match out {
            None => s,
            Some(acc) => acc.append(&s)?,
        });
    }
    out.ok_or_else(|| Error::usage(format!("{what}: no channels")))
}

/// The plant itself must be stabilisable from its inputs and detectable from its outputs: no
/// weight can mend an unstable mode the loop cannot reach or see.
/// Largest plant order `hinf` takes (its Riccati equations are `2n × 2n` with the weights'
/// states added; 200 states take ~10 s): checked before any work.
pub const MAX_PLANT_STATES: usize = 1000;

fn check_plant(g: &StateSpace) -> Result<()> {
    if g.n_states() > MAX_PLANT_STATES {
        return Err(Error::usage(format!(
            "a plant of {} states is beyond the limit of {MAX_PLANT_STATES} for H∞ synthesis: reduce it first (model reduction, or a lower fit order)",
            g.n_states()
        )));
    }
    if g.n_states() == 0 {
        return Ok(());
    }
    if super::hinf::unstabilisable(&g.a, &g.b)? {
        return Err(Error::data(
            "the plant has an unstable mode its inputs do not reach: no controller stabilises it (a non-minimal realisation? refit with a lower order or a minimal realisation)",
        ));
    }
    if super::hinf::unstabilisable(&g.a.transpose(), &g.c.transpose())? {
        return Err(Error::data(
            "the plant has an unstable mode its outputs do not see: no controller stabilises it (measure an output that sees it, or refit with a minimal realisation)",
        ));
    }
    Ok(())
}

/// A plant with more outputs than inputs cannot make `S` small in every output direction:
/// `GK` has rank ≤ `nu < ny`, so `S = (I + GK)⁻¹` has an eigenvalue 1 at every frequency and
/// `‖W_S S‖∞ ≥ max_ω min_i |w_i(jω)|` for a diagonal `W_S` on every output (Skogestad &
/// Postlethwaite §6.10: a tall plant cannot control all its outputs independently).
fn check_tall(ws: &StateSpace, ny: usize, nu: usize) -> Result<()> {
    if ny <= nu {
        return Ok(());
    }
    let mut bound: f64 = 0.0;
    for k in 0..=60 {
        let w = 10f64.powf(-3.0 + k as f64 * 0.1);
        let v = ws.eval_at(crate::C64::new(0.0, w))?;
        bound = bound.max((0..ny).map(|i| v[(i, i)].norm()).fold(f64::INFINITY, f64::min));
    }
    if bound > 0.0 {
        return Err(Error::usage(format!(
            "mixed sensitivity with {ny} outputs and {nu} input(s): |S| = 1 in a direction at all frequencies, so γ ≥ {}: weight S on ≤ {nu} output(s), or use four-block",
            crate::error::show_rounded(bound, 4)
        ))
        .with_field("ws"));
    }
    Ok(())
}

fn weights(w: &Option<Weights>, n: usize, what: &str) -> Result<Option<StateSpace>> {
    w.as_ref().map(|w| diag(w, n, what)).transpose()
}

/// The H∞ problem of `p` (`ny` measurements, `nu` controls) with the request's γ range and
/// tolerance, and its info line.
fn solve(
    p: &StateSpace,
    ny: usize,
    nu: usize,
    req: &SynthRequest,
    label: &str,
    norm: &str,
    notes: &mut Notes,
) -> Result<(StateSpace, f64, f64, f64, usize)> {
    let h = hinfsyn(
        p,
        &HinfRequest { n_meas: ny, n_con: nu, gamma_range: req.gamma_range, tolerance: req.tolerance },
    )?;
    notes.info(format!(
        "{label}: γ_opt in ({:.6}, {:.6}], controller at γ = {:.6} reaches {norm} = {:.6} ({} bisection steps, order {})",
        h.gamma_lower,
        h.gamma,
        h.gamma,
        h.achieved,
        h.steps,
        h.controller.n_states()
    ));
    Ok((h.controller, h.gamma, h.gamma_lower, h.achieved, h.steps))
}

/// Design the controller for `model` (the nominal plant, ny × nu).
///
/// # Errors
/// Weights that do not parse or fit, a failed H∞ assumption (named), no feasible γ, a
/// discrete model the bilinear map cannot take (a pole at z = −1), or a reduction that is not
/// possible.
pub fn synthesize(req: &SynthRequest, model: &StateSpace) -> Result<SynthReport> {
    synthesize_on(req, model, &[])
}

/// [`synthesize`], and the criterion evaluated with the returned controller on each measured
/// FRF of `frfs` (`(frf, name)`; the same channels as the model): the weights at the lines
/// (at the Tustin-warped frequency for a discrete model, so that the numbers are the ones the
/// design bounded by γ), the closed loop from the measured `G`. The largest value over the
/// lines is a lower bound of the norm on the true plant at that operating point.
///
/// # Errors
/// As [`synthesize`]; an FRF of other channels, a line above the Nyquist frequency, or a
/// Glover–McFarlane problem (its margin is defined on the shaped plant: not evaluated).
pub fn synthesize_on(req: &SynthRequest, model: &StateSpace, frfs: &[(&Frf, &str)]) -> Result<SynthReport> {
    let method = Method::Tustin { prewarp_hz: req.prewarp_hz };
    let g = match model.domain {
        Domain::Continuous => model.clone(),
        Domain::Discrete { .. } => model.d2c(method)?,
    };
    let (ny, nu) = (g.n_outputs(), g.n_inputs());
    check_plant(&g)?;
    let mut notes = Notes::new();
    let (k, gamma, lower, achieved, steps) = match &req.problem {
        Problem::MixedSensitivity { s, ks, t } => {
            let ws = weights(s, ny, "the weight on S")?;
            if let Some(w) = &ws {
                check_tall(w, ny, nu)?;
            }
            let p = mixed_sensitivity(
                &g,
                ws.as_ref(),
                weights(ks, nu, "the weight on KS")?.as_ref(),
                weights(t, ny, "the weight on T")?.as_ref(),
            )?;
            solve(&p, ny, nu, req, "mixed sensitivity", "‖T_zw‖∞", &mut notes)?
        }
        Problem::FourBlock { wy, wu, v1, v2 } => {
            let p = four_block(
                &g,
                (weights(wy, ny, "W_y")?.as_ref(), weights(wu, nu, "W_u")?.as_ref()),
                (weights(v1, ny, "V_1")?.as_ref(), weights(v2, nu, "V_2")?.as_ref()),
            )?;
            solve(&p, ny, nu, req, "four-block J = ‖W T V‖∞ (eqs. 5.16–5.17)", "J", &mut notes)?
        }
        Problem::LoopShaping { w1, w2, factor } => {
            let s = ncfsyn(&g, weights(w1, nu, "W_1")?.as_ref(), weights(w2, ny, "W_2")?.as_ref(), *factor)?;
            notes.info(format!(
                "Glover–McFarlane: ε_max = {:.6} (γ_min = {:.6}), designed at γ = {:.6}, achieved margin ε = {:.6} (order {})",
                s.eps_max,
                1.0 / s.eps_max,
                s.gamma,
                s.eps,
                s.controller.n_states()
            ));
            if s.eps_max < 0.25 {
                notes.warn(format!("ε_max = {:.3} < 0.25: the loop shape is not robustly achievable — flatten the shape around crossover", s.eps_max));
            }
            (s.controller, s.gamma, 1.0 / s.eps_max, s.eps, 0)
        }
    };
    let full_order = k.n_states();
    let (k, reduction) = match req.order {
        Some(r) if r < k.n_states() => {
            let red = balanced_truncation(&k, r)?;
            notes.info(format!(
                "controller reduced from {} to {r} states by balanced truncation: ‖K − K_r‖∞ ≤ {:.3e} (2Σσ of the dropped Hankel values)",
                k.n_states(),
                red.bound
            ));
            let file = red.to_file();
            (red.model, Some(file))
        }
        _ => (k, None),
    };
    // K maps the errors (one per plant output, named as the outputs) to the plant inputs
    let mut k = k;
    (k.inputs, k.outputs) = (model.outputs.clone(), model.inputs.clone());
    let controller = match model.domain {
        Domain::Continuous => k,
        Domain::Discrete { dt } => {
            let mut kd = k.c2d(dt, method)?;
            kd.inputs.clone_from(&k.inputs);
            kd.outputs.clone_from(&k.outputs);
            kd
        }
    };
    let mut on_frfs = Vec::new();
    for (frf, name) in frfs {
        let (peak, f) = criterion_on_frf(req, model, &controller, frf).map_err(|e| e.context(name))?;
        notes.info(format!(
            "  on {name}: {peak:.6} at {f:.4} Hz (γ = {gamma:.6}; the lines bound the norm from below)"
        ));
        if peak > gamma * (1.0 + 1e-6) {
            notes.warn(format!(
                "{name}: the measured plant exceeds the design bound: {peak:.4} > γ = {gamma:.4} at {f:.4} Hz (model error or noise at this operating point: the design is not robust to it)"
            ));
        }
        on_frfs.push((peak, f));
    }
    Ok(SynthReport {
        controller,
        gamma,
        gamma_lower: lower,
        achieved,
        reduction,
        on_frfs,
        steps,
        full_order,
        notes,
    })
}

/// A weight as a model (identity when absent), built once for all lines.
fn weight_model(w: &Option<Weights>, n: usize, what: &str) -> Result<StateSpace> {
    match w {
        None => Ok(StateSpace::gain(DMatrix::identity(n, n), Domain::Continuous)),
        Some(w) => diag(w, n, what),
    }
}

fn block2(a: &DMatrix<C64>, b: &DMatrix<C64>) -> DMatrix<C64> {
    // [a; b]
    let mut m = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols());
    m.view_mut((0, 0), a.shape()).copy_from(a);
    m.view_mut((a.nrows(), 0), b.shape()).copy_from(b);
    m
}

fn criterion_on_frf(req: &SynthRequest, model: &StateSpace, k: &StateSpace, frf: &Frf) -> Result<(f64, f64)> {
    let (ny, nu, _) = frf.shape();
    if frf.inputs != model.inputs || frf.outputs != model.outputs {
        return Err(Error::data(format!(
            "the FRF maps {:?} → {:?}, the model {:?} → {:?}",
            frf.inputs, frf.outputs, model.inputs, model.outputs
        )));
    }
    let warp = |f: f64| -> Result<C64> {
        Ok(match model.domain {
            Domain::Continuous => C64::new(0.0, std::f64::consts::TAU * f),
            Domain::Discrete { dt } => {
                if f * dt >= 0.5 {
                    return Err(Error::usage(format!("line {f} Hz lies at or above the Nyquist frequency")));
                }
                let c = match req.prewarp_hz {
                    Some(fp) => std::f64::consts::TAU * fp / (std::f64::consts::PI * fp * dt).tan(),
                    None => 2.0 / dt,
                };
                C64::new(0.0, c * (std::f64::consts::PI * f * dt).tan())
            }
        })
    };
    // the weights as models, once (four at most: S/KS/T or W_y, W_u, V₁, V₂)
    let (sizes, names): ([usize; 4], [&str; 4]) = match &req.problem {
        Problem::MixedSensitivity { .. } => {
            ([ny, nu, ny, 0], ["the weight on S", "the weight on KS", "the weight on T", ""])
        }
        Problem::FourBlock { .. } => ([ny, nu, ny, nu], ["W_y", "W_u", "V_1", "V_2"]),
        Problem::LoopShaping { .. } => {
            return Err(Error::usage(
                "the Glover–McFarlane margin is defined on the shaped plant, not on measured FRFs: analyse the controller on them in a loop analysis",
            ));
        }
    };
    let given: [&Option<Weights>; 4] = match &req.problem {
        Problem::MixedSensitivity { s, ks, t } => [s, ks, t, &None],
        Problem::FourBlock { wy, wu, v1, v2 } => [wy, wu, v1, v2],
        Problem::LoopShaping { .. } => unreachable!("refused above"),
    };
    let models: Vec<StateSpace> =
        (0..4).map(|i| weight_model(given[i], sizes[i], names[i])).collect::<Result<_>>()?;
    let mut best = (0.0, 0.0);
    for l in (0..frf.freq_hz.len()).filter(|&l| frf.freq_hz[l] > 0.0) {
        let f = frf.freq_hz[l];
        let g = DMatrix::from_fn(ny, nu, |o, j| frf.at(o, j, l));
        let kk = k.eval_at(k.domain.point(f))?;
        let s = warp(f)?;
        let cl = closed_loop(&g, &kk).map_err(|e| e.context(format!("{f} Hz")))?;
        let value = match &req.problem {
            Problem::MixedSensitivity { s: ws, ks, t } => {
                let mut m = DMatrix::<C64>::zeros(0, ny);
                if ws.is_some() {
                    m = block2(&m, &(models[0].eval_at(s)? * &cl.s));
                }
                if ks.is_some() {
                    m = block2(&m, &(models[1].eval_at(s)? * &cl.ks));
                }
                if t.is_some() {
                    m = block2(&m, &(models[2].eval_at(s)? * &cl.t));
                }
                sigma_max(&m)
            }
            Problem::FourBlock { .. } => {
                // [W_y; W_u]·[G; I](I + KG)⁻¹[K, I]·diag(V₁, V₂) = [W_y T V₁, W_y SG V₂; W_u KS V₁, W_u S_I V₂]
                let (wy, wu) = (models[0].eval_at(s)?, models[1].eval_at(s)?);
                let (v1, v2) = (models[2].eval_at(s)?, models[3].eval_at(s)?);
                let mut m = DMatrix::<C64>::zeros(ny + nu, ny + nu);
                m.view_mut((0, 0), (ny, ny)).copy_from(&(&wy * &cl.t * &v1));
                m.view_mut((0, ny), (ny, nu)).copy_from(&(&wy * &cl.sg * &v2));
                m.view_mut((ny, 0), (nu, ny)).copy_from(&(&wu * &cl.ks * &v1));
                m.view_mut((ny, ny), (nu, nu)).copy_from(&(&wu * &cl.si * &v2));
                sigma_max(&m)
            }
            Problem::LoopShaping { .. } => unreachable!("refused above"),
        };
        if value > best.0 {
            best = (value, f);
        }
    }
    Ok(best)
}
