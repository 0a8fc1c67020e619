//! The local polynomial method (Pintelon, Schoukens, Vandersteen & Barbé 2010, "Estimation
//! of nonparametric noise and FRF models for multivariable systems — Part I: Theory", MSSP
//! 24(3); Pintelon & Schoukens 2012, ch. 7) for records with transients or non-periodic
//! excitation.
//!
//! On the DFT of the whole record, `Y(k) = G(Ω_k)U(k) + T(Ω_k) + V(k)`: the leakage /
//! transient term `T` and the FRF `G` are smooth in frequency, the noise `V` is not. Around
//! every bin `k`, over `2R + 1` bins `k + r`, both are replaced by polynomials of degree `d`
//! in `r`: `Y(k+r) ≈ Σ_s (G_s U(k+r) + T_s)·r^s`. The least-squares fit
//! `Θ = Y Kᴴ (K Kᴴ)⁻¹` (regressor `K(r) = [U(k+r) ⊗ (1, r, …, r^d); (1, r, …, r^d)]`,
//! `n_θ = (nu + 1)(d + 1)` unknowns per output) gives `G(k) = G_0` and `T(k) = T_0`; the
//! residual `E = Y − ΘK` gives the noise covariance `C_v = E Eᴴ / q` with `q = 2R + 1 − n_θ`
//! degrees of freedom, and `Cov(vec Ĝ) = [(K Kᴴ)⁻¹]ᵀ_{G_0 block} ⊗ C_v`. Near the band's edges the
//! window is shifted to stay inside the data.

use super::confidence::radius_factor;
use super::periodic::Estimated;
use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// LPM settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LpmOptions {
    /// Polynomial degree `d`.
    pub degree: usize,
    /// Half-width `R` of the local window (`2R + 1` bins).
    pub half_width: usize,
}

impl LpmOptions {
    /// The default for `nu` inputs and degree `d`: the smallest `R` leaving `q ≥ n_θ/2 + 2`
    /// noise degrees of freedom (at least 4).
    pub fn default_for(nu: usize, degree: usize) -> Self {
        let n_theta = (nu + 1) * (degree + 1);
        let want = n_theta + (n_theta / 2 + 2).max(4);
        LpmOptions { degree, half_width: want.div_ceil(2) }
    }
}

/// LPM result per estimated bin.
#[derive(Debug, Clone, PartialEq)]
pub struct Lpm {
    /// FRF with std and confidence discs.
    pub g: Estimated,
    /// The transient (leakage) term `T(k)` per bin, one value per output.
    pub transient: Vec<Vec<C64>>,
    /// Noise covariance `C_v(k)` of the output DFT per bin.
    pub noise: Vec<DMatrix<C64>>,
}

/// LPM at the bins `at` (indices into the spectra) from full-record spectra `y[out][bin]`,
/// `u[in][bin]`.
///
/// # Errors
/// A window that leaves no noise degrees of freedom, a bin whose window leaves the record, or a
/// singular local regression (no excitation).
pub fn lpm(y: &[Vec<C64>], u: &[Vec<C64>], at: &[usize], opts: LpmOptions, p: f64) -> Result<Lpm> {
    let (ny, nu) = (y.len(), u.len());
    let nb = y[0].len();
    let d = opts.degree;
    let n_theta = (nu + 1) * (d + 1);
    let width = 2 * opts.half_width + 1;
    if width <= n_theta {
        return Err(Error::usage(format!(
            "the LPM window of {width} bins does not exceed the {n_theta} parameters of degree {d} with {nu} input(s): widen it"
        )));
    }
    if width > nb {
        return Err(Error::usage(format!(
            "the LPM window of {width} bins is wider than the {nb} bins available"
        )));
    }
    let q = (width - n_theta) as f64;
    let mut out = Lpm {
        g: Estimated { value: Vec::new(), std: Vec::new(), dof: Vec::new(), radius: Vec::new() },
        transient: Vec::new(),
        noise: Vec::new(),
    };
    for &k in at {
        // window k−R..k+R shifted into 0..nb
        let start = k.saturating_sub(opts.half_width).min(nb - width);
        let rs: Vec<f64> = (start..start + width).map(|b| b as f64 - k as f64).collect();
        let mut kmat = DMatrix::<C64>::zeros(n_theta, width);
        for (c, &r) in rs.iter().enumerate() {
            let b = start + c;
            let powers: Vec<f64> = (0..=d).map(|s| r.powi(s as i32)).collect();
            for j in 0..nu {
                for (s, pw) in powers.iter().enumerate() {
                    kmat[(j * (d + 1) + s, c)] = u[j][b] * *pw;
                }
            }
            for (s, pw) in powers.iter().enumerate() {
                kmat[(nu * (d + 1) + s, c)] = C64::new(*pw, 0.0);
            }
        }
        let ymat = DMatrix::<C64>::from_fn(ny, width, |i, c| y[i][start + c]);
        let kkh = &kmat * kmat.adjoint();
        let inv = kkh.try_inverse().ok_or_else(|| {
            Error::numerical(format!("bin {k}: the LPM regression is singular (no excitation?)"))
        })?;
        let theta = &ymat * kmat.adjoint() * &inv;
        let resid = &ymat - &theta * &kmat;
        let cv = &resid * resid.adjoint() / C64::new(q, 0.0);
        let g = DMatrix::from_fn(ny, nu, |i, j| theta[(i, j * (d + 1))]);
        let mut std = DMatrix::zeros(ny, nu);
        let mut radius = DMatrix::zeros(ny, nu);
        for i in 0..ny {
            for j in 0..nu {
                let idx = j * (d + 1);
                let var = inv[(idx, idx)].re.max(0.0) * cv[(i, i)].re.max(0.0);
                std[(i, j)] = var.sqrt();
                radius[(i, j)] = var.sqrt() * radius_factor(p, q);
            }
        }
        out.transient.push((0..ny).map(|i| theta[(i, nu * (d + 1))]).collect());
        out.noise.push(cv);
        out.g.value.push(g);
        out.g.std.push(std);
        out.g.dof.push(DMatrix::from_element(ny, nu, q));
        out.g.radius.push(radius);
    }
    Ok(out)
}
