//! Excitation quality measures of §3.4.4: power (eq. 3.23), crest factor (eq. 3.24), RMS
//! (eq. 3.25) and time factor (eq. 3.26), after Pintelon & Schoukens (2001, *System
//! Identification: A Frequency Domain Approach*, ch. 5).

pub use crate::io::signal_file::Metrics;
use crate::spectral::dft;

/// `max|u|/u_RMS` of a sequence (0 for an all-zero sequence).
pub fn crest_factor(u: &[f64]) -> f64 {
    let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let rms = (u.iter().map(|v| v * v).sum::<f64>() / u.len() as f64).sqrt();
    if rms > 0.0 { peak / rms } else { 0.0 }
}

/// Measures of one period `u` with lines of interest `harmonics` (bins of the period's DFT).
pub fn metrics(u: &[f64], harmonics: &[usize]) -> Metrics {
    let n = u.len();
    let nf = n as f64;
    let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let power_total = u.iter().map(|v| v * v).sum::<f64>() / nf;
    let rms = power_total.sqrt();
    let spec = dft(u);
    // one-sided line k != 0, N/2 carries power 2|U(k)|²/N (both signs of frequency)
    let line_power = |k: usize| {
        let p = spec[k].norm_sqr() / nf;
        if k == 0 || 2 * k == n { p } else { 2.0 * p }
    };
    let power_in_band: f64 = harmonics.iter().map(|&k| line_power(k)).sum();
    let power_ratio = if power_total > 0.0 { power_in_band / power_total } else { 0.0 };
    let crest_factor = if rms > 0.0 { peak / rms } else { 0.0 };
    let rms_effective = (power_in_band).sqrt(); // u_RMS·sqrt(P_i/P_T)
    let crest_factor_effective = if rms_effective > 0.0 { peak / rms_effective } else { f64::INFINITY };
    let time_factor = harmonics
        .iter()
        .map(|&k| {
            let uk2 = line_power(k);
            0.5 * crest_factor_effective.powi(2) * rms_effective.powi(2) / uk2
        })
        .fold(0.0f64, f64::max);
    Metrics {
        peak,
        rms,
        power_total,
        power_in_band,
        power_ratio,
        crest_factor,
        crest_factor_effective,
        time_factor,
    }
}
