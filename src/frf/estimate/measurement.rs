//! The measurement report (eqs. 3.7–3.9), the normality tests (§3.8.3) and the convergence
//! curves (eq. 4.4) of a periodic estimate.

use super::PeriodicRequest;
use super::transient::TransientCheck;
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::distortion::{Bin, BinKind, Verdict, summarise};
use crate::frf::periodic::{self, Channels, Method, PeriodSpectra};
use crate::frf::quality::{convergence as e_r, jarque_bera, lilliefors, line_stats, one_period_variance};
use crate::frf::report::{
    ConvergenceFile, ConvergenceSeries, DistortionBand, DistortionReport, DistortionVerdict, NormalityLine,
    NormalityReport, ReportChannel, ReportExperiment, ReportFile, Role, SNR_CAP, TransientKind,
    TransientReport,
};
use crate::plot::spectrum::DistortionPanel;
use crate::plot::xy::{Curve, line_svg};

/// What one experiment file gave.
pub(super) struct Collected {
    /// Period spectra at the lines (with noise bins).
    pub spectra: PeriodSpectra,
    /// Period spectra at the report's extra bins.
    pub extra: Option<PeriodSpectra>,
    /// SHA-256 of the file.
    pub sha256: String,
    /// Operating-point columns: name, mean over the used rows, number of rows.
    pub op_means: Vec<(String, f64, f64)>,
    /// Steady-state check (None when there is nothing to compare).
    pub transient: Option<TransientCheck>,
}

/// The report: per experiment and signal, amplitude, spread and SNR at the lines, and the
/// levels at the non-excited and detection bins.
#[allow(clippy::too_many_arguments)]
pub(super) fn report(
    p: &PeriodicRequest,
    names: &[String],
    (ks, freq): (&[usize], &[f64]),
    exps: &[PeriodSpectra],
    (extras, extra_bins): (&[Option<PeriodSpectra>], &[usize]),
    roles: &[(String, Role)],
    transients: &[Option<TransientCheck>],
    normality: Option<NormalityReport>,
) -> (ReportFile, Vec<DistortionPanel>) {
    let mut panels = Vec::new();
    let ex = &p.excitation;
    let n = ex.grid.samples_per_period;
    let scale = 2.0 / (n as f64).sqrt();
    let is_detection: Vec<bool> = extra_bins.iter().map(|k| ex.detection.contains(k)).collect();
    let hz = |pick: bool| -> Vec<f64> {
        extra_bins
            .iter()
            .zip(&is_detection)
            .filter(|(_, d)| **d == pick)
            .map(|(k, _)| ex.grid.freq_hz(*k))
            .collect()
    };
    let experiments = names
        .iter()
        .zip(exps)
        .zip(extras)
        .zip(transients)
        .map(|(((path, spec), extra), transient)| {
            let distortion: Vec<DistortionReport> = match extra {
                Some(x) if ex.harmonics.iter().all(|k| k % 2 == 1) => roles
                    .iter()
                    .enumerate()
                    .filter(|(_, (_, role))| *role == Role::Output)
                    .map(|(c, (name, _))| {
                        let (rep, panel) = distortion(p, (name, c), (ks, spec), (x, extra_bins));
                        panels.push(DistortionPanel {
                            caption: format!(
                                "{path}: {name} — {}{}",
                                verdict_text(rep.verdict),
                                [("odd", rep.odd_db), ("even", rep.even_db)]
                                    .iter()
                                    .filter_map(|(w, v)| v.map(|v| format!(", {w} {v:.1} dB")))
                                    .collect::<String>()
                            ),
                            ..panel
                        });
                        rep
                    })
                    .collect(),
                _ => Vec::new(),
            };
            let channels = roles
                .iter()
                .enumerate()
                .map(|(c, (name, role))| {
                    let st = line_stats(spec, c, n);
                    let (mut non, mut det, mut det_noise) = (Vec::new(), Vec::new(), Vec::new());
                    if let Some(x) = extra {
                        for (j, d) in is_detection.iter().enumerate() {
                            let p = x.periods as f64;
                            let power = (0..x.periods).map(|k| x.get(c, k, j).norm_sqr()).sum::<f64>() / p;
                            if *d {
                                let mean = x.mean(c, j);
                                let var_mean = if x.periods >= 2 {
                                    (0..x.periods).map(|k| (x.get(c, k, j) - mean).norm_sqr()).sum::<f64>()
                                        / ((p - 1.0) * p)
                                } else {
                                    // one period: the noise of the nearest line, from its noise bins
                                    let f = ex.grid.freq_hz(extra_bins[j]);
                                    let near = (0..freq.len())
                                        .min_by(|&a, &b| (freq[a] - f).abs().total_cmp(&(freq[b] - f).abs()))
                                        .unwrap_or(0);
                                    one_period_variance(spec, c, near)
                                };
                                det.push(scale * mean.norm());
                                det_noise.push(scale * var_mean.sqrt());
                            } else {
                                non.push(scale * power.sqrt());
                            }
                        }
                    }
                    ReportChannel {
                        name: name.clone(),
                        role: *role,
                        amplitude: st.amplitude,
                        std: st.std,
                        snr: st.snr.into_iter().map(|v| v.min(SNR_CAP)).collect(),
                        non_excited_level: non,
                        detection_level: det,
                        detection_noise: det_noise,
                    }
                })
                .collect();
            ReportExperiment {
                file: path.clone(),
                periods: spec.periods,
                transient_periods: p.transient_periods,
                channels,
                non_excited_hz: hz(false),
                detection_hz: hz(true),
                transient: transient.map(|t| TransientReport {
                    check: if t.one_period { TransientKind::OnePeriod } else { TransientKind::FirstPeriod },
                    channel: roles[t.channel].0.clone(),
                    level_db: t.level_db(),
                    critical_db: 10.0
                        * if t.one_period { (t.critical - 1.0).max(1e-30) } else { t.critical }.log10(),
                    relative_db: t.relative_db.max(-300.0),
                    steady: !t.failed(),
                }),
                distortion,
            }
        })
        .collect();
    let file = ReportFile {
        fs_hz: ex.grid.fs_hz,
        samples_per_period: n,
        lines_hz: freq.to_vec(),
        experiments,
        normality,
        robust: None,
    };
    (file, panels)
}

/// The verdict in words.
pub(super) fn verdict_text(v: DistortionVerdict) -> &'static str {
    match v {
        DistortionVerdict::Linear => "linear (no distortion above the noise)",
        DistortionVerdict::LinearEnough => "linear enough (distortion below the threshold)",
        DistortionVerdict::OddDominates => "odd distortion dominates",
        DistortionVerdict::EvenDominates => "even distortion dominates",
    }
}

/// The distortion summary of channel `c` (module doc of [`crate::frf::distortion`]): the
/// excited lines from the line spectra, the non-excited bins (odd / even by their index) from
/// the report's extra bins, noise variances of the means from the spread over periods.
fn distortion(
    p: &PeriodicRequest,
    (name, c): (&str, usize),
    (ks, spec): (&[usize], &PeriodSpectra),
    (x, extra_bins): (&PeriodSpectra, &[usize]),
) -> (DistortionReport, DistortionPanel) {
    let ex = &p.excitation;
    let scale2 = 4.0 / ex.grid.samples_per_period as f64;
    let var_mean = |s: &PeriodSpectra, j: usize| -> Option<f64> {
        (s.periods >= 2).then(|| {
            let m = s.mean(c, j);
            (0..s.periods).map(|k| (s.get(c, k, j) - m).norm_sqr()).sum::<f64>()
                / ((s.periods - 1) * s.periods) as f64
                * scale2
        })
    };
    let mut bins: Vec<Bin> = ks
        .iter()
        .enumerate()
        .map(|(l, &k)| Bin {
            k,
            kind: BinKind::Excited,
            power: scale2 * spec.mean(c, l).norm_sqr(),
            noise: var_mean(spec, l),
        })
        .collect();
    bins.extend(extra_bins.iter().enumerate().map(|(j, &k)| Bin {
        k,
        kind: if k % 2 == 1 { BinKind::Odd } else { BinKind::Even },
        power: scale2 * x.mean(c, j).norm_sqr(),
        noise: var_mean(x, j),
    }));
    let s = summarise(&bins, (spec.periods.max(2) - 1) as f64, p.distortion_threshold_db);
    let hz = |k: usize| ex.grid.freq_hz(k);
    let pick = |kind: BinKind| -> Vec<(f64, f64)> {
        bins.iter().filter(|b| b.kind == kind).map(|b| (hz(b.k), b.power.sqrt())).collect()
    };
    let panel = DistortionPanel {
        caption: String::new(),
        excited: pick(BinKind::Excited),
        odd: pick(BinKind::Odd),
        even: pick(BinKind::Even),
        noise: bins
            .iter()
            .filter(|b| b.kind != BinKind::Excited)
            .filter_map(|b| b.noise.map(|v| (hz(b.k), v.sqrt())))
            .collect(),
        band_top_hz: hz(*ks.iter().max().unwrap_or(&1)) * 1.0001,
    };
    let rep = DistortionReport {
        channel: name.to_string(),
        verdict: match s.verdict {
            Verdict::Linear => DistortionVerdict::Linear,
            Verdict::LinearEnough => DistortionVerdict::LinearEnough,
            Verdict::OddDominates => DistortionVerdict::OddDominates,
            Verdict::EvenDominates => DistortionVerdict::EvenDominates,
        },
        odd_db: s.odd_db,
        even_db: s.even_db,
        threshold_db: p.distortion_threshold_db,
        reason: s.reason,
        bands: s
            .bands
            .iter()
            .map(|b| DistortionBand {
                f_lo_hz: hz(b.k_lo),
                f_hi_hz: hz(b.k_hi),
                above_band: b.above,
                excited_level: b.excited,
                odd_level: b.odd,
                even_level: b.even,
                noise_level: b.noise,
                odd_bins: b.odd_bins,
                even_bins: b.even_bins,
            })
            .collect(),
    };
    (rep, panel)
}

/// Lilliefors (and from 30 periods Jarque–Bera) tests of the real and imaginary parts of the
/// per-period estimates at each kept line (§3.8.3).
pub(super) fn normality(
    exps: &[PeriodSpectra],
    ch: Channels,
    method: &Method,
    kept: &[usize],
    freq: &[f64],
    alpha: f64,
) -> Result<NormalityReport> {
    let p = exps[0].periods;
    if p < 5 {
        return Err(Error::usage(format!(
            "the normality tests need at least 5 periods per experiment, not {p}"
        ))
        .with_field("normality"));
    }
    let (mut rejected, mut tested) = (0, 0);
    let mut lines = Vec::new();
    for &l in kept {
        let g = periodic::per_period(exps, ch, method, l)?;
        let (rows, cols) = g[0].shape();
        let part = |f: &dyn Fn(C64) -> f64, test: fn(&[f64]) -> (f64, f64)| -> Vec<Vec<f64>> {
            (0..rows)
                .map(|i| {
                    (0..cols).map(|j| test(&g.iter().map(|m| f(m[(i, j)])).collect::<Vec<_>>()).1).collect()
                })
                .collect()
        };
        let re = part(&|c| c.re, lilliefors);
        let im = part(&|c| c.im, lilliefors);
        for i in 0..rows {
            for j in 0..cols {
                tested += 1;
                if re[i][j] < alpha || im[i][j] < alpha {
                    rejected += 1;
                }
            }
        }
        let many = p >= 30;
        lines.push(NormalityLine {
            freq_hz: freq[l],
            lilliefors_re: re,
            lilliefors_im: im,
            jarque_bera_re: many.then(|| part(&|c| c.re, jarque_bera)),
            jarque_bera_im: many.then(|| part(&|c| c.im, jarque_bera)),
        });
    }
    Ok(NormalityReport { alpha, lines, rejected, tested })
}

/// `e_R(m)` of every output of every experiment, as JSON and as a plot like Figure 4.3.
pub(super) fn convergence(
    names: &[String],
    exps: &[PeriodSpectra],
    roles: &[(String, Role)],
) -> Result<(ConvergenceFile, String)> {
    let mut series = Vec::new();
    for (path, spec) in names.iter().zip(exps) {
        for (c, (name, role)) in roles.iter().enumerate() {
            if *role == Role::Output {
                series.push(ConvergenceSeries {
                    file: path.clone(),
                    channel: name.clone(),
                    e_r: e_r(spec, c),
                });
            }
        }
    }
    let labels: Vec<String> = series.iter().map(|s| format!("{} ({})", s.channel, s.file)).collect();
    let ms: Vec<Vec<f64>> = series.iter().map(|s| (1..=s.e_r.len()).map(|m| m as f64).collect()).collect();
    let curves: Vec<Curve> =
        series.iter().zip(&labels).zip(&ms).map(|((s, l), m)| Curve { label: l, x: m, y: &s.e_r }).collect();
    let svg = line_svg(
        "Convergence of the averaged output spectra, eq. (4.4)",
        "Number of periods m",
        "e_R(m)",
        &curves,
    )?;
    Ok((ConvergenceFile { series }, svg))
}
