//! The closed loop at one line, once for every stage: the controller `K` (`nu × ny`) on the
//! plant `G` (`ny × nu`, measured or modelled) in negative feedback.
//!
//! With `u = K e`, `e = r − y`, `y = G u` and `L = G K` (loop broken at the plant output):
//! `S = (I + L)⁻¹` (r → e), `T = L S` (r → y), `K S` (r → u) and `S G` (input disturbance → y);
//! at the plant input `T_I = K S G` and `S_I = (I + K G)⁻¹ = I − T_I` (Skogestad &
//! Postlethwaite 2005, §3.2; the push-through rule `K(I + GK)⁻¹ = (I + KG)⁻¹K`). One inverse
//! of `I + G K` gives all of them. Loop shaping (`loopshape`), the H∞ criterion on FRFs
//! (`synth`) and the robust-stability tests (`uncertainty`) take them from here.
//!
//! Stability by the generalised Nyquist count of `det(I + L)`: [`super::nyquist`].

use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// The closed-loop matrices at one line.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// `S = (I + G K)⁻¹`.
    pub s: DMatrix<C64>,
    /// `T = G K S`.
    pub t: DMatrix<C64>,
    /// `K S`.
    pub ks: DMatrix<C64>,
    /// `S G`.
    pub sg: DMatrix<C64>,
    /// `T_I = K S G`, the complementary sensitivity at the plant input.
    pub ti: DMatrix<C64>,
    /// `S_I = (I + K G)⁻¹ = I − T_I`, the sensitivity at the plant input.
    pub si: DMatrix<C64>,
    /// `det(I + G K)`.
    pub det: C64,
}

/// The closed loop of `g` (`ny × nu`) and `k` (`nu × ny`) at one line.
///
/// # Errors
/// Shapes that do not fit, or a singular `I + G K` (a closed-loop pole on the axis).
pub fn closed_loop(g: &DMatrix<C64>, k: &DMatrix<C64>) -> Result<ClosedLoop> {
    let (ny, nu) = g.shape();
    if k.shape() != (nu, ny) {
        return Err(Error::data(format!(
            "a {}×{} controller does not close the loop of a {ny}×{nu} plant",
            k.nrows(),
            k.ncols()
        )));
    }
    let l = g * k;
    let m = DMatrix::<C64>::identity(ny, ny) + &l;
    let det = m.clone().lu().determinant();
    let s = m
        .try_inverse()
        .ok_or_else(|| Error::numerical("I + G K is singular: a closed-loop pole on the axis"))?;
    let t = &l * &s;
    let ks = k * &s;
    let sg = &s * g;
    let ti = k * &sg;
    let si = DMatrix::<C64>::identity(nu, nu) - &ti;
    Ok(ClosedLoop { s, t, ks, sg, ti, si, det })
}
