//! The steady-state step of the periodic pipeline: whether a record's first kept period still
//! holds a transient (the check of the module doc of [`crate::frf::periodic`]), and whether the
//! transient can be removed by a local polynomial over the non-excited bins.

use crate::frf::confidence::log_f_critical;
use crate::frf::periodic::{self, PeriodSpectra};
use crate::signal::lines::show;

/// Whether the transient can be removed by a polynomial of `degree` from the noise bins of `e`
/// (every line's variance inflation at most [`periodic::MAX_TRANSIENT_INFLATION`]): the number
/// of lines whose bins lie on one side only (the polynomial extrapolated by a bin or two, at a
/// band edge), or why not, naming the lines.
pub(super) fn transient_removable(
    e: &PeriodSpectra,
    degree: usize,
    freq: &[f64],
) -> std::result::Result<usize, String> {
    let Some(geometry) = e.transient_geometry(degree) else {
        return Err(format!(
            "a transient polynomial of degree {degree} needs more than {} noise bins per line; {} were collected (raise the noise bins or lower the degree)",
            degree + 1,
            e.noise_bins()
        ));
    };
    let bad: Vec<usize> = (0..geometry.len())
        .filter(|&l| geometry[l].0.is_nan() || geometry[l].0 > periodic::MAX_TRANSIENT_INFLATION)
        .collect();
    if let (Some(&first), Some(&last)) = (bad.first(), bad.last()) {
        let worst = bad.iter().map(|&l| geometry[l].0).fold(0.0, f64::max);
        return Err(format!(
            // the design leaves no non-excited bins near them, so the polynomial would be
            // extrapolated to them: more periods (one discarded), or an odd design
            "the transient cannot be removed at {} of {} lines ({}–{} Hz): no non-excited bins near them (variance ×{} > {}): measure more periods, discard one",
            bad.len(),
            geometry.len(),
            show(freq[first]),
            show(freq[last]),
            if worst < 1e3 { format!("{worst:.1}") } else { format!("{worst:.1e}") },
            periodic::MAX_TRANSIENT_INFLATION
        ));
    }
    Ok(geometry.iter().filter(|g| g.1).count())
}

/// The transient check of one record (module doc of [`crate::frf::periodic`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientCheck {
    /// Two or more periods: the first kept period's power at the non-excited bins over the
    /// later periods' mean (1 in steady state). One period: the pooled F of a smooth
    /// (transient) component in the noise bins (1 in steady state).
    pub ratio: f64,
    /// The ratio that noise alone exceeds with probability ≈ 0.001.
    pub critical: f64,
    /// The transient's power per non-excited bin over the mean power at the lines, in dB.
    pub relative_db: f64,
    /// Which of the two checks.
    pub one_period: bool,
    /// The channel with the largest ratio.
    pub channel: usize,
}

impl TransientCheck {
    /// Level in dB: the ratio (two or more periods) or the transient's energy over the noise
    /// (one period).
    pub fn level_db(&self) -> f64 {
        if self.one_period { 10.0 * (self.ratio - 1.0).max(1e-12).log10() } else { 10.0 * self.ratio.log10() }
    }
    /// Clearly not in steady state: beyond the noise's 0.1 % point, 3 dB, and a leakage
    /// above −100 dB of the lines' power (below that no estimate is biased beyond 1e-5).
    pub fn failed(&self) -> bool {
        self.ratio > self.critical && self.ratio > 2.0 && self.relative_db > -100.0
    }
}

/// The transient check over the channels (see [`TransientCheck`]).
pub(super) fn transient_check(lines: &PeriodSpectra, aux: &PeriodSpectra) -> Option<TransientCheck> {
    let mut worst: Option<TransientCheck> = None;
    let db = |x: f64| 10.0 * x.max(1e-300).log10();
    for ch in 0..lines.channels {
        let line_power = (0..lines.lines)
            .map(|l| {
                (0..lines.periods).map(|k| lines.get(ch, k, l).norm_sqr()).sum::<f64>() / lines.periods as f64
            })
            .sum::<f64>()
            / lines.lines.max(1) as f64;
        if line_power <= 0.0 {
            continue;
        }
        let c = if lines.periods == 1 {
            let (f, d1, d2, noise) = lines.smooth_leakage(ch)?;
            TransientCheck {
                ratio: f,
                critical: log_f_critical(d1, d2),
                relative_db: db((f - 1.0) * noise / line_power),
                one_period: true,
                channel: ch,
            }
        } else {
            if aux.lines == 0 {
                return None;
            }
            let p = aux.periods;
            let rest: Vec<f64> = (0..aux.lines)
                .map(|j| (1..p).map(|k| aux.get(ch, k, j).norm_sqr()).sum::<f64>() / (p - 1) as f64)
                .collect();
            let first: f64 = (0..aux.lines).map(|j| aux.get(ch, 0, j).norm_sqr()).sum();
            let total: f64 = rest.iter().sum();
            if total <= 0.0 {
                continue;
            }
            let m_eff = total * total / rest.iter().map(|v| v * v).sum::<f64>();
            TransientCheck {
                ratio: first / total,
                critical: log_f_critical(m_eff, m_eff * (p - 1) as f64),
                relative_db: db((first - total) / aux.lines as f64 / line_power),
                one_period: false,
                channel: ch,
            }
        };
        if worst.is_none_or(|w| c.ratio / c.critical > w.ratio / w.critical) {
            worst = Some(c);
        }
    }
    worst
}
