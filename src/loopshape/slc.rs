//! Sequential loop closing (thesis §5.2.5, eq. 5.13): the plant a loop sees once other loops are
//! closed. With the loops split into open ones `o` and closed ones `c` (each closed loop `c_k`
//! with its controller, `C_c` diagonal),
//!
//! `G_eq = G_oo − G_oc C_c (I + G_cc C_c)⁻¹ G_co`,
//!
//! which for 2 × 2 with loop 2 closed is eq. (5.13), `G11 − G12 C22 G21/(1 + G22 C22)`
//! (Maciejowski 1989, §5.5; Skogestad & Postlethwaite 2005, §10.6.5).

use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// `G_eq` from the open loops `open` to themselves with the loops `closed` closed by the
/// controller values `c` (one per closed loop, same order), at one frequency.
///
/// # Errors
/// Loop indices or controller counts that do not fit the plant, a loop both open and closed, or a
/// singular closed part.
pub fn equivalent_plant(
    g: &DMatrix<C64>,
    open: &[usize],
    closed: &[usize],
    c: &[C64],
) -> Result<DMatrix<C64>> {
    let n = g.nrows();
    if g.ncols() != n || open.iter().chain(closed).any(|&i| i >= n) || c.len() != closed.len() {
        return Err(Error::usage("equivalent plant: loop indices or controllers do not match the plant"));
    }
    if open.iter().any(|i| closed.contains(i)) {
        return Err(Error::usage("a loop cannot be open and closed at once"));
    }
    let sub = |r: &[usize], k: &[usize]| DMatrix::from_fn(r.len(), k.len(), |i, j| g[(r[i], k[j])]);
    let (goo, goc, gco, gcc) = (sub(open, open), sub(open, closed), sub(closed, open), sub(closed, closed));
    let cc = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(c));
    // C_c (I + G_cc C_c)⁻¹ is K S of the closed part's own loop (control::closed_loop)
    let part = crate::control::closed_loop(&gcc, &cc).map_err(|_| {
        Error::numerical("I + G_cc C_c is singular: the closed loops have a pole on the axis")
    })?;
    Ok(goo - goc * part.ks * gco)
}
