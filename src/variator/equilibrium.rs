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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variator::example;
    use crate::variator::kappa::KappaCurve;
    use crate::variator::simulate::{Cmm, SigmaCurve, stepped_primary_pressure};

    use crate::variator::test_curve::{self, dln_kappa, ln_kappa};

    #[test]
    fn stepped_primary_pressure_recovers_the_thrust_ratio_curve() {
        // the nonlinear CMM variator with a known κ(r_s), the primary pressure stepped through the
        // equilibria of 120 ratios at p_s = 20 bar; speeds logged with 0.02 % noise
        let p = example();
        let truth = test_curve::table();
        let sigma = SigmaCurve { rs: vec![0.5, 1.9], sigma: vec![0.003, 0.003] };
        let cmm = Cmm { params: &p, kappa: &truth, sigma: &sigma, np_rpm: 2000.0 };
        let ratios: Vec<f64> = (0..120).map(|k| 0.5 + 1.4 * k as f64 / 119.0).collect();
        let (dt, hold) = (0.01, 1500); // 15 s per step
        let ps0 = 20e5;
        let pp = stepped_primary_pressure(&cmm, &ratios, ps0, hold).unwrap();
        let ps = vec![ps0; pp.len()];
        let mut rec = cmm.record(ratios[0], &pp, &ps, dt, 2).unwrap();
        // the thrust-ratio points are exact on the noise-free record's settled samples
        let k = hold - 1;
        let (_, rsm) = geometry::radii(&p, rec.rs[k]).unwrap();
        assert!((rec.fs[k] - p.secondary_force(ps0, rec.ns[k], rsm)).abs() < 1e-9);
        assert!(((rec.fp[k] / rec.fs[k]).ln() - ln_kappa(rec.rs[k])).abs() < 1e-6);
        rec.add_noise(&[0.0, 0.0, 0.4, 0.3, 0.0, 0.0, 0.0, 0.0], 2);
        let (np, ns) = (rec.np.clone(), rec.ns.clone());
        let det = Detection { step_tol: 1e-4, settle: 1000, min_len: 300, drift_tol: 1e-3 };
        let seg = segments(&p, &pp, &ps, &np, &ns, &det).unwrap();
        assert!(seg.len() >= 110, "{} segments", seg.len());
        for s in &seg {
            assert!(
                (s.kappa.ln() - ln_kappa(s.rs)).abs() < 2e-3,
                "r_s = {}: ln κ {} vs {}",
                s.rs,
                s.kappa.ln(),
                ln_kappa(s.rs)
            );
        }
        let c = KappaCurve::fit(
            &seg.iter().map(|s| s.rs).collect::<Vec<_>>(),
            &seg.iter().map(|s| s.kappa).collect::<Vec<_>>(),
            0.2,
        )
        .unwrap();
        for (k, &x) in c.rs.iter().enumerate() {
            if (0.7..=1.7).contains(&x) {
                let want = dln_kappa(x);
                assert!(
                    (c.dln_kappa[k] - want).abs() < 0.05 * want,
                    "r_s = {x}: {} vs {want}",
                    c.dln_kappa[k]
                );
            }
        }
        // the rig's own step labels give the same steps; a measured R_s (here from the logged
        // x_s) replaces the geometry's
        let labels: Vec<f64> = (0..pp.len()).map(|k| (k / hold) as f64).collect();
        let bounds = labelled_steps(&labels);
        assert_eq!(bounds.len(), ratios.len() + 1);
        let rs_m: Vec<f64> = rec.xs.iter().map(|&x| geometry::radius_from_sheave(&p, x)).collect();
        let rec2 = Record { pp: &pp, ps: &ps, np: &np, ns: &ns, rs_m: Some(&rs_m) };
        let seg2 = averaged(&p, &rec2, Some(&bounds), &det).unwrap();
        assert_eq!(seg2.len(), seg.len());
        for (a, b) in seg.iter().zip(&seg2) {
            assert_eq!(a.range, b.range);
            assert!((a.fs - b.fs).abs() < 1e-6 * a.fs, "{} vs {}", a.fs, b.fs);
        }
        assert!(averaged(&p, &rec2, Some(&[0, 5]), &det).unwrap_err().to_string().contains("boundaries"));
        // bad input names the column and row
        let mut bad = np.clone();
        bad[7] = f64::NAN;
        assert!(
            segments(&p, &pp, &ps, &bad, &ns, &det).unwrap_err().to_string().contains("column 'Np', row 8")
        );
    }

    #[test]
    fn noisy_pressures_still_give_the_steps_and_a_slope_within_5_percent() {
        // 200 Pa on both pressures (10⁻⁴ of p_s: the old fixed tolerance split every step), the
        // κ of the reference curve (a tanh bend at r_s = 1: the slope goes 0.5 → 1.7 → 0.4),
        // 10 noise seeds, default settings: every step found, the adaptive curve's slope
        // within 5 % wherever its window is two-sided, and its own std covering the error
        let p = example();
        let truth = test_curve::table();
        let sigma = SigmaCurve { rs: vec![0.5, 1.9], sigma: vec![0.003, 0.003] };
        let cmm = Cmm { params: &p, kappa: &truth, sigma: &sigma, np_rpm: 2000.0 };
        let ratios: Vec<f64> = (0..120).map(|k| 0.5 + 1.4 * k as f64 / 119.0).collect();
        let (dt, hold) = (0.01, 1500);
        let ps0 = 20e5;
        let pp = stepped_primary_pressure(&cmm, &ratios, ps0, hold).unwrap();
        let ps = vec![ps0; pp.len()];
        let clean = cmm.record(ratios[0], &pp, &ps, dt, 2).unwrap();
        let det = Detection { step_tol: 1e-4, settle: 1000, min_len: 300, drift_tol: 1e-3 };
        let (mut worst, mut covered, mut checked) = (0.0f64, 0usize, 0usize);
        for seed in 0..10u64 {
            let mut rec = clean.clone();
            rec.add_noise(&[200.0, 200.0, 0.4, 0.3, 0.0, 0.0, 0.0, 0.0], 10 + seed);
            let r = Record { pp: &rec.pp, ps: &rec.ps, np: &rec.np, ns: &rec.ns, rs_m: None };
            let (seg, rej) = averaged_with_rejections(&p, &r, None, &det).unwrap();
            assert!(seg.len() >= 118, "seed {seed}: {} steps ({rej:?})", seg.len());
            assert!((rej.pressure_noise / 200.0 - 1.0).abs() < 0.05, "noise {}", rej.pressure_noise);
            let rs: Vec<f64> = seg.iter().map(|s| s.rs).collect();
            let kappa: Vec<f64> = seg.iter().map(|s| s.kappa).collect();
            let (c, info) = KappaCurve::fit_adaptive(&rs, &kappa).unwrap();
            let std = c.dln_kappa_std.as_ref().unwrap();
            for (k, &x) in c.rs.iter().enumerate() {
                if info.one_sided[k] {
                    continue;
                }
                let want = dln_kappa(x);
                let err = (c.dln_kappa[k] - want).abs();
                worst = worst.max(err / want);
                assert!(err < 0.05 * want, "seed {seed}, r_s = {x}: {} vs {want}", c.dln_kappa[k]);
                covered += usize::from(err <= 3.0 * std[k]);
                checked += 1;
            }
            let ends = info.one_sided.iter().filter(|o| **o).count();
            assert!(ends <= 12, "seed {seed}: {ends} one-sided points");
        }
        eprintln!(
            "adaptive κ: worst slope error {:.2} %, |error| ≤ 3 std at {covered} of {checked}",
            100.0 * worst
        );
        // the reported std is a noise std (the bias of a local cubic is not in it): it still
        // covers nearly every error at 3 σ
        assert!(covered as f64 >= 0.9 * checked as f64, "{covered} of {checked}");
    }
}
