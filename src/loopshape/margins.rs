//! Classical stability margins of a SISO loop gain `L` known only at measured lines
//! (Skogestad & Postlethwaite 2005, §2.4; thesis Tables 4.1 and 5.1).
//!
//! Between lines the loop gain is the local rational interpolant of [`super::interp`] (exact for
//! strictly proper loops of degree ≤ 4 through the four lines around an interval); crossings are
//! searched on [`super::interp::SUBPOINTS`] sub-points of each interval where one can lie (a sign
//! change at the lines, or a line that is a local extremum) and refined by bisection, never beyond
//! the measured band:
//! * gain crossover: `|L| = 1`; the phase there is continued from the line's unwrapped phase;
//! * phase crossover: `∠L = −180° + k·360°`.
//!
//! Every crossing carries a **grid-error estimate**: the difference between the margin of the
//! primary interpolant and that of the alternate one (three lines). A crossing between lines
//! further apart than [`WIDE_SPACING`], or with a grid error above [`GRID_ERROR_DEG`] /
//! [`GRID_ERROR_DB`], gets a warning.
//!
//! The phase margin of a crossover is `180° + ∠L` wrapped into (−180°, 180°]: its magnitude is the
//! phase distance of `L` from −180°. The loop's **phase margin** is the crossover nearest to
//! instability — smallest `|PM|` — and its **gain margins** the phase crossovers nearest to 0 dB
//! from above (`1/|L| > 1`: the gain may grow that much) and from below (`< 1`, a conditionally
//! stable loop: the gain may shrink that much). `‖S‖∞ = max |1/(1 + L)|` and
//! `‖T‖∞ = max |L/(1 + L)|` over the lines and the interpolant around every local maximum; the
//! modulus margin is `1/‖S‖∞`, the delay margin `min PM/ω_c` over the crossovers with `PM > 0`.
//! The disk margin's peak is taken over the same points and the crossings, so it never exceeds the
//! classical margins it bounds (at a gain crossover `|S − ½| = ½|tan(∠L/2)|`, which caps the disk's
//! phase at `|PM|`; likewise for the gains).

use super::interp::{Lines, Order, SUBPOINTS, Sub, parabola_vertex};
use crate::C64;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// A gain crossover.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainCrossing {
    /// Frequency in Hz.
    pub f_hz: f64,
    /// Phase margin in degrees, in (−180°, 180°].
    pub phase_margin_deg: f64,
    /// Grid-error estimate of the phase margin in degrees (module doc).
    #[serde(default)]
    pub grid_error_deg: f64,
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
    /// Grid-error estimate of the gain margin in dB (module doc).
    #[serde(default)]
    pub grid_error_db: f64,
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
    /// The phase margin nearest to instability, smallest `|PM|` (absent without a gain crossover
    /// in the band).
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

impl Margins {
    /// The gain margin nearest to 0 dB on either side (upper or lower).
    pub fn nearest_gain_margin(&self) -> Option<&PhaseCrossing> {
        [self.gain_margin.as_ref(), self.lower_gain_margin.as_ref()]
            .into_iter()
            .flatten()
            .min_by(|a, b| a.gain_margin_db.abs().total_cmp(&b.gain_margin_db.abs()))
    }

    /// The bounds the disk margin must respect: its phase at most every crossover's `|PM|`, its
    /// gain range inside the classical gain margins. `Err` names the first contradiction (an
    /// internal error; checked by the tests on every loop).
    ///
    /// # Errors
    /// A disk that exceeds a classical margin.
    pub fn check_disk_bound(&self) -> std::result::Result<(), String> {
        const SLACK: f64 = 1e-9;
        if self.disk.skew != 0.0 {
            return Ok(());
        }
        for g in &self.gain_crossings {
            if self.disk.phase_deg > g.phase_margin_deg.abs() * (1.0 + SLACK) + SLACK {
                return Err(format!(
                    "disk-margin phase ±{}° exceeds the phase margin {}° at {} Hz",
                    self.disk.phase_deg, g.phase_margin_deg, g.f_hz
                ));
            }
        }
        for p in &self.phase_crossings {
            // the disk's ends are snapped to ∞ and 0 within 1e-12 of the boundary
            // (disk_from_peak): gain margins beyond 1e11 (below 1e-11) are the same to it
            let inside = if p.gain_margin > 1.0 {
                self.disk.gain_upper.map_or(p.gain_margin >= 1e11, |u| u <= p.gain_margin * (1.0 + SLACK))
            } else {
                self.disk.gain_lower >= p.gain_margin * (1.0 - SLACK)
                    || (self.disk.gain_lower == 0.0 && p.gain_margin <= 1e-11)
            };
            if !inside {
                return Err(format!(
                    "the disk's gain range [{}, {:?}] reaches past the gain margin {} at {} Hz",
                    self.disk.gain_lower, self.disk.gain_upper, p.gain_margin, p.f_hz
                ));
            }
        }
        Ok(())
    }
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

/// `|S + (σ − 1)/2|` of loop gain `l`: the disk margin's peak function.
fn disk_fn(l: C64, sigma: f64) -> f64 {
    (crate::numerics::complex::div(C64::new(1.0, 0.0), 1.0 + l) + (sigma - 1.0) / 2.0).norm()
}

/// The disk margin of skew `sigma` from `L` at the lines (no interpolation; [`margins`] refines it).
///
/// # Panics
/// If `l` is empty or `freq_hz` shorter than `l`.
pub fn disk_margin(freq_hz: &[f64], l: &[C64], sigma: f64) -> DiskMargin {
    let v: Vec<f64> = l.iter().map(|&x| disk_fn(x, sigma)).collect();
    let (k, &m) = v.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("non-empty");
    disk_from_peak(Peak { value: m, db: db(m), f_hz: freq_hz[k] }, sigma)
}

fn disk_from_peak(p: Peak, sigma: f64) -> DiskMargin {
    let alpha = if p.value > 0.0 { 1.0 / p.value } else { f64::MAX };
    // the real-axis ends of the disk: δ = ∓α
    let end = |d: f64| (1.0 + d * (1.0 - sigma) / 2.0) / (1.0 - d * (1.0 + sigma) / 2.0);
    // within rounding of the origin (α(1 − σ)/2 = 1) the lower gain is 0: any reduction holds
    let gain_lower = if 1.0 - alpha * (1.0 - sigma) / 2.0 <= 1e-12 { 0.0 } else { end(-alpha).max(0.0) };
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
/// Phase-margin grid error (degrees) above which a crossing gets a warning.
pub const GRID_ERROR_DEG: f64 = 1.0;
/// Gain-margin grid error (dB) above which a crossing gets a warning.
pub const GRID_ERROR_DB: f64 = 0.1;
/// Largest relative difference between the primary and alternate rational interpolants inside an
/// interval for them to be used (module doc); beyond it the quadratic is.
pub const AGREEMENT: f64 = 0.01;
/// A line that is a local extremum of `ln|L|` within this of 0 (10 dB) is searched for a hidden
/// pair of gain crossovers in its intervals.
const HIDDEN_LN_GAIN: f64 = std::f64::consts::LN_10 / 2.0;
/// Likewise a local extremum of the phase within this of −180° (mod 360°), in radians (30°).
const HIDDEN_PHASE: f64 = std::f64::consts::PI / 6.0;

fn db(v: f64) -> f64 {
    20.0 * v.log10()
}

/// Wrap a phase margin in degrees into (−180°, 180°].
fn wrap_deg(pm: f64) -> f64 {
    let w = pm - 360.0 * ((pm + 180.0) / 360.0).ceil() + 360.0;
    if w <= -180.0 { w + 360.0 } else { w }
}

/// The largest of `values` at `freq` refined by the parabola in `ln f` through it and its two
/// neighbours: `(f, value)`.
fn parabola_peak(freq: &[f64], values: &[f64]) -> (f64, f64) {
    let (k, &v) = values.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("non-empty");
    if k == 0 || k + 1 == values.len() {
        return (freq[k], v);
    }
    match parabola_vertex(
        [freq[k - 1].ln(), freq[k].ln(), freq[k + 1].ln()],
        [values[k - 1], values[k], values[k + 1]],
    ) {
        Some((xv, yv)) if yv > v => (xv.exp(), yv),
        _ => (freq[k], v),
    }
}

/// `|S| = |1/(1 + L)|`.
fn s_mag(l: C64) -> f64 {
    1.0 / (1.0 + l).norm()
}

/// `|T| = |L/(1 + L)|`.
fn t_mag(l: C64) -> f64 {
    crate::numerics::complex::div(l, 1.0 + l).norm()
}

/// Most crossings with a grid-error warning each; more are one band warning.
pub const MAX_CROSSING_NOTES: usize = 3;

/// The warnings for crossings the line spacing leaves uncertain: one each up to
/// [`MAX_CROSSING_NOTES`], else one for the band they fill (noisy lines crossing 0 dB or −180°
/// again and again: a noise band, not crossovers).
fn uncertain_notes(list: &[(f64, f64)], what: &str, crossings: &str, unit: &str, warnings: &mut Vec<String>) {
    let prec = if unit == "°" { 2 } else { 3 };
    if list.len() <= MAX_CROSSING_NOTES {
        for (f, err) in list {
            warnings.push(format!(
                "the {what} at {f:.4} Hz is uncertain by ~{err:.prec$}{unit} from the line spacing alone"
            ));
        }
        return;
    }
    let lo = list.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
    let hi = list.iter().map(|c| c.0).fold(0.0, f64::max);
    let worst = list.iter().map(|c| c.1).fold(0.0, f64::max);
    warnings.push(format!(
        "{} {crossings} between {lo:.4} Hz and {hi:.4} Hz are uncertain from the line spacing (up to ~{worst:.prec$}{unit}): \
         noisy lines crossing again and again — a noise band, not crossovers (smooth or average the FRF there)",
        list.len()
    ));
}

/// The root of the alternate interpolant nearest to `x`: its `(x, L, phase)`.
fn nearest(roots: Vec<(f64, C64, f64)>, x: f64) -> Option<(f64, C64, f64)> {
    roots.into_iter().min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))
}

/// Margins of the loop gain `l` sampled at increasing, positive `freq_hz`, with the balanced
/// disk margin.
///
/// # Errors
/// As [`margins_with_skew`].
pub fn margins(freq_hz: &[f64], l: &[C64]) -> Result<Margins> {
    margins_with_skew(freq_hz, l, 0.0)
}

/// Whether line `k` is a local extremum of `v` (a crossing pair may hide next to it).
fn extremum(v: &[f64], k: usize) -> bool {
    k > 0
        && k + 1 < v.len()
        && ((v[k] >= v[k - 1] && v[k] >= v[k + 1]) || (v[k] <= v[k - 1] && v[k] <= v[k + 1]))
}

/// The phase crossover targets `−π + 2πm` within `[lo, hi]`.
fn phase_targets(lo: f64, hi: f64) -> impl Iterator<Item = f64> {
    use std::f64::consts::PI;
    let m0 = ((lo + PI) / (2.0 * PI)).floor() as i64;
    let m1 = ((hi + PI) / (2.0 * PI)).ceil() as i64;
    (m0..=m1).map(|m| -PI + 2.0 * PI * m as f64).filter(move |t| *t >= lo && *t <= hi)
}

/// [`margins`] with a disk margin of skew `skew` (σ ∈ [−1, 1] is usual: σ = 1 gives the disk
/// `1/‖S‖∞`, σ = −1 the one of `1/‖T‖∞`).
///
/// # Errors
/// A non-finite skew, fewer than 2 lines, a non-positive or non-increasing frequency, or lines of
/// unequal count.
///
/// # Panics
/// Only in this crate's unit tests, on an internal inconsistency (a disk margin beyond the
/// classical margins); elsewhere that is a warning.
pub fn margins_with_skew(freq_hz: &[f64], l: &[C64], skew: f64) -> Result<Margins> {
    check_lines(freq_hz, l, skew)?;
    let n = freq_hz.len();
    let mut scan = Scan::new(freq_hz, l, skew);
    for k in 0..n - 1 {
        scan.interval(k);
    }
    let Scan {
        lines,
        mut warnings,
        uncertain_pm,
        uncertain_gm,
        mut gc,
        mut pc,
        extra,
        s_lines,
        t_lines,
        d_lines,
        ..
    } = scan;
    uncertain_notes(&uncertain_pm, "phase margin", "gain crossings", "°", &mut warnings);
    uncertain_notes(&uncertain_gm, "gain margin", "phase crossings", " dB", &mut warnings);
    let mut warnings = counted_once(warnings);
    gc.sort_by(|a, b| a.f_hz.total_cmp(&b.f_hz));
    pc.sort_by(|a, b| a.f_hz.total_cmp(&b.f_hz));
    if lines.lnmag[0] < 0.0 {
        warnings.push(format!(
            "|L| < 1 at the lowest line ({} Hz): a gain crossover below the data is not seen (outside data)",
            freq_hz[0]
        ));
    }
    if lines.lnmag[n - 1] > 0.0 {
        warnings.push(format!(
            "|L| > 1 at the highest line ({} Hz): a gain crossover above the data is not seen (outside data)",
            freq_hz[n - 1]
        ));
    }
    let phase_margin =
        gc.iter().min_by(|a, b| a.phase_margin_deg.abs().total_cmp(&b.phase_margin_deg.abs())).cloned();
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
    // the peak over the lines (their values computed above), the parabola through the largest
    // line, and the points between lines
    let peak_over = |at_lines: &[f64], h: &dyn Fn(C64) -> f64| {
        let parabola = parabola_peak(freq_hz, at_lines);
        let between = extra.iter().map(|&(f, v)| (f, h(v)));
        let (f, v) = freq_hz
            .iter()
            .copied()
            .zip(at_lines.iter().copied())
            .chain(between)
            .chain(std::iter::once(parabola))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("lines");
        Peak { value: v, db: db(v), f_hz: f }
    };
    let ms = peak_over(&s_lines, &s_mag);
    let mt = peak_over(&t_lines, &t_mag);
    let disk = disk_from_peak(peak_over(&d_lines, &|v| disk_fn(v, skew)), skew);
    let delay_margin_s = gc
        .iter()
        .filter(|g| g.phase_margin_deg > 0.0)
        .map(|g| g.phase_margin_deg.to_radians() / (std::f64::consts::TAU * g.f_hz))
        .reduce(f64::min)
        .or(if gc.iter().any(|g| g.phase_margin_deg <= 0.0) { Some(0.0) } else { None });
    let m = Margins {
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
    };
    if let Err(e) = m.check_disk_bound() {
        // the disk's peak includes every crossing, so this cannot happen (module doc)
        if crate::limits::strict() {
            panic!("internal error: {e}");
        }
        let mut m = m;
        m.warnings.push(format!("internal inconsistency (please report): {e}"));
        return Ok(m);
    }
    Ok(m)
}

/// The request checks of [`margins_with_skew`].
fn check_lines(freq_hz: &[f64], l: &[C64], skew: f64) -> Result<()> {
    if !skew.is_finite() {
        return Err(Error::usage(format!("disk-margin skew {skew} must be finite")));
    }
    let n = freq_hz.len();
    if n < 2 || l.len() != n {
        return Err(Error::usage("margins need the loop gain at two or more lines"));
    }
    if freq_hz.iter().any(|f| !f.is_finite() || *f <= 0.0) {
        return Err(Error::usage("margins need positive frequencies (drop the DC line)"));
    }
    if freq_hz.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::usage("margins need increasing frequencies"));
    }
    if l.iter().any(|v| !v.is_finite()) {
        return Err(Error::numerical("the loop gain is not finite at every line"));
    }
    Ok(())
}

/// The same note for many intervals (widely spaced lines) once, with the count.
fn counted_once(warnings: Vec<String>) -> Vec<String> {
    let mut seen: Vec<(String, usize)> = Vec::new();
    for w in warnings {
        match seen.iter_mut().find(|(s, _)| *s == w) {
            Some(e) => e.1 += 1,
            None => seen.push((w, 1)),
        }
    }
    seen.into_iter().map(|(w, n)| if n > 1 { format!("{w} ({n}×)") } else { w }).collect()
}

/// The crossings and between-line peak points found interval by interval.
struct Scan<'a> {
    freq_hz: &'a [f64],
    l: &'a [C64],
    skew: f64,
    lines: Lines<'a>,
    warnings: Vec<String>,
    // crossings the line spacing leaves uncertain: (frequency, grid error), reported one by one
    // or, many of them, as one band (noisy lines crossing 0 dB or −180° again and again)
    uncertain_pm: Vec<(f64, f64)>,
    uncertain_gm: Vec<(f64, f64)>,
    gc: Vec<GainCrossing>,
    pc: Vec<PhaseCrossing>,
    // the points the peaks (‖S‖∞, ‖T‖∞, disk) are taken over besides the lines
    extra: Vec<(f64, C64)>,
    s_lines: Vec<f64>,
    t_lines: Vec<f64>,
    d_lines: Vec<f64>,
    tops: [f64; 3],
}

impl<'a> Scan<'a> {
    fn new(freq_hz: &'a [f64], l: &'a [C64], skew: f64) -> Self {
        let s_lines: Vec<f64> = l.iter().map(|&v| s_mag(v)).collect();
        let t_lines: Vec<f64> = l.iter().map(|&v| t_mag(v)).collect();
        let d_lines: Vec<f64> = l.iter().map(|&v| disk_fn(v, skew)).collect();
        let top = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        let tops = [top(&s_lines), top(&t_lines), top(&d_lines)];
        Scan {
            freq_hz,
            l,
            skew,
            lines: Lines::new(freq_hz, l),
            warnings: Vec::new(),
            uncertain_pm: Vec::new(),
            uncertain_gm: Vec::new(),
            gc: Vec::new(),
            pc: Vec::new(),
            extra: Vec::new(),
            s_lines,
            t_lines,
            d_lines,
            tops,
        }
    }

    fn spacing_note(&mut self, k: usize, what: &str) {
        let f = self.freq_hz;
        if f[k + 1] / f[k] > WIDE_SPACING {
            self.warnings.push(format!(
                "the {what} between {} Hz and {} Hz lies between widely spaced lines (more than {WIDE_SPACING}× apart): interpolated",
                f[k],
                f[k + 1]
            ));
        }
    }

    /// The interval between lines `k` and `k + 1`: its crossings and peaks, where the lines
    /// show or may hide one.
    fn interval(&mut self, k: usize) {
        let (n, lines) = (self.freq_hz.len(), &self.lines);
        let (a, b) = (lines.lnmag[k], lines.lnmag[k + 1]);
        let (pa, pb) = (lines.phase[k], lines.phase[k + 1]);
        // a line that is a local extremum of v and satisfies `near` may hide a pair of crossings
        // (or a peak) in an adjacent interval
        let hides = |v: &[f64], near: &dyn Fn(f64) -> bool| {
            [k, k + 1].into_iter().any(|i| extremum(v, i) && near(v[i]))
        };
        let last = k + 2 == n;
        let gain_here = (a >= 0.0) != (b >= 0.0)
            || a == 0.0
            || b == 0.0
            || hides(&lines.lnmag, &|m| m.abs() < HIDDEN_LN_GAIN);
        let phase_here = phase_targets(pa.min(pb), pa.max(pb)).next().is_some()
            || hides(&lines.phase, &|p| phase_targets(p - HIDDEN_PHASE, p + HIDDEN_PHASE).next().is_some());
        let [s_top, t_top, d_top] = self.tops;
        let peak_here = hides(&self.s_lines, &|v| v > 0.5 * s_top)
            || hides(&self.t_lines, &|v| v > 0.5 * t_top)
            || hides(&self.d_lines, &|v| v > 0.5 * d_top);
        if !(gain_here || phase_here || peak_here) {
            return;
        }
        // the rational interpolants where the lines agree with a low-order rational function
        // locally (primary and alternate within AGREEMENT); elsewhere (noisy lines, where exact
        // interpolation swings between them) the smooth quadratic, checked against the primary
        let (prim, alt) = {
            let p = Sub::new(lines, k, Order::Primary);
            let a = Sub::new(lines, k, Order::Alternate);
            let scale = self.l[k].norm().max(self.l[k + 1].norm());
            let apart = p.l.iter().zip(&a.l).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
            if apart <= AGREEMENT * scale { (p, a) } else { (Sub::new(lines, k, Order::Quadratic), p) }
        };
        let turn = (prim.phase[SUBPOINTS - 1]
            + crate::numerics::complex::arg_ratio(prim.l[SUBPOINTS], prim.l[SUBPOINTS - 1])
            - pb)
            .abs();
        if turn > std::f64::consts::FRAC_PI_2 {
            self.warnings.push(format!(
                "between {} Hz and {} Hz the interpolated phase turns {:.0}° otherwise than the lines: the grid is too coarse there",
                self.freq_hz[k],
                self.freq_hz[k + 1],
                turn.to_degrees()
            ));
        }
        if gain_here {
            self.gain_crossings(k, &prim, &alt, last, (pb - pa).abs().to_degrees());
        }
        if phase_here {
            self.phase_crossings(k, &prim, &alt, last, (a - b).abs() * 20.0 / std::f64::consts::LN_10);
        }
        if peak_here {
            self.peaks(k, &prim, &alt);
        }
    }

    /// Gain crossings in interval `k`; `fallback` is the grid error where the alternate
    /// interpolant has no crossing near (the phase change across the interval).
    fn gain_crossings(&mut self, k: usize, prim: &Sub, alt: &Sub, last: bool, fallback: f64) {
        let g = |v: C64, _: f64| 0.5 * v.norm_sqr().max(1e-300).ln();
        let roots = prim.roots(g, last);
        let alt_roots = if roots.is_empty() { Vec::new() } else { alt.roots(g, last) };
        for (x, v, ph) in roots {
            let pm = wrap_deg(180.0 + ph.to_degrees());
            let err = match nearest(alt_roots.clone(), x) {
                Some((_, _, pha)) => wrap_deg(180.0 + pha.to_degrees() - pm).abs(),
                None => fallback,
            };
            self.gc.push(GainCrossing { f_hz: x.exp(), phase_margin_deg: pm, grid_error_deg: err });
            self.extra.push((x.exp(), v));
            self.spacing_note(k, "gain crossover");
            if err > GRID_ERROR_DEG {
                self.uncertain_pm.push((x.exp(), err));
            }
        }
    }

    /// Phase crossings (every −180° + k·360°) in interval `k`; `fallback` is the grid error
    /// without an alternate crossing near (the gain change across the interval, dB).
    fn phase_crossings(&mut self, k: usize, prim: &Sub, alt: &Sub, last: bool, fallback: f64) {
        let lo = prim.phase.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = prim.phase.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for target in phase_targets(lo, hi) {
            let g = |_: C64, ph: f64| ph - target;
            let roots = prim.roots(g, last);
            let alt_roots = if roots.is_empty() { Vec::new() } else { alt.roots(g, last) };
            for (x, v, _) in roots {
                let lm = v.norm();
                let gm_db = -db(lm);
                let err = match nearest(alt_roots.clone(), x) {
                    Some((_, va, _)) => (-db(va.norm()) - gm_db).abs(),
                    None => fallback,
                };
                self.pc.push(PhaseCrossing {
                    f_hz: x.exp(),
                    gain_margin: 1.0 / lm,
                    gain_margin_db: gm_db,
                    grid_error_db: err,
                });
                self.extra.push((x.exp(), v));
                self.spacing_note(k, "phase crossover");
                if err > GRID_ERROR_DB {
                    self.uncertain_gm.push((x.exp(), err));
                }
            }
        }
    }

    /// Peaks of |S|, |T| and the disk function between lines `k` and `k + 1`.
    fn peaks(&mut self, k: usize, prim: &Sub, alt: &Sub) {
        let (l, skew) = (self.l, self.skew);
        for h in [&s_mag as &dyn Fn(C64) -> f64, &t_mag, &|v: C64| disk_fn(v, skew)] {
            // a peak between lines counts only where both interpolants see it alike (within
            // a tenth of its rise above the lines): on noisy lines the interpolants swing
            // between them, each its own way; there the parabola in ln f through the lines
            // (below) stands
            let (vp, xp) = prim.peak(h);
            let (va, xa) = alt.peak(h);
            let rise = vp.max(va) - h(l[k]).max(h(l[k + 1]));
            if rise > 0.0 && (vp - va).abs() <= 0.1 * rise {
                let (x, local) = if vp <= va { (xp, &prim.local) } else { (xa, &alt.local) };
                self.extra.push((x.exp(), local.eval(x.exp())));
            }
        }
    }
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
    /// The phase margin nearest to instability (smallest `|PM|`).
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
        .min_by(|a, b| a.value.phase_margin_deg.abs().total_cmp(&b.value.phase_margin_deg.abs()));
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
