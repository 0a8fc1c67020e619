//! System norms: H∞ (with the frequency of the peak) and H2.
//!
//! H∞: the Boyd–Balakrishnan–Bruinsma–Steinbuch iteration (Boyd, Balakrishnan & Kabamba,
//! Math. Control Signals Systems 2, 1989; Bruinsma & Steinbuch, "A fast algorithm to compute
//! the H∞-norm of a transfer function matrix", Systems & Control Letters 14, 1990). For
//! `γ > σ̄(D)`, with `R = DᵀD − γ²I` and `S = DDᵀ − γ²I`,
//!
//! ```text
//! H(γ) = [[A − BR⁻¹DᵀC,  −γBR⁻¹Bᵀ], [γCᵀS⁻¹C,  −(A − BR⁻¹DᵀC)ᵀ]]
//! ```
//!
//! has an eigenvalue jω exactly when γ is a singular value of G(jω). Starting from a lower
//! bound (σ̄ at ω = 0, ∞ and the poles' natural frequencies), each step takes
//! `γ = (1 + 2ε)·γ_lb`, finds the crossing frequencies ωᵢ on the axis and raises γ_lb to the
//! largest σ̄ at the midpoints of consecutive crossings; without crossings `γ` is an upper
//! bound and the iteration stops (quadratic convergence). A final golden-section search in
//! log ω around the best frequency polishes the attained value. Discrete models go through the
//! bilinear map `z = (1 + s)/(1 − s)`, which keeps the norm (`ν = tan(θ/2)`).
//!
//! H2: `‖G‖₂² = tr(C P Cᵀ)` with `AP + PAᵀ + BBᵀ = 0` (continuous, D = 0) or
//! `tr(C P Cᵀ + DDᵀ)` with `APAᵀ − P + BBᵀ = 0` (discrete) (Zhou, Doyle & Glover §4.4).

use super::freqresp::FrequencyEvaluator;
use super::{Domain, StateSpace};
use crate::C64;
use crate::error::{Error, Result};
use crate::numerics::linalg::sigma_max;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Relative gap between the bounds at which the H∞ iteration stops.
pub const HINF_TOLERANCE: f64 = 1e-10;

/// Most steps of the H∞ iteration.
const MAX_STEPS: usize = 60;

/// The H∞ norm and where it is attained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// `sup_ω σ̄(G(jω))` (attained within [`HINF_TOLERANCE`]).
    pub value: f64,
    /// Frequency of the peak in Hz (`inf` for a peak at infinite frequency of a continuous
    /// model; the Nyquist frequency for a discrete one).
    pub f_hz: f64,
}

/// `σ̄(G(jω))` through the Hessenberg form (O(n²) per point, [`FrequencyEvaluator`]).
fn sv(ev: &FrequencyEvaluator, d: &DMatrix<f64>, w: f64) -> f64 {
    if w.is_infinite() {
        return sigma_max(&d.map(|v| C64::new(v, 0.0)));
    }
    ev.at(C64::new(0.0, w)).map(|g| sigma_max(&g)).unwrap_or(f64::INFINITY)
}

/// L∞ norm of a continuous model without poles on the imaginary axis: `(value, ω rad/s)`.
fn linf_continuous(sys: &StateSpace) -> Result<(f64, f64)> {
    let n = sys.n_states();
    let ev = FrequencyEvaluator::new(sys);
    let sv = |w: f64| sv(&ev, &sys.d, w);
    let mut best = (sv(f64::INFINITY), f64::INFINITY);
    if n == 0 || sys.n_inputs() == 0 || sys.n_outputs() == 0 {
        return Ok(best);
    }
    let poles = sys.try_poles()?;
    let mut candidates = vec![0.0];
    for p in &poles {
        candidates.push(p.norm());
        candidates.push(p.im.abs());
    }
    for &w in &candidates {
        let v = sv(w);
        if v.is_infinite() {
            return Err(Error::numerical(format!("the model has a pole on the imaginary axis at {w} rad/s")));
        }
        if v > best.0 {
            best = (v, w);
        }
    }
    let (a, b, c, d) = (&sys.a, &sys.b, &sys.c, &sys.d);
    let (m, p) = (sys.n_inputs(), sys.n_outputs());
    let scale = a.amax().max(b.amax() * c.amax()).max(1e-300);
    for _ in 0..MAX_STEPS {
        if best.0 == 0.0 {
            break;
        }
        let g = (1.0 + 2.0 * HINF_TOLERANCE) * best.0;
        let r = d.transpose() * d - DMatrix::<f64>::identity(m, m) * (g * g);
        let s = d * d.transpose() - DMatrix::<f64>::identity(p, p) * (g * g);
        let (Some(ri), Some(si)) = (r.try_inverse(), s.try_inverse()) else { break };
        let a0 = a - b * &ri * d.transpose() * c;
        let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&a0);
        h.view_mut((0, n), (n, n)).copy_from(&(b * &ri * b.transpose() * (-g)));
        h.view_mut((n, 0), (n, n)).copy_from(&(c.transpose() * &si * c * g));
        h.view_mut((n, n), (n, n)).copy_from(&(-a0.transpose()));
        let ev = crate::numerics::linalg::eigenvalues(&h, "the H∞ Hamiltonian")?;
        let mut ws: Vec<f64> = ev
            .iter()
            .filter(|e| e.im >= 0.0 && e.re.abs() <= 1e-8 * (scale + e.norm()))
            .map(|e| e.im)
            .collect();
        ws.sort_by(f64::total_cmp);
        if ws.is_empty() {
            break;
        }
        let mut mids: Vec<f64> = ws.windows(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        mids.extend_from_slice(&ws);
        let mut improved = false;
        for w in mids {
            let v = sv(w);
            if v > best.0 * (1.0 + HINF_TOLERANCE) {
                best = (v, w);
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    // polish: golden-section search in log ω around the peak (values only ever increase)
    if best.1.is_finite() && best.1 > 0.0 {
        let (mut lo, mut hi) = ((best.1 * 0.999).ln(), (best.1 * 1.001).ln());
        let r = (5f64.sqrt() - 1.0) / 2.0;
        let mut x1 = hi - r * (hi - lo);
        let mut x2 = lo + r * (hi - lo);
        let (mut f1, mut f2) = (sv(x1.exp()), sv(x2.exp()));
        for _ in 0..80 {
            if f1 > f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - r * (hi - lo);
                f1 = sv(x1.exp());
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + r * (hi - lo);
                f2 = sv(x2.exp());
            }
        }
        for (f, x) in [(f1, x1), (f2, x2)] {
            if f > best.0 && f.is_finite() {
                best = (f, x.exp());
            }
        }
    }
    Ok(best)
}

/// The bilinear image `z = (1 + s)/(1 − s)` of a discrete model: a continuous model with
/// `G_c(jν) = G_d(e^{jθ})`, `ν = tan(θ/2)`.
fn bilinear_image(sys: &StateSpace) -> Result<StateSpace> {
    let n = sys.n_states();
    let ai = (&sys.a + DMatrix::<f64>::identity(n, n))
        .try_inverse()
        .ok_or_else(|| Error::numerical("the model has a pole at z = −1"))?;
    let r2 = std::f64::consts::SQRT_2;
    StateSpace::new(
        &ai * (&sys.a - DMatrix::<f64>::identity(n, n)),
        &ai * &sys.b * r2,
        &sys.c * &ai * r2,
        &sys.d - &sys.c * &ai * &sys.b,
        Domain::Continuous,
        sys.inputs.clone(),
        sys.outputs.clone(),
    )
}

/// The H∞ norm of a stable model and the frequency of its peak.
///
/// # Errors
/// An unstable model (its H∞ norm is infinite), a pole on the stability boundary, or an
/// eigenvalue iteration that does not converge.
pub fn hinf_norm(sys: &StateSpace) -> Result<Peak> {
    let stable = sys.try_poles()?.iter().all(|p| match sys.domain {
        Domain::Continuous => p.re < 0.0,
        Domain::Discrete { .. } => p.norm() < 1.0,
    });
    if !stable {
        return Err(Error::numerical("the H∞ norm of an unstable model is infinite"));
    }
    match sys.domain {
        Domain::Continuous => {
            let (value, w) = linf_continuous(sys)?;
            Ok(Peak { value, f_hz: w / TAU })
        }
        Domain::Discrete { dt } => {
            let (value, nu) = linf_continuous(&bilinear_image(sys)?)?;
            let theta = if nu.is_infinite() { PI } else { 2.0 * nu.atan() };
            Ok(Peak { value, f_hz: theta / (TAU * dt) })
        }
    }
}

/// The H2 norm of a stable model (continuous models need D = 0).
///
/// # Errors
/// An unstable model, or a continuous model with a feed-through (infinite H2 norm).
pub fn h2_norm(sys: &StateSpace) -> Result<f64> {
    if sys.n_states() == 0 {
        return match sys.domain {
            Domain::Continuous if sys.has_feedthrough() => {
                Err(Error::numerical("the H2 norm of a continuous model with D ≠ 0 is infinite"))
            }
            Domain::Continuous => Ok(0.0),
            Domain::Discrete { .. } => Ok(sys.d.norm()),
        };
    }
    let bb = &sys.b * sys.b.transpose();
    let v = match sys.domain {
        Domain::Continuous => {
            if sys.has_feedthrough() {
                return Err(Error::numerical("the H2 norm of a continuous model with D ≠ 0 is infinite"));
            }
            let p = crate::numerics::lyapunov::lyap(&sys.a, &bb)?;
            (&sys.c * p * sys.c.transpose()).trace()
        }
        Domain::Discrete { .. } => {
            let p = crate::numerics::lyapunov::dlyap(&sys.a, &bb)?;
            (&sys.c * p * sys.c.transpose() + &sys.d * sys.d.transpose()).trace()
        }
    };
    Ok(v.max(0.0).sqrt())
}
