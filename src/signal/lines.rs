//! Frequency lines: the MATLAB-like list syntax, the DFT grid they must sit on, and the odd /
//! random-odd line sets of Pintelon & Schoukens (2012, *System Identification: A Frequency
//! Domain Approach*, 2nd ed., §2.5 and §4.3) that leave detection lines unexcited.

use crate::error::{Error, Result};
use crate::rng::{SeededRng, Stream};

/// The DFT grid of a periodic signal: line `k` lies at `k·fs/N` Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Samples per period `N`.
    pub samples_per_period: usize,
}

impl Grid {
    /// Frequency resolution `fs/N` in Hz.
    pub fn resolution_hz(&self) -> f64 {
        self.fs_hz / self.samples_per_period as f64
    }
    /// Frequency of harmonic `k` in Hz, computed as `k·fs/N` (one rounding).
    pub fn freq_hz(&self, k: usize) -> f64 {
        k as f64 * self.fs_hz / self.samples_per_period as f64
    }
    /// Highest harmonic strictly below Nyquist.
    pub fn max_harmonic(&self) -> usize {
        (self.samples_per_period - 1) / 2
    }
    /// Harmonic index of `f_hz`, or an error naming the line and the nearest valid lines.
    /// Lines must satisfy `0 < f < fs/2` and lie on the grid within 1e-6 of a bin.
    ///
    /// # Errors
    /// A non-positive or non-finite frequency, one off the grid `k·fs/N` (the error names the
    /// nearest valid lines), or one at or above fs/2.
    pub fn harmonic(&self, f_hz: f64) -> Result<usize> {
        let nyq = self.fs_hz / 2.0;
        if !f_hz.is_finite() || f_hz <= 0.0 {
            return Err(Error::usage(format!("line {} Hz: frequency lines must be positive", show(f_hz))));
        }
        let x = f_hz / self.resolution_hz();
        let k = x.round();
        if (x - k).abs() > 1e-6 {
            let lo = x.floor() as usize;
            let valid: Vec<usize> =
                [lo, lo + 1].into_iter().filter(|&k| k >= 1 && k <= self.max_harmonic()).collect();
            // every value printed in its shortest round-trip form, so that two different values
            // never print alike
            let near: Vec<String> = valid
                .iter()
                .map(|&k| format!("bin {k} = {} Hz", crate::error::show_number(self.freq_hz(k))))
                .collect();
            let near = if near.is_empty() { "none".to_string() } else { near.join(", ") };
            let bins: Vec<String> = valid.iter().map(|k| k.to_string()).collect();
            let at = format!("{x:.6}").trim_end_matches('0').trim_end_matches('.').to_string();
            return Err(Error::usage(format!(
                "line {} Hz is off the grid k·{} Hz (fs = {} Hz, N = {}): it falls at bin {at}; nearest: {near}{}",
                crate::error::show_number(f_hz),
                show(self.resolution_hz()),
                show(self.fs_hz),
                self.samples_per_period,
                if bins.is_empty() { String::new() } else { format!(" (or give 'bins:{}')", bins.join(",")) }
            )));
        }
        let k = k as usize;
        if 2 * k >= self.samples_per_period {
            return Err(Error::usage(format!(
                "line {} Hz is at or above the Nyquist frequency fs/2 = {} Hz",
                show(f_hz),
                show(nyq)
            )));
        }
        Ok(k)
    }
    /// Harmonic indices of a list of lines, sorted; duplicates are an error.
    ///
    /// # Errors
    /// As [`Grid::harmonic`] for any frequency, and a frequency given twice.
    pub fn harmonics(&self, freqs_hz: &[f64]) -> Result<Vec<usize>> {
        let mut ks = freqs_hz.iter().map(|&f| self.harmonic(f)).collect::<Result<Vec<_>>>()?;
        ks.sort_unstable();
        if let Some(w) = ks.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::usage(format!(
                "line {} Hz is listed more than once",
                show(self.freq_hz(w[0]))
            )));
        }
        Ok(ks)
    }
}

/// Display a frequency compactly (13 significant digits, trailing zeros removed) so that
/// `0.1 + 0.2` shows as `0.3` in messages; files always carry the exact value.
pub fn show(x: f64) -> String {
    crate::error::show_short(x)
}

/// Parse a MATLAB-like list of numbers: comma-separated items, each a number `a`, a range
/// `a:c` (step 1) or `a:b:c` (step `b`, end inclusive within a relative 1e-9), e.g.
/// `"0.1:0.1:1.5,2:15"`. Values are returned in the order written.
///
/// # Errors
/// An empty item, a value that is not a number, a range that is not `a:c` or `a:b:c` or has a
/// non-positive step, too many values.
pub fn parse_list(text: &str) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for item in text.split(',') {
        let item = item.trim();
        if item.is_empty() {
            return Err(Error::usage(format!("empty item in list '{text}'")));
        }
        let parts: Vec<f64> =
            item.split(':')
                .map(|p| {
                    p.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                        Error::usage(format!("'{}' in list '{text}' is not a number", p.trim()))
                    })
                })
                .collect::<Result<_>>()?;
        let (a, b, c) = match parts[..] {
            [a] => {
                out.push(a);
                continue;
            }
            [a, c] => (a, 1.0, c),
            [a, b, c] => (a, b, c),
            _ => {
                return Err(Error::usage(format!("'{item}' in list '{text}' is not a, a:c or a:b:c")));
            }
        };
        if b <= 0.0 {
            return Err(Error::usage(format!("range '{item}' needs a positive step")));
        }
        if c < a {
            return Err(Error::usage(format!("range '{item}' ends before it starts")));
        }
        // the count as a float first: `1:15e77` saturated the cast and wrapped to no values
        let steps = ((c - a) / b + 1e-9).floor();
        if steps.is_nan() || steps >= 10_000_000.0 {
            return Err(Error::usage(format!("range '{item}' has too many values (at most 10000000)")));
        }
        let count = steps as usize + 1;
        out.extend((0..count).map(|i| a + i as f64 * b));
    }
    Ok(out)
}

/// Requested lines: in Hz (each on the grid `k·fs/N`) or by DFT bin index `k` (exact whatever
/// the sample rate's digits).
#[derive(Debug, Clone, PartialEq)]
pub enum Lines {
    /// Frequencies in Hz.
    Hz(Vec<f64>),
    /// Bin indices `k` (line `k·fs/N`).
    Bins(Vec<usize>),
}

impl Lines {
    /// Parse a line list: `bins:LIST` (bin indices, e.g. `bins:1:2:199` for the odd bins up to
    /// 199) or `LIST` in Hz, `LIST` in the syntax of [`parse_list`].
    ///
    /// # Errors
    /// What [`parse_list`] refuses, and a bin that is not a whole non-negative number.
    pub fn parse(text: &str) -> Result<Lines> {
        let Some(rest) = text.trim().strip_prefix("bins:") else { return Ok(Lines::Hz(parse_list(text)?)) };
        let values = parse_list(rest)?;
        let bins = values
            .iter()
            .map(|&v| {
                if v >= 0.0 && v.fract() == 0.0 && v < 1e15 {
                    Ok(v as usize)
                } else {
                    Err(Error::usage(format!("bin {v} in '{text}' is not a whole number ≥ 0")))
                }
            })
            .collect::<Result<_>>()?;
        Ok(Lines::Bins(bins))
    }

    /// Harmonic indices on `grid`, sorted; duplicates are an error.
    ///
    /// # Errors
    /// As [`Grid::harmonics`] for lines in Hz; a bin of 0 or at or above `N/2`, or a bin given
    /// twice.
    pub fn harmonics(&self, grid: &Grid) -> Result<Vec<usize>> {
        match self {
            Lines::Hz(hz) => grid.harmonics(hz),
            Lines::Bins(bins) => {
                let mut ks = bins.clone();
                ks.sort_unstable();
                if let Some(&k) = ks.iter().find(|&&k| k == 0 || 2 * k >= grid.samples_per_period) {
                    return Err(Error::usage(format!(
                        "bin {k} is outside 1…{} (below the Nyquist frequency of N = {} samples)",
                        grid.max_harmonic(),
                        grid.samples_per_period
                    )));
                }
                if let Some(w) = ks.windows(2).find(|w| w[0] == w[1]) {
                    return Err(Error::usage(format!("bin {} is listed more than once", w[0])));
                }
                Ok(ks)
            }
        }
    }
}

/// Which of the requested lines are excited.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineSet {
    /// Every requested line.
    Full,
    /// Only lines with an odd harmonic index; requested even lines become even detection lines.
    Odd,
    /// Odd lines, with one line chosen at random in every group of `group` consecutive odd
    /// lines left out as an odd detection line (random-odd multisine).
    RandomOdd {
        /// Group size (≥ 2).
        group: usize,
    },
}

/// A detection line: a requested line deliberately left unexcited.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DetectionLine {
    /// Harmonic index.
    pub k: usize,
    /// `true` for an odd harmonic (detects odd nonlinear distortion), `false` for even.
    pub odd: bool,
}

/// Split requested harmonics into excited and detection lines according to `set`.
///
/// # Errors
/// A random-odd group size below 2.
pub fn apply_line_set(
    harmonics: &[usize],
    set: LineSet,
    seed: u64,
) -> Result<(Vec<usize>, Vec<DetectionLine>)> {
    let (odd, even): (Vec<usize>, Vec<usize>) = harmonics.iter().partition(|&&k| k % 2 == 1);
    let mut detection: Vec<DetectionLine> = Vec::new();
    let excited = match set {
        LineSet::Full => harmonics.to_vec(),
        LineSet::Odd | LineSet::RandomOdd { .. } => {
            detection.extend(even.iter().map(|&k| DetectionLine { k, odd: false }));
            match set {
                LineSet::RandomOdd { group } => {
                    if group < 2 {
                        return Err(Error::usage("random-odd needs a group size of at least 2"));
                    }
                    let mut rng = SeededRng::new(seed, Stream::LineSelection);
                    let mut keep = Vec::with_capacity(odd.len());
                    for chunk in odd.chunks(group) {
                        if chunk.len() == group {
                            let drop = rng.below(group as u64) as usize;
                            for (i, &k) in chunk.iter().enumerate() {
                                if i == drop {
                                    detection.push(DetectionLine { k, odd: true });
                                } else {
                                    keep.push(k);
                                }
                            }
                        } else {
                            keep.extend_from_slice(chunk);
                        }
                    }
                    keep
                }
                _ => odd,
            }
        }
    };
    if excited.is_empty() {
        return Err(Error::usage(
            "the line set leaves no excited line (odd line sets keep only odd harmonics k of fs/N)",
        ));
    }
    detection.sort_by_key(|d| d.k);
    Ok((excited, detection))
}
