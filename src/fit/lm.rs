//! Nonlinear refinement of the poles: Levenberg–Marquardt on the variable-projection cost
//! (Golub & Pereyra, "The differentiation of pseudo-inverses and nonlinear least squares
//! problems whose variables separate", SIAM J. Numer. Anal. 10(2), 1973).
//!
//! The residues enter the model linearly, so for given poles they are the weighted linear
//! least-squares solution ([`super::basis::fit_element`]); the cost
//! `V(θ) = Σ_e Σ_l |w_el (H_e(p_l) − Ĥ_e(p_l; θ))|²` is then a function of the pole
//! parameters `θ` alone, minimised by Levenberg–Marquardt with the gain-ratio damping update
//! of Nielsen (Madsen, Nielsen & Tingleff, *Methods for non-linear least squares problems*,
//! DTU 2004, Algorithm 3.16) and the analytic variable-projection Jacobian ([`jacobian`]:
//! both Golub–Pereyra terms, checked against central differences in the tests). With
//! weights `1/σ` this is the (Gaussian) maximum-likelihood estimator of Pintelon & Schoukens,
//! *System Identification: A Frequency Domain Approach*, 2nd ed. 2012, §9.4 (noise on the
//! output only).
//!
//! The poles are parametrised so that they stay in the stable region when asked:
//! continuous (scaled) real poles `q = −(e^θ + ε)`, pairs by `ω_n = e^{θ₁} + ε` and damping
//! `ζ = ε + (1 − ε)/(1 + e^{−θ₂}) ∈ (ε, 1)`; discrete real poles `q = (1 − ε) tanh θ`, pairs
//! `ρ = (1 − ε)/(1 + e^{−θ₁})`, `arg q = π/(1 + e^{−θ₂})`, with the margin `ε = 1e-12`. Without the constraint,
//! `q = sinh θ`, `ζ = tanh θ₂` and `ρ = e^{θ₁}`. A pair stays a pair (it cannot split into two
//! real poles during the refinement); the pole structure is the one the SK stage found.

use super::basis::{ElementData, PoleSet, Solved, fit_element, solve_element};
use crate::C64;
use crate::error::Result;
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

/// What one parameter `θ_k` moves: the first basis column of its pole (two columns for a
/// pair), the pole and `∂q/∂θ_k`.
#[derive(Debug, Clone, Copy)]
pub struct Move {
    /// First basis column of the pole.
    pub col: usize,
    /// A complex pair (columns `col`, `col + 1`).
    pub pair: bool,
    /// The pole (Im > 0 for a pair).
    pub q: C64,
    /// `∂q/∂θ_k`.
    pub dq: C64,
}

impl Parametrisation {
    /// `θ` of a pole set (poles outside the allowed region are clamped inside it).
    pub fn to_theta(&self, poles: &PoleSet) -> Vec<f64> {
        let mut t = Vec::with_capacity(poles.order());
        for &q in &poles.real {
            t.push(match (self.discrete, self.stable) {
                (false, true) => (-q - MARGIN).max(1e-300).ln(),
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
                t.push((wn - MARGIN).max(1e-300).ln());
                t.push(if self.stable {
                    logit((zeta - MARGIN) / (1.0 - MARGIN))
                } else {
                    zeta.clamp(-1.0 + 1e-15, 1.0 - 1e-15).atanh()
                });
            }
        }
        t
    }

    /// How every parameter moves the poles: `∂q/∂θ_k` of the pole it belongs to (the pole
    /// with Im > 0 of a pair), in the order of `θ`.
    pub fn moves(&self, t: &[f64]) -> Vec<Move> {
        let poles = self.poles(t);
        let (re, pa) = t.split_at(self.n_real);
        let mut out = Vec::with_capacity(t.len());
        for (i, (&x, &q)) in re.iter().zip(&poles.real).enumerate() {
            let dq = match (self.discrete, self.stable) {
                (false, true) => -x.exp(),
                (true, true) => (1.0 - MARGIN) * (1.0 - x.tanh().powi(2)),
                (_, false) => x.cosh(),
            };
            out.push(Move { col: i, pair: false, q: C64::new(q, 0.0), dq: C64::new(dq, 0.0) });
        }
        for (j, (c, &q)) in pa.chunks(2).zip(&poles.pairs).enumerate() {
            let col = self.n_real + 2 * j;
            let (d0, d1) = if self.discrete {
                let (s0, s1) = (logistic(c[0]), logistic(c[1]));
                let drho = if self.stable { (1.0 - MARGIN) * s0 * (1.0 - s0) } else { q.norm() };
                (q / q.norm() * drho, C64::new(0.0, PI * s1 * (1.0 - s1)) * q)
            } else {
                let wn = c[0].exp() + MARGIN;
                let (zeta, dzeta) = if self.stable {
                    let s1 = logistic(c[1]);
                    (MARGIN + (1.0 - MARGIN) * s1, (1.0 - MARGIN) * s1 * (1.0 - s1))
                } else {
                    (c[1].tanh(), 1.0 - c[1].tanh().powi(2))
                };
                let root = (1.0 - zeta * zeta).max(0.0).sqrt();
                let dim = if root > 0.0 { -zeta / root } else { 0.0 };
                // ∂q/∂θ₁ = q·e^{θ₁}/ω_n
                (q * (c[0].exp() / wn), C64::new(-wn, wn * dim) * dzeta)
            };
            out.push(Move { col, pair: true, q, dq: d0 });
            out.push(Move { col, pair: true, q, dq: d1 });
        }
        out
    }

    /// The pole set of `θ`.
    pub fn poles(&self, t: &[f64]) -> PoleSet {
        let (re, pa) = t.split_at(self.n_real);
        let real = re
            .iter()
            .map(|&x| match (self.discrete, self.stable) {
                (false, true) => -(x.exp() + MARGIN),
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
                    let wn = c[0].exp() + MARGIN;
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
///
/// # Errors
/// A pole of `θ` whose basis function overflows at a line.
pub fn residual(
    par: &Parametrisation,
    t: &[f64],
    rho: usize,
    elements: &[ElementData],
) -> Result<DVector<f64>> {
    Ok(evaluate(par, t, rho, elements)?.0)
}

/// The residual and every element's solved residue problem (what [`jacobian_at`] needs).
fn evaluate(
    par: &Parametrisation,
    t: &[f64],
    rho: usize,
    elements: &[ElementData],
) -> Result<(DVector<f64>, Vec<Solved>)> {
    let poles = par.poles(t);
    let solved: Vec<Solved> =
        elements.iter().map(|e| solve_element(&poles, rho, *e)).collect::<Result<_>>()?;
    let rows = solved.iter().map(|s| s.residual.len()).sum();
    let r = DVector::from_iterator(rows, solved.iter().flat_map(|s| s.residual.iter().copied()));
    Ok((r, solved))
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

/// Central-difference Jacobian of [`residual`] with respect to `θ` (the check of
/// [`jacobian`]).
///
/// # Errors
/// As [`residual`], at `θ` or a neighbour.
pub fn jacobian_differences(
    par: &Parametrisation,
    t: &[f64],
    rho: usize,
    elements: &[ElementData],
) -> Result<DMatrix<f64>> {
    let mut j = DMatrix::zeros(residual(par, t, rho, elements)?.len(), t.len());
    let mut tp = t.to_vec();
    for i in 0..t.len() {
        let h = 1e-6 * t[i].abs().max(1.0);
        tp[i] = t[i] + h;
        let rp = residual(par, &tp, rho, elements)?;
        tp[i] = t[i] - h;
        let rm = residual(par, &tp, rho, elements)?;
        tp[i] = t[i];
        j.set_column(i, &((rp - rm) / (2.0 * h)));
    }
    Ok(j)
}

/// The Jacobian of [`residual`] with respect to `θ`, analytic: for every element the
/// variable-projection derivative `∂r = −(P⊥·∂M·y + (M⁺)ᵀ·∂Mᵀ·r)` of `r = b − M·M⁺b`,
/// `M = A·Z` ([`super::basis::Factor::residual_derivative`]; Golub & Pereyra 1973, eq. 4.1).
///
/// `∂A` has one (real pole) or two (pair) non-zero columns per parameter: `∂φ/∂q = 1/(p − q)²`,
/// for a pair `∂φ₁ = a²·∂q + b²·∂q̄`, `∂φ₂ = j(a²·∂q − b²·∂q̄)` with `a = 1/(p − q)`,
/// `b = 1/(p − q̄)`, chained with `∂q/∂θ` of the parametrisation ([`Parametrisation::moves`]).
/// For `ρ ≥ 2` the coefficients live in the null space of the moment constraints `G(θ)c = 0`;
/// the residual depends on that space only, so any smooth basis of it gives the same
/// derivative, and the one through `Z` with `∂Z = −G⁺·∂G·Z` (the derivative of
/// `(I − G⁺G)·Z`, `G` of full row rank) keeps the formula closed:
/// `∂M·y = ∂A·c − A·G⁺·∂G·c` and `∂Mᵀr = Zᵀ(∂Aᵀr − ∂Gᵀ·G⁺ᵀAᵀr)` with `c = Z·y`.
///
/// # Errors
/// As [`residual`].
pub fn jacobian(
    par: &Parametrisation,
    t: &[f64],
    rho: usize,
    elements: &[ElementData],
) -> Result<DMatrix<f64>> {
    let (_, solved) = evaluate(par, t, rho, elements)?;
    Ok(jacobian_at(par, t, rho, elements, &solved))
}

/// [`jacobian`] from the solved residue problems at `θ`.
fn jacobian_at(
    par: &Parametrisation,
    t: &[f64],
    rho: usize,
    elements: &[ElementData],
    solved: &[Solved],
) -> DMatrix<f64> {
    let moves = par.moves(t);
    let np = t.len();
    let rows = solved.iter().map(|s| s.residual.len()).sum();
    let mut j = DMatrix::zeros(rows, np);
    let mut at = 0;
    for (data, s) in elements.iter().zip(solved) {
        let block = element_jacobian(&moves, rho, *data, s);
        j.view_mut((at, 0), (block.nrows(), np)).copy_from(&block);
        at += block.nrows();
    }
    j
}

/// One element's block of [`jacobian`].
fn element_jacobian(moves: &[Move], rho: usize, data: ElementData, s: &Solved) -> DMatrix<f64> {
    let l = data.points.len();
    let np = moves.len();
    let ncol = s.a.ncols();
    let (c, r) = (&s.coef, &s.residual);
    // the moment constraints' pseudo-inverse and G⁺ᵀAᵀr (ρ ≥ 2)
    let constraints = s.z.as_ref().map(|(z, pinv)| (z, pinv, pinv.tr_mul(&s.a.tr_mul(r))));
    let m = s.z.as_ref().map_or(ncol, |(z, _)| z.ncols());
    let mut v = DMatrix::zeros(2 * l, np);
    let mut w = DMatrix::zeros(m, np);
    let mut datr = DVector::zeros(ncol);
    for (k, mv) in moves.iter().enumerate() {
        let (dq, dqc) = (mv.dq, mv.dq.conj());
        datr.fill(0.0);
        // ∂A·c into column k of v, ∂Aᵀr at the moved columns
        for (i, (&p, &wt)) in data.points.iter().zip(data.weights).enumerate() {
            if mv.pair {
                let (a, b) = (1.0 / (p - mv.q), 1.0 / (p - mv.q.conj()));
                let (ta, tb) = (a * a * dq, b * b * dqc);
                let (d1, d2) = ((ta + tb) * wt, C64::new(0.0, 1.0) * (ta - tb) * wt);
                v[(i, k)] = d1.re * c[mv.col] + d2.re * c[mv.col + 1];
                v[(l + i, k)] = d1.im * c[mv.col] + d2.im * c[mv.col + 1];
                datr[mv.col] += d1.re * r[i] + d1.im * r[l + i];
                datr[mv.col + 1] += d2.re * r[i] + d2.im * r[l + i];
            } else {
                let a = 1.0 / (p - mv.q);
                let d = a * a * dq * wt;
                v[(i, k)] = d.re * c[mv.col];
                v[(l + i, k)] = d.im * c[mv.col];
                datr[mv.col] += d.re * r[i] + d.im * r[l + i];
            }
        }
        match &constraints {
            Some((z, pinv, h)) => {
                // ∂G (rows m = 0 … ρ−2): ∂(q^m) = m·q^{m−1}·∂q at the moved columns
                let rows = rho - 1;
                let mut dgc = DVector::zeros(rows);
                for mm in 1..rows {
                    let dqm = mv.q.powi(mm as i32 - 1) * (mm as f64) * dq;
                    let (g0, g1) = if mv.pair { (2.0 * dqm.re, -2.0 * dqm.im) } else { (dqm.re, 0.0) };
                    dgc[mm] = g0 * c[mv.col] + if mv.pair { g1 * c[mv.col + 1] } else { 0.0 };
                    datr[mv.col] -= g0 * h[mm];
                    if mv.pair {
                        datr[mv.col + 1] -= g1 * h[mm];
                    }
                }
                let adz = &s.a * (*pinv * dgc);
                for i in 0..2 * l {
                    v[(i, k)] -= adz[i];
                }
                w.set_column(k, &z.tr_mul(&datr));
            }
            _ => w.set_column(k, &datr),
        }
    }
    s.factor.residual_derivative(&v, &w)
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
    let Ok((mut r, solved)) = evaluate(par, &t, rho, elements) else {
        return Refined { theta: t, cost_start: f64::INFINITY, cost: f64::INFINITY, iterations: 0 };
    };
    let cost_start = r.norm_squared();
    let mut cost = cost_start;
    let np = t.len();
    if np == 0 || max_iter == 0 || cost == 0.0 {
        return Refined { theta: t, cost_start, cost, iterations: 0 };
    }
    let mut jac = jacobian_at(par, &t, rho, elements, &solved);
    drop(solved);
    let mut a = jac.tr_mul(&jac);
    let mut g = jac.tr_mul(&r);
    // Marquardt's scaling: the damping is μ·diag(JᵀJ), so μ is dimensionless and starts at
    // τ = 1e-3 (Madsen, Nielsen & Tingleff 2004, §3.2, with D = diag(JᵀJ))
    let mut mu = 1e-3;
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
        // a step whose poles make a basis function overflow at a line is rejected like one that
        // raises the cost
        let (rn, solved) = match evaluate(par, &tn, rho, elements) {
            Ok(e) => e,
            Err(_) => (DVector::from_element(1, f64::INFINITY), Vec::new()),
        };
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
            jac = jacobian_at(par, &t, rho, elements, &solved);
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
///
/// # Errors
/// The residue problem of the kept poles fails (a basis function overflowing at a line).
pub(super) fn polish(
    problem: &super::init::Problem,
    elements: &[ElementData],
    sk: &super::init::Sk,
    warnings: &mut Vec<String>,
) -> Result<Polished> {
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
    let fits: Vec<super::basis::LinearFit> = elements
        .iter()
        .enumerate()
        .map(|(k, e)| {
            fit_element(&poles, rho, *e).map_err(|err| {
                let (o, i) = (k / problem.nu, k % problem.nu);
                err.context(format!(
                    "order {}, element {} ← {}",
                    problem.n, problem.frf.outputs[o], problem.frf.inputs[i]
                ))
            })
        })
        .collect::<Result<_>>()?;
    let cost: f64 = fits.iter().map(|f| f.residual.iter().map(|r| r * r).sum::<f64>()).sum();
    let condition_residues = fits.iter().map(|f| f.condition).fold(0.0, f64::max);
    if condition_residues > 1e12 {
        warnings.push(format!(
            "the residue least-squares problem is ill-conditioned (condition {condition_residues:.1e}): \
             poles nearly coincide; lower the order"
        ));
    }
    Ok(Polished { par, theta, poles, fits, cost, condition_residues, iterations: refined.iterations })
}
