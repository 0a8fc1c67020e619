//! Confidence regions for complex FRF estimates.
//!
//! The thesis (§3.8.3) builds intervals with Student's t and df = M − 1 on one real quantity.
//! An FRF estimate is complex and, with periodic excitation and DFT averaging, circular
//! complex normal to a good approximation (§3.8.2: Pintelon et al. 2003 make the same
//! assumption), so the natural region is a disc. With `Ĝ − G ~ CN(0, σ²)`,
//! `|Ĝ − G|²/σ² ~ χ²₂/2`; with `σ̂²` estimated from `ν` complex degrees of freedom,
//! `ν·σ̂²/σ² ~ χ²_{2ν}/2`, independent of it. Hence `|Ĝ − G|²/σ̂² ~ F(2, 2ν)` — the complex
//! (circular) form of Hotelling's T² (Pintelon & Schoukens 2012, *System Identification: A
//! Frequency Domain Approach*, 2nd ed., ch. 2; Hotelling 1931) — and the p-region is the disc
//! of radius `σ̂·sqrt(F⁻¹_{2,2ν}(p))` around `Ĝ`. Using Student's t per real part would both
//! square the region and ignore that two components share the variance estimate.

/// p-quantile of the F distribution with (2, d2) degrees of freedom, in closed form: its CDF is
/// `1 − (1 + 2x/d2)^(−d2/2)`, so `x_p = (d2/2)·((1 − p)^(−2/d2) − 1)`.
///
/// # Panics
/// If `p` lies outside `[0, 1)` or `d2` is not positive.
pub fn f2_quantile(p: f64, d2: f64) -> f64 {
    assert!((0.0..1.0).contains(&p) && d2 > 0.0);
    0.5 * d2 * ((1.0 - p).powf(-2.0 / d2) - 1.0)
}

/// Radius factor `sqrt(F⁻¹_{2,2ν}(p))` of the p-disc of a circular complex estimate whose
/// standard deviation was estimated with `ν` complex degrees of freedom. As `ν → ∞` it tends to
/// `sqrt(−ln(1 − p))` (1.731 for p = 0.95).
pub fn radius_factor(p: f64, nu: f64) -> f64 {
    f2_quantile(p, 2.0 * nu).sqrt()
}

/// Upper 0.1 % point of an F ratio with `d1`, `d2` complex degrees of freedom (`2·d1`, `2·d2`
/// real), to the normal approximation of `ln F` (`Var ln F ≈ 2/(2d1) + 2/(2d2)`):
/// `exp(3.09·sqrt(1/d1 + 1/d2))`. A pooled power ratio of noise alone stays below it with
/// probability ≈ 0.999 — the test of a level against its noise floor.
pub fn log_f_critical(d1: f64, d2: f64) -> f64 {
    (3.09 * (1.0 / d1 + 1.0 / d2).sqrt()).exp()
}

/// Welch–Satterthwaite effective degrees of freedom of `Σ c_e` where each term `c_e` is a
/// variance estimate with `ν_e` degrees of freedom: `(Σ c_e)² / Σ (c_e²/ν_e)` (Satterthwaite
/// 1946). Terms that are zero do not count; all zero gives the smallest `ν_e`.
///
/// The terms are scaled by a power of two near the largest (exact: the result is bit for bit
/// the unscaled formula's wherever that does not overflow), so variances up to `f64::MAX` do
/// not overflow in their squares.
pub fn satterthwaite(terms: &[(f64, f64)]) -> f64 {
    let largest = terms.iter().map(|t| t.0).fold(0.0, f64::max);
    let s = pow2_scale(largest);
    let total: f64 = terms.iter().map(|t| t.0 * s).sum();
    let denom: f64 = terms.iter().filter(|t| t.0 > 0.0).map(|t| (t.0 * s) * (t.0 * s) / t.1).sum();
    if denom > 0.0 { total * total / denom } else { terms.iter().map(|t| t.1).fold(f64::INFINITY, f64::min) }
}

/// `2^−e` for the binary exponent `e` of `x` (1 for zero, subnormal or non-finite `x`): a factor
/// that brings `x` into [1, 2) exactly ([2, 4) above 2¹⁰²³, where `2^−e` is not normal).
#[doc(hidden)]
pub fn pow2_scale(x: f64) -> f64 {
    let e = ((x.to_bits() >> 52) & 0x7ff).min(2045) as i64;
    if x.is_finite() && e > 0 { f64::from_bits(((2046 - e) as u64) << 52) } else { 1.0 }
}
