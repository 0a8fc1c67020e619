//! FRF estimation from random (non-periodic) excitation by averaged cross-spectra (§3.4.3):
//! `G = S_yu·S_uu⁻¹` (eq. 3.22 in matrix form, the H1 estimator — averaged spectra, not
//! averaged ratios, after Broersen 1995) from `K` windowed, overlapping segments (Welch 1967),
//! optionally smoothed over `2M + 1` neighbouring bins (Daniell). In closed loop the references
//! take the place of the inputs: `G = S_yr·S_ur⁻¹` (the indirect method of eqs. 3.37–3.38 with
//! cross-spectra).
//!
//! Uncertainty (Bendat & Piersol 2010, *Random Data*, 4th ed., §9.3 on multiple-input
//! estimates): with the residual `w = y − G·u` and `B = S_uu⁻¹` (direct) or `B = S_ur⁻¹`
//! (indirect, excitation r), `Var(Ĝ_ij) ≈ S_ww,ii·(Bᴴ S_xx B)_jj / (n_d − q)`, `q` the number
//! of excitations and `n_d` the equivalent number of independent averages: Welch's formula for
//! overlapping windows, `n_d = K / (1 + 2 Σ_{j≥1} (1 − j/K) ρ(j))` with `ρ(j)` the squared
//! normalised overlap correlation of the window at shift `j·hop`, times `2M + 1` for Daniell
//! smoothing (approximate: neighbouring windowed bins are slightly correlated). Coherence:
//! ordinary `γ²_ij = |S_{y_i x_j}|² / (S_{y_i y_i} S_{x_j x_j})` and multiple
//! `γ²_i = 1 − S_ww,ii / S_{y_i y_i}`.

use super::confidence::radius_factor;
use super::periodic::Estimated;
use crate::C64;
use crate::error::{Error, Result};
use crate::spectral::Window;
use nalgebra::DMatrix;
use realfft::RealFftPlanner;

/// Streams rows into windowed, overlapping segments and accumulates cross-spectra at `bins`.
pub struct WelchCollector {
    l: usize,
    hop: usize,
    window: Vec<f64>,
    detrend: crate::spectral::Detrend,
    bins: Vec<usize>,
    buf: Vec<Vec<f64>>,
    fft: std::sync::Arc<dyn realfft::RealToComplex<f64>>,
    input: Vec<f64>,
    spectra: Vec<Vec<C64>>,
    scratch: Vec<C64>,
    /// `Σ X Xᴴ` per bin, `channels × channels` column-major.
    acc: Vec<DMatrix<C64>>,
    segments: usize,
}

/// Averaged cross-spectral matrices and the equivalent number of averages.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossSpectra {
    /// `S = (1/K) Σ_segments X Xᴴ` per bin (then Daniell-smoothed).
    pub s: Vec<DMatrix<C64>>,
    /// Segments averaged.
    pub segments: usize,
    /// Equivalent number of independent averages `n_d`.
    pub n_eff: f64,
}

impl WelchCollector {
    /// Segments of `l` samples overlapping by the fraction `overlap ∈ [0, 1)`, window
    /// `window`, cross-spectra of `channels` signals at the DFT bins `bins` of a segment.
    ///
    /// # Errors
    /// A segment of fewer than 4 samples, an overlap outside [0, 1), a bin outside the one-sided
    /// spectrum.
    pub fn new(l: usize, overlap: f64, window: Window, bins: &[usize], channels: usize) -> Result<Self> {
        if l < 4 {
            return Err(Error::usage("a segment needs at least 4 samples"));
        }
        if !(0.0..1.0).contains(&overlap) {
            return Err(Error::usage(format!("overlap {overlap} must lie in [0, 1)")));
        }
        let hop = ((l as f64) * (1.0 - overlap)).round().max(1.0) as usize;
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(l);
        Ok(WelchCollector {
            l,
            hop,
            window: window.samples(l),
            detrend: crate::spectral::Detrend::None,
            bins: bins.to_vec(),
            buf: vec![Vec::with_capacity(l); channels],
            input: fft.make_input_vec(),
            spectra: vec![fft.make_output_vec(); channels],
            scratch: fft.make_scratch_vec(),
            fft,
            acc: vec![DMatrix::zeros(channels, channels); bins.len()],
            segments: 0,
        })
    }

    /// Remove `detrend` from every segment before it is windowed.
    pub fn with_detrend(mut self, detrend: crate::spectral::Detrend) -> Self {
        self.detrend = detrend;
        self
    }

    /// Add one row (one value per channel).
    ///
    /// # Panics
    /// If `row` has fewer values than channels.
    pub fn push(&mut self, row: &[f64]) {
        for (b, &v) in self.buf.iter_mut().zip(row) {
            b.push(v);
        }
        if self.buf[0].len() == self.l {
            for (ch, b) in self.buf.iter().enumerate() {
                self.input.copy_from_slice(b);
                self.detrend.apply(&mut self.input);
                for (x, &w) in self.input.iter_mut().zip(&self.window) {
                    *x *= w;
                }
                self.fft
                    .process_with_scratch(&mut self.input, &mut self.spectra[ch], &mut self.scratch)
                    .expect("buffer sizes come from the planner");
            }
            let nch = self.buf.len();
            for (m, &k) in self.acc.iter_mut().zip(&self.bins) {
                for i in 0..nch {
                    for j in 0..nch {
                        m[(i, j)] += self.spectra[i][k] * self.spectra[j][k].conj();
                    }
                }
            }
            self.segments += 1;
            for b in &mut self.buf {
                b.drain(..self.hop);
            }
        }
    }

    /// Average, smooth over `2·daniell + 1` bins and return the cross-spectra.
    ///
    /// # Errors
    /// A record of fewer than 2 segments; a Daniell window wider than the spectrum.
    pub fn finish(self, daniell: usize) -> Result<CrossSpectra> {
        let k = self.segments;
        if k < 2 {
            return Err(Error::data(format!(
                "the record holds {k} segment(s) of {} samples: at least 2 are needed (shorten the segments)",
                self.l
            ))
            .with_field("segment_samples"));
        }
        let width = daniell.checked_mul(2).and_then(|w| w.checked_add(1)).unwrap_or(usize::MAX);
        if width > self.acc.len() {
            return Err(Error::usage(format!(
                "a Daniell window of 2·{daniell} + 1 bins is wider than the {} bins of the spectrum (at most {})",
                self.acc.len(),
                self.acc.len().saturating_sub(1) / 2
            ))
            .with_field("daniell"));
        }
        // Welch (1967): equivalent averages of overlapping segments
        let w2: f64 = self.window.iter().map(|w| w * w).sum();
        let mut denom = 1.0;
        for j in 1..k {
            let shift = j * self.hop;
            if shift >= self.l {
                break;
            }
            let c: f64 = (0..self.l - shift).map(|n| self.window[n] * self.window[n + shift]).sum();
            denom += 2.0 * (1.0 - j as f64 / k as f64) * (c / w2).powi(2);
        }
        let n_eff = k as f64 / denom * (2 * daniell + 1) as f64;
        let avg: Vec<DMatrix<C64>> = self.acc.iter().map(|m| m / C64::new(k as f64, 0.0)).collect();
        let s = if daniell == 0 {
            avg
        } else {
            (0..avg.len())
                .map(|i| {
                    let lo = i.saturating_sub(daniell);
                    let hi = (i + daniell).min(avg.len() - 1);
                    let sum = avg[lo..=hi]
                        .iter()
                        .fold(DMatrix::zeros(avg[i].nrows(), avg[i].ncols()), |a, b| a + b);
                    sum / C64::new((hi - lo + 1) as f64, 0.0)
                })
                .collect()
        };
        Ok(CrossSpectra { s, segments: k, n_eff })
    }
}

/// H1 result: the estimate and the coherences per bin.
#[derive(Debug, Clone, PartialEq)]
pub struct H1 {
    /// Estimate with std and confidence discs.
    pub g: Estimated,
    /// Ordinary coherence between output `i` and excitation `j`.
    pub coherence: Vec<DMatrix<f64>>,
    /// Multiple coherence of each output with all excitations.
    pub multiple_coherence: Vec<Vec<f64>>,
}

/// H1 estimate from cross-spectra of channels `[y (ny), u (nu), r (nr)]`. With `nr = 0` the
/// direct `G = S_yu S_uu⁻¹`; with references (nr = nu, any ny) the indirect `G = S_yr S_ur⁻¹`.
///
/// # Errors
/// A singular excitation cross-spectrum at a bin (no excitation there).
pub fn h1(cs: &CrossSpectra, ny: usize, nu: usize, nr: usize, p: f64) -> Result<H1> {
    let nx = if nr > 0 { nr } else { nu };
    let x0 = if nr > 0 { ny + nu } else { ny };
    if nr > 0 && nr != nu {
        return Err(Error::usage(format!(
            "the indirect H1 estimate needs as many references as plant inputs (G = S_yr·S_ur⁻¹ with S_ur square): {nu} inputs, {nr} references"
        )));
    }
    if cs.n_eff <= nx as f64 {
        return Err(Error::data(format!(
            "{:.1} equivalent averages are too few for {nx} excitation(s)",
            cs.n_eff
        )));
    }
    let dof = cs.n_eff - nx as f64;
    let mut out = H1 {
        g: Estimated { value: Vec::new(), std: Vec::new(), dof: Vec::new(), radius: Vec::new() },
        coherence: Vec::new(),
        multiple_coherence: Vec::new(),
    };
    for (b, s) in cs.s.iter().enumerate() {
        let sub = |r0: usize, nr_: usize, c0: usize, nc: usize| s.view((r0, c0), (nr_, nc)).into_owned();
        let syx = sub(0, ny, x0, nx);
        let sux = sub(ny, nu, x0, nx);
        let sxx = sub(x0, nx, x0, nx);
        let syy = sub(0, ny, 0, ny);
        let fail = || {
            Error::numerical(format!("bin {b}: the excitation cross-spectrum is singular (no excitation?)"))
        };
        let (g, bmat) = if nr > 0 {
            let b_ = sux.try_inverse().ok_or_else(fail)?;
            (&syx * &b_, b_)
        } else {
            let b_ = sxx.clone().try_inverse().ok_or_else(fail)?;
            (&syx * &b_, b_)
        };
        // residual spectrum S_ww of w = y − G u
        let suu = sub(ny, nu, ny, nu);
        let syu = sub(0, ny, ny, nu);
        let sww = &syy - &g * syu.adjoint() - &syu * g.adjoint() + &g * &suu * g.adjoint();
        let bsb = bmat.adjoint() * &sxx * &bmat;
        let mut std = DMatrix::zeros(ny, nu);
        let mut radius = DMatrix::zeros(ny, nu);
        for i in 0..ny {
            for j in 0..nu {
                let var = (sww[(i, i)].re.max(0.0) * bsb[(j, j)].re.max(0.0)) / dof;
                std[(i, j)] = var.sqrt();
                radius[(i, j)] = var.sqrt() * radius_factor(p, dof);
            }
        }
        out.coherence.push(DMatrix::from_fn(ny, nx, |i, j| {
            (syx[(i, j)].norm_sqr() / (syy[(i, i)].re * sxx[(j, j)].re)).clamp(0.0, 1.0)
        }));
        out.multiple_coherence
            .push((0..ny).map(|i| (1.0 - sww[(i, i)].re / syy[(i, i)].re).clamp(0.0, 1.0)).collect());
        out.g.value.push(g);
        out.g.std.push(std);
        out.g.dof.push(DMatrix::from_element(ny, nu, dof));
        out.g.radius.push(radius);
    }
    Ok(out)
}
