//! Real constant approximations of complex matrices: the ALIGN algorithm, and the static
//! decouplers built on it (thesis §5.2.1–5.2.2).
//!
//! **The ALIGN variant implemented** (Kouvaritakis 1974; Maciejowski 1989, §3.6): given a
//! complex `n × n` matrix `Z`, find a real `K` whose rows `kᵢ` solve
//! `min_{kᵢ ∈ ℝⁿ, θᵢ} Σⱼ |kᵢ zⱼ − δᵢⱼ e^{jθᵢ}|²` (`zⱼ` the columns of `Z`), i.e. `K Z` is as
//! close as possible to a diagonal matrix of unit-modulus entries with free phases. With
//! `M = [Re Z, Im Z]` (n × 2n) and `c(θ) = cos θ·[eᵢᵀ, 0] + sin θ·[0, eᵢᵀ]`, the optimum over `k`
//! for a fixed `θ` is `k = c Mᵀ(MMᵀ)⁻¹` with residual `c (I − P) cᵀ`, `P = Mᵀ(MMᵀ)⁻¹M`; that
//! residual is a quadratic form in `(cos θ, sin θ)` whose 2 × 2 matrix is read off `I − P`,
//! and the best `θ` is its eigenvector of the smaller eigenvalue — a closed form, no iteration.
//!
//! **Which side is which.** The decoupled plant is `G_d = T_y G T_u` (T_y after the plant, on
//! the outputs; T_u before it). With `G = W Λ W⁻¹` (eq. 5.1), `W⁻¹ G W = Λ` (eq. 5.2), so
//! `T_y ≈ W⁻¹` and `T_u ≈ W`. Eqs. (5.3)–(5.4) of the thesis pair them the other way round
//! (`W ≈ T_y`, `W⁻¹ ≈ T_u`), which would give `W G W⁻¹`, not diagonal in general; frfkit uses
//! `T_y W ≈ D` (ALIGN of `Z = W`) and `W⁻¹ T_u ≈ D'` (ALIGN of `Z = (W⁻¹)ᵀ`, transposed), so that
//! `T_y G T_u = (T_y W) Λ (W⁻¹ T_u) ≈ D Λ D'`.

use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// ALIGN: the real `K` with `K Z ≈ diag(e^{jθᵢ})` (module doc).
///
/// # Errors
/// A non-square matrix, or one whose aligned real approximation is singular.
pub fn align(z: &DMatrix<C64>) -> Result<DMatrix<f64>> {
    let n = z.nrows();
    if z.ncols() != n || n == 0 {
        return Err(Error::usage("ALIGN needs a square matrix"));
    }
    // K(sZ) ≈ D gives K = K's: Z is scaled by the power of two s nearest 1/max|z| first, so
    // ZZᵀ neither overflows nor underflows for any finite Z (and the result is scale-exact)
    let top = z.iter().map(|v| v.re.abs().max(v.im.abs())).fold(0.0, f64::max);
    let s = 1.0 / crate::numerics::pow2_near(top);
    let m = DMatrix::from_fn(n, 2 * n, |i, j| s * if j < n { z[(i, j)].re } else { z[(i, j - n)].im });
    let mmt = &m * m.transpose();
    let inv = mmt
        .clone()
        .try_inverse()
        .filter(|i| i.iter().all(|v| v.is_finite()))
        .ok_or_else(|| Error::numerical("ALIGN: the matrix to align is singular"))?;
    let pinv = m.transpose() * &inv; // 2n × n
    let p = &pinv * &m; // projection, 2n × 2n
    let mut k = DMatrix::zeros(n, n);
    for i in 0..n {
        let (a, b, c) = (1.0 - p[(i, i)], -p[(i, n + i)], 1.0 - p[(n + i, n + i)]);
        // eigenvector of [[a, b], [b, c]] for the smaller eigenvalue
        let theta = 0.5 * (2.0 * b).atan2(a - c) + std::f64::consts::FRAC_PI_2;
        let (cs, sn) = (theta.cos(), theta.sin());
        for col in 0..n {
            k[(i, col)] = s * (cs * pinv[(i, col)] + sn * pinv[(n + i, col)]);
        }
    }
    Ok(k)
}

/// Static compensators.
#[derive(Debug, Clone, PartialEq)]
pub struct Compensators {
    /// Pre-compensator (plant input side).
    pub tu: DMatrix<f64>,
    /// Post-compensator (plant output side).
    pub ty: DMatrix<f64>,
}

impl Compensators {
    /// Rows of `T_y` and columns of `T_u` scaled to unit 2-norm with a non-negative diagonal
    /// entry: µ of the interaction matrix is invariant under these diagonal scalings
    /// (`E → D E D⁻¹`), unlike scalings of the rows of `T_u` (module `optimal`).
    ///
    /// # Errors
    /// A compensator with a zero row or column.
    pub fn normalised(mut self) -> Result<Self> {
        let n = self.tu.nrows();
        for i in 0..n {
            let r = self.ty.row(i).norm();
            let c = self.tu.column(i).norm();
            if !(r > 0.0 && c > 0.0 && r.is_finite() && c.is_finite()) {
                return Err(Error::numerical("a compensator has a zero row or column"));
            }
            let sr = if self.ty[(i, i)] < 0.0 { -1.0 / r } else { 1.0 / r };
            let sc = if self.tu[(i, i)] < 0.0 { -1.0 / c } else { 1.0 / c };
            self.ty.row_mut(i).scale_mut(sr);
            self.tu.column_mut(i).scale_mut(sc);
        }
        Ok(self)
    }

    /// `T_y G T_u`.
    pub fn apply(&self, g: &DMatrix<C64>) -> DMatrix<C64> {
        self.ty.map(|v| C64::new(v, 0.0)) * g * self.tu.map(|v| C64::new(v, 0.0))
    }
}

/// Eigenvectors `W` of `G` (columns), ordered so that eigenvector `i` is the one with the
/// largest `|W_ii|` product over the assignment — the decoupled loop `i` stays nearest to the
/// plant's channel `i`.
fn eigenvectors(g: &DMatrix<C64>) -> Result<DMatrix<C64>> {
    let (_, w) = crate::numerics::linalg::eigen_complex(g)?;
    Ok(best_assignment(&w))
}

/// Columns of `w` permuted to maximise `Π |w_{i,p(i)}|` (n ≤ 6: all permutations).
fn best_assignment(w: &DMatrix<C64>) -> DMatrix<C64> {
    let n = w.nrows();
    if n > 6 {
        return w.clone();
    }
    let mut perm: Vec<usize> = (0..n).collect();
    let mut best = (f64::NEG_INFINITY, perm.clone());
    permute(&mut perm, 0, &mut |p| {
        let score: f64 = (0..n).map(|i| w[(i, p[i])].norm().max(1e-300).ln()).sum();
        if score > best.0 {
            best = (score, p.to_vec());
        }
    });
    DMatrix::from_fn(n, n, |i, j| w[(i, best.1[j])])
}

fn permute(p: &mut Vec<usize>, k: usize, visit: &mut impl FnMut(&[usize])) {
    if k == p.len() {
        visit(p);
        return;
    }
    for i in k..p.len() {
        p.swap(k, i);
        permute(p, k + 1, visit);
        p.swap(k, i);
    }
}

fn inverse(m: &DMatrix<C64>, what: &str) -> Result<DMatrix<C64>> {
    m.clone()
        .try_inverse()
        .filter(|i| i.iter().all(|v| v.re.is_finite() && v.im.is_finite()))
        .ok_or_else(|| Error::numerical(format!("{what} is singular")))
}

/// `align-eig`: `T_y = ALIGN(W)`, `T_u = ALIGN((W⁻¹)ᵀ)ᵀ` for `G = W Λ W⁻¹` (eqs. 5.1–5.4 with
/// the sides as in the module doc).
///
/// # Errors
/// A matrix whose eigendecomposition fails or whose eigenvectors are dependent, or an ALIGN problem
/// that is singular.
pub fn align_eig(g: &DMatrix<C64>) -> Result<Compensators> {
    let w = eigenvectors(g)?;
    let winv = inverse(&w, "the eigenvector matrix (G is not diagonalisable)")?;
    Compensators { ty: align(&w)?, tu: align(&winv.transpose())?.transpose() }.normalised()
}

/// `svd`: `G = U Σ Vᴴ`, `T_y = ALIGN(U) ≈ Uᴴ`, `T_u = ALIGN(V̄)ᵀ ≈ V` (Skogestad &
/// Postlethwaite 2005, §3.3.4 and §10.6).
///
/// # Errors
/// A matrix whose SVD fails, or an ALIGN problem that is singular.
pub fn svd(g: &DMatrix<C64>) -> Result<Compensators> {
    let d = crate::numerics::linalg::svd_complex(g)?;
    let v_conj = d.vt.transpose(); // (Vᴴ)ᵀ = V̄
    Compensators { ty: align(&d.u)?, tu: align(&v_conj)?.transpose() }.normalised()
}

/// `align-direct`: `T_y = I`, `T_u = ALIGN(Gᵀ)ᵀ ≈ G⁻¹` up to the diagonal (§5.2.2).
///
/// # Errors
/// A non-square or singular matrix.
pub fn align_direct(g: &DMatrix<C64>) -> Result<Compensators> {
    let n = g.nrows();
    Compensators { ty: DMatrix::identity(n, n), tu: align(&g.transpose())?.transpose() }.normalised()
}
