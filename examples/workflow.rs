//! The identification-to-control chain of the thesis (§3.9.1, chapters 4–5) as library calls in
//! one process, on the committed second-order fixture (G(s) = 1/(s² + 5s + 100), eq. 3.46,
//! sampled with a zero-order hold at 50 Hz, 50 periods of a Schroeder multisine, output noise
//! σ = 5·10⁻³):
//!
//! 1. [`frf::estimate`]: the periodic direct estimate with its std (eqs. 3.4–3.9);
//! 2. [`fit::fit`]: an order-2 discrete model of the estimate;
//! 3. [`loopshape::design`] + [`loopshape::analyse`]: an integrating loop and its margins on the
//!    measured lines, with intervals sampled from their confidence regions, on the fitted model
//!    and on the true sampled plant.
//!
//! Nothing is written to disk. `cargo run --release --example workflow [FIXTURE_DIR]` prints the
//! results; `cargo test --release` runs the same chain as a test and checks it against the
//! true plant.

use frfkit::fit::{self, FitOptions, FitRequest, ModeTest};
use frfkit::frf::{self, BodeRequest, EstimateRequest, Estimator, Excitation, Frequencies, Frf};
use frfkit::frf::{PeriodicMethod, PeriodicRequest};
use frfkit::io::experiment::open_experiment;
use frfkit::io::signal_file::SignalFile;
use frfkit::loopshape::design::MarginIntervals;
use frfkit::loopshape::margins::Margins;
use frfkit::loopshape::{self, AnalyseRequest, DesignRequest, IntervalRequest};
use frfkit::lti::{Domain, StateSpace};
use frfkit::stage::no_progress;
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Sample time of the fixture \[s\].
const DT: f64 = 0.02;
/// Natural frequency of the plant's poles, `√100/(2π)` Hz, and their damping `5/(2·10)`.
const F0: f64 = 10.0 / std::f64::consts::TAU;
const ZETA0: f64 = 0.25;
/// The loop: an integrator crossing over at about 0.5 Hz, below the resonance (1.59 Hz).
const CONTROLLER: &str = "300 * int";

/// What the chain found.
pub struct Workflow {
    /// The estimate.
    pub estimate: Frf,
    /// The true sampled plant at the estimate's lines.
    pub truth: Frf,
    /// The fitted mode: natural frequency and damping of `s = ln(z)/dt`, with their std.
    pub mode: ModeTest,
    /// The loop's margins on the measured lines and 95 % intervals from their std.
    pub measured: (Margins, MarginIntervals),
    /// The margins on the true plant at the measured lines.
    pub truth_at_lines: Margins,
    /// The margins on the fitted model and on the true plant, on a dense grid.
    pub dense: [(&'static str, Margins); 2],
}

/// The loop's margins on `frf`, with intervals when asked for.
fn margins(frf: &Frf, name: &str, intervals: bool) -> Result<(Margins, Option<MarginIntervals>)> {
    let (design, _) = loopshape::design(&DesignRequest::new(vec![(1, CONTROLLER.into())]), frf)?;
    let mut req = AnalyseRequest::new(vec![name.into()]);
    if intervals {
        req.intervals = Some(IntervalRequest { samples: 400, level: 0.95, seed: 1 });
    }
    let mut report = loopshape::analyse(&req, std::slice::from_ref(frf), &design, None, None, &[])?;
    let mut result = report.file.loops.swap_remove(0);
    Ok((result.per_frf.swap_remove(0), result.intervals.pop().flatten()))
}

/// `model` at `lines` (Hz).
fn response(model: &StateSpace, name: &str, frequencies: Frequencies) -> Result<Frf> {
    Ok(frf::bode(&BodeRequest { frequencies, plot: false, source: name.into() }, model)?.frf)
}

/// Run the chain on the fixture in `dir`.
///
/// # Errors
/// A fixture that cannot be read, and whatever a stage refuses.
pub fn run(dir: &Path) -> Result<Workflow> {
    // 1. the periodic estimate: lines, period and rate from the signal design
    let signal = SignalFile::read(&dir.join("signal.json"))?;
    let mut periodic = PeriodicRequest::new(Excitation::from_signal_file(&signal, "signal.json"));
    periodic.method = PeriodicMethod::Direct;
    let request =
        EstimateRequest::new(Estimator::Periodic(Box::new(periodic)), vec!["y".into()], vec!["u".into()]);
    let mut sources = [open_experiment(&dir.join("experiment.csv.gz"))?];
    let estimate = frf::estimate(&request, &mut sources, &no_progress)?.g;

    // the truth: the continuous plant sampled with a zero-order hold
    let plant = StateSpace::read(&dir.join("plant.json"))?.c2d_zoh(DT)?;
    let truth = response(&plant, "plant", Frequencies::Lines(estimate.freq_hz.clone()))?;

    // 2. the parametric fit
    let options = FitOptions::new(2, Domain::Discrete { dt: DT });
    let fitted = fit::fit(&FitRequest::new(options, "estimate"), &estimate)?;
    let mode = fitted.fit.report.modes.first().cloned().ok_or_else(|| Error::numerical("no mode fitted"))?;

    // 3. the loop on the data, on the truth at the same lines, on the model and the truth densely
    let (m, intervals) = margins(&estimate, "estimate", true)?;
    let intervals = intervals.ok_or_else(|| Error::numerical("the estimate has no std"))?;
    let dense = Frequencies::Log { lo: 0.05, hi: 24.0, points: 4000 };
    Ok(Workflow {
        measured: (m, intervals),
        truth_at_lines: margins(&truth, "plant", false)?.0,
        dense: [
            ("fitted model", margins(&response(&fitted.fit.model, "fit", dense.clone())?, "fit", false)?.0),
            ("true plant", margins(&response(&plant, "plant", dense)?, "plant", false)?.0),
        ],
        estimate,
        truth,
        mode,
    })
}

/// Largest `|Ĝ − G₀|/σ̂` over the lines.
fn max_normalised_error(w: &Workflow) -> f64 {
    let std = w.estimate.std.as_deref().unwrap_or_default();
    w.estimate
        .response
        .iter()
        .zip(&w.truth.response)
        .zip(std)
        .map(|((g, g0), s)| (g - g0).norm() / s)
        .fold(0.0, f64::max)
}

fn describe(m: &Margins) -> String {
    let pm = m
        .phase_margin
        .as_ref()
        .map_or("none".into(), |c| format!("{:.2}° at {:.3} Hz", c.phase_margin_deg, c.f_hz));
    let gm = m
        .gain_margin
        .as_ref()
        .map_or("none".into(), |c| format!("{:.2} dB at {:.3} Hz", c.gain_margin_db, c.f_hz));
    format!("PM {pm}, GM {gm}, ‖S‖∞ {:.2} dB", m.ms.db)
}

fn main() -> ExitCode {
    let dir = std::env::args_os()
        .nth(1)
        .map_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/second-order"), PathBuf::from);
    let w = match run(&dir) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("workflow: {}: {e}", dir.display());
            return ExitCode::FAILURE;
        }
    };
    println!(
        "estimate: {} lines from {}, largest |G - G0|/σ = {:.2}",
        w.estimate.freq_hz.len(),
        dir.display(),
        max_normalised_error(&w)
    );
    let m = &w.mode;
    println!(
        "fitted mode: f = {:.4} ± {:.4} Hz (true {F0:.4}), ζ = {:.4} ± {:.4} (true {ZETA0})",
        m.f_hz,
        m.f_hz_std.unwrap_or(f64::NAN),
        m.zeta,
        m.zeta_std.unwrap_or(f64::NAN)
    );
    let (measured, iv) = &w.measured;
    println!("loop C = {CONTROLLER}:");
    println!("  measured lines: {}", describe(measured));
    let show = |i: Option<[f64; 2]>| i.map_or("-".into(), |[a, b]| format!("[{a:.2}, {b:.2}]"));
    println!(
        "   {:.0} % intervals: PM {}°, GM {} dB, ‖S‖∞ {} dB",
        iv.level * 100.0,
        show(iv.phase_margin_deg),
        show(iv.gain_margin_db),
        show(Some(iv.ms_db))
    );
    println!("  true at lines:  {}", describe(&w.truth_at_lines));
    for (name, m) in &w.dense {
        println!("  {name:<14}: {} (dense grid)", describe(m));
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inside(x: f64, [lo, hi]: [f64; 2]) -> bool {
        lo <= x && x <= hi
    }

    #[test]
    fn the_chain_recovers_the_true_plant_and_its_margins() {
        let w = run(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/second-order")).unwrap();
        // |Ĝ − G₀|²/σ² is about Exp(1) per line: over 23 lines a ratio above 4 (e^-16 per
        // line) is a bias, not noise; below 0.1 everywhere the std would be far too large
        let worst = max_normalised_error(&w);
        assert!(worst > 0.1 && worst < 4.0, "largest normalised error {worst}");
        // the fitted mode lies within 4 of its standard deviations of the true one
        let m = &w.mode;
        let (f_std, zeta_std) = (m.f_hz_std.unwrap(), m.zeta_std.unwrap());
        assert!(f_std > 0.0 && f_std < 0.05 && zeta_std > 0.0 && zeta_std < 0.05, "{m:?}");
        assert!((m.f_hz - F0).abs() < 4.0 * f_std, "{m:?}");
        assert!((m.zeta - ZETA0).abs() < 4.0 * zeta_std, "{m:?}");
        // the true plant's margins at the measured lines lie in the 95 % intervals of the
        // measured ones
        let (_, iv) = &w.measured;
        let width = |[lo, hi]: [f64; 2]| hi - lo;
        // (intervals as wide as the margins themselves would say nothing)
        assert!(
            width(iv.phase_margin_deg.unwrap()) < 30.0 && width(iv.gain_margin_db.unwrap()) < 3.0,
            "{iv:?}"
        );
        let t = &w.truth_at_lines;
        let pm = t.phase_margin.as_ref().unwrap().phase_margin_deg;
        let gm = t.gain_margin.as_ref().unwrap().gain_margin_db;
        assert!(inside(pm, iv.phase_margin_deg.unwrap()), "PM {pm} outside {iv:?}");
        assert!(inside(gm, iv.gain_margin_db.unwrap()), "GM {gm} outside {iv:?}");
        assert!(inside(t.ms.db, iv.ms_db), "‖S‖∞ {} outside {iv:?}", t.ms.db);
        // the fitted model averages the lines' noise: its margins differ from the truth's by
        // less than the width of one line's interval
        let [(_, fitted), (_, truth)] = &w.dense;
        let (f, t) = (fitted.phase_margin.as_ref().unwrap(), truth.phase_margin.as_ref().unwrap());
        assert!((f.phase_margin_deg - t.phase_margin_deg).abs() < width(iv.phase_margin_deg.unwrap()));
        let (f, t) = (fitted.gain_margin.as_ref().unwrap(), truth.gain_margin.as_ref().unwrap());
        assert!((f.gain_margin_db - t.gain_margin_db).abs() < width(iv.gain_margin_db.unwrap()));
        assert!((fitted.ms.db - truth.ms.db).abs() < width(iv.ms_db));
    }
}
