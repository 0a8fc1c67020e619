//! Linear-quadratic regulators and Kalman gains from the Riccati equations
//! ([`crate::numerics::riccati`]; Anderson & Moore, *Optimal Control: Linear Quadratic
//! Methods*, 1990, §2.4 and §3.3; the estimator is the dual problem).
//!
//! | gain | equation | gain |
//! | --- | --- | --- |
//! | [`lqr`] | `AᵀX + XA − XBR⁻¹BᵀX + Q = 0` | `K = R⁻¹BᵀX`, `u = −Kx` |
//! | [`dlqr`] | `X = AᵀXA − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q` | `K = (R + BᵀXB)⁻¹BᵀXA` |
//! | [`kalman`] | `AP + PAᵀ − PCᵀV⁻¹CP + W = 0` | `L = PCᵀV⁻¹`, `x̂' = Ax̂ + Bu + L(y − Cx̂)` |

use crate::error::{Error, Result};
use crate::numerics::riccati::{CareSolution, care, dare};
use nalgebra::DMatrix;

/// A gain and the Riccati solution it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    /// The gain (`K`, m × n, or `L`, n × p).
    pub gain: DMatrix<f64>,
    /// The Riccati solution (X, or P for the estimator) with its residual and conditioning.
    pub riccati: CareSolution,
}

/// The continuous LQR gain: `u = −Kx` minimises `∫ xᵀQx + uᵀRu dt`.
///
/// # Errors
/// What [`care`] refuses (sizes, R not positive definite, not stabilisable / detectable).
pub fn lqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Gain> {
    let s = care(a, b, q, r)?;
    let gain = r
        .clone()
        .lu()
        .solve(&(b.transpose() * &s.x))
        .ok_or_else(|| Error::numerical("LQR: R is singular"))?;
    Ok(Gain { gain, riccati: s })
}

/// The discrete LQR gain: `u[k] = −Kx[k]` minimises `Σ xᵀQx + uᵀRu`.
///
/// # Errors
/// What [`dare`] refuses.
pub fn dlqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Gain> {
    let s = dare(a, b, q, r)?;
    let gain = (r + b.transpose() * &s.x * b)
        .lu()
        .solve(&(b.transpose() * &s.x * a))
        .ok_or_else(|| Error::numerical("LQR: R + BᵀXB is singular"))?;
    Ok(Gain { gain, riccati: s })
}

/// The steady-state Kalman–Bucy gain for process noise covariance W (on the states) and
/// measurement noise covariance V.
///
/// # Errors
/// What [`care`] refuses on the dual problem (`(A, C)` not detectable, ...).
pub fn kalman(a: &DMatrix<f64>, c: &DMatrix<f64>, w: &DMatrix<f64>, v: &DMatrix<f64>) -> Result<Gain> {
    let s = care(&a.transpose(), &c.transpose(), w, v)?;
    let gain = v
        .clone()
        .lu()
        .solve(&(c * &s.x))
        .ok_or_else(|| Error::numerical("Kalman: V is singular"))?
        .transpose();
    Ok(Gain { gain, riccati: s })
}
