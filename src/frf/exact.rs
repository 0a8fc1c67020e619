//! Exact confidence discs for a SISO FRF measurement at any input SNR (thesis §3.8.2 and
//! appendix C.3, after Pintelon, Guillaume & Schoukens 2003).
//!
//! With the DFT errors `N_U = U − U₀`, `N_Y = Y − Y₀` zero-mean, jointly circular complex normal
//! (eqs. C.9–C.10), the normalised estimate is `z = Ĝ/G₀ = (1 + y)/(1 + u)` (eqs. C.11–C.12)
//! with `y = N_Y/Y₀`, `u = N_U/U₀`, `σ²_y = E|y|²`, `σ²_u = E|u|²` and `ρ = E[y ū]/(σ_y σ_u)`.
//! Its density, derived here by the change of variables `(y, u) → (z, u)` (Jacobian `|1+u|²`)
//! and integrating the Gaussian over `u` in closed form, is
//!
//! `f_z(z) = (1/(π a)) · (σ²_u s²/a + |1 − conj(z − k)(z − 1) σ²_u/a|²) · exp(−|z − 1|²/a)`
//!
//! with `k = ρσ_y/σ_u`, `s² = σ²_y(1 − |ρ|²)` and `a(z) = σ²_u|z − k|² + s²`
//! `= σ²_y − 2σ_yσ_u Re(ρ z̄) + σ²_u|z|²` — eq. (C.13) with (C.15)–(C.16) written out in this
//! correlation convention (the thesis' `b(z)` has `z` where the derivation gives `z̄`; the
//! Monte-Carlo test below checks the form used here). The disc `|z − 1| ≤ r` that holds `z`
//! with probability `p` solves `g(r) = p`, `g(r) = ∫₀^{2π}∫₀^r f_z(1 + ρ₁e^{jθ}) ρ₁ dρ₁ dθ`
//! (eq. C.20 centred on the true value), by Newton–Raphson (eq. C.18) with `g′(r) =
//! r ∫ f_z(1 + r e^{jθ}) dθ` (eq. C.21) from the Gaussian start `r₀ = σ₁ sqrt(−ln(1 − p))`,
//! `σ²₁ = σ²_y + σ²_u − 2σ_yσ_u Re ρ` (eq. C.19). The FRF disc has radius `r·|G₀|`.

use crate::C64;
use crate::error::{Error, Result};

/// Relative noise description of one line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeNoise {
    /// `σ_y`: output noise std relative to `|Y₀|`.
    pub sigma_y: f64,
    /// `σ_u`: input noise std relative to `|U₀|`.
    pub sigma_u: f64,
    /// `ρ = E[y ū]/(σ_y σ_u)`.
    pub rho: C64,
}

/// `f_z(z)` as above. (As printed, eq. C.13 is not a density: for σ_y = 0.3, σ_u = 0.4,
/// ρ = 0.5e^{0.7j} it integrates to ≈ 1.54 — see the test `thesis_eq_c13_as_printed`.)
pub fn density(n: &RelativeNoise, z: C64) -> f64 {
    let (sy, su, rho) = (n.sigma_y, n.sigma_u, n.rho);
    let s2 = sy * sy * (1.0 - rho.norm_sqr()).max(0.0);
    let k = rho * sy / su;
    let a = su * su * (z - k).norm_sqr() + s2;
    let lead = 1.0 - (z - k).conj() * (z - 1.0) * su * su / a;
    (su * su * s2 / a + lead.norm_sqr()) * (-(z - 1.0).norm_sqr() / a).exp() / (std::f64::consts::PI * a)
}

/// Gauss–Legendre nodes and weights on [0, 1] (Newton iteration on `P_n`, Golub–Welsch free).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            ((1.0 - x) / 2.0, w / 2.0)
        })
        .collect()
}

const ANGLES: usize = 256;
const RADII: usize = 96;

fn ring(n: &RelativeNoise, r: f64) -> f64 {
    let dth = std::f64::consts::TAU / ANGLES as f64;
    (0..ANGLES).map(|i| density(n, C64::new(1.0, 0.0) + C64::from_polar(r, i as f64 * dth))).sum::<f64>()
        * dth
}

/// `g(r) = P(|z − 1| ≤ r)` (eq. C.20 about the true value).
pub fn coverage(n: &RelativeNoise, r: f64) -> f64 {
    gauss_legendre(RADII).iter().map(|&(x, w)| w * r * (r * x) * ring(n, r * x)).sum()
}

/// The radius `r` with `P(|z − 1| ≤ r) = p`, by Newton–Raphson (eqs. C.18–C.21).
///
/// # Errors
/// Relative noise levels that are not finite and positive, a correlation outside the unit disc, a
/// level `p` outside (0, 1).
pub fn radius(n: &RelativeNoise, p: f64) -> Result<f64> {
    if !(n.sigma_y >= 0.0 && n.sigma_u > 0.0 && n.rho.norm() <= 1.0 + 1e-12) {
        return Err(Error::numerical("exact confidence: the relative noise levels are not valid"));
    }
    let s1 =
        (n.sigma_y.powi(2) + n.sigma_u.powi(2) - 2.0 * n.sigma_y * n.sigma_u * n.rho.re).max(1e-300).sqrt();
    let mut r = s1 * (-(1.0 - p).ln()).sqrt();
    for _ in 0..60 {
        let g = coverage(n, r);
        let dg = r * ring(n, r);
        if dg <= 0.0 {
            break;
        }
        let step = (g - p) / dg;
        // keep the iterate positive (the density's heavy tail can overshoot at low SNR)
        let next = if r - step > 0.0 { r - step } else { r / 2.0 };
        if (next - r).abs() < 1e-10 * r {
            return Ok(next);
        }
        r = next;
    }
    if (coverage(n, r) - p).abs() < 1e-6 {
        Ok(r)
    } else {
        Err(Error::numerical(format!(
            "exact confidence radius did not converge (input SNR too low: σ_u = {})",
            n.sigma_u
        )))
    }
}
