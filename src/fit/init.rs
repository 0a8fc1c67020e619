//! Stages 1–2 of the rational fit (module doc of [`super`]): the problem set up from the FRF and
//! the options — checks, line weights, the scaled evaluation points — and Levy's linearisation
//! followed by Sanathanan–Koerner iterations in a partial-fraction basis from starting poles
//! spread over the band.

use super::basis::{ElementData, PoleSet, fit_element, sk_step};
use super::{FitOptions, RELATIVE_FLOOR, Weighting};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::lti::Domain;
use std::f64::consts::TAU;

/// A fit problem, checked: the data at the fitted lines, their weights and the scaled points.
pub(super) struct Problem<'a> {
    /// The FRF.
    pub frf: &'a Frf,
    /// The options.
    pub opts: &'a FitOptions,
    /// Outputs and inputs.
    pub ny: usize,
    /// Inputs.
    pub nu: usize,
    /// Order `n`.
    pub n: usize,
    /// Relative degree `ρ`.
    pub rho: usize,
    /// The weighting used (`Auto` resolved).
    pub weighting: Weighting,
    /// Lines fitted (weight > 0).
    pub nl: usize,
    /// Their frequencies in Hz.
    pub freq: Vec<f64>,
    /// Parameters of the model (poles and linear coefficients).
    pub n_params: usize,
    /// Frequency scale `ω₀` (continuous) or 1.
    pub scale: f64,
    /// The band in rad/s.
    pub w_lo: f64,
    /// Top of the band.
    pub w_hi: f64,
    /// Evaluation points (scaled `s` or `z`) per fitted line.
    points: Vec<C64>,
    /// Per element `o·nu + i`: the data at the fitted lines.
    pub values: Vec<Vec<C64>>,
    /// Per element: the weights.
    weights: Vec<Vec<f64>>,
    /// Per element: the band factors over the element's rms magnitude (an absolute error of
    /// every element brought to one scale): the weights of the second start.
    normalised: Vec<Vec<f64>>,
}

impl<'a> Problem<'a> {
    /// Check the options against the data and build the weighted problem.
    pub fn new(frf: &'a Frf, opts: &'a FitOptions) -> Result<Problem<'a>> {
        let (ny, nu, nf) = frf.shape();
        let n = opts.order;
        let rho = opts.relative_degree;
        if n == 0 {
            return Err(Error::usage("the order must be at least 1"));
        }
        if rho > n {
            return Err(Error::usage(format!("relative degree {rho} exceeds the order {n}")));
        }
        if !(opts.rank_tol >= 0.0 && opts.rank_tol < 1.0) {
            return Err(Error::usage(format!("rank tolerance {} must lie in [0, 1)", opts.rank_tol)));
        }
        let weighting = match opts.weighting {
            Weighting::Auto if frf.std.is_some() => Weighting::Std,
            Weighting::Auto => Weighting::Relative,
            Weighting::Std if frf.std.is_none() => {
                return Err(Error::usage("std weighting needs an FRF with 'std'").with_field("weighting"));
            }
            w => w,
        };
        if let Domain::Discrete { dt } = opts.domain
            && let Some(f) = frf.freq_hz.iter().find(|&&f| f * dt > 0.5 + 1e-12)
        {
            return Err(Error::usage(format!(
                "line {f} Hz lies above the Nyquist frequency {} Hz of the discrete model",
                0.5 / dt
            )));
        }
        // line weights from the bands; lines with weight 0 are not fitted
        let band_factor: Vec<f64> = frf
            .freq_hz
            .iter()
            .map(|&f| {
                opts.band_weights
                    .iter()
                    .filter(|(lo, hi, _)| f >= *lo && f <= *hi)
                    .map(|b| b.2)
                    .product::<f64>()
            })
            .collect();
        if opts.band_weights.iter().any(|b| !(b.2 >= 0.0 && b.2.is_finite())) {
            return Err(Error::usage("band weight factors must be finite and non-negative"));
        }
        let used: Vec<usize> = (0..nf).filter(|&l| band_factor[l] > 0.0).collect();
        let nl = used.len();
        let freq: Vec<f64> = used.iter().map(|&l| frf.freq_hz[l]).collect();
        let per_element = n + usize::from(rho == 0);
        if 2 * nl < per_element + n {
            return Err(Error::usage(format!(
                "order {n} needs at least {} lines, the fit has {nl}",
                (per_element + n).div_ceil(2)
            )));
        }
        let n_linear = n - rho.saturating_sub(1) + usize::from(rho == 0);
        let n_params = n + ny * nu * n_linear;
        if 2 * nl * ny * nu <= n_params {
            return Err(Error::usage(format!(
                "order {n} has {n_params} parameters but the {nl} lines give only {} real data: \
                 lower the order or fit more lines",
                2 * nl * ny * nu
            )));
        }
        let (w_lo, w_hi) = (TAU * freq[0], TAU * freq[nl - 1]);
        let scale = match opts.domain {
            Domain::Continuous => w_hi,
            Domain::Discrete { .. } => 1.0,
        };
        let points: Vec<C64> = freq
            .iter()
            .map(|&f| match opts.domain {
                Domain::Continuous => C64::new(0.0, TAU * f / scale),
                d => d.point(f),
            })
            .collect();
        let mut values: Vec<Vec<C64>> = Vec::with_capacity(ny * nu);
        let mut weights: Vec<Vec<f64>> = Vec::with_capacity(ny * nu);
        let mut normalised: Vec<Vec<f64>> = Vec::with_capacity(ny * nu);
        let h_max = used
            .iter()
            .flat_map(|&l| (0..ny).flat_map(move |o| (0..nu).map(move |i| (o, i, l))))
            .map(|(o, i, l)| frf.at(o, i, l).norm())
            .fold(0.0, f64::max);
        if weighting == Weighting::Relative && h_max == 0.0 {
            return Err(Error::data("the FRF is zero at every fitted line: nothing to fit"));
        }
        for o in 0..ny {
            for i in 0..nu {
                let h: Vec<C64> = used.iter().map(|&l| frf.at(o, i, l)).collect();
                let std = frf.element_std(o, i);
                let mut w = Vec::with_capacity(nl);
                for (k, &l) in used.iter().enumerate() {
                    let base = match weighting {
                        Weighting::Std => {
                            let s = std.expect("checked")[l];
                            if s.is_nan() || s <= 0.0 {
                                return Err(Error::data(format!(
                                    "std of {}/{} is 0 at {} Hz: cannot weight by 1/std (weight relatively instead)",
                                    frf.outputs[o], frf.inputs[i], frf.freq_hz[l]
                                ))
                                .with_field("weighting"));
                            }
                            1.0 / s
                        }
                        // floored at RELATIVE_FLOOR of the largest magnitude, so that (nearly) zero
                        // elements — the off-diagonal of a decoupled plant — stay finite-weighted
                        Weighting::Relative => 1.0 / h[k].norm().max(RELATIVE_FLOOR * h_max),
                        _ => 1.0,
                    };
                    w.push(base * band_factor[l]);
                }
                // rms by a scaled sum (no overflow for |H| up to the fit's range)
                let top = h.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let rms = if top > 0.0 {
                    top * (h.iter().map(|v| (v.norm() / top).powi(2)).sum::<f64>() / nl as f64).sqrt()
                } else {
                    1.0
                };
                normalised.push(used.iter().map(|&l| band_factor[l] / rms).collect());
                values.push(h);
                weights.push(w);
            }
        }
        Ok(Problem {
            frf,
            opts,
            ny,
            nu,
            n,
            rho,
            weighting,
            nl,
            freq,
            n_params,
            scale,
            w_lo,
            w_hi,
            points,
            values,
            weights,
            normalised,
        })
    }

    /// The elements' data as the basis functions take them.
    pub fn elements(&self) -> Vec<ElementData<'_>> {
        self.values
            .iter()
            .zip(&self.weights)
            .map(|(v, w)| ElementData { points: &self.points, values: v, weights: w })
            .collect()
    }

    /// The elements' data with the weights of the second start: every element's absolute error
    /// over its rms magnitude.
    pub fn normalised_elements(&self) -> Vec<ElementData<'_>> {
        self.values
            .iter()
            .zip(&self.normalised)
            .map(|(v, w)| ElementData { points: &self.points, values: v, weights: w })
            .collect()
    }
}

/// The weighted cost `V` of the best residues for `poles` (infinite where a basis function
/// overflows at a line).
pub(super) fn cost_of(p: &PoleSet, rho: usize, elements: &[ElementData]) -> f64 {
    elements
        .iter()
        .map(|e| match fit_element(p, rho, *e) {
            Ok(f) => f.residual.iter().map(|r| r * r).sum::<f64>(),
            Err(_) => f64::INFINITY,
        })
        .sum()
}

/// What stages 1–2 found.
pub(super) struct Sk {
    /// The poles (sorted, stabilised when asked): of the iterates, the one of least cost.
    pub poles: PoleSet,
    /// Largest condition number of the SK systems.
    pub condition: f64,
    /// Iterations run.
    pub iterations: usize,
    /// `max|σ − 1| < 1e-10` reached.
    pub converged: bool,
    /// The cost `V` of `poles`.
    pub cost: f64,
}

/// Levy (first pass) and SK iterations in the partial-fraction basis, from the starting poles
/// spread over the band. The cost `V` (with `cost_elements`' weights) of every iterate is
/// evaluated and the least-cost one kept: with noisy data the SK iterates need not converge,
/// and the last one need not be the best (Gustavsen, IEEE Trans. Power Delivery 21(3), 2006,
/// §II; Pintelon & Schoukens 2012, §9.8). An iteration that fails (a relocated pole on a line,
/// lost to infinity) ends the iterations with the best iterate so far; a failing first step is
/// an error.
pub(super) fn sanathanan_koerner(
    problem: &Problem,
    elements: &[ElementData],
    cost_elements: &[ElementData],
    warnings: &mut Vec<String>,
) -> Result<Sk> {
    let (n, rho, opts) = (problem.n, problem.rho, problem.opts);
    let mut poles = starting_poles(n, problem.w_lo, problem.w_hi, opts.domain, problem.scale);
    let mut best = (cost_of(&poles, rho, cost_elements), poles.clone(), 0usize);
    let mut condition_sk: f64 = 0.0;
    let mut sk_iterations = 0;
    let mut sk_converged = false;
    let mut reflected = 0;
    let mut stopped = None;
    for _ in 0..opts.sk_iterations.max(1) {
        let step = sk_step(&poles, rho == 0, elements).and_then(|(next, dev, cond)| {
            if next.order() == n {
                Ok((next, dev, cond))
            } else {
                Err(Error::numerical(format!("the relocation lost poles ({} of {n} left)", next.order())))
            }
        });
        let (mut next, dev, cond) = match step {
            Ok(s) => s,
            Err(e) if sk_iterations == 0 => {
                return Err(Error::numerical(format!(
                    "order {n}: the first Sanathanan–Koerner step failed ({}); the data do not support order {n}",
                    e.message()
                )));
            }
            Err(e) => {
                stopped = Some(e);
                break;
            }
        };
        condition_sk = condition_sk.max(cond);
        sk_iterations += 1;
        reflected = if opts.stable { next.stabilize(opts.domain) } else { 0 };
        poles = next;
        let cost = cost_of(&poles, rho, cost_elements);
        if cost < best.0 {
            best = (cost, poles.clone(), sk_iterations);
        }
        if dev < 1e-10 {
            sk_converged = true;
            break;
        }
    }
    if let Some(e) = stopped {
        warnings.push(format!(
            "SK iteration {} failed ({}); the LM refinement starts from iteration {}'s poles",
            sk_iterations + 1,
            e.message(),
            best.2
        ));
    } else if !sk_converged {
        warnings.push(format!(
            "SK iterations did not converge in {sk_iterations} steps; the LM refinement starts from the poles of least cost (iteration {})",
            best.2
        ));
    }
    if reflected > 0 && best.2 == sk_iterations {
        warnings.push(format!(
            "{reflected} unstable pole(s) were reflected into the stable region in the last SK iteration"
        ));
    }
    if !best.0.is_finite() {
        return Err(Error::numerical(format!(
            "order {n}: no Sanathanan–Koerner iterate has finite cost (every one has a pole on a line); \
             the data do not support order {n}"
        )));
    }
    let (cost, poles, _) = best;
    Ok(Sk { poles, condition: condition_sk, iterations: sk_iterations, converged: sk_converged, cost })
}

/// Starting poles: complex pairs with damping 1 % at natural frequencies log-spaced over the
/// band, and one real pole at the band's geometric centre when `n` is odd (Gustavsen &
/// Semlyen 1999, §III); for discrete models the same s-plane poles mapped by `z = e^{s·dt}`.
fn starting_poles(n: usize, w_lo: f64, w_hi: f64, domain: Domain, scale: f64) -> PoleSet {
    let np = n / 2;
    let w_lo = w_lo.max(w_hi * 1e-6);
    let s_poles: Vec<C64> = (0..np)
        .map(|k| {
            let w = if np == 1 {
                (w_lo * w_hi).sqrt()
            } else {
                w_lo * (w_hi / w_lo).powf(k as f64 / (np - 1) as f64)
            };
            C64::new(-w / 100.0, w)
        })
        .collect();
    let real_s = (n % 2 == 1).then(|| -(w_lo * w_hi).sqrt());
    match domain {
        Domain::Continuous => PoleSet {
            real: real_s.map(|q| q / scale).into_iter().collect(),
            pairs: s_poles.iter().map(|q| q / scale).collect(),
        },
        Domain::Discrete { dt } => PoleSet {
            real: real_s.map(|q| (q * dt).exp()).into_iter().collect(),
            pairs: s_poles.iter().map(|q| (q * dt).exp()).collect(),
        },
    }
}
