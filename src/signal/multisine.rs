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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::dft_naive;

    /// Direct summation of eq. (3.28): the oracle for the inverse-DFT synthesis.
    fn sum_of_cosines(n: usize, ks: &[usize], a: &[f64], p: &[f64]) -> Vec<f64> {
        (0..n)
            .map(|i| {
                ks.iter()
                    .zip(a)
                    .zip(p)
                    .map(|((&k, &a), &p)| {
                        a * (std::f64::consts::TAU * ((k * i) % n) as f64 / n as f64 + p).cos()
                    })
                    .sum()
            })
            .collect()
    }

    #[test]
    fn schroeder_phase_formula() {
        let p = schroeder_phases(5);
        for (i, &v) in p.iter().enumerate() {
            let k = (i + 1) as f64;
            let expect = -k * (k - 1.0) * PI / 5.0;
            assert!((wrap(v - expect)).abs() < 1e-12);
        }
    }

    #[test]
    fn weighted_schroeder_reduces_to_eq_3_28_and_helps_shaped_spectra() {
        let flat = schroeder_phases_for(&[2.0; 7]);
        for (a, b) in flat.iter().zip(schroeder_phases(7)) {
            assert!(wrap(a - b).abs() < 1e-12);
        }
        // the general formula equals its closed form for unequal powers too
        let amp = [1.0, 2.0, 3.0, 4.0];
        let total: f64 = amp.iter().map(|a| a * a).sum();
        let p = schroeder_phases_for(&amp);
        for (k, pk) in p.iter().enumerate() {
            let direct: f64 = -std::f64::consts::TAU
                * (0..k).map(|l| (k - l) as f64 * amp[l] * amp[l] / total).sum::<f64>();
            assert!(wrap(pk - direct).abs() < 1e-12, "k={k}");
        }
        // amplitude ∝ f on 60 consecutive lines: lower crest than the flat formula's phases
        let n = 4096;
        let ks: Vec<usize> = (1..=60).collect();
        let a: Vec<f64> = ks.iter().map(|&k| k as f64).collect();
        let cf_flat = crest_factor(&synthesize(n, &ks, &a, &schroeder_phases(60)));
        let cf_weighted = crest_factor(&synthesize(n, &ks, &a, &schroeder_phases_for(&a)));
        assert!(cf_weighted < cf_flat - 0.2, "{cf_weighted} vs {cf_flat}");
    }

    #[test]
    fn schroeder_multisine_has_energy_only_at_requested_lines() {
        // §3.9.1 multisine on the 50 Hz grid with a 10 s period, amplitude x3 above 2 Hz.
        let n = 500;
        let ks: Vec<usize> =
            vec![1, 2, 3, 4, 5, 7, 9, 11, 13, 15, 17, 19, 25, 30, 40, 50, 60, 70, 80, 90, 100, 140, 200];
        let a: Vec<f64> = ks.iter().map(|&k| if k > 20 { 3.0 } else { 1.0 }).collect();
        let p = schroeder_phases(ks.len());
        let u = synthesize(n, &ks, &a, &p);
        let oracle = sum_of_cosines(n, &ks, &a, &p);
        for (x, y) in u.iter().zip(&oracle) {
            assert!((x - y).abs() < 1e-12, "synthesis vs direct sum");
        }
        let spec = dft_naive(&u);
        let peak = spec.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for (k, v) in spec.iter().enumerate().take(n / 2 + 1) {
            if let Some(i) = ks.iter().position(|&kk| kk == k) {
                let expect = C64::from_polar((n as f64).sqrt() * a[i] / 2.0, p[i]);
                assert!((v - expect).norm() < 1e-12 * expect.norm(), "line {k}");
            } else {
                assert!(v.norm() < 1e-10 * peak, "bin {k} has {}", v.norm() / peak);
            }
        }
    }

    #[test]
    fn schroeder_crest_is_low_and_minimisation_lowers_it_further() {
        let n = 4096;
        let ks: Vec<usize> = (1..=64).collect();
        let a = vec![1.0; ks.len()];
        let cf_s = crest_factor(&synthesize(n, &ks, &a, &schroeder_phases(ks.len())));
        // random phases: average over 20 realisations
        let cf_r: f64 =
            (0..20).map(|s| crest_factor(&synthesize(n, &ks, &a, &random_phases(ks.len(), s)))).sum::<f64>()
                / 20.0;
        assert!(cf_s < 1.8, "Schroeder crest {cf_s}");
        assert!(cf_r > 2.5, "random-phase crest {cf_r}");
        let (p, rep) = minimize_crest(n, &ks, &a, &schroeder_phases(ks.len()), 200);
        assert!((rep.before - cf_s).abs() < 1e-12);
        let u = synthesize(n, &ks, &a, &p);
        assert!((crest_factor(&u) - rep.after).abs() < 1e-12);
        assert!(rep.after < rep.before - 0.05, "{rep:?}");
        // amplitudes untouched
        let spec = dft(&u);
        for (&k, &ak) in ks.iter().zip(&a) {
            assert!((spec[k].norm() - (n as f64).sqrt() * ak / 2.0).abs() < 1e-10);
        }
        let (_, rep_r) = minimize_crest(n, &ks, &a, &random_phases(ks.len(), 1), 200);
        assert!(rep_r.after < rep_r.before * 0.8, "{rep_r:?}");
    }
}
