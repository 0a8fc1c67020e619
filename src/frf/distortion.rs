//! Nonlinear-distortion summary of an odd or random-odd multisine measurement.
//!
//! With only odd harmonics excited, a static or dynamic nonlinearity shows at the bins no line
//! excites: odd-order distortion (x³, saturation, dead zone — symmetric characteristics) at the
//! odd non-excited bins (the detection lines a random-odd design leaves out, and the odd bins
//! above the excited band), even-order distortion (x², asymmetric characteristics) at the even
//! bins (Pintelon & Schoukens 2012, *System Identification*, 2nd ed., §4.3 "detection of
//! nonlinear distortions"; Schoukens, Pintelon, Dobrowiecki & Rolain 2005, *Automatica* 41).
//! Per band the mean power at the excited, odd and even bins is compared with the noise power
//! of the period mean there:
//!
//! * two or more periods: the noise variance of each bin's mean comes from the spread over the
//!   periods (eq. 3.9 divided by P), so both odd and even distortion are tested against it;
//! * one period: there is no noise estimate independent of the non-excited bins, so the odd
//!   bins are tested against the even ones (odd distortion above noise + even distortion),
//!   and even distortion cannot be told from noise.
//!
//! A band's level is *significant* when its power over the noise (or over the even bins)
//! exceeds the 0.1 % point of noise alone (log-normal approximation of the pooled F ratio,
//! [`log_f_critical`]); the odd and even levels reported are the highest significant band
//! levels. The verdict: no significant distortion → linear; a significant one whose excess
//! power lies more than `threshold_db` below the output's power at the excited lines → linear
//! enough; otherwise the kind with the higher per-bin level in more of the bands that hold
//! both dominates (ties: the higher band level). Comparing per band, not over all bins, keeps
//! the counts and frequency spread of the bins out of it: a random-odd design has several even
//! bins per odd detection line, and distortion levels fall with frequency.

use crate::frf::confidence::log_f_critical;

/// What a bin is to an odd design.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinKind {
    /// An excited (odd) line.
    Excited,
    /// An odd bin no line excites (odd detection line).
    Odd,
    /// An even bin.
    Even,
}

/// One bin of one channel: harmonic index, kind, power of the period mean (on the report's
/// amplitude scale squared) and, with two or more periods, the variance of that mean.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bin {
    /// Harmonic index.
    pub k: usize,
    /// Excited, odd or even.
    pub kind: BinKind,
    /// `|X̄|²`.
    pub power: f64,
    /// `Var(X̄)` (None with one period).
    pub noise: Option<f64>,
}

/// Levels in one band (RMS amplitudes; None where the band has no such bin).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Lowest and highest harmonic index of the band.
    pub k_lo: usize,
    /// Highest harmonic index.
    pub k_hi: usize,
    /// Above the excited band (harmonics only).
    pub above: bool,
    /// RMS level at the excited lines.
    pub excited: Option<f64>,
    /// RMS level at the odd non-excited bins.
    pub odd: Option<f64>,
    /// RMS level at the even bins.
    pub even: Option<f64>,
    /// RMS noise level of the period mean over the band's non-excited bins (two or more periods).
    pub noise: Option<f64>,
    /// Number of odd non-excited bins.
    pub odd_bins: usize,
    /// Number of even bins.
    pub even_bins: usize,
}

/// The verdict of [`summarise`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// No significant distortion.
    Linear,
    /// Distortion detected, below the threshold relative to the output.
    LinearEnough,
    /// Odd-order distortion dominates.
    OddDominates,
    /// Even-order distortion dominates.
    EvenDominates,
}

/// Summary of one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Bands: up to three logarithmic ones over the excited band, then the band above it.
    pub bands: Vec<Band>,
    /// The verdict.
    pub verdict: Verdict,
    /// Excess odd power (odd − noise, or odd − even with one period) over the excited lines'
    /// power, in dB, when significant.
    pub odd_db: Option<f64>,
    /// Excess even power over the excited lines' power, in dB, when significant (two or more
    /// periods).
    pub even_db: Option<f64>,
    /// One sentence saying why.
    pub reason: String,
}

/// A band's significant odd and even excess (dB), and its per-bin odd and even powers.
type BandExcess = (Option<f64>, Option<f64>, Option<(f64, f64)>);

/// Mean of `f` over the bins of `kind` in `set`, with their count.
fn mean_of(set: &[&Bin], kind: BinKind, f: impl Fn(&Bin) -> f64) -> (Option<f64>, usize) {
    let v: Vec<f64> = set.iter().filter(|b| b.kind == kind).map(|b| f(b)).collect();
    let n = v.len();
    ((n > 0).then(|| v.iter().sum::<f64>() / n as f64), n)
}

/// Band edges over the excited harmonics `k_min..=k_max`: three logarithmic bands when the
/// band spans a factor 4 or more, else one.
fn edges(k_min: usize, k_max: usize) -> Vec<(usize, usize)> {
    if k_max < 4 * k_min {
        return vec![(k_min, k_max)];
    }
    let r = (k_max as f64 / k_min as f64).powf(1.0 / 3.0);
    let cut1 = (k_min as f64 * r).round() as usize;
    let cut2 = (k_min as f64 * r * r).round() as usize;
    vec![(k_min, cut1), (cut1 + 1, cut2), (cut2 + 1, k_max)]
}

/// Summarise the bins of one channel. `noise_dof` is the degrees of freedom of each bin's
/// noise variance (`P − 1`); `threshold_db` the excess level below which detected distortion
/// counts as linear enough (e.g. −40 dB: 1 % in amplitude).
///
/// # Panics
/// Without an excited bin.
pub fn summarise(bins: &[Bin], noise_dof: f64, threshold_db: f64) -> Summary {
    let excited: Vec<usize> = bins.iter().filter(|b| b.kind == BinKind::Excited).map(|b| b.k).collect();
    let (k_min, k_max) =
        (*excited.iter().min().expect("excited bins"), *excited.iter().max().expect("excited"));
    let k_top = bins.iter().map(|b| b.k).max().unwrap_or(k_max);
    let mut ranges: Vec<(usize, usize, bool)> =
        edges(k_min, k_max).into_iter().map(|(a, b)| (a, b, false)).collect();
    if k_top > k_max {
        ranges.push((k_max + 1, k_top, true));
    }
    let one_period = bins.iter().any(|b| b.kind != BinKind::Excited && b.noise.is_none());
    let bands = ranges
        .iter()
        .map(|&(lo, hi, above)| {
            let set: Vec<&Bin> = bins.iter().filter(|b| (lo..=hi).contains(&b.k)).collect();
            let rms = |m: Option<f64>| m.map(f64::sqrt);
            let (exc, _) = mean_of(&set, BinKind::Excited, |b| b.power);
            let (odd, odd_bins) = mean_of(&set, BinKind::Odd, |b| b.power);
            let (even, even_bins) = mean_of(&set, BinKind::Even, |b| b.power);
            let noise: Vec<f64> =
                set.iter().filter(|b| b.kind != BinKind::Excited).filter_map(|b| b.noise).collect();
            let noise =
                (!noise.is_empty() && !one_period).then(|| noise.iter().sum::<f64>() / noise.len() as f64);
            Band {
                k_lo: lo,
                k_hi: hi,
                above,
                excited: rms(exc),
                odd: rms(odd),
                even: rms(even),
                noise: rms(noise),
                odd_bins,
                even_bins,
            }
        })
        .collect();
    let all: Vec<&Bin> = bins.iter().collect();
    let (p_exc, _) = mean_of(&all, BinKind::Excited, |b| b.power);
    let p_exc = p_exc.unwrap_or(0.0).max(f64::MIN_POSITIVE);
    let db = |x: f64| 10.0 * x.max(1e-300).log10();
    // excess of a level over its reference, when significant
    let excess = |p: Option<f64>, n: usize, reference: Option<f64>, d2: f64| -> Option<f64> {
        let (p, r) = (p?, reference?);
        if n == 0 || r <= 0.0 {
            return None;
        }
        (p / r > log_f_critical(n as f64, d2)).then(|| db((p - r) / p_exc))
    };
    // per band, per-bin levels: odd and even bins are compared where they lie side by side, so
    // their counts and how they spread over the bands (a random-odd design has several even
    // bins per odd detection line, and the levels fall with frequency) do not decide the verdict
    let per_band: Vec<BandExcess> = ranges
        .iter()
        .map(|&(lo, hi, _)| {
            let set: Vec<&Bin> = bins.iter().filter(|b| (lo..=hi).contains(&b.k)).collect();
            let (p_odd, n_odd) = mean_of(&set, BinKind::Odd, |b| b.power);
            let (p_even, n_even) = mean_of(&set, BinKind::Even, |b| b.power);
            let (o, e) = if one_period {
                (excess(p_odd, n_odd, p_even, n_even as f64), None)
            } else {
                let (n_o, _) = mean_of(&set, BinKind::Odd, |b| b.noise.unwrap_or(0.0));
                let (n_e, _) = mean_of(&set, BinKind::Even, |b| b.noise.unwrap_or(0.0));
                (
                    excess(p_odd, n_odd, n_o, n_odd as f64 * noise_dof),
                    excess(p_even, n_even, n_e, n_even as f64 * noise_dof),
                )
            };
            (o, e, p_odd.zip(p_even))
        })
        .collect();
    let top =
        |v: &mut dyn Iterator<Item = f64>| v.fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
    let odd_db = top(&mut per_band.iter().filter_map(|b| b.0));
    let even_db = top(&mut per_band.iter().filter_map(|b| b.1));
    // which dominates: the kind of the higher per-bin level in more of the bands that hold both
    // (at least one significant), else the higher band level
    let (mut odd_wins, mut even_wins) = (0, 0);
    for (o, e, levels) in &per_band {
        if let (Some((po, pe)), true) = (levels, o.is_some() || e.is_some()) {
            if po > pe {
                odd_wins += 1;
            } else if pe > po {
                even_wins += 1;
            }
        }
    }
    let against = if one_period {
        "the even bins (one period: even distortion is not separable from noise)"
    } else {
        "the noise"
    };
    let (verdict, reason) = match (odd_db, even_db) {
        (None, None) => (Verdict::Linear, format!("odd and even levels are within {against}")),
        _ => {
            let (worst, what) = match (odd_db, even_db) {
                (Some(o), Some(e)) if even_wins > odd_wins || (even_wins == odd_wins && e > o) => (e, "even"),
                (Some(o), _) => (o, "odd"),
                (None, Some(e)) => (e, "even"),
                (None, None) => unreachable!("matched above"),
            };
            let level = format!(
                "{what} distortion {worst:.1} dB relative to the output at the excited lines (odd {}, even {}; against {against})",
                odd_db.map_or("not significant".to_string(), |v| format!("{v:.1} dB")),
                even_db.map_or(
                    if one_period { "not separable".to_string() } else { "not significant".to_string() },
                    |v| format!("{v:.1} dB")
                )
            );
            if worst < threshold_db {
                (Verdict::LinearEnough, format!("{level}: below the {threshold_db} dB threshold"))
            } else if what == "odd" {
                (Verdict::OddDominates, level)
            } else {
                (Verdict::EvenDominates, level)
            }
        }
    };
    Summary { bands, verdict, odd_db, even_db, reason }
}
