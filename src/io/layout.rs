//! The one conversion between frfkit's in-memory layout of response-shaped data — flat, in
//! `[output][input][frequency]` order, element `(o, i)` at `(o·nu + i)·nf + f` — and the nested
//! arrays the files hold (`v[o][i][f]`).

use crate::error::{Error, Result};

/// Nest a flat `[output][input][frequency]` array of shape `ny × nu × nf`.
///
/// # Panics
/// If `flat` is shorter than `ny·nu·nf`.
pub fn nest<T: Copy>(flat: &[T], ny: usize, nu: usize, nf: usize) -> Vec<Vec<Vec<T>>> {
    (0..ny)
        .map(|o| (0..nu).map(|i| flat[(o * nu + i) * nf..(o * nu + i + 1) * nf].to_vec()).collect())
        .collect()
}

/// Flatten nested arrays `v[o][i][f]`, which must have shape `ny × nu × nf` (`what` names the
/// field in the error).
///
/// # Errors
/// Invalid data when the shape differs.
pub fn flatten<T: Copy>(what: &str, v: &[Vec<Vec<T>>], ny: usize, nu: usize, nf: usize) -> Result<Vec<T>> {
    if v.len() != ny || v.iter().any(|r| r.len() != nu || r.iter().any(|c| c.len() != nf)) {
        return Err(Error::data(format!(
            "'{what}' must have shape [{ny}][{nu}][{nf}] (outputs × inputs × frequencies)"
        )));
    }
    Ok(v.iter().flatten().flatten().copied().collect())
}
