//! Frequency responses of a state-space model at many points in O(n²) per point.
//!
//! `G(p) = C(pI − A)⁻¹B + D` by the approach of SLICOT's TB05AD (Laub, "Efficient multivariable
//! frequency response computations", IEEE TAC 26(2), 1981): `A` is reduced once to upper
//! Hessenberg form `H = QᵀAQ` by orthogonal (Householder) similarity, O(n³); then at each point
//! `G(p) = (CQ)(pI − H)⁻¹(QᵀB) + D`, and `pI − H` is still Hessenberg, so Gaussian elimination
//! with partial pivoting between neighbouring rows factors it in O(n²) and each input's
//! solve costs O(n²) — instead of O(n³) for a general LU at every point. The points are
//! independent and evaluated in parallel; each point's arithmetic does not depend on the
//! number of threads, so the result is the same bit for bit.

use super::StateSpace;
use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;
use rayon::prelude::*;

/// A model prepared for evaluation at many points (module doc).
#[derive(Debug, Clone)]
pub struct FrequencyEvaluator {
    n: usize,
    /// `H`, row-major `n × n` (upper Hessenberg).
    h: Vec<f64>,
    /// `QᵀB`, row-major `n × m`.
    b: Vec<f64>,
    /// `CQ`, `p × n`.
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    m: usize,
}

impl FrequencyEvaluator {
    /// Reduce `ss` to Hessenberg form (O(n³), once).
    pub fn new(ss: &StateSpace) -> FrequencyEvaluator {
        let n = ss.n_states();
        let m = ss.n_inputs();
        let (h, q) = if n == 0 {
            (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0))
        } else {
            let hess = nalgebra::linalg::Hessenberg::new(ss.a.clone());
            let (q, h) = hess.unpack();
            (h, q)
        };
        let b = if n == 0 { DMatrix::zeros(0, m) } else { q.transpose() * &ss.b };
        let c = if n == 0 { DMatrix::zeros(ss.n_outputs(), 0) } else { &ss.c * &q };
        let row_major = |x: &DMatrix<f64>| -> Vec<f64> {
            (0..x.nrows()).flat_map(|i| (0..x.ncols()).map(move |j| (i, j))).map(|(i, j)| x[(i, j)]).collect()
        };
        FrequencyEvaluator { n, h: row_major(&h), b: row_major(&b), c, d: ss.d.clone(), m }
    }

    /// `G(p)`.
    ///
    /// # Errors
    /// `p` at a pole (a zero pivot, or a response that is not finite).
    pub fn at(&self, p: C64) -> Result<DMatrix<C64>> {
        self.at_in(&mut Workspace::default(), p)
    }

    /// `G(p)` with the buffers of `ws` (reused from point to point: no allocation of `n²`
    /// per point).
    fn at_in(&self, ws: &mut Workspace, p: C64) -> Result<DMatrix<C64>> {
        let (n, m) = (self.n, self.m);
        let d = self.d.map(|v| C64::new(v, 0.0));
        if n == 0 {
            return Ok(d);
        }
        // pI − H, row-major, and the right-hand sides QᵀB (row-major n × m)
        let (u, x) = (&mut ws.u, &mut ws.x);
        u.clear();
        u.extend(self.h.iter().map(|&v| C64::new(-v, 0.0)));
        for i in 0..n {
            u[i * n + i] += p;
        }
        x.clear();
        x.extend(self.b.iter().map(|&v| C64::new(v, 0.0)));
        let pole = || Error::numerical(format!("the model has a pole at the evaluation point {p}"));
        // elimination of the subdiagonal with partial pivoting between rows k and k + 1
        for k in 0..n - 1 {
            let (top, rest) = u.split_at_mut((k + 1) * n);
            let (row_k, row_k1) = (&mut top[k * n..], &mut rest[..n]);
            if row_k1[k].norm_sqr() > row_k[k].norm_sqr() {
                row_k[k..].swap_with_slice(&mut row_k1[k..]);
                let (xt, xr) = x.split_at_mut((k + 1) * m);
                xt[k * m..].swap_with_slice(&mut xr[..m]);
            }
            if row_k[k] == C64::new(0.0, 0.0) {
                if row_k1[k] == C64::new(0.0, 0.0) {
                    continue; // nothing to eliminate; a zero pivot shows in the back substitution
                }
                return Err(pole());
            }
            let l = row_k1[k] / row_k[k];
            if l != C64::new(0.0, 0.0) {
                for j in k + 1..n {
                    row_k1[j] -= l * row_k[j];
                }
                row_k1[k] = C64::new(0.0, 0.0);
                let (xt, xr) = x.split_at_mut((k + 1) * m);
                for r in 0..m {
                    xr[r] -= l * xt[k * m + r];
                }
            }
        }
        // back substitution on the upper triangle
        for i in (0..n).rev() {
            let piv = u[i * n + i];
            if piv == C64::new(0.0, 0.0) {
                return Err(pole());
            }
            for r in 0..m {
                let mut s = x[i * m + r];
                for j in i + 1..n {
                    s -= u[i * n + j] * x[j * m + r];
                }
                x[i * m + r] = s / piv;
            }
        }
        if x.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())) {
            return Err(pole());
        }
        let xm = DMatrix::from_fn(n, m, |i, r| x[i * m + r]);
        Ok(self.c.map(|v| C64::new(v, 0.0)) * xm + d)
    }

    /// `G(p)` at every point, in parallel (the same result as one by one).
    ///
    /// # Errors
    /// As [`FrequencyEvaluator::at`], for the first point (in order) that fails.
    pub fn at_all(&self, points: &[C64]) -> Result<Vec<DMatrix<C64>>> {
        points.par_iter().map_init(Workspace::default, |ws, &p| self.at_in(ws, p)).collect()
    }
}

/// The buffers of one evaluation: `pI − H` and the right-hand sides.
#[derive(Debug, Default)]
struct Workspace {
    u: Vec<C64>,
    x: Vec<C64>,
}
