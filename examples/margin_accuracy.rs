//! How accurate are margins from sparse lines? A family of 24 analytic loops (integrators with one
//! to three lags, resonances above and below crossover, delays, leads, a right-half-plane zero),
//! each sampled on three coarse grids — the thesis' 29 lines `[0.1:0.1:1.5, 2:15]` Hz with the
//! crossover between 2 and 3 Hz, and log grids of 5 and 10 lines per decade — against the true
//! margins of the analytic loop (every crossing found on a dense grid and refined by bisection).
//!
//! `cargo run --release --example margin_accuracy [OUT.json]` prints frfkit's errors and, with
//! `OUT.json`, writes every case's lines and true crossings for `benches/margins_peer.py`, which
//! runs python-control's `stability_margins` on an FRD of the same lines and prints both side by
//! side (`just bench-margins`). `cargo test --release` runs the test below: the error bounds and
//! the grid-error estimate's coverage.

use frfkit::C64;
use frfkit::loopshape::margins::{Margins, margins};
use serde_json::json;
use std::f64::consts::TAU;
use std::process::ExitCode;

/// A loop shape in `s̃ = s/ω_c`, scaled to `|L(jω_c)| = 1`.
type Shape = Box<dyn Fn(C64) -> C64>;

fn lag(s: C64, a: f64) -> C64 {
    s / a + 1.0
}

/// The 24 loop shapes, named.
fn family() -> Vec<(String, Shape)> {
    let mut v: Vec<(String, Shape)> = Vec::new();
    for a in [0.5, 1.0, 2.0] {
        v.push((format!("1/(s(s/{a}+1))"), Box::new(move |s| 1.0 / (s * lag(s, a)))));
    }
    for (a, b) in [(1.0, 3.0), (0.7, 5.0), (2.0, 2.0)] {
        v.push((format!("1/(s(s/{a}+1)(s/{b}+1))"), Box::new(move |s| 1.0 / (s * lag(s, a) * lag(s, b)))));
    }
    for (a, b, c) in [(1.0, 2.0, 4.0), (1.5, 3.0, 6.0), (0.8, 5.0, 10.0)] {
        v.push((
            format!("1/(s(s/{a}+1)(s/{b}+1)(s/{c}+1))"),
            Box::new(move |s| 1.0 / (s * lag(s, a) * lag(s, b) * lag(s, c))),
        ));
    }
    for (w0, z) in [(3.0, 0.05), (5.0, 0.02), (2.0, 0.3), (0.3, 0.1), (0.5, 0.2)] {
        v.push((
            format!("1/(s·res({w0}, ζ={z}))"),
            Box::new(move |s| 1.0 / (s * (s * s / (w0 * w0) + 2.0 * z * s / w0 + 1.0))),
        ));
    }
    for t in [0.3, 0.6, 1.0] {
        v.push((format!("e^(-{t}s)/(s(s/2+1))"), Box::new(move |s| (-s * t).exp() / (s * lag(s, 2.0)))));
    }
    for (t, a, b) in [(0.2, 1.0, 4.0), (0.5, 2.0, 3.0)] {
        v.push((
            format!("e^(-{t}s)/(s(s/{a}+1)(s/{b}+1))"),
            Box::new(move |s| (-s * t).exp() / (s * lag(s, a) * lag(s, b))),
        ));
    }
    for (z, p) in [(1.0 / 3.0, 3.0), (0.5, 5.0)] {
        v.push((format!("(s/{z:.3}+1)/(s²(s/{p}+1))"), Box::new(move |s| lag(s, z) / (s * s * lag(s, p)))));
    }
    for (z, p1, p2) in [(0.3, 2.0, 8.0), (0.5, 1.5, 20.0)] {
        v.push((
            format!("(s/{z}+1)/(s(s/{p1}+1)(s/{p2}+1))·lag-lead"),
            Box::new(move |s| lag(s, z) / (s * lag(s, p1) * lag(s, p2) * lag(s, 10.0 * z))),
        ));
    }
    v.push(("(1-s/3)/(s(s/2+1))".into(), Box::new(|s| (1.0 - s / 3.0) / (s * lag(s, 2.0)))));
    v
}

/// The grids, each with the crossover frequencies its loops are placed at.
fn grids() -> Vec<(&'static str, Vec<f64>, Vec<f64>)> {
    let thesis: Vec<f64> = (1..=15).map(|i| i as f64 / 10.0).chain((2..=15).map(|i| i as f64)).collect();
    let log = |per_decade: usize| -> Vec<f64> {
        let n = 4 * per_decade + 1;
        (0..n).map(|i| 10f64.powf(-2.0 + i as f64 / per_decade as f64)).collect()
    };
    // crossovers spread over the grid's sparse part, never on a line
    let on_thesis: Vec<f64> = (0..24).map(|i| 2.05 + 0.9 * i as f64 / 23.0).collect();
    let on_log: Vec<f64> = (0..24).map(|i| 10f64.powf(-0.83 + 1.6 * i as f64 / 23.0)).collect();
    vec![
        ("thesis-29", thesis, on_thesis),
        ("log-5/dec", log(5), on_log.clone()),
        ("log-10/dec", log(10), on_log),
    ]
}

/// True crossings of `l` over `[lo, hi]` Hz: `(gain crossovers (f, PM°), phase crossovers (f, GM dB))`.
/// Crossings `(f Hz, margin)`: PM in degrees or GM in dB.
type Crossings = Vec<(f64, f64)>;

fn truth(l: &dyn Fn(f64) -> C64, lo: f64, hi: f64) -> (Crossings, Crossings) {
    let n = 200_000;
    let f: Vec<f64> = (0..n).map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64)).collect();
    let v: Vec<C64> = f.iter().map(|&f| l(f)).collect();
    // continuous phase along the dense grid, starting in (−180°, 180°]
    let mut ph = vec![v[0].arg()];
    for k in 1..n {
        ph.push(ph[k - 1] + (v[k] / v[k - 1]).arg());
    }
    let bisect = |g: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
        let ga = g(a) >= 0.0;
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if (g(m) >= 0.0) == ga { a = m } else { b = m }
        }
        0.5 * (a + b)
    };
    let (mut gc, mut pc) = (Vec::new(), Vec::new());
    for k in 0..n - 1 {
        let (a, b) = (v[k].norm().ln(), v[k + 1].norm().ln());
        if (a >= 0.0) != (b >= 0.0) {
            let fc = bisect(&|f| l(f).norm().ln(), f[k], f[k + 1]);
            let p = ph[k] + (l(fc) / v[k]).arg();
            let mut pm = 180.0 + p.to_degrees();
            pm -= 360.0 * ((pm + 180.0) / 360.0).ceil() - 360.0;
            if pm <= -180.0 {
                pm += 360.0;
            }
            gc.push((fc, pm));
        }
        let (pa, pb) = (ph[k], ph[k + 1]);
        let m = ((pa.min(pb) + std::f64::consts::PI) / TAU).ceil();
        let target = -std::f64::consts::PI + TAU * m;
        if target >= pa.min(pb) && target < pa.max(pb) {
            let fp = bisect(&|f| ph[k] + (l(f) / v[k]).arg() - target, f[k], f[k + 1]);
            pc.push((fp, -20.0 * l(fp).norm().log10()));
        }
    }
    (gc, pc)
}

/// One case's errors on the margins a user reads — the phase margin nearest to instability
/// (smallest `|PM|`) and the gain margin nearest to 0 dB on either side, as python-control's
/// `stability_margins` reports them: `|ΔPM|` (°) and `|ΔGM|` (dB), infinite when the true
/// crossing exists and none is reported; and whether frfkit's grid-error estimates cover them.
#[derive(Debug, Clone, Copy)]
pub struct CaseError {
    /// Phase-margin error in degrees.
    pub pm: f64,
    /// Gain-margin error in dB (0 without a true phase crossover).
    pub gm: f64,
    /// Both errors are within their grid-error estimates.
    pub covered: bool,
}

/// The true critical margins: `(PM°, GM dB)` nearest to instability.
pub fn critical(gc: &[(f64, f64)], pc: &[(f64, f64)]) -> (Option<f64>, Option<f64>) {
    let pm = gc.iter().map(|c| c.1).min_by(|a, b| a.abs().total_cmp(&b.abs()));
    let gm = pc.iter().map(|c| c.1).min_by(|a, b| a.abs().total_cmp(&b.abs()));
    (pm, gm)
}

fn errors(m: &Margins, gc: &[(f64, f64)], pc: &[(f64, f64)]) -> CaseError {
    let (pm0, gm0) = critical(gc, pc);
    let mut covered = true;
    let pm = match (pm0, &m.phase_margin) {
        (Some(t), Some(c)) => {
            let e = (c.phase_margin_deg - t).abs();
            covered &= e <= c.grid_error_deg + 1e-9;
            e
        }
        (None, None) => 0.0,
        _ => {
            covered = false;
            f64::INFINITY
        }
    };
    let gm = match (gm0, m.nearest_gain_margin()) {
        (Some(t), Some(c)) => {
            let e = (c.gain_margin_db - t).abs();
            covered &= e <= c.grid_error_db + 1e-9;
            e
        }
        (None, None) => 0.0,
        _ => {
            covered = false;
            f64::INFINITY
        }
    };
    CaseError { pm, gm, covered }
}

/// One loop on one grid.
pub struct Case {
    /// Grid name.
    pub grid: String,
    /// Loop name.
    pub name: String,
    /// The lines in Hz.
    pub freq: Vec<f64>,
    /// `L` at the lines.
    pub l: Vec<C64>,
    /// True gain crossovers `(f, PM°)`.
    pub gc: Crossings,
    /// True phase crossovers `(f, GM dB)`.
    pub pc: Crossings,
    /// frfkit's margins from the lines.
    pub margins: Margins,
    /// Their errors.
    pub err: CaseError,
}

/// Every loop on every grid.
pub fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for (grid, freq, fcs) in grids() {
        for ((name, shape), &fc) in family().into_iter().zip(&fcs) {
            let wc = TAU * fc;
            let k = 1.0 / shape(C64::new(0.0, 1.0)).norm();
            let l = |f: f64| k * shape(C64::new(0.0, TAU * f / wc));
            let lines: Vec<C64> = freq.iter().map(|&f| l(f)).collect();
            let (gc, pc) = truth(&l, freq[0], freq[freq.len() - 1]);
            let m = margins(&freq, &lines).expect("margins");
            let err = errors(&m, &gc, &pc);
            out.push(Case {
                grid: grid.to_string(),
                name,
                freq: freq.clone(),
                l: lines,
                gc,
                pc,
                margins: m,
                err,
            });
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn main() -> ExitCode {
    let out = std::env::args().nth(1);
    let cases = cases();
    let mut json_cases = Vec::new();
    for grid in ["thesis-29", "log-5/dec", "log-10/dec"] {
        let c: Vec<_> = cases.iter().filter(|c| c.grid == grid).collect();
        let pm: Vec<f64> = c.iter().map(|c| c.err.pm).collect();
        let gm: Vec<f64> = c.iter().filter(|c| !c.pc.is_empty()).map(|c| c.err.gm).collect();
        let cov = c.iter().filter(|c| c.err.covered).count();
        println!(
            "{grid:>11}: {} loops, PM error median {:.2e}° worst {:.2e}°, GM error median {:.2e} dB worst {:.2e} dB, grid-error estimate covers {cov}/{}",
            c.len(),
            median(pm.clone()),
            pm.iter().copied().fold(0.0, f64::max),
            median(gm.clone()),
            gm.iter().copied().fold(0.0, f64::max),
            c.len()
        );
    }
    for c in &cases {
        json_cases.push(json!({
            "grid": c.grid, "loop": c.name, "freq_hz": c.freq,
            "re": c.l.iter().map(|v| v.re).collect::<Vec<_>>(), "im": c.l.iter().map(|v| v.im).collect::<Vec<_>>(),
            "true_gain_crossings": c.gc, "true_phase_crossings": c.pc,
            "frfkit": {"pm_error_deg": c.err.pm, "gm_error_db": if c.pc.is_empty() { None } else { Some(c.err.gm) },
                       "covered": c.err.covered, "gain_crossings": c.margins.gain_crossings.len(),
                       "phase_crossings": c.margins.phase_crossings.len()},
        }));
    }
    if let Some(path) = out {
        let text = serde_json::to_string(&json!({ "cases": json_cases })).expect("json");
        if let Err(e) = std::fs::write(&path, text) {
            eprintln!("margin_accuracy: cannot write {path}: {e}");
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margins_on_coarse_grids_are_accurate_and_their_grid_error_covers_the_truth() {
        let cases = cases();
        assert_eq!(cases.len(), 72);
        for grid in ["thesis-29", "log-5/dec", "log-10/dec"] {
            let c: Vec<_> = cases.iter().filter(|c| c.grid == grid).collect();
            let pm: Vec<f64> = c.iter().map(|c| c.err.pm).collect();
            let cov = c.iter().filter(|c| c.err.covered).count() as f64 / c.len() as f64;
            assert!(cov >= 0.95, "{grid}: grid-error estimate covers {cov}");
            // python-control's spline on the same lines (docs/benchmarks.md): medians ≥ 0.0075° and
            // ≥ 0.0035 dB, worst ≥ 160° and ≥ 11 dB; frfkit's must stay well below both
            let gm: Vec<f64> = c.iter().filter(|c| !c.pc.is_empty()).map(|c| c.err.gm).collect();
            let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
            assert!(median(pm.clone()) < 1e-3, "{grid}: median PM error {}°", median(pm.clone()));
            assert!(worst(&pm) < 0.01, "{grid}: worst PM error {}°", worst(&pm));
            assert!(median(gm.clone()) < 1e-3, "{grid}: median GM error {} dB", median(gm.clone()));
            assert!(worst(&gm) < 0.05, "{grid}: worst GM error {} dB", worst(&gm));
            for c in &c {
                assert!(
                    c.margins.check_disk_bound().is_ok(),
                    "{grid} {}: {:?}",
                    c.name,
                    c.margins.check_disk_bound()
                );
            }
        }
    }
}
