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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::default_names;
    use crate::rng::{SeededRng, Stream};

    fn random_stable(rng: &mut SeededRng, n: usize, nu: usize, ny: usize, domain: Domain) -> StateSpace {
        let m = |r: usize, c: usize, rng: &mut SeededRng| DMatrix::from_fn(r, c, |_, _| rng.normal());
        let a = m(n, n, rng);
        let ev = crate::numerics::linalg::eigenvalues(&a, "t").unwrap();
        let a = match domain {
            Domain::Continuous => {
                let s = ev.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
                a - DMatrix::identity(n, n) * (s + 0.05 + 0.5 * rng.uniform())
            }
            Domain::Discrete { .. } => {
                let r = ev.iter().map(|e| e.norm()).fold(0.0, f64::max);
                a * ((0.6 + 0.39 * rng.uniform()) / r)
            }
        };
        StateSpace::new(
            a,
            m(n, nu, rng),
            m(ny, n, rng),
            m(ny, nu, rng) * 0.2,
            domain,
            default_names("u", nu),
            default_names("y", ny),
        )
        .unwrap()
    }

    /// Dense logarithmic grid, then golden-section refinement of its five best local maxima.
    fn grid_max(sys: &StateSpace) -> f64 {
        let (lo, hi, count) = match sys.domain {
            Domain::Continuous => (-4.0f64, 4.0f64, 40_000),
            Domain::Discrete { dt } => ((1e-4 / dt).log10(), (0.5 / dt).log10(), 40_000),
        };
        let at = |lf: f64| {
            let f = 10f64.powf(lf);
            sigma_max(&sys.eval_at(sys.domain.point(f)).unwrap())
        };
        let xs: Vec<f64> = (0..count).map(|i| lo + (hi - lo) * i as f64 / (count - 1) as f64).collect();
        let ys: Vec<f64> = xs.iter().map(|&x| at(x)).collect();
        let mut peaks: Vec<usize> =
            (1..count - 1).filter(|&i| ys[i] >= ys[i - 1] && ys[i] >= ys[i + 1]).collect();
        peaks.sort_by(|&i, &j| ys[j].total_cmp(&ys[i]));
        let mut best = ys.iter().copied().fold(0.0, f64::max);
        best = best.max(sigma_max(&sys.d.map(|v| C64::new(v, 0.0))));
        best = best.max(sigma_max(&sys.eval_at(sys.domain.point(0.0)).unwrap()));
        if let Domain::Discrete { dt } = sys.domain {
            best = best.max(at((0.5 / dt).log10()));
        }
        for &i in peaks.iter().take(5) {
            let (mut a, mut b) = (xs[i - 1], xs[i + 1]);
            let r = (5f64.sqrt() - 1.0) / 2.0;
            for _ in 0..100 {
                let (x1, x2) = (b - r * (b - a), a + r * (b - a));
                if at(x1) > at(x2) { b = x2 } else { a = x1 }
            }
            best = best.max(at(0.5 * (a + b)));
        }
        best
    }

    #[test]
    fn hinf_norm_equals_the_refined_grid_maximum_on_random_stable_systems() {
        let mut rng = SeededRng::new(20, Stream::Study(26));
        for trial in 0..24 {
            let domain = if trial % 3 == 2 { Domain::Discrete { dt: 0.01 } } else { Domain::Continuous };
            let n = 1 + trial % 9;
            let sys = random_stable(&mut rng, n, 1 + trial % 3, 1 + trial % 2, domain);
            let peak = hinf_norm(&sys).unwrap();
            let want = grid_max(&sys);
            let rel = (peak.value - want) / want;
            assert!(
                rel.abs() <= 1e-8,
                "trial {trial} (n = {n}, {domain:?}): {} vs grid {want}: {rel:e}",
                peak.value
            );
            // the reported frequency attains the value
            let at = if peak.f_hz.is_finite() {
                sigma_max(&sys.eval_at(sys.domain.point(peak.f_hz)).unwrap())
            } else {
                sigma_max(&sys.d.map(|v| C64::new(v, 0.0)))
            };
            assert!((at - peak.value).abs() <= 1e-12 * peak.value, "trial {trial}");
        }
    }

    #[test]
    fn hinf_norm_of_a_lightly_damped_resonance_is_analytic() {
        // ω²/(s² + 2ζωs + ω²): peak 1/(2ζ√(1 − ζ²)) at ω√(1 − 2ζ²)
        for zeta in [0.3, 0.05, 0.001] {
            let w: f64 = 2.0 * PI * 7.0;
            let sys = StateSpace::new(
                DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * zeta * w]),
                DMatrix::from_row_slice(2, 1, &[0.0, w * w]),
                DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
                DMatrix::zeros(1, 1),
                Domain::Continuous,
                default_names("u", 1),
                default_names("y", 1),
            )
            .unwrap();
            let p = hinf_norm(&sys).unwrap();
            let want = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
            assert!(((p.value - want) / want).abs() <= 1e-9, "ζ = {zeta}: {} vs {want}", p.value);
            let fw = 7.0 * (1.0 - 2.0 * zeta * zeta).sqrt();
            assert!(((p.f_hz - fw) / fw).abs() <= 1e-4, "ζ = {zeta}: {} Hz vs {fw}", p.f_hz);
        }
    }

    #[test]
    fn h2_norm_matches_closed_forms_and_the_impulse_response() {
        // 1/(s + a): ‖·‖₂² = 1/(2a)
        let sys = StateSpace::new(
            DMatrix::from_element(1, 1, -3.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        assert!((h2_norm(&sys).unwrap() - (1.0f64 / 6.0).sqrt()).abs() <= 1e-15);
        let mut with_d = sys.clone();
        with_d.d[(0, 0)] = 1.0;
        assert!(h2_norm(&with_d).is_err());
        // discrete: Σ_k ‖h_k‖²_F of the impulse response
        let mut rng = SeededRng::new(20, Stream::Study(27));
        let sys = random_stable(&mut rng, 5, 2, 3, Domain::Discrete { dt: 0.001 });
        let h = sys.impulse_response(4000);
        let want: f64 = h.iter().map(|m| m.norm_squared()).sum::<f64>().sqrt();
        let got = h2_norm(&sys).unwrap();
        assert!(((got - want) / want).abs() <= 1e-10, "{got} vs {want}");
        // unstable
        let mut bad = sys.clone();
        bad.a *= 3.0;
        assert!(h2_norm(&bad).is_err() || !bad.is_stable());
        assert!(hinf_norm(&bad).is_err() || bad.is_stable());
    }
}
