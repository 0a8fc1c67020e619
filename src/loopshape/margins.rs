//! Classical stability margins of a SISO loop gain `L` known only at measured lines
//! (Skogestad & Postlethwaite 2005, §2.4; thesis Tables 4.1 and 5.1).
//!
//! Crossings are located between adjacent lines, never beyond the measured band:
//! * gain crossover (`|L| = 1`): the root of `ln|L|` as a function of `ln f` between the two
//!   lines, the phase (unwrapped along the lines) evaluated there;
//! * phase crossover (`∠L = −180° + k·360°`): the root of the unwrapped phase, `ln|L|`
//!   evaluated there.
//!
//! Both use the quadratic through the two lines and the nearer neighbour (Lagrange
//! interpolation in `ln f`; linear with only two lines), the root found by bisection inside the
//! interval — third-order accurate in the line spacing.
//!
//! The phase margin is `180° + ∠L` at a gain crossover, wrapped into (−180°, 180°]; the gain
//! margins are `1/|L|` at the phase crossovers — above 1 (upper margins: the gain may grow
//! that much) or below 1 (lower margins of a conditionally stable loop: the gain may shrink that
//! much). `‖S‖∞ = max |1/(1 + L)|` and `‖T‖∞ = max |L/(1 + L)|` over the lines, refined by a
//! parabola through the largest value and its neighbours in `ln f`; the modulus margin is
//! `1/‖S‖∞`, the delay margin `min PM/ω_c` over the crossovers.

use crate::C64;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// A gain crossover.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainCrossing {
    /// Frequency in Hz.
    pub f_hz: f64,
    /// Phase margin in degrees.
    pub phase_margin_deg: f64,
}

/// A phase crossover.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseCrossing {
    /// Frequency in Hz.
    pub f_hz: f64,
    /// `1/|L|` there.
    pub gain_margin: f64,
    /// The same in dB.
    pub gain_margin_db: f64,
}

/// A peak and where it is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Peak {
    /// Value (ratio).
    pub value: f64,
    /// In dB.
    pub db: f64,
    /// Frequency in Hz.
    pub f_hz: f64,
}

/// All margins of one loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Margins {
    /// Every gain crossover in the band.
    pub gain_crossings: Vec<GainCrossing>,
    /// Every phase crossover in the band.
    pub phase_crossings: Vec<PhaseCrossing>,
    /// The smallest phase margin (absent without a gain crossover in the band).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_margin: Option<GainCrossing>,
    /// The smallest upper gain margin (> 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_margin: Option<PhaseCrossing>,
    /// The largest lower gain margin (< 1), for conditionally stable loops.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_gain_margin: Option<PhaseCrossing>,
    /// `‖S‖∞`.
    pub ms: Peak,
    /// `‖T‖∞`.
    pub mt: Peak,
    /// `1/‖S‖∞`.
    pub modulus_margin: f64,
    /// `min PM/ω_c` in seconds (absent without a gain crossover).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_margin_s: Option<f64>,
    /// The disk margin over the lines (skew 0, balanced, unless asked otherwise).
    pub disk: DiskMargin,
    /// Crossings near the band's ends, between widely spaced lines, ...
    pub warnings: Vec<String>,
}

/// A disk margin (Seiler, Packard & Gahinet, IEEE Control Systems 40(3), 2020, §"Disk margins"):
/// the loop stays stable for every simultaneous gain and phase variation `f` in the disk
/// `D(α, σ) = {(1 + δ(1 − σ)/2)/(1 − δ(1 + σ)/2) : |δ| < α}`; `α_max = 1/max_ω |S + (σ − 1)/2|`.
/// For skew σ = 0 the disk covers gains in `[(2 − α)/(2 + α), (2 + α)/(2 − α)]` and phases
/// `±2·atan(α/2)` — never more than the classical margins, which consider gain and phase apart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiskMargin {
    /// Skew σ (0: balanced).
    pub skew: f64,
    /// `α_max`.
    pub alpha: f64,
    /// Frequency of the critical line (where `|S + (σ − 1)/2|` peaks).
    pub f_hz: f64,
    /// Smallest gain factor in the disk.
    pub gain_lower: f64,
    /// Largest gain factor (absent: unbounded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_upper: Option<f64>,
    /// Phase variation in degrees the disk allows at unit gain.
    pub phase_deg: f64,
}

/// The disk margin of skew `sigma` from `L` at the lines.
pub fn disk_margin(freq_hz: &[f64], l: &[C64], sigma: f64) -> DiskMargin {
    let v: Vec<f64> = l.iter().map(|x| (1.0 / (1.0 + x) + (sigma - 1.0) / 2.0).norm()).collect();
    let p = peak(freq_hz, &v);
    let alpha = if p.value > 0.0 { 1.0 / p.value } else { f64::MAX };
    // the real-axis ends of the disk: δ = ∓α
    let end = |d: f64| (1.0 + d * (1.0 - sigma) / 2.0) / (1.0 - d * (1.0 + sigma) / 2.0);
    let gain_lower = end(-alpha).max(0.0);
    let upper_den = 1.0 - alpha * (1.0 + sigma) / 2.0;
    // within rounding of the boundary (α(1 + σ)/2 = 1) the disk is a half-plane: unbounded
    let gain_upper = (upper_den > 1e-12).then(|| end(alpha));
    // phase: the disk's intersection with the unit circle, cos φ = (1 + g_l g_u)/(g_l + g_u)
    let phase_deg = match gain_upper {
        Some(gu) if gain_lower + gu > 0.0 => {
            ((1.0 + gain_lower * gu) / (gain_lower + gu)).clamp(-1.0, 1.0).acos().to_degrees()
        }
        _ => {
            // unbounded disk (a half-plane): the boundary circle through g_l and ∞
            if gain_lower < 1.0 { (gain_lower).acos().to_degrees() } else { 0.0 }
        }
    };
    DiskMargin { skew: sigma, alpha, f_hz: p.f_hz, gain_lower, gain_upper, phase_deg }
}

/// Ratio of adjacent lines above which a crossing located between them gets a warning.
pub const WIDE_SPACING: f64 = 1.5;

fn unwrap_deg(l: &[C64]) -> Vec<f64> {
    crate::numerics::phase::unwrapped_phase_deg(l)
}

fn db(v: f64) -> f64 {
    20.0 * v.log10()
}

/// Peak of `values` over `freq` with a parabolic refinement in `ln f` around the largest sample.
fn peak(freq: &[f64], values: &[f64]) -> Peak {
    let (k, &v) = values.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("non-empty");
    let (mut best, mut at) = (v, freq[k]);
    if k > 0 && k + 1 < values.len() && freq[k - 1] > 0.0 {
        let (x0, x1, x2) = (freq[k - 1].ln(), freq[k].ln(), freq[k + 1].ln());
        let (y0, y1, y2) = (values[k - 1], values[k], values[k + 1]);
        // vertex of the parabola through the three points
        let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
        let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
        let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
        if a < 0.0 {
            let xv = -b / (2.0 * a);
            if xv > x0 && xv < x2 {
                let c = y0 - a * x0 * x0 - b * x0;
                let yv = a * xv * xv + b * xv + c;
                if yv >= best {
                    best = yv;
                    at = xv.exp();
                }
            }
        }
    }
    Peak { value: best, db: db(best), f_hz: at }
}

/// The three line indices used around the interval `[k, k + 1]`.
fn triple(n: usize, k: usize, x: &[f64], at: f64) -> Option<[usize; 3]> {
    if n < 3 {
        return None;
    }
    let left = k > 0 && (k + 2 >= n || (at - x[k - 1]).abs() <= (x[k + 2] - at).abs());
    Some(if left { [k - 1, k, k + 1] } else { [k, k + 1, k + 2] })
}

/// `y` at `at` by the quadratic through the lines of [`triple`] (linear with two lines).
fn interp(x: &[f64], y: &[f64], k: usize, at: f64) -> f64 {
    match triple(x.len(), k, x, at) {
        Some([i, j, l]) => {
            let (xi, xj, xl) = (x[i], x[j], x[l]);
            y[i] * (at - xj) * (at - xl) / ((xi - xj) * (xi - xl))
                + y[j] * (at - xi) * (at - xl) / ((xj - xi) * (xj - xl))
                + y[l] * (at - xi) * (at - xj) / ((xl - xi) * (xl - xj))
        }
        None => y[k] + (at - x[k]) / (x[k + 1] - x[k]) * (y[k + 1] - y[k]),
    }
}

/// The `x` in `[x_k, x_{k+1}]` where the interpolant of `y` equals `target` (bisection; the
/// data bracket the target).
fn root(x: &[f64], y: &[f64], k: usize, target: f64) -> f64 {
    let (mut a, mut b) = (x[k], x[k + 1]);
    let lin = if y[k + 1] == y[k] { a } else { a + (target - y[k]) / (y[k + 1] - y[k]) * (b - a) };
    let g = |v: f64| interp(x, y, k, v) - target;
    let (ga, gb) = (g(a), g(b));
    if ga == 0.0 {
        return a;
    }
    if (ga > 0.0) == (gb > 0.0) {
        return lin; // the quadratic does not bracket (should not happen): keep the linear root
    }
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if (g(m) > 0.0) == (ga > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Margins of the loop gain `l` sampled at increasing, positive `freq_hz`, with the balanced
/// disk margin.
///
/// # Errors
/// As [`margins_with_skew`].
pub fn margins(freq_hz: &[f64], l: &[C64]) -> Result<Margins> {
    margins_with_skew(freq_hz, l, 0.0)
}

/// [`margins`] with a disk margin of skew `skew` (σ ∈ [−1, 1] is usual: σ = 1 gives the disk
/// `1/‖S‖∞`, σ = −1 the one of `1/‖T‖∞`).
///
/// # Errors
/// A non-finite skew, fewer than 2 lines, a non-positive frequency, or lines of unequal count.
pub fn margins_with_skew(freq_hz: &[f64], l: &[C64], skew: f64) -> Result<Margins> {
    if !skew.is_finite() {
        return Err(Error::usage(format!("disk-margin skew {skew} must be finite")));
    }
    let n = freq_hz.len();
    if n < 2 || l.len() != n {
        return Err(Error::usage("margins need the loop gain at two or more lines"));
    }
    if freq_hz.iter().any(|f| f.is_nan() || *f <= 0.0) {
        return Err(Error::usage("margins need positive frequencies (drop the DC line)"));
    }
    let x: Vec<f64> = freq_hz.iter().map(|f| f.ln()).collect();
    let mag: Vec<f64> = l.iter().map(|v| v.norm().max(1e-300).ln()).collect();
    let ph = unwrap_deg(l);
    let mut warnings = Vec::new();
    let spacing_note = |k: usize, what: &str, warnings: &mut Vec<String>| {
        if freq_hz[k + 1] / freq_hz[k] > WIDE_SPACING {
            warnings.push(format!(
                "the {what} between {} Hz and {} Hz lies between widely spaced lines: interpolated",
                freq_hz[k],
                freq_hz[k + 1]
            ));
        }
    };
    let mut gc = Vec::new();
    for k in 0..n - 1 {
        let (a, b) = (mag[k], mag[k + 1]);
        if (a >= 0.0) != (b >= 0.0) || a == 0.0 {
            let xc = root(&x, &mag, k, 0.0);
            let phase = interp(&x, &ph, k, xc);
            let mut pm = 180.0 + phase;
            pm -= 360.0 * ((pm + 180.0) / 360.0).ceil() - 360.0;
            if pm <= -180.0 {
                pm += 360.0;
            }
            gc.push(GainCrossing { f_hz: xc.exp(), phase_margin_deg: pm });
            spacing_note(k, "gain crossover", &mut warnings);
        }
    }
    let mut pc = Vec::new();
    for k in 0..n - 1 {
        let (a, b) = (ph[k], ph[k + 1]);
        let (lo, hi) = (a.min(b), a.max(b));
        // every −180 + 360 m in [lo, hi)
        let m0 = ((lo + 180.0) / 360.0).ceil() as i64;
        let mut m = m0;
        while -180.0 + 360.0 * m as f64 <= hi && b != a {
            let target = -180.0 + 360.0 * m as f64;
            if target < hi || (target == hi && hi == b) {
                let xc = root(&x, &ph, k, target);
                let lm = interp(&x, &mag, k, xc).exp();
                pc.push(PhaseCrossing { f_hz: xc.exp(), gain_margin: 1.0 / lm, gain_margin_db: -db(lm) });
                spacing_note(k, "phase crossover", &mut warnings);
            }
            m += 1;
        }
    }
    if mag[0] < 0.0 {
        warnings.push(format!(
            "|L| < 1 at the lowest line ({} Hz): a gain crossover below the data is not seen (outside data)",
            freq_hz[0]
        ));
    }
    if mag[n - 1] > 0.0 {
        warnings.push(format!(
            "|L| > 1 at the highest line ({} Hz): a gain crossover above the data is not seen (outside data)",
            freq_hz[n - 1]
        ));
    }
    let phase_margin = gc.iter().min_by(|a, b| a.phase_margin_deg.total_cmp(&b.phase_margin_deg)).cloned();
    let gain_margin = pc
        .iter()
        .filter(|p| p.gain_margin > 1.0)
        .min_by(|a, b| a.gain_margin.total_cmp(&b.gain_margin))
        .cloned();
    let lower_gain_margin = pc
        .iter()
        .filter(|p| p.gain_margin < 1.0)
        .max_by(|a, b| a.gain_margin.total_cmp(&b.gain_margin))
        .cloned();
    let s: Vec<f64> = l.iter().map(|v| 1.0 / (1.0 + v).norm()).collect();
    let t: Vec<f64> = l.iter().map(|v| (v / (1.0 + v)).norm()).collect();
    let ms = peak(freq_hz, &s);
    let mt = peak(freq_hz, &t);
    let delay_margin_s = gc
        .iter()
        .filter(|g| g.phase_margin_deg > 0.0)
        .map(|g| g.phase_margin_deg.to_radians() / (std::f64::consts::TAU * g.f_hz))
        .reduce(f64::min)
        .or(if gc.iter().any(|g| g.phase_margin_deg <= 0.0) { Some(0.0) } else { None });
    let disk = disk_margin(freq_hz, l, skew);
    Ok(Margins {
        disk,
        gain_crossings: gc,
        phase_crossings: pc,
        phase_margin,
        gain_margin,
        lower_gain_margin,
        ms,
        mt,
        modulus_margin: 1.0 / ms.value,
        delay_margin_s,
        warnings,
    })
}

/// A worst value and the index of the FRF where it occurs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Worst<T> {
    /// Index of the FRF.
    pub frf: usize,
    /// The value there.
    pub value: T,
}

/// Worst-case margins over several FRFs (operating points).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorstCase {
    /// Smallest phase margin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_margin: Option<Worst<GainCrossing>>,
    /// Smallest upper gain margin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_margin: Option<Worst<PhaseCrossing>>,
    /// Largest `‖S‖∞`.
    pub ms: Worst<Peak>,
    /// Largest `‖T‖∞`.
    pub mt: Worst<Peak>,
}

/// The worst case of `per` (one [`Margins`] per FRF, at least one).
///
/// # Errors
/// No margins to combine.
///
/// # Panics
/// Never: an empty input is an error before.
pub fn worst_case(per: &[Margins]) -> Result<WorstCase> {
    if per.is_empty() {
        return Err(Error::usage("no margins to combine"));
    }
    let pm = per
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.phase_margin.clone().map(|v| Worst { frf: i, value: v }))
        .min_by(|a, b| a.value.phase_margin_deg.total_cmp(&b.value.phase_margin_deg));
    let gm = per
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.gain_margin.clone().map(|v| Worst { frf: i, value: v }))
        .min_by(|a, b| a.value.gain_margin.total_cmp(&b.value.gain_margin));
    let peak = |f: fn(&Margins) -> Peak| {
        per.iter()
            .enumerate()
            .map(|(i, m)| Worst { frf: i, value: f(m) })
            .max_by(|a, b| a.value.value.total_cmp(&b.value.value))
            .expect("non-empty")
    };
    Ok(WorstCase { phase_margin: pm, gain_margin: gm, ms: peak(|m| m.ms), mt: peak(|m| m.mt) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn sample(l: impl Fn(C64) -> C64, lo: f64, hi: f64, n: usize) -> (Vec<f64>, Vec<C64>) {
        let f = crate::frf::log_grid(lo, hi, n).unwrap();
        let v = f.iter().map(|&f| l(C64::new(0.0, TAU * f))).collect();
        (f, v)
    }

    /// Bisection for the root of a monotone `g` on [a, b].
    fn bisect(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if (g(m) > 0.0) == (g(a) > 0.0) { a = m } else { b = m }
        }
        0.5 * (a + b)
    }

    #[test]
    fn third_order_loop_has_its_analytic_margins() {
        // L(s) = 10/(s(s + 1)(s + 5)): phase −180° at ω = √5 where |L| = 1/3 → GM = 3
        let l = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        let (f, v) = sample(l, 0.01 / TAU, 100.0 / TAU, 400);
        let m = margins(&f, &v).unwrap();
        let gm = m.gain_margin.clone().unwrap();
        assert!((gm.gain_margin - 3.0).abs() < 1e-6, "{gm:?}");
        assert!((gm.gain_margin_db - 9.542).abs() < 1e-3);
        assert!((gm.f_hz * TAU - 5f64.sqrt()).abs() < 1e-6 * 5f64.sqrt(), "{gm:?}");
        // exact crossover and phase margin
        let wc = bisect(|w| l(C64::new(0.0, w)).norm() - 1.0, 0.1, 10.0);
        let pm_exact = 180.0 + l(C64::new(0.0, wc)).arg().to_degrees()
            - if l(C64::new(0.0, wc)).arg() > 0.0 { 360.0 } else { 0.0 };
        let pm = m.phase_margin.clone().unwrap();
        assert!((pm.phase_margin_deg - pm_exact).abs() < 0.05, "{} vs {pm_exact}", pm.phase_margin_deg);
        assert!((pm.f_hz * TAU - wc).abs() < 1e-3 * wc);
        // ‖S‖∞ against a dense evaluation
        let dense = crate::frf::log_grid(0.01, 100.0, 200_001).unwrap();
        let ms = dense.iter().map(|&w| 1.0 / (1.0 + l(C64::new(0.0, w))).norm()).fold(0.0, f64::max);
        assert!((m.ms.value - ms).abs() < 1e-3 * ms, "{} vs {ms}", m.ms.value);
        assert!((m.modulus_margin - 1.0 / m.ms.value).abs() < 1e-15);
        let dm = m.delay_margin_s.unwrap();
        assert!((dm - pm_exact.to_radians() / wc).abs() < 1e-3 * dm);
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    }

    #[test]
    fn disk_margins_of_known_loops() {
        // L = 1/s: |S − ½| = ½ at every frequency → α = 2: gains [0, ∞), phase ±90°
        let (f, v) = sample(|s: C64| 1.0 / s, 0.01, 100.0, 200);
        let d = margins(&f, &v).unwrap().disk;
        assert!(
            (d.alpha - 2.0).abs() < 1e-12 && d.gain_upper.is_none() && d.gain_lower.abs() < 1e-12,
            "{d:?}"
        );
        assert!((d.phase_deg - 90.0).abs() < 1e-6, "{d:?}");
        // L = 10/(s(s + 1)(s + 5)): α against a dense evaluation; the disk margins never exceed
        // the classical ones
        let l = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        let (f, v) = sample(l, 0.01 / TAU, 100.0 / TAU, 400);
        let m = margins(&f, &v).unwrap();
        let dense = crate::frf::log_grid(0.01, 100.0, 200_001).unwrap();
        let peak =
            dense.iter().map(|&w| (1.0 / (1.0 + l(C64::new(0.0, w))) - 0.5).norm()).fold(0.0, f64::max);
        assert!((m.disk.alpha - 1.0 / peak).abs() < 1e-3 / peak, "{} vs {}", m.disk.alpha, 1.0 / peak);
        let gu = m.disk.gain_upper.unwrap();
        assert!(
            gu <= m.gain_margin.unwrap().gain_margin
                && m.disk.phase_deg <= m.phase_margin.unwrap().phase_margin_deg
        );
        // σ = 0 relations: g_l·g_u = 1, φ = 2·atan(α/2)
        assert!((gu * m.disk.gain_lower - 1.0).abs() < 1e-12);
        assert!((m.disk.phase_deg - 2.0 * (m.disk.alpha / 2.0).atan().to_degrees()).abs() < 1e-9);
    }

    #[test]
    fn skewed_disk_margins_touch_the_critical_point() {
        // the critical f* = −1/L(jω) at the peak frequency must lie on the disk boundary:
        // |δ(f*)| = α with δ(f) = (f − 1)/((1 − σ)/2 + f(1 + σ)/2), the inverse of D(α, σ)
        let l = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        let (f, v) = sample(l, 0.01 / TAU, 100.0 / TAU, 4000);
        for sigma in [-0.5, 0.5, 1.0] {
            let d = margins_with_skew(&f, &v, sigma).unwrap().disk;
            let fs = -1.0 / l(C64::new(0.0, TAU * d.f_hz));
            let delta = (fs - 1.0) / ((1.0 - sigma) / 2.0 + fs * (1.0 + sigma) / 2.0);
            assert!(
                (delta.norm() - d.alpha).abs() < 1e-4 * d.alpha,
                "σ = {sigma}: |δ| {} vs α {}",
                delta.norm(),
                d.alpha
            );
            assert_eq!(d.skew, sigma);
        }
        // σ = 1: α = 1/‖S‖∞ and the gain range [1/(1 + α), 1/(1 − α)]
        let m = margins_with_skew(&f, &v, 1.0).unwrap();
        assert!((m.disk.alpha - m.modulus_margin).abs() < 1e-12);
        assert!((m.disk.gain_lower - 1.0 / (1.0 + m.disk.alpha)).abs() < 1e-12);
        assert!((m.disk.gain_upper.unwrap() - 1.0 / (1.0 - m.disk.alpha)).abs() < 1e-12);
        assert!(margins_with_skew(&f, &v, f64::NAN).is_err());
    }

    #[test]
    fn two_gain_crossovers_and_a_conditionally_stable_loop() {
        // a resonance pushing |L| above 1 a second time: L = 0.5(s/ω+1)²… two crossovers
        let w0 = 10.0;
        let l2 =
            |s: C64| 2.0 / (s + 1.0) + 0.8 * w0 * w0 / (s * s + 0.02 * w0 * s + w0 * w0) * 3.0 / (s + 1.0);
        let (f, v) = sample(l2, 0.01, 20.0, 2000);
        let m = margins(&f, &v).unwrap();
        assert!(m.gain_crossings.len() >= 3, "{:?}", m.gain_crossings);
        let worst = m.gain_crossings.iter().map(|g| g.phase_margin_deg).fold(f64::INFINITY, f64::min);
        assert_eq!(m.phase_margin.unwrap().phase_margin_deg, worst);
        // conditionally stable: L = k(s + 1)²/(s³(s/10 + 1)…) has the phase below −180° at low
        // frequency and above it near crossover: a lower and an upper gain margin
        let lc = |s: C64| 30.0 * (s + 0.5) * (s + 0.5) / (s * s * s * (s / 20.0 + 1.0) * (s / 50.0 + 1.0));
        let (f, v) = sample(lc, 0.001, 100.0, 2000);
        let m = margins(&f, &v).unwrap();
        let low = m.lower_gain_margin.clone().expect("a lower gain margin");
        let up = m.gain_margin.clone().expect("an upper gain margin");
        assert!(low.gain_margin < 1.0 && up.gain_margin > 1.0 && low.f_hz < up.f_hz, "{m:?}");
        assert_eq!(m.phase_crossings.len(), 2, "{:?}", m.phase_crossings);
    }

    #[test]
    fn crossings_outside_the_data_are_not_extrapolated() {
        let l = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        // band 5–50 rad/s: |L| < 1 everywhere, the crossover (≈ 1.2 rad/s) lies below it
        let (f, v) = sample(l, 5.0 / TAU, 50.0 / TAU, 50);
        let m = margins(&f, &v).unwrap();
        assert!(m.gain_crossings.is_empty() && m.phase_margin.is_none());
        assert!(m.warnings.iter().any(|w| w.contains("outside data")), "{:?}", m.warnings);
        // widely spaced lines around the crossover
        let f = vec![0.05, 0.5, 5.0];
        let v: Vec<C64> = f.iter().map(|&f| l(C64::new(0.0, TAU * f))).collect();
        let m = margins(&f, &v).unwrap();
        assert!(m.warnings.iter().any(|w| w.contains("widely spaced")), "{:?}", m.warnings);
    }
}
