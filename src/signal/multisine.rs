//! Multisines: Schroeder and random phases, synthesis, and crest-factor minimisation.
//!
//! `u(t) = Σ_{k=1}^{F} A_k cos(2π f_k t + φ_k)` — eq. (3.28), with Schroeder's phases
//! `φ_k = −k(k−1)π/F` (Schroeder 1970), where `k = 1..F` numbers the excited components
//! (not their harmonic index). Synthesis places `√N·A_k/2·e^{jφ_k}` in bin `f_k·N/fs` and takes
//! the inverse DFT of eq. (3.2), so every other bin is zero to rounding (≈1e-16 of the peak).

use super::metrics::crest_factor;
use crate::C64;
pub use crate::io::signal_file::CrestReport;
use crate::rng::{SeededRng, Stream};
use crate::spectral::{dft, idft};
use std::f64::consts::PI;

/// Schroeder phases `φ_k = −k(k−1)π/F` for `F` components, eq. (3.28).
pub fn schroeder_phases(f: usize) -> Vec<f64> {
    (1..=f)
        .map(|k| {
            let k = k as f64;
            // reduce modulo 2π exactly in k(k−1) mod 2F before multiplying by π/F
            let m = ((k * (k - 1.0)) as u64 % (2 * f as u64)) as f64;
            wrap(-m * PI / f as f64)
        })
        .collect()
}

/// Schroeder's phases for an arbitrary amplitude spectrum (Schroeder 1970, "Synthesis of
/// low-peak-factor signals and binary sequences with low autocorrelation", IEEE Trans. Inf.
/// Theory 16(1), eq. 11): `φ_k = −2π Σ_{l<k} (k − l)·p_l` with the relative powers
/// `p_l = A_l²/Σ A²`. For equal amplitudes `p_l = 1/F` and the sum is `k(k−1)/2`, so this is
/// exactly eq. (3.28); for shaped spectra (e.g. amplitude ∝ f) it keeps the crest factor low
/// where eq. (3.28) does not.
pub fn schroeder_phases_for(amplitude: &[f64]) -> Vec<f64> {
    let total: f64 = amplitude.iter().map(|a| a * a).sum();
    if amplitude.iter().all(|&a| a == amplitude[0]) || total == 0.0 {
        return schroeder_phases(amplitude.len());
    }
    // φ_k = −2π Σ_{l<k} (k − l) p_l, accumulated as φ_{k+1} − φ_k = −2π Σ_{l≤k} p_l
    let mut out = Vec::with_capacity(amplitude.len());
    let (mut phi, mut cum) = (0.0f64, 0.0f64);
    for a in amplitude {
        out.push(wrap(phi));
        cum += a * a / total;
        phi = (phi - std::f64::consts::TAU * cum) % std::f64::consts::TAU;
    }
    out
}

/// Independent uniform phases in `[0, 2π)`, seeded (random-phase multisine).
pub fn random_phases(f: usize, seed: u64) -> Vec<f64> {
    let mut rng = SeededRng::new(seed, Stream::Phases);
    (0..f).map(|_| wrap(std::f64::consts::TAU * rng.uniform())).collect()
}

/// Wrap an angle into `(−π, π]`.
pub fn wrap(phi: f64) -> f64 {
    let mut p = phi % std::f64::consts::TAU;
    if p > PI {
        p -= std::f64::consts::TAU;
    } else if p <= -PI {
        p += std::f64::consts::TAU;
    }
    p
}

/// One period of `Σ A_l cos(2π k_l n/N + φ_l)` by inverse DFT (eq. 3.2).
pub fn synthesize(n: usize, harmonics: &[usize], amplitude: &[f64], phase: &[f64]) -> Vec<f64> {
    let mut spec = vec![C64::new(0.0, 0.0); n / 2 + 1];
    let root_n = (n as f64).sqrt();
    for ((&k, &a), &p) in harmonics.iter().zip(amplitude).zip(phase) {
        spec[k] = C64::from_polar(root_n * a / 2.0, p);
    }
    idft(&spec, n)
}

/// Minimise the crest factor `max|u|/u_RMS` of a multisine by changing only its phases, with
/// the time–frequency swapping (clipping) algorithm of Van der Ouderaa, Schoukens & Renneboog
/// (1988, "Peak factor minimization using a time-frequency domain swapping algorithm", IEEE
/// Trans. Instrum. Meas. 37(1)): clip the time signal at a level below its peak, transform,
/// keep the new phases at the excited lines and restore the prescribed amplitudes; other lines
/// stay exactly zero. The clipping level adapts: it moves towards the peak when an iteration
/// does not improve. The amplitudes `A_l` are untouched, so the power spectrum is exactly the
/// requested one; the best phases seen are returned.
pub fn minimize_crest(
    n: usize,
    harmonics: &[usize],
    amplitude: &[f64],
    phase: &[f64],
    iterations: usize,
) -> (Vec<f64>, CrestReport) {
    let mut current = phase.to_vec();
    let u0 = synthesize(n, harmonics, amplitude, &current);
    let before = crest_factor(&u0);
    let mut best = (before, current.clone());
    let mut clip = 0.85; // clip level relative to the current peak
    let mut stale = 0;
    let mut u = u0;
    for _ in 0..iterations {
        let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let level = clip * peak;
        let clipped: Vec<f64> = u.iter().map(|v| v.clamp(-level, level)).collect();
        let spec = dft(&clipped);
        for (p, &k) in current.iter_mut().zip(harmonics) {
            if spec[k].norm() > 0.0 {
                *p = spec[k].arg();
            }
        }
        u = synthesize(n, harmonics, amplitude, &current);
        let cf = crest_factor(&u);
        if cf < best.0 * (1.0 - 1e-9) {
            best = (cf, current.clone());
            stale = 0;
        } else {
            stale += 1;
            if stale >= 5 {
                // restart from the best phases with a gentler clip
                clip = 0.5 * (clip + 1.0);
                current.clone_from(&best.1);
                u = synthesize(n, harmonics, amplitude, &current);
                stale = 0;
            }
        }
    }
    (best.1, CrestReport { before, after: best.0, iterations })
}
