//! The report of a fit (module doc of [`super`]): cost and degrees of freedom, the poles'
//! standard deviations from the variable-projection Jacobian, every mode's F-test, the
//! per-element errors and zeros, and the warnings.

use super::basis::ElementData;
use super::init::{Problem, Sk, cost_of};
use super::lm::{self, Polished};
use super::realise::{Realised, all_poles, singular_values};
use super::{
    Complex, ElementFit, Fit, FitMethod, FitReport, FitVerdict, Grade, ModeTest, Weighting, ZERO_AT_INFINITY,
    element_errors, pole_info,
};
use crate::C64;
use crate::error::Result;
use crate::lti::Domain;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};
use std::f64::consts::TAU;

/// The report of the fit and the model.
pub(super) fn report(
    problem: &Problem,
    elements: &[ElementData],
    sk: &Sk,
    polished: &Polished,
    realised: Realised,
    mut warnings: Vec<String>,
) -> Result<Fit> {
    let Problem { frf, opts, ny, nu, n, rho, weighting, nl, n_params, scale, .. } = *problem;
    let freq = &problem.freq;
    let cost = polished.cost;
    let Realised { mode_pole, n_real, residues, model, transfer_function, .. } = realised;
    let dof = 2 * nl * ny * nu - n_params; // > 0, checked above
    let normalised_cost = 2.0 * cost / dof as f64;
    // with σ estimated from ν_c complex degrees of freedom, |e|²/σ̂² ~ F(2, 2ν_c) whose mean
    // is ν_c/(ν_c − 1): that, not 1, is what a perfect model reaches
    // (SISO only: the elements of a MIMO estimate combine several experiments, each with
    // its own degrees of freedom)
    let expected_normalised_cost = match (weighting, frf.dof) {
        (Weighting::Std, _) if ny * nu > 1 => None,
        (Weighting::Std, Some(nc)) if nc > 1.0 => Some(nc / (nc - 1.0)),
        (Weighting::Std, None) => Some(1.0),
        _ => None,
    };
    let modes = mode_tests(problem, elements, polished, &mode_pole, &residues, dof, &mut warnings)?;
    if let Some(note) = rank_note(&modes, polished.poles.real.len(), opts.rank_tol, model.n_states()) {
        warnings.push(note);
    }
    let (element_fits, mut relative) = element_fits(problem, &model)?;
    let all_poles = all_poles(&mode_pole, n_real);
    let verdict = verdict(weighting, normalised_cost, expected_normalised_cost, &mut relative);
    if verdict.grade != Grade::Good {
        warnings.push(verdict_warning(&verdict));
    }
    let report = FitReport {
        method: FitMethod::SkLm,
        order: n,
        relative_degree: rho,
        states: model.n_states(),
        weighting,
        stable: opts.stable,
        lines: nl,
        freq_range_hz: [freq[0], freq[nl - 1]],
        frequency_scale_rad_s: matches!(opts.domain, Domain::Continuous).then_some(scale),
        sk_iterations: sk.iterations,
        sk_converged: sk.converged,
        lm_iterations: polished.iterations,
        cost_sk: sk.cost,
        cost,
        dof,
        normalised_cost,
        expected_normalised_cost,
        // a singular system reports the largest finite number rather than JSON-less infinity
        condition_sk: sk.condition.min(f64::MAX),
        condition_residues: polished.condition_residues.min(f64::MAX),
        poles: all_poles.iter().map(|&q| pole_info(q, opts.domain)).collect(),
        modes,
        elements: element_fits,
        verdict: Some(verdict),
        warnings,
    };
    Ok(Fit { model, transfer_function, report })
}

/// Covariance of θ from the variable-projection Jacobian at the optimum, `Cov θ = s²(JᵀJ)⁻¹`
/// with `s² = V/ν` (Golub & Pereyra 1973, §6; Pintelon & Schoukens §9.4).
fn theta_covariance(
    polished: &Polished,
    rho: usize,
    elements: &[ElementData],
    dof: usize,
) -> Option<nalgebra::DMatrix<f64>> {
    lm::jacobian(&polished.par, &polished.theta, rho, elements)
        .ok()
        .and_then(|j| j.tr_mul(&j).try_inverse())
        .filter(|_| dof > 0)
        .map(|m| m * (polished.cost / dof as f64))
}

/// Standard deviations of mode `k`'s frequency (Hz) and damping: the covariance of θ carried
/// through the gradient of `(f, ζ)`, taken by central differences over the mode's parameters.
fn mode_std(problem: &Problem, polished: &Polished, cov: &nalgebra::DMatrix<f64>, k: usize) -> (f64, f64) {
    let Polished { par, theta, poles, .. } = polished;
    let idx: Vec<usize> = if k < poles.real.len() {
        vec![k]
    } else {
        vec![par.n_real + 2 * (k - poles.real.len()), par.n_real + 2 * (k - poles.real.len()) + 1]
    };
    let domain = problem.opts.domain;
    let info_at = |t: &[f64]| {
        let p = par.poles(t);
        let q = if k < p.real.len() { C64::new(p.real[k], 0.0) } else { p.pairs[k - p.real.len()] };
        let q = if matches!(domain, Domain::Continuous) { q * problem.scale } else { q };
        let i = pole_info(q, domain);
        (i.f_hz, i.zeta)
    };
    let mut grad = Vec::with_capacity(idx.len());
    for &i in &idx {
        let h = 1e-6 * theta[i].abs().max(1.0);
        let (mut tp, mut tm) = (theta.clone(), theta.clone());
        tp[i] += h;
        tm[i] -= h;
        let (a, b) = (info_at(&tp), info_at(&tm));
        grad.push(((a.0 - b.0) / (2.0 * h), (a.1 - b.1) / (2.0 * h)));
    }
    let (mut vf, mut vz) = (0.0, 0.0);
    for (a, &i) in idx.iter().enumerate() {
        for (b, &j) in idx.iter().enumerate() {
            vf += grad[a].0 * cov[(i, j)] * grad[b].0;
            vz += grad[a].1 * cov[(i, j)] * grad[b].1;
        }
    }
    (vf.max(0.0).sqrt(), vz.max(0.0).sqrt())
}

/// Every mode's significance (the F-test of the model with the mode removed), the std of its
/// frequency and damping, and the warnings about insignificant, poorly determined or boundary
/// modes.
fn mode_tests(
    problem: &Problem,
    elements: &[ElementData],
    polished: &Polished,
    mode_pole: &[C64],
    residues: &[nalgebra::DMatrix<C64>],
    dof: usize,
    warnings: &mut Vec<String>,
) -> Result<Vec<ModeTest>> {
    let Problem { opts, ny, nu, rho, w_hi, .. } = *problem;
    let (poles, cost) = (&polished.poles, polished.cost);
    let theta_cov = theta_covariance(polished, rho, elements, dof);
    let fdist_dof = dof.max(1) as f64;
    let mut modes = Vec::with_capacity(mode_pole.len());
    for k in 0..mode_pole.len() {
        let is_pair = k >= poles.real.len();
        let mut reduced = poles.clone();
        if is_pair {
            reduced.pairs.remove(k - poles.real.len());
        } else {
            reduced.real.remove(k);
        }
        let removed_order = if is_pair { 2 } else { 1 };
        let sv = singular_values(&residues[k])?;
        let info = pole_info(mode_pole[k], opts.domain);
        let (f_statistic, p_value) = if reduced.order() < rho || reduced.order() == 0 && rho > 0 {
            (None, None)
        } else {
            let reduced_cost = cost_of(&reduced, rho, elements);
            let kappa = (removed_order + ny * nu * removed_order) as f64;
            // capped so that a noise-free fit (V → 0) still writes a number
            let f = (((reduced_cost - cost).max(0.0) / kappa) / (cost.max(f64::MIN_POSITIVE) / fdist_dof))
                .min(f64::MAX);
            let p = FisherSnedecor::new(kappa, fdist_dof).map(|d| d.sf(f)).unwrap_or(1.0);
            (Some(f), Some(if p.is_finite() { p.clamp(0.0, 1.0) } else { 1.0 }))
        };
        if let (Some(f), Some(p)) = (f_statistic, p_value)
            && p > 0.01
        {
            warnings.push(format!(
                "the mode at {:.4} Hz (ζ = {:.3}) is not significant (F = {:.3}, p = {:.2}): the order is probably too high",
                info.f_hz, info.zeta, f, p
            ));
        }
        let std = theta_cov.as_ref().map(|cov| mode_std(problem, polished, cov, k));
        let (f_hz_std, zeta_std) = (std.map(|s| s.0), std.map(|s| s.1));
        if let Some(sd) = f_hz_std.filter(|&sd| sd > 0.5 * info.f_hz) {
            warnings.push(format!(
                "the mode at {:.4} Hz is poorly determined (std of its frequency {sd:.3} Hz): the order is probably too high",
                info.f_hz
            ));
        }
        // continuous-equivalent real part against the band's top: ~0 means the stability
        // constraint holds the pole on the boundary
        let s_re = -info.zeta * TAU * info.f_hz;
        if opts.stable && s_re > -1e-9 * w_hi {
            warnings.push(format!(
                "the mode at {:.4} Hz sits on the stability boundary (the stability constraint is active): \
                 the data ask for an integrator or an unstable pole (allow unstable poles), or the order is too high",
                info.f_hz
            ));
        }
        modes.push(ModeTest {
            f_hz: info.f_hz,
            zeta: info.zeta,
            f_hz_std,
            zeta_std,
            f_statistic,
            p_value,
            residue_singular_values: sv,
        });
    }
    Ok(modes)
}

/// Nearly rank-deficient residue matrices (noise keeps them full rank): which tolerance would
/// give the smaller realisation. `n_real` modes come first, the rest are pairs.
fn rank_note(modes: &[ModeTest], n_real: usize, rank_tol: f64, states: usize) -> Option<String> {
    let ratios: Vec<(usize, Vec<f64>)> = modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let sv = &m.residue_singular_values;
            let s1 = sv.first().copied().unwrap_or(0.0);
            (k, sv.iter().map(|s| if s1 > 0.0 { s / s1 } else { 0.0 }).collect())
        })
        .collect();
    let small = ratios.iter().flat_map(|(_, r)| r.iter().copied()).filter(|&r| r > rank_tol && r < 1e-2);
    let largest_small = small.reduce(f64::max)?;
    let tol = 10f64.powf((2.0 * largest_small).log10().ceil());
    let fewer: usize = ratios
        .iter()
        .map(|(k, r)| r.iter().filter(|&&x| x > tol).count() * if *k >= n_real { 2 } else { 1 })
        .sum();
    Some(format!(
        "the realisation has {states} states, but residue matrices are nearly of lower rank (σ_i/σ_1 ≤ {largest_small:.1e}): \
         a rank tolerance of {tol:e} gives {fewer} states"
    ))
}

/// Per-element errors of the realised model over the fitted lines, and its zeros; with the
/// relative error of every line (for the verdict).
fn element_fits(problem: &Problem, model: &crate::lti::StateSpace) -> Result<(Vec<ElementFit>, Vec<f64>)> {
    let Problem { frf, ny, nu, nl, scale, .. } = *problem;
    let values = &problem.values;
    let response = model.frequency_response(&problem.freq)?;
    let mut element_fits = Vec::with_capacity(ny * nu);
    let mut relative: Vec<f64> = Vec::with_capacity(nl * ny * nu);
    for o in 0..ny {
        for i in 0..nu {
            let m: Vec<C64> = response.iter().map(|g| g[(o, i)]).collect();
            relative.extend(
                m.iter()
                    .zip(&values[o * nu + i])
                    .filter(|(_, h)| h.norm() > 0.0)
                    .map(|(g, h)| (g - h).norm() / h.norm()),
            );
            let (rms_rel, max_rel, rms_db, max_db, rms_deg, max_deg) =
                element_errors(&m, &values[o * nu + i]);
            let zeros = model
                .element_zeros(o, i, scale, ZERO_AT_INFINITY)?
                .into_iter()
                .map(|z| Complex { re: z.re, im: z.im })
                .collect();
            element_fits.push(ElementFit {
                output: frf.outputs[o].clone(),
                input: frf.inputs[i].clone(),
                rms_rel,
                max_rel,
                rms_db,
                max_db,
                rms_deg,
                max_deg,
                zeros,
            });
        }
    }
    Ok((element_fits, relative))
}

/// The verdict of a fit ([`FitVerdict`]): `2V/ν` over its error-free value with std weighting,
/// else the median relative error (`relative` is reordered).
pub(super) fn verdict(
    weighting: Weighting,
    normalised_cost: f64,
    expected: Option<f64>,
    relative: &mut [f64],
) -> FitVerdict {
    let median_rel = if relative.is_empty() {
        0.0
    } else {
        let mid = relative.len() / 2;
        let (_, m, _) = relative.select_nth_unstable_by(mid, f64::total_cmp);
        *m
    };
    let std_weighted = weighting == Weighting::Std;
    let (criterion, value) = if std_weighted {
        ("normalised-cost-ratio", normalised_cost / expected.unwrap_or(1.0))
    } else {
        ("median-relative-error", median_rel)
    };
    let (good_below, poor_above) = super::VERDICT_THRESHOLDS[usize::from(!std_weighted)];
    FitVerdict {
        grade: FitVerdict::grade_of(std_weighted, value),
        criterion: criterion.to_string(),
        value,
        good_below,
        poor_above,
        median_rel,
        suggestion: None,
    }
}

/// The warning of a verdict that is not good.
pub(super) fn verdict_warning(v: &FitVerdict) -> String {
    let what = if v.criterion == "normalised-cost-ratio" {
        format!(
            "2V/ν is {} times its error-free value (good ≤ {}, poor > {})",
            crate::error::show_rounded(v.value, 3),
            v.good_below,
            v.poor_above
        )
    } else {
        format!(
            "the median relative error is {:.1} % (good ≤ {} %, poor > {} %)",
            100.0 * v.value,
            100.0 * v.good_below,
            100.0 * v.poor_above
        )
    };
    match v.grade {
        Grade::Poor => format!("the fit failed: the model does not follow the data; {what}"),
        _ => format!("the model error is visible: {what}"),
    }
}
