//! `fit` as one library call: [`fit`] takes a [`FitRequest`] and an FRF and returns the fitted
//! model with its diagnostics, the lines it was fitted on, its summary and its figure.

use super::figures::figure;
use super::{Fit, FitOptions, FitReport, fit_frf};
use crate::error::Result;
use crate::frf::Frf;
use crate::io::model_file::ModelFile;
use crate::lti::Domain;
use crate::stage::Notes;
use std::path::Path;

/// What to fit.
#[derive(Debug, Clone)]
pub struct FitRequest {
    /// The numerical options (order, domain, relative degree, weighting, ...).
    pub options: FitOptions,
    /// Fit only these lines of the FRF (Hz, each matched within 1e-9 relative).
    pub lines: Option<Vec<f64>>,
    /// Fit only the lines in `[lo, hi]` Hz.
    pub band: Option<(f64, f64)>,
    /// Draw the figure (Bode of data and model, and `|H − Ĥ|` against σ).
    pub plot: bool,
    /// Fit the lines the estimate marked as weak-input too (default: weight 0).
    pub include_weak: bool,
    /// The FRF's name (its file, as given), for the description and the figure's title.
    pub source: String,
}

impl FitRequest {
    /// Fit with `options`, every line, no figure.
    pub fn new(options: FitOptions, source: impl Into<String>) -> Self {
        FitRequest {
            options,
            lines: None,
            band: None,
            plot: false,
            include_weak: false,
            source: source.into(),
        }
    }
}

/// What [`fit`] found.
#[derive(Debug, Clone)]
pub struct FitOutput {
    /// The model and its diagnostics.
    pub fit: Fit,
    /// The FRF at the lines it was fitted on.
    pub data: Frf,
    /// `order-N continuous|discrete fit of SOURCE`.
    pub description: String,
    /// Bode of data and model with the residual panel, when asked for.
    pub figure: Option<String>,
    /// Lines left out because the estimate marked them weak-input.
    pub skipped_weak: usize,
}

impl FitOutput {
    /// The model file (state space, SISO transfer function, diagnostics, description).
    pub fn to_file(&self) -> ModelFile {
        self.fit.to_file(Some(self.description.clone()))
    }

    /// The headline numbers (docs/cli.md, `fit`): `order`, `states`, `stable`, `lines`,
    /// `cost`, `normalised_cost` (and `expected_normalised_cost` where known), the worst
    /// residual over elements and lines (`max_rel`, `max_db`, `max_deg`), the verdict's
    /// `grade`, and `skipped_weak`.
    pub fn values(&self) -> crate::stage::Values {
        let r = &self.fit.report;
        let mut v = crate::stage::Values::new();
        v.insert("order".into(), r.order.into());
        v.insert("states".into(), r.states.into());
        v.insert("stable".into(), r.stable.into());
        v.insert("lines".into(), r.lines.into());
        v.insert("cost".into(), r.cost.into());
        v.insert("normalised_cost".into(), r.normalised_cost.into());
        if let Some(e) = r.expected_normalised_cost {
            v.insert("expected_normalised_cost".into(), e.into());
        }
        let worst = |f: fn(&super::ElementFit) -> f64| r.elements.iter().map(f).fold(0.0, f64::max);
        v.insert("max_rel".into(), worst(|e| e.max_rel).into());
        v.insert("max_db".into(), worst(|e| e.max_db).into());
        v.insert("max_deg".into(), worst(|e| e.max_deg).into());
        if let Some(verdict) = &r.verdict {
            v.insert("grade".into(), serde_json::to_value(verdict.grade).unwrap_or_default());
        }
        v.insert("skipped_weak".into(), self.skipped_weak.into());
        v
    }

    /// The summary: the fit's figures of merit, every mode, every element, then the warnings.
    pub fn notes(&self) -> Notes {
        let mut n = summary(&self.fit.report);
        if self.skipped_weak > 0 {
            n.info(format!(
                "{} line(s) not fitted: the estimate marks their input as too weak (weak_input; {{include_weak}} fits them)",
                self.skipped_weak
            ));
        }
        n
    }
}

/// Fit a rational model with one common denominator to every element of `frf` (module doc of
/// [`super`]; the numerics are [`fit_frf`]).
///
/// # Errors
/// A line that is not one of the FRF's, an empty band, and everything [`fit_frf`] refuses.
pub fn fit(req: &FitRequest, frf: &Frf) -> Result<FitOutput> {
    let data = match &req.lines {
        Some(wanted) => frf.select_lines(wanted).map_err(|e| e.context(&req.source).with_field("lines"))?,
        None => frf.clone(),
    };
    check_ranges(&data, &req.options.band_weights).map_err(|e| e.context(&req.source))?;
    let mut opts = req.options.clone();
    if let Some((lo, hi)) = req.band {
        // everything outside [lo, hi] weighs 0 (the edges widened by 1e-12 relative, so a line at
        // an edge typed as printed stays in)
        opts.band_weights.extend([(0.0, lo * (1.0 - 1e-12), 0.0), (hi * (1.0 + 1e-12), f64::INFINITY, 0.0)]);
    }
    // lines where any input is too weak weigh 0 (a tight interval around each)
    let mut skipped_weak = 0;
    if !req.include_weak {
        for (l, &f) in data.freq_hz.iter().enumerate() {
            if (0..data.inputs.len()).any(|i| data.weak(i, l)) {
                opts.band_weights.push((f * (1.0 - 1e-12), f * (1.0 + 1e-12), 0.0));
                skipped_weak += 1;
            }
        }
    }
    let fitted = fit_frf(&data, &opts).map_err(|e| e.context(&req.source))?;
    let description = format!(
        "order-{} {} fit of {}",
        opts.order,
        if matches!(opts.domain, Domain::Continuous) { "continuous" } else { "discrete" },
        req.source
    );
    let figure = if req.plot {
        let name =
            Path::new(&req.source).file_name().map_or(req.source.clone(), |n| n.to_string_lossy().into());
        Some(figure(&format!("Order-{} fit of {name}", opts.order), &data, &fitted, &opts)?)
    } else {
        None
    };
    Ok(FitOutput { fit: fitted, data, description, figure, skipped_weak })
}

/// Largest magnitude of an FRF value, std or weight factor the fit takes: beyond it the
/// least-squares matrix (values times weights times basis functions, squared in the
/// Sanathanan–Koerner iterations) overflows: measured, |H|·w up to 1e100 fits, 1e120 does not.
pub const MAX_MAGNITUDE: f64 = 1e50;
/// Highest frequency the fit takes, Hz.
pub const MAX_FREQUENCY_HZ: f64 = 1e12;

/// The documented ranges of the fit's inputs: every response value at most [`MAX_MAGNITUDE`] in
/// magnitude, every non-zero std within `1/MAX_MAGNITUDE … MAX_MAGNITUDE`, every frequency at most [`MAX_FREQUENCY_HZ`], every weight
/// factor at most [`MAX_MAGNITUDE`].
///
/// # Errors
/// The first value out of range, named by line and element.
pub fn check_ranges(frf: &Frf, band_weights: &[(f64, f64, f64)]) -> Result<()> {
    let (ny, nu, nf) = frf.shape();
    if let Some(l) = frf.freq_hz.iter().position(|f| *f > MAX_FREQUENCY_HZ) {
        return Err(crate::error::Error::data(format!(
            "line {} lies at {:e} Hz, above the {MAX_FREQUENCY_HZ:e} Hz the fit takes",
            l + 1,
            frf.freq_hz[l]
        )));
    }
    for o in 0..ny {
        for i in 0..nu {
            let h = frf.element(o, i);
            let s = frf.element_std(o, i);
            for l in 0..nf {
                let big = h[l].norm() > MAX_MAGNITUDE
                    || s.is_some_and(|s| s[l] > MAX_MAGNITUDE || (s[l] > 0.0 && s[l] < 1.0 / MAX_MAGNITUDE));
                if big {
                    return Err(crate::error::Error::data(format!(
                        "{} → {} at {} Hz: |H| = {:e} or its std lies outside the 1e-50…{MAX_MAGNITUDE:e} the fit takes; rescale the signals",
                        frf.inputs[i],
                        frf.outputs[o],
                        frf.freq_hz[l],
                        h[l].norm()
                    )));
                }
            }
        }
    }
    if let Some(w) = band_weights.iter().find(|w| w.2 > MAX_MAGNITUDE) {
        return Err(crate::error::Error::usage(format!(
            "weight factor {:e} on {}:{} Hz exceeds {MAX_MAGNITUDE:e}",
            w.2, w.0, w.1
        ))
        .with_field("weight"));
    }
    Ok(())
}

/// The summary of a fit: cost and iterations, every mode with its uncertainty, F-test and
/// residue rank, every element's errors and zeros, then the warnings.
pub fn summary(r: &FitReport) -> Notes {
    let mut out = Notes::new();
    out.info(format!(
        "fit: order {}, {} states, {} lines {}–{} Hz, {} weighting: 2V/ν = {} (ν = {}{}), SK {} iterations{}, LM {} steps",
        r.order,
        r.states,
        r.lines,
        crate::error::show_number(r.freq_range_hz[0]),
        crate::error::show_number(r.freq_range_hz[1]),
        r.weighting.name(),
        crate::error::show_rounded(r.normalised_cost, 4),
        r.dof,
        r.expected_normalised_cost.map_or(String::new(), |e| format!("; ≈ {e:.3} for a model without error")),
        r.sk_iterations,
        if r.sk_converged { "" } else { " (not converged)" },
        r.lm_iterations
    ));
    for m in &r.modes {
        let std = match (m.f_hz_std, m.zeta_std) {
            (Some(a), Some(b)) if b > 0.0 => format!(" (± {a:.3e} Hz, ± {b:.3e})"),
            (Some(a), _) => format!(" (± {a:.3e} Hz)"),
            _ => String::new(),
        };
        let test = match m.p_value {
            Some(p) => format!(", F-test p = {p:.2e}"),
            None => String::new(),
        };
        // MIMO: how far the residue matrix is from lower rank (its states = rank, ×2 for a pair)
        let sv = &m.residue_singular_values;
        let rank = match sv.first() {
            Some(&s1) if sv.len() > 1 && s1 > 0.0 => {
                let ratios: Vec<String> = sv[1..].iter().map(|s| format!("{:.2e}", s / s1)).collect();
                format!(", residue σ_i/σ_1 = {}", ratios.join(", "))
            }
            _ => String::new(),
        };
        out.info(format!("  mode {:.6} Hz, ζ = {:.5}{std}{test}{rank}", m.f_hz, m.zeta));
    }
    for e in &r.elements {
        // conjugate zeros are listed once, as re ± im·j
        let zeros: Vec<String> =
            e.zeros
                .iter()
                .filter(|z| z.im >= 0.0)
                .map(|z| {
                    if z.im > 0.0 {
                        format!("{:.5e} ± {:.5e}j", z.re, z.im)
                    } else {
                        format!("{:.5e}", z.re)
                    }
                })
                .collect();
        let zeros = if zeros.is_empty() { String::new() } else { format!("; zeros {}", zeros.join(", ")) };
        out.info(format!(
            "  {} ← {}: rms error {:.3e} ({:.3} dB, {:.3}°), max {:.3e} ({:.3} dB, {:.3}°){zeros}",
            e.output, e.input, e.rms_rel, e.rms_db, e.rms_deg, e.max_rel, e.max_db, e.max_deg
        ));
    }
    for w in &r.warnings {
        out.warn(w.clone());
    }
    out
}
