//! The numerics layer below every domain module: complex division without overflow
//! ([`complex`]), dense linear algebra ([`linalg`]: SVD, σ̄,
//! least squares, eigendecomposition), derivative-free minimisation ([`optim`]: Nelder–Mead)
//! and phase unwrapping ([`phase`]). Domain modules share these helpers through here, never
//! through each other.

pub mod complex;
pub mod linalg;
pub mod lyapunov;
pub mod optim;
pub mod phase;
pub mod riccati;
