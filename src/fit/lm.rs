//! Nonlinear refinement of the poles: Levenberg–Marquardt on the variable-projection cost
//! (Golub & Pereyra, "The differentiation of pseudo-inverses and nonlinear least squares
//! problems whose variables separate", SIAM J. Numer. Anal. 10(2), 1973).
//!
//! The residues enter the model linearly, so for given poles they are the weighted linear
//! least-squares solution ([`super::basis::fit_element`]); the cost
//! `V(θ) = Σ_e Σ_l |w_el (H_e(p_l) − Ĥ_e(p_l; θ))|²` is then a function of the pole
//! parameters `θ` alone, minimised by Levenberg–Marquardt with the gain-ratio damping update
//! of Nielsen (Madsen, Nielsen & Tingleff, *Methods for non-linear least squares problems*,
//! DTU 2004, Algorithm 3.16) and a central-difference Jacobian. With weights `1/σ` this is the
//! (Gaussian) maximum-likelihood estimator of Pintelon & Schoukens, *System Identification: A
//! Frequency Domain Approach*, 2nd ed. 2012, §9.4 (noise on the output only).
//!
//! The poles are parametrised so that they stay in the stable region when asked:
//! continuous (scaled) real poles `q = −e^θ`, pairs by `ω_n = e^{θ₁}` and damping
//! `ζ = ε + (1 − ε)/(1 + e^{−θ₂}) ∈ (ε, 1)`; discrete real poles `q = (1 − ε) tanh θ`, pairs
//! `ρ = (1 − ε)/(1 + e^{−θ₁})`, `arg q = π/(1 + e^{−θ₂})`, with the margin `ε = 1e-12`. Without the constraint,
//! `q = sinh θ`, `ζ = tanh θ₂` and `ρ = e^{θ₁}`. A pair stays a pair (it cannot split into two
//! real poles during the refinement); the pole structure is the one the SK stage found.

use super::basis::{ElementData, PoleSet, fit_element};
use crate::C64;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Stable poles stay this far inside the boundary (`|z| ≤ 1 − MARGIN`, `ζ ≥ MARGIN`), so that a
/// pole pushed against it by noise is still strictly stable in floating point.
const MARGIN: f64 = 1e-12;

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}
fn logit(p: f64) -> f64 {
    let p = p.clamp(1e-15, 1.0 - 1e-15);
    (p / (1.0 - p)).ln()
}

/// The map between poles and the unconstrained parameters `θ`.
#[derive(Debug, Clone, Copy)]
pub struct Parametrisation {
    /// Continuous or discrete.
    pub discrete: bool,
    /// Keep the poles stable.
    pub stable: bool,
    /// Number of real poles (the rest are pairs).
    pub n_real: usize,
}

impl Parametrisation {
    /// `θ` of a pole set (poles outside the allowed region are clamped inside it).
    pub fn to_theta(&self, poles: &PoleSet) -> Vec<f64> {
        let mut t = Vec::with_capacity(poles.order());
        for &q in &poles.real {
            t.push(match (self.discrete, self.stable) {
                (false, true) => (-q).max(1e-300).ln(),
                (true, true) => (q / (1.0 - MARGIN)).clamp(-1.0 + 1e-15, 1.0 - 1e-15).atanh(),
                (_, false) => q.asinh(),
            });
        }
        for &q in &poles.pairs {
            if self.discrete {
                let rho = q.norm();
                t.push(if self.stable { logit(rho / (1.0 - MARGIN)) } else { rho.ln() });
                t.push(logit(q.arg() / PI));
            } else {
                let wn = q.norm();
                let zeta = -q.re / wn;
                t.push(wn.ln());
                t.push(if self.stable {
                    logit((zeta - MARGIN) / (1.0 - MARGIN))
                } else {
                    zeta.clamp(-1.0 + 1e-15, 1.0 - 1e-15).atanh()
                });
            }
        }
        t
    }

    /// The pole set of `θ`.
    pub fn poles(&self, t: &[f64]) -> PoleSet {
        let (re, pa) = t.split_at(self.n_real);
        let real = re
            .iter()
            .map(|&x| match (self.discrete, self.stable) {
                (false, true) => -x.exp(),
                (true, true) => (1.0 - MARGIN) * x.tanh(),
                (_, false) => x.sinh(),
            })
            .collect();
        let pairs = pa
            .chunks(2)
            .map(|c| {
                if self.discrete {
                    let rho = if self.stable { (1.0 - MARGIN) * logistic(c[0]) } else { c[0].exp() };
                    C64::from_polar(rho, PI * logistic(c[1]))
                } else {
                    let wn = c[0].exp();
                    let zeta =
                        if self.stable { MARGIN + (1.0 - MARGIN) * logistic(c[1]) } else { c[1].tanh() };
                    C64::new(-zeta * wn, wn * (1.0 - zeta * zeta).max(0.0).sqrt())
                }
            })
            .collect();
        PoleSet { real, pairs }
    }
}

/// The stacked weighted residual of all elements for the poles of `θ`.
pub fn residual(par: &Parametrisation, t: &[f64], rho: usize, elements: &[ElementData]) -> DVector<f64> {
    let poles = par.poles(t);
    let parts: Vec<Vec<f64>> = elements.iter().map(|e| fit_element(&poles, rho, *e).residual).collect();
    DVector::from_iterator(parts.iter().map(Vec::len).sum(), parts.into_iter().flatten())
}

/// Outcome of the refinement.
#[derive(Debug, Clone)]
pub struct Refined {
    /// Final parameters.
    pub theta: Vec<f64>,
    /// Cost `Σ r²` at the start and at the end.
    pub cost_start: f64,
    /// Final cost.
    pub cost: f64,
    /// Accepted iterations.
    pub iterations: usize,
}

/// Central-difference Jacobian of [`residual`] with respect to `θ`.
pub fn jacobian(
    par: &Parametrisation,
    t: &[f64],
    rho: usize,
    elements: &[ElementData],
    rows: usize,
) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(rows, t.len());
    let mut tp = t.to_vec();
    for i in 0..t.len() {
        let h = 1e-6 * t[i].abs().max(1.0);
        tp[i] = t[i] + h;
        let rp = residual(par, &tp, rho, elements);
        tp[i] = t[i] - h;
        let rm = residual(par, &tp, rho, elements);
        tp[i] = t[i];
        j.set_column(i, &((rp - rm) / (2.0 * h)));
    }
    j
}

/// Minimise the variable-projection cost from `start` (at most `max_iter` accepted steps).
pub fn refine(
    par: &Parametrisation,
    start: &[f64],
    rho: usize,
    elements: &[ElementData],
    max_iter: usize,
) -> Refined {
    let mut t = start.to_vec();
    let mut r = residual(par, &t, rho, elements);
    let cost_start = r.norm_squared();
    let mut cost = cost_start;
    let np = t.len();
    if np == 0 || max_iter == 0 || cost == 0.0 {
        return Refined { theta: t, cost_start, cost, iterations: 0 };
    }
    let mut jac = jacobian(par, &t, rho, elements, r.len());
    let mut a = jac.tr_mul(&jac);
    let mut g = jac.tr_mul(&r);
    let mut mu = 1e-3 * a.diagonal().max();
    let mut nu = 2.0;
    let mut iterations = 0;
    let mut tries = 0;
    while iterations < max_iter && tries < 20 * max_iter {
        tries += 1;
        if g.amax() <= 1e-15 * cost.max(1e-300).sqrt() * a.diagonal().max().sqrt() {
            break;
        }
        let mut m = a.clone();
        for i in 0..np {
            m[(i, i)] += mu * a[(i, i)].max(1e-300);
        }
        let Some(h) = m.cholesky().map(|c| c.solve(&(-&g))) else {
            mu *= nu;
            nu *= 2.0;
            continue;
        };
        let step = h.norm();
        let scale = DVector::from_column_slice(&t).norm();
        if step <= 1e-14 * (scale + 1e-14) {
            break;
        }
        let tn: Vec<f64> = t.iter().zip(h.iter()).map(|(x, d)| x + d).collect();
        let rn = residual(par, &tn, rho, elements);
        let cn = rn.norm_squared();
        let mut damped = h.clone();
        for i in 0..np {
            damped[i] *= mu * a[(i, i)].max(1e-300);
        }
        let predicted = h.dot(&(damped - &g));
        let gain = if predicted > 0.0 { (cost - cn) / predicted } else { -1.0 };
        if cn.is_finite() && gain > 0.0 {
            let rel = (cost - cn) / cost;
            t = tn;
            r = rn;
            cost = cn;
            iterations += 1;
            mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * gain - 1.0).powi(3));
            nu = 2.0;
            if rel < 1e-13 {
                break;
            }
            jac = jacobian(par, &t, rho, elements, r.len());
            a = jac.tr_mul(&jac);
            g = jac.tr_mul(&r);
        } else {
            mu *= nu;
            nu *= 2.0;
            if !mu.is_finite() {
                break;
            }
        }
    }
    Refined { theta: t, cost_start, cost, iterations }
}

/// What stage 3 gave: the refined poles with their parametrisation, and the residue fits.
pub(super) struct Polished {
    /// The parametrisation of the poles.
    pub par: Parametrisation,
    /// The parameters at the optimum.
    pub theta: Vec<f64>,
    /// The poles (in the order of `theta`).
    pub poles: PoleSet,
    /// The residue fit of every element.
    pub fits: Vec<super::basis::LinearFit>,
    /// The weighted cost `V`.
    pub cost: f64,
    /// Largest condition number of the residue least-squares systems.
    pub condition_residues: f64,
    /// Accepted LM steps.
    pub iterations: usize,
}

/// Stage 3 of the fit: Levenberg–Marquardt on the variable-projection cost from the SK poles,
/// kept only when it lowers the cost.
pub(super) fn polish(
    problem: &super::init::Problem,
    elements: &[ElementData],
    sk: &super::init::Sk,
    warnings: &mut Vec<String>,
) -> Polished {
    let (opts, rho) = (problem.opts, problem.rho);
    let par = Parametrisation {
        discrete: matches!(opts.domain, crate::lti::Domain::Discrete { .. }),
        stable: opts.stable,
        n_real: sk.poles.real.len(),
    };
    let refined = refine(&par, &par.to_theta(&sk.poles), rho, elements, opts.lm_iterations);
    let theta = if refined.cost <= sk.cost { refined.theta.clone() } else { par.to_theta(&sk.poles) };
    // the pole order stays that of θ (sorted after SK), so modes and parameters correspond
    let poles = par.poles(&theta);
    let fits: Vec<super::basis::LinearFit> = elements.iter().map(|e| fit_element(&poles, rho, *e)).collect();
    let cost: f64 = fits.iter().map(|f| f.residual.iter().map(|r| r * r).sum::<f64>()).sum();
    let condition_residues = fits.iter().map(|f| f.condition).fold(0.0, f64::max);
    if condition_residues > 1e12 {
        warnings.push(format!(
            "the residue least-squares problem is ill-conditioned (condition {condition_residues:.1e}): \
             poles nearly coincide; lower the order"
        ));
    }
    Polished { par, theta, poles, fits, cost, condition_residues, iterations: refined.iterations }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parametrisation_round_trips() {
        let poles = PoleSet { real: vec![-0.3], pairs: vec![C64::new(-0.2, 1.5)] };
        for stable in [true, false] {
            let par = Parametrisation { discrete: false, stable, n_real: 1 };
            let back = par.poles(&par.to_theta(&poles));
            assert!((back.real[0] - poles.real[0]).abs() < 1e-14);
            assert!((back.pairs[0] - poles.pairs[0]).norm() < 1e-14);
        }
        let dpoles = PoleSet { real: vec![0.95], pairs: vec![C64::from_polar(0.99, 0.1)] };
        for stable in [true, false] {
            let par = Parametrisation { discrete: true, stable, n_real: 1 };
            let back = par.poles(&par.to_theta(&dpoles));
            assert!((back.real[0] - 0.95).abs() < 1e-13);
            assert!((back.pairs[0] - dpoles.pairs[0]).norm() < 1e-13);
        }
    }

    #[test]
    fn refinement_finds_the_true_poles_from_a_perturbed_start() {
        // H(s) = 1/((s + 0.5)(s² + 0.4 s + 1.04)) sampled noise-free: the cost minimum is at
        // the true poles, reached from 10 % off.
        let truth = PoleSet { real: vec![-0.5], pairs: vec![C64::new(-0.2, 1.0)] };
        let points: Vec<C64> = (1..60).map(|k| C64::new(0.0, 0.05 * k as f64)).collect();
        let values: Vec<C64> = points.iter().map(|&s| 1.0 / ((s + 0.5) * (s * s + 0.4 * s + 1.04))).collect();
        let weights = vec![1.0; points.len()];
        let data = [ElementData { points: &points, values: &values, weights: &weights }];
        let par = Parametrisation { discrete: false, stable: true, n_real: 1 };
        let start = PoleSet { real: vec![-0.55], pairs: vec![C64::new(-0.25, 1.08)] };
        let out = refine(&par, &par.to_theta(&start), 3, &data, 100);
        let got = par.poles(&out.theta);
        assert!((got.real[0] - truth.real[0]).abs() < 1e-8, "{got:?}");
        assert!((got.pairs[0] - truth.pairs[0]).norm() < 1e-8, "{got:?}");
        assert!(out.cost < 1e-20 && out.cost < out.cost_start);
    }
}
