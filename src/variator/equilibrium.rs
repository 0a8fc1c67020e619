//! Equilibrium experiments (thesis §6.3.2): the primary pressure is stepped at constant secondary
//! pressure; after each step the ratio settles. Each steady segment, averaged, gives one point
//! `(r_s, κ = F_p/F_s)` of the thrust-ratio curve.
//!
//! Segments: a new one starts where the primary pressure (the mean of the next 16 samples)
//! leaves the running mean of the current one by more than `step_tol` (relative) or six
//! standard deviations of the pressure noise — measured from the record itself, robustly from
//! its first differences — whichever is larger; the first `settle` samples of every segment
//! (the ratio transient) are dropped, and a segment is kept only if `settle + min_len` samples
//! long and its ratio drifts between the two halves of the kept part by less than `drift_tol`
//! (relative) beyond four standard deviations of the ratio noise.

use super::{Params, geometry};
use crate::error::{Error, Result};

/// One averaged steady segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// First and one-past-last sample averaged.
    pub range: (usize, usize),
    /// Mean pressures \[Pa\] and speeds \[rpm\].
    pub pp: f64,
    /// Secondary pressure.
    pub ps: f64,
    /// Primary speed.
    pub np: f64,
    /// Secondary speed.
    pub ns: f64,
    /// `r_s = N_s/N_p`.
    pub rs: f64,
    /// Clamping forces (eqs. 2.4–2.5, `R_s` from the geometry at `r_g = r_s`).
    pub fp: f64,
    /// Secondary force.
    pub fs: f64,
    /// `κ = F_p/F_s`.
    pub kappa: f64,
}

/// Detection settings (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Relative pressure change that starts a new segment.
    pub step_tol: f64,
    /// Samples dropped at the start of each segment.
    pub settle: usize,
    /// Samples needed after them.
    pub min_len: usize,
    /// Largest relative ratio drift between the halves of a kept segment.
    pub drift_tol: f64,
}

/// An equilibrium record: pressures \[Pa\], speeds \[rpm\], optionally the measured secondary
/// running radius \[m\] (else `R_s` comes from the geometry at `r_g = r_s`, no slip).
#[derive(Debug, Clone, Copy)]
pub struct Record<'a> {
    /// Primary pressure.
    pub pp: &'a [f64],
    /// Secondary pressure.
    pub ps: &'a [f64],
    /// Primary speed.
    pub np: &'a [f64],
    /// Secondary speed.
    pub ns: &'a [f64],
    /// Measured `R_s` (e.g. from `x_s` by eq. 6.3).
    pub rs_m: Option<&'a [f64]>,
}

impl Record<'_> {
    fn check(&self) -> Result<usize> {
        let n = self.pp.len();
        let mut cols = vec![("pp", self.pp), ("ps", self.ps), ("Np", self.np), ("Ns", self.ns)];
        if let Some(r) = self.rs_m {
            cols.push(("Rs", r));
        }
        if cols.iter().any(|(_, c)| c.len() != n) {
            return Err(Error::data("the equilibrium columns have different lengths"));
        }
        for (name, v) in cols {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::data(format!("column '{name}', row {}: not a finite number", k + 1)));
            }
        }
        if let Some(k) = self.np.iter().position(|x| *x <= 0.0) {
            return Err(Error::data(format!(
                "column 'Np', row {}: the primary speed must be positive",
                k + 1
            )));
        }
        Ok(n)
    }
}

/// The step boundaries given by a label column (a rig's step counter): a step is a run of rows
/// with the same label.
pub fn labelled_steps(labels: &[f64]) -> Vec<usize> {
    let mut bounds = vec![0];
    for k in 1..labels.len() {
        if labels[k] != labels[k - 1] {
            bounds.push(k);
        }
    }
    bounds.push(labels.len());
    bounds
}

/// The steady segments of an equilibrium record (`pp`, `ps` in Pa, `np`, `ns` in rpm), the steps
/// detected from the primary pressure (module doc).
///
/// # Errors
/// Columns of unequal length, or a non-finite value.
pub fn segments(
    p: &Params,
    pp: &[f64],
    ps: &[f64],
    np: &[f64],
    ns: &[f64],
    d: &Detection,
) -> Result<Vec<Segment>> {
    averaged(p, &Record { pp, ps, np, ns, rs_m: None }, None, d)
}

/// The steady segments of `rec`: steps from `bounds` (start rows and the end, e.g.
/// [`labelled_steps`]) when given, else detected from the primary pressure; every step then
/// settled, checked for drift and averaged as in [`segments`].
///
/// # Errors
/// Step boundaries that do not start at 0, increase and end at the last row; columns of unequal
/// length; a non-finite value; forces that cannot be computed.
pub fn averaged(p: &Params, rec: &Record, bounds: Option<&[usize]>, d: &Detection) -> Result<Vec<Segment>> {
    averaged_with_rejections(p, rec, bounds, d).map(|(s, _)| s)
}

/// What the step detection left out, and why.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rejections {
    /// Candidate steps (at least 32 samples) shorter than `settle + min_len`.
    pub short: usize,
    /// Steps whose ratio drifted beyond `drift_tol` plus its noise.
    pub drifting: usize,
    /// The largest relative drift among those.
    pub worst_drift: f64,
    /// The pressure noise the detector measured (standard deviation, Pa).
    pub pressure_noise: f64,
}

/// [`averaged`], also reporting what was rejected.
///
/// # Errors
/// As [`averaged`].
pub fn averaged_with_rejections(
    p: &Params,
    rec: &Record,
    bounds: Option<&[usize]>,
    d: &Detection,
) -> Result<(Vec<Segment>, Rejections)> {
    let n = rec.check()?;
    if let Some(b) = bounds
        && (b.first() != Some(&0) || b.last() != Some(&n) || b.windows(2).any(|w| w[1] <= w[0]))
    {
        return Err(Error::usage("step boundaries must start at row 0, increase and end at the last row"));
    }
    let sigma = noise_sd(rec.pp);
    let detected;
    let bounds = match bounds {
        Some(b) => b,
        None => {
            detected = detect(rec.pp, d, sigma);
            &detected
        }
    };
    let (seg, mut rej) = average_steps(p, rec, bounds, d)?;
    rej.pressure_noise = sigma;
    Ok((seg, rej))
}

/// Robust standard deviation of white noise on `x` from its first differences:
/// `1.4826·median|Δx|/√2` (the median ignores the few differences that are steps).
pub fn noise_sd(x: &[f64]) -> f64 {
    if x.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    1.4826 * *m / std::f64::consts::SQRT_2
}

/// Samples of the look-ahead window of the step detector.
const WINDOW: usize = 16;

/// Step starts from the primary pressure (module doc): a new step starts where the mean of
/// the next [`WINDOW`] samples leaves the running mean of the current step by more than
/// `max(step_tol·|mean|, 6σ·sqrt(1/W + 1/n))` — `sigma` the pressure noise ([`noise_sd`]), `n` the
/// samples so far — so the tolerance follows the sensor noise instead of splitting a noisy
/// step into pieces.
fn detect(pp: &[f64], d: &Detection, sigma: f64) -> Vec<usize> {
    let mut prefix = vec![0.0; pp.len() + 1];
    for (k, &x) in pp.iter().enumerate() {
        prefix[k + 1] = prefix[k] + x;
    }
    let mut bounds = vec![0];
    let (mut sum, mut cnt) = (0.0, 0usize);
    let mut k = 0;
    while k < pp.len() {
        if cnt > 0 {
            let mean = sum / cnt as f64;
            let end = (k + WINDOW).min(pp.len());
            let ahead = (prefix[end] - prefix[k]) / (end - k) as f64;
            let rel = d.step_tol * mean.abs().max(1.0);
            let tol = rel.max(6.0 * sigma * (1.0 / (end - k) as f64 + 1.0 / cnt as f64).sqrt());
            if (ahead - mean).abs() > tol {
                // the step is in the window: it starts at the first sample clearly off the
                // running mean (or at the window's start when no single sample is)
                let single = rel.max(4.0 * sigma);
                let at = (k..end).find(|&j| (pp[j] - mean).abs() > single).unwrap_or(k);
                bounds.push(at);
                sum = 0.0;
                cnt = 0;
                k = at;
            }
        }
        sum += pp[k];
        cnt += 1;
        k += 1;
    }
    bounds.push(pp.len());
    bounds
}

/// Settle, drift-check and average every step.
fn average_steps(
    p: &Params,
    rec: &Record,
    bounds: &[usize],
    d: &Detection,
) -> Result<(Vec<Segment>, Rejections)> {
    let Record { pp, ps, np, ns, rs_m } = *rec;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut out = Vec::new();
    let mut rej = Rejections::default();
    for w in bounds.windows(2) {
        let (a, b) = (w[0] + d.settle, w[1]);
        if b < a + d.min_len {
            rej.short += usize::from(w[1] - w[0] >= 2 * WINDOW);
            continue;
        }
        let r: Vec<f64> = (a..b).map(|k| ns[k] / np[k]).collect();
        let half = r.len() / 2;
        let (r1, r2) = (mean(&r[..half]), mean(&r[half..]));
        // a drift counts beyond what the ratio's noise explains (4 σ of the halves' difference)
        let noise = 4.0 * noise_sd(&r) * (1.0 / half as f64 + 1.0 / (r.len() - half) as f64).sqrt();
        if (r2 - r1).abs() - noise > d.drift_tol * r1.abs() {
            rej.drifting += 1;
            rej.worst_drift = rej.worst_drift.max(((r2 - r1) / r1).abs());
            continue;
        }
        let (mpp, mps, mnp, mns) = (mean(&pp[a..b]), mean(&ps[a..b]), mean(&np[a..b]), mean(&ns[a..b]));
        let rs = mns / mnp;
        let rsm = match rs_m {
            Some(r) => mean(&r[a..b]),
            None => {
                geometry::radii(p, rs).map_err(|e| e.context(format!("segment at rows {}–{}", a + 1, b)))?.1
            }
        };
        let fp = p.primary_force(mpp, mnp);
        let fs = p.secondary_force(mps, mns, rsm);
        if !(fp > 0.0 && fs > 0.0) {
            return Err(Error::data(format!(
                "segment at rows {}–{}: non-positive clamping force (F_p = {fp} N, F_s = {fs} N)",
                a + 1,
                b
            )));
        }
        out.push(Segment { range: (a, b), pp: mpp, ps: mps, np: mnp, ns: mns, rs, fp, fs, kappa: fp / fs });
    }
    Ok((out, rej))
}
