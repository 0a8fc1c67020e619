//! Uncertainty models from many FRFs and robust stability (thesis §3.8.1, §4.7, Figures 3.12 and
//! 4.15, appendix C.2; structures and tests after Skogestad & Postlethwaite 2005, §8.2.3 and
//! Table 8.1).
//!
//! Per line, each measured plant `G_p` is written as the nominal `G_n` perturbed in one of the
//! structures, and the perturbation `E` is the smallest weight that covers it:
//!
//! | structure | model | `E` | robust stability (full complex Δ) |
//! | --- | --- | --- | --- |
//! | additive (eq. 3.40) | `G_p = G_n + w_A Δ` | `G_p − G_n` | `‖w_A K S‖∞ < 1` |
//! | input multiplicative | `G_p = G_n (I + w_I Δ)` | `G_n⁻¹ (G_p − G_n)` | `‖w_I T_I‖∞ < 1` |
//! | output multiplicative | `G_p = (I + w_O Δ) G_n` | `(G_p − G_n) G_n⁻¹` | `‖w_O T‖∞ < 1` |
//! | inverse output multiplicative | `G_p = (I − w_iO Δ)⁻¹ G_n` | `(G_p − G_n) G_p⁻¹` | `‖w_iO S‖∞ < 1` |
//!
//! with `S = (I + G_n K)⁻¹`, `T = G_n K S`, `T_I = K G_n (I + K G_n)⁻¹`. The radius at a line is
//! `max_p σ̄(E_p)` (`|E_p|` for SISO; element-wise `max_p |E_p,ij|` as an option).
//!
//! **Noise** (appendix C.2, Oomen & Bosgra 2008a, simplified to the frequency domain): an FRF
//! with std `σ` per element is, at confidence `p`, within `ρ = σ·√(−ln(1 − p))` of its true value
//! (circular complex normal: `P(|e| ≤ ρ) = 1 − e^{−ρ²/σ²}`). The part of the spread that noise can
//! explain is not counted: element-wise `max(0, |E_ij| − ρ_ij·s)` and for σ̄
//! `max(0, σ̄(E) − ‖ρ‖_F·s)` (`‖N‖₂ ≤ ‖N‖_F`), with `s` the gain that maps a plant error into `E`
//! (1 for additive, `σ̄(G_n⁻¹)` or `σ̄(G_p⁻¹)` for the multiplicative forms).

pub mod circle;
mod figures;
pub mod file;
mod stage;
pub mod weight;

pub use file::Model;
pub use stage::{BuildReport, BuildRequest, CheckedController, Nominal, build, check};

use crate::C64;
use crate::control::closed_loop;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::numerics::linalg::sigma_max;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// How the plants are perturbed around the nominal (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Structure {
    /// `G_p = G_n + w_A Δ` (eq. 3.40).
    Additive,
    /// `G_p = G_n (I + w_I Δ)`.
    InputMultiplicative,
    /// `G_p = (I + w_O Δ) G_n`.
    OutputMultiplicative,
    /// `G_p = (I − w_iO Δ)⁻¹ G_n`.
    InverseOutputMultiplicative,
}

impl Structure {
    /// Name in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Structure::Additive => "additive",
            Structure::InputMultiplicative => "input-multiplicative",
            Structure::OutputMultiplicative => "output-multiplicative",
            Structure::InverseOutputMultiplicative => "inverse-output-multiplicative",
        }
    }

    /// The closed-loop map whose weighted peak decides robust stability (module doc).
    pub fn test_name(&self) -> &'static str {
        match self {
            Structure::Additive => "‖w K S‖∞",
            Structure::InputMultiplicative => "‖w T_I‖∞",
            Structure::OutputMultiplicative => "‖w T‖∞",
            Structure::InverseOutputMultiplicative => "‖w S‖∞",
        }
    }
}

fn inverse(m: &DMatrix<C64>, what: &str) -> Result<DMatrix<C64>> {
    if m.nrows() != m.ncols() {
        return Err(Error::data(format!("a multiplicative structure needs a square plant ({what})")));
    }
    m.clone().try_inverse().ok_or_else(|| Error::numerical(format!("{what} is singular")))
}

/// `E` of one plant at one line, and the gain `s` from a plant error to `E` (module doc).
///
/// # Errors
/// A non-square plant for a multiplicative structure, or a singular nominal (or measured plant,
/// inverse structure).
pub fn perturbation(
    structure: Structure,
    gn: &DMatrix<C64>,
    gp: &DMatrix<C64>,
) -> Result<(DMatrix<C64>, f64)> {
    let d = gp - gn;
    Ok(match structure {
        Structure::Additive => (d, 1.0),
        Structure::InputMultiplicative => {
            let i = inverse(gn, "the nominal")?;
            let s = sigma_max(&i);
            (i * d, s)
        }
        Structure::OutputMultiplicative => {
            let i = inverse(gn, "the nominal")?;
            let s = sigma_max(&i);
            (d * i, s)
        }
        Structure::InverseOutputMultiplicative => {
            let i = inverse(gp, "a measured plant")?;
            let s = sigma_max(&i);
            (d * i, s)
        }
    })
}

/// Element-wise radii `[o][i][line]`.
pub type ElementRadii = Vec<Vec<Vec<f64>>>;

/// The covering radii over a set of plants.
#[derive(Debug, Clone, PartialEq)]
pub struct Radii {
    /// Per line: `max_p σ̄(E_p)`.
    pub radius: Vec<f64>,
    /// Per line: the index of the plant that sets it.
    pub worst: Vec<usize>,
    /// `[o][i][line]`: `max_p |E_p,oi|`.
    pub elementwise: ElementRadii,
    /// With noise correction: the same two after removing the noise part (module doc).
    pub corrected: Option<(Vec<f64>, ElementRadii)>,
}

/// Check that every FRF of `set` has the channels and lines of `set[0]`.
///
/// # Errors
/// No FRF, or FRFs of other channels or lines than the first.
pub fn check_set(set: &[&Frf], names: &[String]) -> Result<()> {
    let first =
        set.first().ok_or_else(|| Error::usage("the uncertainty needs at least one FRF of the set"))?;
    for (f, n) in set.iter().zip(names) {
        if f.inputs != first.inputs || f.outputs != first.outputs {
            return Err(Error::data(format!(
                "{n}: channels {:?} → {:?}, but {} has {:?} → {:?}",
                f.inputs, f.outputs, names[0], first.inputs, first.outputs
            )));
        }
        if f.freq_hz.len() != first.freq_hz.len()
            || f.freq_hz.iter().zip(&first.freq_hz).any(|(a, b)| (a - b).abs() > 1e-9 * b.abs())
        {
            return Err(Error::data(format!("{n}: its lines differ from those of {}", names[0])));
        }
    }
    Ok(())
}

/// The matrix of `frf` at line `l`.
pub fn at_line(frf: &Frf, l: usize) -> DMatrix<C64> {
    let (ny, nu, _) = frf.shape();
    DMatrix::from_fn(ny, nu, |o, i| frf.at(o, i, l))
}

/// Radii of `set` around `nominal` (one matrix per line of the set), with the noise correction
/// at confidence `noise_p` for FRFs that carry std.
///
/// # Errors
/// A nominal of another line count, a noise level outside (0, 1), and what [`perturbation`]
/// refuses.
///
/// # Panics
/// If `set` is empty (checked by [`check_set`] before).
pub fn radii(
    structure: Structure,
    nominal: &[DMatrix<C64>],
    set: &[Frf],
    noise_p: Option<f64>,
) -> Result<Radii> {
    let nf = set[0].freq_hz.len();
    if nominal.len() != nf {
        return Err(Error::data(format!("the nominal has {} lines, the set {nf}", nominal.len())));
    }
    if let Some(p) = noise_p
        && !(p > 0.0 && p < 1.0)
    {
        return Err(Error::usage(format!("noise confidence {p} must lie in (0, 1)")));
    }
    let (ny, nu, _) = set[0].shape();
    // E is ny × nu for additive uncertainty, square (the plant must be) otherwise
    let (en, eu) = if structure == Structure::Additive { (ny, nu) } else { (ny, ny) };
    let mut radius = vec![0.0; nf];
    let mut worst = vec![0; nf];
    let mut elem = vec![vec![vec![0.0; nf]; eu]; en];
    let any_std = noise_p.is_some() && set.iter().any(|f| f.std.is_some());
    let mut c_radius = vec![0.0; nf];
    let mut c_elem = vec![vec![vec![0.0; nf]; eu]; en];
    let kp = noise_p.map_or(0.0, |p| (-(1.0 - p).ln()).sqrt());
    for l in 0..nf {
        for (p, frf) in set.iter().enumerate() {
            let (e, s) = perturbation(structure, &nominal[l], &at_line(frf, l))
                .map_err(|e| e.context(format!("FRF {} at {} Hz", p + 1, frf.freq_hz[l])))?;
            let sv = sigma_max(&e);
            if sv > radius[l] {
                radius[l] = sv;
                worst[l] = p;
            }
            // noise radii of the plant's elements at confidence p
            let rho: Option<DMatrix<f64>> = frf
                .std
                .as_ref()
                .filter(|_| any_std)
                .map(|_| DMatrix::from_fn(ny, nu, |o, i| kp * frf.element_std(o, i).expect("std")[l]));
            let rho_f = rho.as_ref().map_or(0.0, |r| r.iter().map(|v| v * v).sum::<f64>().sqrt());
            c_radius[l] = f64::max(c_radius[l], (sv - rho_f * s).max(0.0));
            for o in 0..en {
                for i in 0..eu {
                    let v = e[(o, i)].norm();
                    elem[o][i][l] = f64::max(elem[o][i][l], v);
                    // element-wise, the additive noise of the same element; multiplicative: bounded by ‖ρ‖_F·s
                    let r = match (&rho, structure) {
                        (Some(r), Structure::Additive) => r[(o, i)],
                        (Some(_), _) => rho_f * s,
                        (None, _) => 0.0,
                    };
                    c_elem[o][i][l] = f64::max(c_elem[o][i][l], (v - r).max(0.0));
                }
            }
        }
    }
    Ok(Radii { radius, worst, elementwise: elem, corrected: any_std.then_some((c_radius, c_elem)) })
}

/// The element-wise nominal that minimises every element's covering radius: the centre of the
/// minimal enclosing circle of the set's values per element and line (§3.8.1), and those radii.
/// For SISO additive uncertainty it is the optimal nominal; for σ̄ radii of MIMO sets it is a
/// good, not an optimal, choice.
pub fn center_nominal(set: &[Frf]) -> Vec<DMatrix<C64>> {
    let (ny, nu, nf) = set[0].shape();
    (0..nf)
        .map(|l| {
            DMatrix::from_fn(ny, nu, |o, i| {
                let pts: Vec<C64> = set.iter().map(|f| f.at(o, i, l)).collect();
                circle::minimal_enclosing_circle(&pts).center
            })
        })
        .collect()
}

/// The weighted peak of the robust-stability test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustPeak {
    /// `max_ω w(ω)·σ̄(M(jω))`.
    pub peak: f64,
    /// Where.
    pub f_hz: f64,
    /// `1/peak`: the factor by which the uncertainty may grow before stability can be lost;
    /// absent when the peak is 0 (a zero weight: no uncertainty to grow).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// `peak < 1`.
    pub robustly_stable: bool,
}

/// `max w·σ̄(M)` over the lines for the structure's `M` (module doc) with controller values
/// `k[l]` (`nu × ny`) and weight magnitudes `w[l]`.
///
/// # Errors
/// A singular closed loop at a line, or a controller whose shape does not fit the plant.
pub fn robust_peak(
    structure: Structure,
    freq: &[f64],
    nominal: &[DMatrix<C64>],
    k: &[DMatrix<C64>],
    w: &[f64],
) -> Result<RobustPeak> {
    let mut best = (f64::NEG_INFINITY, 0.0);
    for l in 0..freq.len() {
        let cl = closed_loop(&nominal[l], &k[l]).map_err(|e| e.context(format!("{} Hz", freq[l])))?;
        let m = match structure {
            Structure::Additive => cl.ks,
            Structure::OutputMultiplicative => cl.t,
            Structure::InverseOutputMultiplicative => cl.s,
            Structure::InputMultiplicative => cl.ti,
        };
        let v = w[l] * sigma_max(&m);
        if v > best.0 {
            best = (v, freq[l]);
        }
    }
    let margin = (best.0 > 0.0).then(|| 1.0 / best.0);
    Ok(RobustPeak { peak: best.0, f_hz: best.1, margin, robustly_stable: best.0 < 1.0 })
}

/// Robust stability of `controller` against the uncertainty model `u` (read from `name`): the
/// structure's test with the radius at the lines, the static bound and the rational weight as
/// the weight, on the nominal at every line.
///
/// # Errors
/// A controller of the wrong size, or a closed loop that cannot be evaluated at a line.
pub fn robust_check(
    u: &file::Model,
    controller: &crate::control::MimoController,
    name: &str,
) -> Result<file::RobustCheck> {
    let nominal = u.nominal_matrices()?;
    let (ny, nu) = (u.outputs.len(), u.inputs.len());
    if controller.tu.nrows() != nu || controller.ty.ncols() != ny {
        return Err(Error::data(format!(
            "the controller is {}×{}, the uncertainty model's plant {ny}×{nu}",
            controller.tu.nrows(),
            controller.ty.ncols()
        )));
    }
    let k: Vec<DMatrix<C64>> = u.freq_hz.iter().map(|&f| controller.at(f)).collect::<Result<_>>()?;
    let r = u.bounded_radius();
    let stat = vec![u.static_bound; r.len()];
    let w: Vec<f64> = u.freq_hz.iter().map(|&f| u.weight.weight.at(f).norm()).collect();
    let peak = |w: &[f64]| robust_peak(u.structure, &u.freq_hz, &nominal, &k, w);
    Ok(file::RobustCheck {
        uncertainty: name.to_string(),
        structure: u.structure,
        test: u.structure.test_name().to_string(),
        lines: peak(r)?,
        static_bound: peak(&stat)?,
        weight: peak(&w)?,
    })
}
