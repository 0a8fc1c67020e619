//! The generalised Nyquist count (Skogestad & Postlethwaite 2005, Theorem 4.9; Maciejowski 1989,
//! §2.8), on measured lines ([`generalized_nyquist`]) and on a discrete loop of models with
//! delays, on a grid of the unit circle fine enough to count ([`discrete_loop_verdict`]).
//!
//! The closed loop has `Z = P − N` poles in the right half plane (outside the unit circle),
//! where `P` is the number of open-loop unstable poles of `L` (not counting those on the axis)
//! and `N` the number of anticlockwise encirclements of the origin by `det(I + L)` along the
//! Nyquist contour, indented to the right around `m` poles at `s = 0` (`z = 1`). Only
//! `0 < f_min … f_max` is measured; with `φ` the phase of `det(I + L)` unwrapped along the
//! lines, the contour's phase change is `2·(φ(∞) − φ(0⁺)) − m·π` (the lower half mirrors the
//! upper one for a real system; the indentation turns `c/sᵐ` by `−mπ`), so
//! `N = (φ(∞) − φ(0⁺))/π − m/2`. The ends are where `det(I + L)` is real: `φ(0⁺) ≡ −m·π/2
//! (mod π)` and `φ(∞)` (or `φ` at the Nyquist frequency of a sampled loop) `≡ 0 (mod π)`; each
//! is taken as the allowed value nearest the measured end phase, with a warning when the
//! measured phase is far from it (the data do not reach the ends) or when the phase jumps by
//! more than 60° between lines (too coarse to count encirclements).
//!
//! For a sampled loop the unit circle maps to `0 ≤ f ≤ f_s/2` and the same count holds (the
//! exterior of the circle is the image of the right half plane under `z = e^{sT}`).

use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// What the generalised Nyquist criterion says.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NyquistVerdict {
    /// `P`: open-loop poles in the right half plane (given).
    pub open_loop_unstable: usize,
    /// `m`: open-loop poles at `s = 0` (indented).
    pub integrators: usize,
    /// `N`: anticlockwise encirclements of the origin by `det(I + L)`.
    pub encirclements: i64,
    /// `Z = P − N`: closed-loop poles in the right half plane.
    pub closed_loop_unstable: i64,
    /// `Z == 0` and the verdict is conclusive.
    pub stable: bool,
    /// The verdict: stable, unstable, or inconclusive (with [`NyquistVerdict::reason`]).
    pub verdict: Verdict,
    /// Why the verdict is inconclusive (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// `min |det(I + L)|` over the lines (how close the locus comes to the origin).
    pub min_abs_det: f64,
    /// Frequency of that minimum.
    pub min_abs_det_f_hz: f64,
    /// Coarse grid, ends not reached, a near pass of the origin.
    pub warnings: Vec<String>,
}

/// What the Nyquist count says about the closed loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// `Z = 0` from data that reach both ends and a grid fine enough to count.
    Stable,
    /// `Z > 0` from such data.
    Unstable,
    /// The count cannot be trusted: a negative `Z` (the data contradict `P` or `m`), ends not
    /// reached, or a grid too coarse to count encirclements.
    Inconclusive,
}

impl NyquistVerdict {
    /// One line: the verdict with `N`, `P`, `m` and `Z`.
    pub fn headline(&self) -> String {
        let counts = format!(
            "N = {}, P = {}, m = {}, Z = {}",
            self.encirclements, self.open_loop_unstable, self.integrators, self.closed_loop_unstable
        );
        match self.verdict {
            Verdict::Stable => format!("stable ({counts})"),
            Verdict::Unstable => {
                format!("UNSTABLE, {} closed-loop pole(s) in the RHP ({counts})", self.closed_loop_unstable)
            }
            Verdict::Inconclusive => format!(
                "inconclusive: {} ({counts})",
                self.reason.as_deref().unwrap_or("the count cannot be trusted")
            ),
        }
    }
}

/// Largest phase step of `det(I + L)` between adjacent lines before the count is called unreliable.
pub const MAX_PHASE_STEP_DEG: f64 = 60.0;
/// Largest distance of a measured end phase from the value where `det(I + L)` is real.
pub const MAX_END_GAP_DEG: f64 = 30.0;

/// The generalised Nyquist verdict from `det(I + L)` at increasing positive `freq_hz` (module doc).
///
/// # Errors
/// Fewer than 2 lines, or non-positive frequencies.
///
/// # Panics
/// If `det` has fewer values than `freq_hz`.
pub fn generalized_nyquist(
    freq_hz: &[f64],
    det: &[C64],
    integrators: usize,
    open_loop_unstable: usize,
) -> Result<NyquistVerdict> {
    if freq_hz.len() < 2 || det.len() != freq_hz.len() {
        return Err(Error::usage("the Nyquist count needs det(I + L) at two or more lines"));
    }
    if freq_hz.iter().any(|f| f.is_nan() || *f <= 0.0) {
        return Err(Error::usage("the Nyquist count needs positive frequencies"));
    }
    let mut warnings = Vec::new();
    let mut reasons: Vec<&str> = Vec::new();
    let ph = crate::numerics::phase::unwrapped_phase_deg(det);
    let coarse: Vec<(usize, f64)> = (1..ph.len())
        .map(|k| (k, (ph[k] - ph[k - 1]).abs()))
        .filter(|&(_, step)| step > MAX_PHASE_STEP_DEG)
        .collect();
    if !coarse.is_empty() {
        reasons.push("the grid is too coarse to count encirclements");
    }
    if coarse.len() <= 3 {
        for &(k, step) in &coarse {
            warnings.push(format!(
                "the phase of det(I + L) turns by {step:.0}° between {} Hz and {} Hz: the grid is too coarse to count encirclements reliably",
                freq_hz[k - 1],
                freq_hz[k]
            ));
        }
    } else {
        // noisy lines: one warning for all of them
        let worst = coarse.iter().map(|c| c.1).fold(0.0, f64::max);
        warnings.push(format!(
            "the phase of det(I + L) turns by more than {MAX_PHASE_STEP_DEG}° between neighbouring lines at {} places from {} Hz to {} Hz (up to {worst:.0}°): the grid is too coarse, or the lines too noisy, to count encirclements reliably",
            coarse.len(),
            freq_hz[coarse[0].0 - 1],
            freq_hz[coarse[coarse.len() - 1].0]
        ));
    }
    let m = integrators as f64;
    // φ(0⁺) ∈ {−m·180/2 + k·180}, φ(end) ∈ {k·180}: nearest to the measured ends
    let lo = ph[0];
    let k0 = ((lo + m * 90.0) / 180.0).round();
    let phi0 = k0 * 180.0 - m * 90.0;
    let hi = *ph.last().expect("two lines");
    let k1 = (hi / 180.0).round();
    let phi1 = k1 * 180.0;
    if (lo - phi0).abs() > MAX_END_GAP_DEG {
        reasons.push("the data do not reach low enough");
        warnings.push(format!(
            "at the lowest line ({} Hz) det(I + L) has phase {lo:.0}°, {:.0}° from its low-frequency limit (m = {integrators} integrators): the data may not reach low enough",
            freq_hz[0],
            (lo - phi0).abs()
        ));
    }
    if (hi - phi1).abs() > MAX_END_GAP_DEG {
        reasons.push("the data do not reach high enough");
        warnings.push(format!(
            "at the highest line ({} Hz) det(I + L) has phase {hi:.0}°, {:.0}° from real: encirclements above the band cannot be excluded",
            freq_hz[freq_hz.len() - 1],
            (hi - phi1).abs()
        ));
    }
    // N = (φ(∞) − φ(0⁺))/π − m/2 = k1 − k0 (the m/2 is inside φ0)
    let n_enc = (k1 - k0) as i64;
    let z = open_loop_unstable as i64 - n_enc;
    if z < 0 {
        reasons.insert(0, "Z < 0: the data contradict the open-loop RHP poles P or the integrators m given");
        warnings.push(format!(
            "Z = P − N = {z} < 0 is impossible: the data contradict P = {open_loop_unstable} or m = {integrators} (e.g. plant integrators not declared)"
        ));
    }
    let (kmin, dmin) =
        det.iter().map(|d| d.norm()).enumerate().min_by(|a, b| a.1.total_cmp(&b.1)).expect("two lines");
    if dmin < 0.05 {
        warnings.push(format!(
            "det(I + L) passes within {dmin:.3} of the origin at {} Hz: the verdict is marginal",
            freq_hz[kmin]
        ));
    }
    Ok(NyquistVerdict {
        open_loop_unstable,
        integrators,
        encirclements: n_enc,
        closed_loop_unstable: z,
        stable: z == 0 && reasons.is_empty(),
        verdict: match (reasons.is_empty(), z) {
            (false, _) => Verdict::Inconclusive,
            (true, 0) => Verdict::Stable,
            (true, _) => Verdict::Unstable,
        },
        reason: (!reasons.is_empty()).then(|| reasons.join("; ")),
        min_abs_det: dmin,
        min_abs_det_f_hz: freq_hz[kmin],
        warnings,
    })
}

/// Points on the unit circle at most for [`discrete_loop_verdict`].
pub const MAX_CIRCLE_POINTS: usize = 1 << 22;

/// Largest phase step of `det(I + L)` between neighbouring points that
/// [`discrete_loop_verdict`] leaves unrefined.
const REFINE_STEP_DEG: f64 = 20.0;

/// The generalised Nyquist verdict of the sampled loop `L = G K` of the discrete `plant` and
/// controller `k` (delays as `e^{−jθd}`), from `det(I + L)` on the upper unit circle `z = e^{jθ}`,
/// `0 < θ ≤ π` (module doc): `P` counts the poles of `plant` and of `k`'s rational part outside
/// the unit circle, `m` those at `z = 1`. The grid has `16·(Σd + n + 8)` uniform points (at most
/// 20° of the delays' phase between neighbours), 64 logarithmic ones below the first, and is
/// bisected wherever the phase of `det(I + L)` still turns by more than 20° between neighbours
/// (up to [`MAX_CIRCLE_POINTS`]). This is the stability test for loops whose delays are too long
/// to realise as states ([`crate::lti::delayed::DENSE_DELAY_LIMIT`]).
///
/// # Errors
/// A continuous model, sample times or channels that do not fit, a pole of the loop on the
/// unit circle other than `z = 1` (the count is undefined there).
///
/// # Panics
/// Never: the grid always has its last point.
pub fn discrete_loop_verdict(
    plant: &crate::lti::StateSpace,
    k: &crate::lti::DelayedSs,
) -> Result<NyquistVerdict> {
    use crate::lti::Domain;
    use crate::lti::freqresp::FrequencyEvaluator;
    use rayon::prelude::*;
    let (Domain::Discrete { dt }, Domain::Discrete { dt: dk }) = (plant.domain, k.domain()) else {
        return Err(Error::usage("the sampled Nyquist count needs a discrete plant and controller"));
    };
    if ((dt - dk) / dt).abs() > 1e-9 {
        return Err(Error::usage(format!(
            "plant sample time {dt} s and controller sample time {dk} s differ"
        )));
    }
    let ny = plant.n_outputs();
    if k.n_inputs() != ny || k.n_outputs() != plant.n_inputs() {
        return Err(Error::data(format!(
            "the controller maps {} signals to {}, the plant has {ny} outputs and {} inputs",
            k.n_inputs(),
            k.n_outputs(),
            plant.n_inputs()
        )));
    }
    let (mut p, mut m) = (0, 0);
    for q in plant.try_poles()?.into_iter().chain(k.rational.try_poles()?) {
        if (q - C64::new(1.0, 0.0)).norm() <= 1e-8 {
            m += 1;
        } else if (q.norm() - 1.0).abs() <= 1e-10 {
            return Err(Error::numerical(format!(
                "the loop has a pole on the unit circle at z = {:.6}{:+.6}j: the Nyquist count is undefined",
                q.re, q.im
            )));
        } else if q.norm() > 1.0 {
            p += 1;
        }
    }
    let (pe, ke) = (FrequencyEvaluator::new(plant), FrequencyEvaluator::new(&k.rational));
    let det_at = |theta: f64| -> Result<C64> {
        let z = C64::from_polar(1.0, theta);
        let g = pe.at(z)?;
        let kk = k.on_circle(ke.at(z)?, theta);
        Ok((DMatrix::<C64>::identity(ny, ny) + g * kk).lu().determinant())
    };
    let n = plant.n_states() + k.rational.n_states();
    let uniform = (16 * (k.total_delay() + n + 8)).clamp(1024, MAX_CIRCLE_POINTS / 2);
    let step = std::f64::consts::PI / uniform as f64;
    let mut theta: Vec<f64> = (0..64).map(|j| step * 10f64.powf(-6.0 + 6.0 * j as f64 / 64.0)).collect();
    theta.extend((1..=uniform).map(|j| step * j as f64));
    *theta.last_mut().expect("points") = std::f64::consts::PI;
    let mut det: Vec<C64> = theta.par_iter().map(|&t| det_at(t)).collect::<Result<_>>()?;
    for _ in 0..12 {
        let coarse: Vec<usize> = (1..theta.len())
            .filter(|&j| (det[j] / det[j - 1]).arg().abs().to_degrees() > REFINE_STEP_DEG)
            .collect();
        if coarse.is_empty() || theta.len() + coarse.len() > MAX_CIRCLE_POINTS {
            break;
        }
        let mid: Vec<f64> = coarse.iter().map(|&j| 0.5 * (theta[j - 1] + theta[j])).collect();
        let mid_det: Vec<C64> = mid.par_iter().map(|&t| det_at(t)).collect::<Result<_>>()?;
        let (mut t2, mut d2) =
            (Vec::with_capacity(theta.len() + mid.len()), Vec::with_capacity(det.len() + mid.len()));
        let mut c = 0;
        for j in 0..theta.len() {
            if c < coarse.len() && coarse[c] == j {
                t2.push(mid[c]);
                d2.push(mid_det[c]);
                c += 1;
            }
            t2.push(theta[j]);
            d2.push(det[j]);
        }
        (theta, det) = (t2, d2);
    }
    let freq: Vec<f64> = theta.iter().map(|t| t / (std::f64::consts::TAU * dt)).collect();
    generalized_nyquist(&freq, &det, m, p)
}
