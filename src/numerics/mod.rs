//! The numerics layer below every domain module: complex division without overflow
//! ([`complex`]), dense linear algebra ([`linalg`]: SVD, σ̄,
//! least squares, eigendecomposition), derivative-free minimisation ([`optim`]: Nelder–Mead)
//! and phase unwrapping ([`phase`]). Domain modules share these helpers through here, never
//! through each other.

pub mod complex;

/// The power of two nearest to `x` (positive, normal; otherwise 1), exponent clamped to ±1000:
/// the factor of an exact scaling (multiplying by it commutes with rounding).
pub fn pow2_near(x: f64) -> f64 {
    if x.is_normal() && x > 0.0 { 2f64.powi(x.log2().round().clamp(-1000.0, 1000.0) as i32) } else { 1.0 }
}
pub mod linalg;
pub mod lyapunov;
pub mod optim;
pub mod phase;
pub mod riccati;
