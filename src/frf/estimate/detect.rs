//! The excited lines of a periodic record found from the record itself (`--lines auto`): the
//! DFT of the period mean of an excitation channel (a reference, else a plant input), and the
//! bins that stand out of its spectrum.
//!
//! A generated multisine's non-excited bins hold only leakage of noise and rounding, tens to
//! hundreds of dB below its lines; a measured input's non-excited bins hold its noise. The
//! excited bins are those above the **largest gap** of the sorted bin powers (in dB, levels
//! below [`FLOOR_DB`] under the strongest taken as empty), provided
//! that gap is at least [`MIN_GAP_DB`] and what lies above it is a single contiguous group of
//! levels (the lines' own spread, e.g. a profile, stays within it); a spectrum without such a
//! gap (random noise, a sweep not on the grid) is refused. The detection lines of an odd or
//! random-odd design — every excited bin odd — are the odd bins inside the band that are not
//! excited (Pintelon & Schoukens 2012, §4.3).

use super::Excitation;
use crate::C64;
use crate::error::{Error, Result};
use crate::io::experiment::ExperimentSource;
use crate::signal::lines::Grid;

/// The least gap, in dB, between the excited and the non-excited bin powers.
pub const MIN_GAP_DB: f64 = 20.0;

/// Bin levels below this many dB under the strongest bin are taken as empty.
pub const FLOOR_DB: f64 = -200.0;

/// The excited harmonics of one period `x` (the period mean of an excitation channel): the
/// bins above the largest gap of the sorted powers, and the gap in dB.
///
/// # Errors
/// Fewer than 4 samples, or no gap of [`MIN_GAP_DB`] between excited and other bins.
pub fn excited_bins(x: &[f64]) -> Result<(Vec<usize>, f64)> {
    let n = x.len();
    if n < 4 {
        return Err(Error::usage("finding the excited lines needs a period of 4 samples or more"));
    }
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut input = x.to_vec();
    let mut spectrum = fft.make_output_vec();
    fft.process(&mut input, &mut spectrum).map_err(|e| Error::numerical(format!("the period's DFT: {e}")))?;
    // bins 1 … (N − 1)/2: DC (the operating point) and Nyquist are never lines
    let top = (n - 1) / 2;
    let peak = spectrum[1..=top].iter().map(C64::norm_sqr).fold(0.0, f64::max);
    if !(peak > 0.0 && peak.is_finite()) {
        return Err(Error::data("the excitation channel has no power at any bin: nothing excites it"));
    }
    // levels below FLOOR_DB are rounding (a generated signal's empty bins lie anywhere from
    // −300 dB to exactly zero): all the same, so that no gap opens among them
    let db: Vec<(usize, f64)> =
        (1..=top).map(|k| (k, (10.0 * (spectrum[k].norm_sqr() / peak).log10()).max(FLOOR_DB))).collect();
    let mut sorted: Vec<f64> = db.iter().map(|d| d.1).collect();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let (mut gap, mut at) = (0.0, 0);
    for (i, w) in sorted.windows(2).enumerate() {
        if w[0] - w[1] > gap {
            gap = w[0] - w[1];
            at = i;
        }
    }
    if sorted.len() < 2 || gap < MIN_GAP_DB {
        return Err(Error::data(format!(
            "no excited lines stand out of the spectrum (largest gap between bin levels {gap:.1} dB, {MIN_GAP_DB} dB needed): random or swept? give the lines, or use H1 or LPM"
        )));
    }
    let threshold = sorted[at + 1];
    let lines: Vec<usize> = db.iter().filter(|d| d.1 > threshold).map(|d| d.0).collect();
    Ok((lines, gap))
}

/// The excitation of a periodic record found from the record: the period mean of `column` of
/// `src` (`transient_periods` discarded) at `n` samples per period and `fs_hz`.
///
/// # Errors
/// A record that is not an integer number of periods, too few periods, a column the source
/// lacks or cannot read, and what [`excited_bins`] refuses.
pub fn from_record(
    src: &mut dyn ExperimentSource,
    column: &str,
    fs_hz: Option<f64>,
    n: usize,
    transient_periods: usize,
) -> Result<(Excitation, f64)> {
    if n < 4 {
        return Err(Error::usage("a period needs at least 4 samples").with_field("period_samples"));
    }
    crate::limits::check_samples("a period", n, "period_samples")?;
    let c = src.column_index(column)?;
    let mut sum = vec![0.0; n];
    let mut row = 0usize;
    let timing = src.stream(&[c], fs_hz, &mut |v| {
        if row / n >= transient_periods {
            sum[row % n] += v[0];
        }
        row += 1;
        Ok(())
    })?;
    src.restart()?;
    let path = src.path().display().to_string();
    if !row.is_multiple_of(n) {
        return Err(Error::data(format!(
            "{path}: {row} samples are not a whole number of periods of {n} samples ({} periods and {} samples)",
            row / n,
            row % n
        ))
        .with_field("period_samples"));
    }
    let periods = row / n;
    if periods <= transient_periods {
        return Err(Error::data(format!(
            "{path}: {periods} period(s) of {n} samples, {transient_periods} discarded: none left to find the lines from"
        ))
        .with_field("transient_periods"));
    }
    let (k, gap) = excited_bins(&sum).map_err(|e| e.context(format!("{path}: column '{column}'")))?;
    let grid = Grid { fs_hz: timing.fs_hz, samples_per_period: n };
    let odd = k.iter().all(|k| k % 2 == 1);
    let detection = match (odd, k.first(), k.last()) {
        (true, Some(&lo), Some(&hi)) => {
            (lo..=hi).filter(|j| j % 2 == 1 && k.binary_search(j).is_err()).collect()
        }
        _ => Vec::new(),
    };
    Ok((
        Excitation {
            grid,
            harmonics: k,
            channels: Vec::new(),
            detection,
            zipper_owners: None,
            source: format!("{path}: column '{column}'"),
            periods: Some(periods),
        },
        gap,
    ))
}
