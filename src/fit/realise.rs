//! Realisation of a fitted model (module doc of [`super`]): the unscaled poles and residue
//! matrices, Gilbert's minimal state-space realisation and, for SISO fits, the transfer function.

use super::init::Problem;
use super::lm::Polished;
use crate::C64;
use crate::error::Result;
use crate::frf::Frf;
use crate::lti::{Domain, Rational, StateSpace, poly};
use nalgebra::DMatrix;

/// The realised model with the modes it came from.
pub(super) struct Realised {
    /// One pole per real pole and per pair (upper half plane), unscaled: the real poles first.
    pub mode_pole: Vec<C64>,
    /// How many of `mode_pole` are real poles (the rest are pairs, even where a pair's
    /// imaginary part has become 0: a double real pole).
    pub n_real: usize,
    /// The residue matrix of each mode.
    pub residues: Vec<DMatrix<C64>>,
    /// The minimal realisation.
    pub model: StateSpace,
    /// The transfer function of a SISO fit.
    pub transfer_function: Option<Rational>,
}

/// Realise the polished fit.
pub(super) fn realise(problem: &Problem, p: &Polished) -> Result<Realised> {
    let (ny, nu, n, rho, opts, scale) =
        (problem.ny, problem.nu, problem.n, problem.rho, problem.opts, problem.scale);
    let (poles, fits) = (&p.poles, &p.fits);
    // unscaled poles and residue matrices, one per real pole and per pair
    let n_modes = poles.real.len() + poles.pairs.len();
    let mode_pole: Vec<C64> = poles
        .real
        .iter()
        .map(|&q| C64::new(q, 0.0))
        .chain(poles.pairs.iter().copied())
        .map(|q| if matches!(opts.domain, Domain::Continuous) { q * scale } else { q })
        .collect();
    let residue_scale = if matches!(opts.domain, Domain::Continuous) { scale } else { 1.0 };
    let residues: Vec<DMatrix<C64>> = (0..n_modes)
        .map(|k| DMatrix::from_fn(ny, nu, |o, i| poles.residues(&fits[o * nu + i].coef)[k] * residue_scale))
        .collect();
    let d = DMatrix::from_fn(ny, nu, |o, i| fits[o * nu + i].coef[n]);

    let n_real = poles.real.len();
    let model = gilbert(&mode_pole, n_real, &residues, &d, opts.rank_tol, opts.domain, problem.frf)?;
    let transfer_function =
        (ny == 1 && nu == 1).then(|| siso_rational(&mode_pole, n_real, &residues, d[(0, 0)], n, rho));
    Ok(Realised { mode_pole, n_real, residues, model, transfer_function })
}

/// `U_r, σ_r, V_rᴴ` of the singular values above `tol·σ₁` (largest first) of a residue matrix.
fn truncated_svd(m: &DMatrix<C64>, tol: f64) -> Result<(DMatrix<C64>, Vec<f64>, DMatrix<C64>)> {
    let svd = crate::numerics::linalg::svd_complex(m)?;
    let smax = svd.s.first().copied().unwrap_or(0.0);
    let k = svd.s.iter().filter(|&&s| s > 0.0 && s > tol * smax).count();
    Ok((svd.u.columns(0, k).into_owned(), svd.s[..k].to_vec(), svd.vt.rows(0, k).into_owned()))
}

pub(super) fn singular_values(m: &DMatrix<C64>) -> Result<Vec<f64>> {
    Ok(crate::numerics::linalg::svd_complex(m)?.s)
}

/// Gilbert's realisation of `Σ_k R_k/(p − q_k) + D` (pairs: `R/(p − q) + R̄/(p − q̄)`): with
/// `R = U Σ Vᴴ` truncated to the singular values above `tol·σ₁`, a real pole contributes
/// `ẋ = q x + Σ^{½}Vᵀu`, `y = UΣ^{½}x`; a pair the real form of the complex states,
/// `A = [[αI, −βI], [βI, αI]]`, `B = [Re B_c; Im B_c]`, `C = [2 Re C_c, −2 Im C_c]` with
/// `B_c = Σ^{½}Vᴴ`, `C_c = UΣ^{½}`. The first `n_real` poles are real, the rest pairs.
pub(super) fn gilbert(
    poles: &[C64],
    n_real: usize,
    residues: &[DMatrix<C64>],
    d: &DMatrix<f64>,
    tol: f64,
    domain: Domain,
    frf: &Frf,
) -> Result<StateSpace> {
    let (ny, nu) = (d.nrows(), d.ncols());
    let mut blocks: Vec<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> = Vec::new();
    for (k, (q, r)) in poles.iter().zip(residues).enumerate() {
        if k < n_real {
            // a real pole has a real residue matrix: real SVD factors
            let svd = crate::numerics::linalg::svd_real(&r.map(|v| v.re))?;
            let smax = svd.s.first().copied().unwrap_or(0.0);
            let kr = svd.s.iter().filter(|&&s| s > 0.0 && s > tol * smax).count();
            if kr == 0 {
                continue;
            }
            let c = DMatrix::from_fn(ny, kr, |o, j| svd.u[(o, j)] * svd.s[j].sqrt());
            let b = DMatrix::from_fn(kr, nu, |j, i| svd.vt[(j, i)] * svd.s[j].sqrt());
            blocks.push((DMatrix::from_diagonal_element(kr, kr, q.re), b, c));
        } else {
            let (u, s, vt) = truncated_svd(r, tol)?;
            let kr = s.len();
            if kr == 0 {
                continue;
            }
            let cc = DMatrix::from_fn(ny, kr, |o, j| u[(o, j)] * s[j].sqrt());
            let bc = DMatrix::from_fn(kr, nu, |j, i| vt[(j, i)] * s[j].sqrt());
            let mut a = DMatrix::zeros(2 * kr, 2 * kr);
            for j in 0..kr {
                a[(j, j)] = q.re;
                a[(kr + j, kr + j)] = q.re;
                a[(j, kr + j)] = -q.im;
                a[(kr + j, j)] = q.im;
            }
            let mut b = DMatrix::zeros(2 * kr, nu);
            b.view_mut((0, 0), (kr, nu)).copy_from(&bc.map(|v| v.re));
            b.view_mut((kr, 0), (kr, nu)).copy_from(&bc.map(|v| v.im));
            let mut c = DMatrix::zeros(ny, 2 * kr);
            c.view_mut((0, 0), (ny, kr)).copy_from(&cc.map(|v| 2.0 * v.re));
            c.view_mut((0, kr), (ny, kr)).copy_from(&cc.map(|v| -2.0 * v.im));
            blocks.push((a, b, c));
        }
    }
    let ns: usize = blocks.iter().map(|b| b.0.nrows()).sum();
    let mut a = DMatrix::zeros(ns, ns);
    let mut b = DMatrix::zeros(ns, nu);
    let mut c = DMatrix::zeros(ny, ns);
    let mut at = 0;
    for (ak, bk, ck) in &blocks {
        let k = ak.nrows();
        a.view_mut((at, at), (k, k)).copy_from(ak);
        b.view_mut((at, 0), (k, nu)).copy_from(bk);
        c.view_mut((0, at), (ny, k)).copy_from(ck);
        at += k;
    }
    StateSpace::new(a, b, c, d.clone(), domain, frf.inputs.clone(), frf.outputs.clone())
}

/// Every pole of the modes, conjugates included: `q` for a real pole (the first `n_real`),
/// `q, q̄` for a pair.
pub(super) fn all_poles(mode_pole: &[C64], n_real: usize) -> Vec<C64> {
    mode_pole
        .iter()
        .enumerate()
        .flat_map(|(k, &q)| if k < n_real { vec![q] } else { vec![q, q.conj()] })
        .collect()
}

/// Numerator of a SISO fit: `Σ_k r_k Π_{l≠k}(p − q_l) + d·Π(p − q_l)` over all poles
/// (conjugates included), real coefficients of degree `n − ρ` (higher ones are zero by the
/// constraints and dropped).
fn numerator(
    poles: &[C64],
    n_real: usize,
    residues: &[DMatrix<C64>],
    d: f64,
    n: usize,
    rho: usize,
) -> Vec<f64> {
    let mut terms: Vec<(C64, C64)> = Vec::new(); // (pole, residue)
    for (k, (q, r)) in poles.iter().zip(residues).enumerate() {
        terms.push((*q, r[(0, 0)]));
        if k >= n_real {
            terms.push((q.conj(), r[(0, 0)].conj()));
        }
    }
    let all: Vec<C64> = terms.iter().map(|t| t.0).collect();
    let mut num = poly::from_roots(&all).into_iter().map(|c| c * d).collect::<Vec<_>>();
    for (k, (_, r)) in terms.iter().enumerate() {
        let others: Vec<C64> = all.iter().enumerate().filter(|(l, _)| *l != k).map(|(_, q)| *q).collect();
        let part: Vec<C64> = poly::from_roots(&others).into_iter().map(|c| c * r).collect();
        num = poly::add(&num, &part);
    }
    let keep = n - rho + 1;
    num[num.len() - keep..].iter().map(|c| c.re).collect()
}

fn siso_rational(
    poles: &[C64],
    n_real: usize,
    residues: &[DMatrix<C64>],
    d: f64,
    n: usize,
    rho: usize,
) -> Rational {
    let den: Vec<f64> = poly::from_roots(&all_poles(poles, n_real)).iter().map(|c| c.re).collect();
    let num = numerator(poles, n_real, residues, d, n, rho);
    Rational { num, den }
}
