//! The robust method over random-phase realisations, and the regrouping of a zippered
//! experiment's lines (module doc of [`super`]).

use super::estimators::{empty, push};
use super::{Estimate, Estimated, PeriodSpectra};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::confidence::radius_factor;
use nalgebra::DMatrix;

/// The robust method for the best linear approximation (Pintelon & Schoukens 2012, §4.3 and
/// ch. 3 on nonlinear systems): `M` random-phase realisations, each estimated from its
/// periods. The BLA is the mean over realisations; the spread over realisations estimates the
/// total variance (noise + stochastic nonlinear distortion), the realisations' own noise
/// estimates the noise variance, and their difference the nonlinear-distortion variance.
#[derive(Debug, Clone, PartialEq)]
pub struct Robust {
    /// BLA with the total standard deviation (`M − 1` dof) and confidence discs.
    pub bla: Estimated,
    /// Standard deviation of the BLA due to noise alone, `sqrt(Σ_m σ²_m) / M`.
    pub noise_std: Vec<DMatrix<f64>>,
    /// Standard deviation of the BLA due to the stochastic nonlinear distortions,
    /// `sqrt(max(σ²_total − σ²_noise, 0))`.
    pub nonlinear_std: Vec<DMatrix<f64>>,
}

/// Combine the estimates of `M ≥ 2` realisations (same lines kept in each).
///
/// # Errors
/// Fewer than 2 realisations, or realisations of other lines or shapes.
pub fn robust(parts: &[Estimate], p: f64) -> Result<Robust> {
    let m = parts.len();
    if m < 2 {
        return Err(Error::usage("the robust method needs at least 2 realisations"));
    }
    if parts.iter().any(|e| e.kept != parts[0].kept) {
        return Err(Error::numerical(
            "the realisations kept different lines (a singular line in one of them)",
        ));
    }
    let lines = parts[0].kept.len();
    let (rows, cols) = parts[0].g.value[0].shape();
    let mf = m as f64;
    let mut out = Robust { bla: empty(), noise_std: Vec::new(), nonlinear_std: Vec::new() };
    for l in 0..lines {
        let mean = parts.iter().fold(DMatrix::<C64>::zeros(rows, cols), |a, e| a + &e.g.value[l])
            / C64::new(mf, 0.0);
        let mut total = DMatrix::zeros(rows, cols);
        let mut noise = DMatrix::zeros(rows, cols);
        for e in parts {
            for i in 0..rows {
                for j in 0..cols {
                    total[(i, j)] += (e.g.value[l][(i, j)] - mean[(i, j)]).norm_sqr() / (mf * (mf - 1.0));
                    noise[(i, j)] += e.g.std[l][(i, j)].powi(2) / (mf * mf);
                }
            }
        }
        let std = total.map(|v: f64| v.sqrt());
        let radius = std.map(|s| s * radius_factor(p, mf - 1.0));
        out.nonlinear_std.push(total.zip_map(&noise, |t: f64, n: f64| (t - n).max(0.0).sqrt()));
        out.noise_std.push(noise.map(|v: f64| v.sqrt()));
        push(&mut out.bla, mean, (std, DMatrix::from_element(rows, cols, mf - 1.0), radius));
    }
    Ok(out)
}

/// Zippered excitation (one experiment whose `n` inputs excite interleaved line sets): turn
/// one experiment's spectra into `n` virtual experiments over groups of lines. Group `g`
/// takes one line per input, `groups[g][e]` the line excited by input `e`, and virtual
/// experiment `e` holds the data of that line — so the usual multi-experiment estimators see
/// an excitation matrix with one dominant direction per column. Column `e` of the estimate at
/// group `g` is then measured at the frequency of line `groups[g][e]`: exact in open loop,
/// and an approximation where the estimator mixes columns (`G = T·CS⁻¹` in closed loop) as far
/// as the response changes between neighbouring lines.
///
/// # Errors
/// A group that does not hold one valid line per input.
pub fn zipper_regroup(spec: &PeriodSpectra, groups: &[Vec<usize>]) -> Result<Vec<PeriodSpectra>> {
    let n = groups.first().map_or(0, Vec::len);
    if n == 0 || groups.iter().any(|g| g.len() != n || g.iter().any(|&l| l >= spec.lines)) {
        return Err(Error::usage("zipper groups need one valid line per input"));
    }
    Ok((0..n).map(|e| spec.select(&groups.iter().map(|g| g[e]).collect::<Vec<_>>())).collect())
}
