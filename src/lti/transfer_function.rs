use super::{Domain, StateSpace};
use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// A SISO rational function `num(p)/den(p)`, coefficients in descending powers of `p`
/// (`s` or `z`), as in MATLAB's `tf` and python-control.
#[derive(Debug, Clone, PartialEq)]
pub struct Rational {
    /// Numerator coefficients, highest power first.
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power first.
    pub den: Vec<f64>,
}

fn trim(c: &[f64]) -> &[f64] {
    let first = c.iter().position(|&v| v != 0.0).unwrap_or(c.len());
    &c[first..]
}

fn horner(c: &[f64], p: C64) -> C64 {
    c.iter().fold(C64::new(0.0, 0.0), |acc, &v| acc * p + v)
}

impl Rational {
    /// Check finiteness and properness (`deg num ≤ deg den`, denominator not zero).
    ///
    /// # Errors
    /// Non-finite coefficients or a zero denominator.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Result<Self> {
        if num.iter().chain(&den).any(|v| !v.is_finite()) {
            return Err(Error::data("transfer-function coefficients must be finite"));
        }
        let (n, d) = (trim(&num), trim(&den));
        if d.is_empty() {
            return Err(Error::data("transfer-function denominator is zero"));
        }
        if n.len() > d.len() {
            return Err(Error::data(format!(
                "transfer function is improper: numerator degree {} > denominator degree {}",
                n.len() - 1,
                d.len() - 1
            )));
        }
        Ok(Rational { num: n.to_vec(), den: d.to_vec() })
    }
    /// Value at the complex point `p`, by Horner's rule.
    pub fn eval_at(&self, p: C64) -> C64 {
        horner(&self.num, p) / horner(&self.den, p)
    }
    /// Controllable canonical realisation `(A, B, C, D)` (MATLAB `tf2ss` form): with
    /// `den = s^n + a1 s^{n−1} + … + an` (normalised), `D = b0` and the strictly proper rest
    /// `num − b0·den = c1 s^{n−1} + … + cn`, `A` has first row `[−a1 … −an]` and ones on its
    /// subdiagonal, `B = e1`, `C = [c1 … cn]` (Kailath 1980, *Linear Systems*, §2.1).
    fn realize(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64) {
        let lead = self.den[0];
        let den: Vec<f64> = self.den.iter().map(|v| v / lead).collect();
        let n = den.len() - 1;
        let mut num = vec![0.0; n + 1];
        let off = n + 1 - self.num.len();
        for (i, v) in self.num.iter().enumerate() {
            num[off + i] = v / lead;
        }
        let d = num[0];
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        for i in 0..n {
            a[(0, i)] = -den[i + 1];
            c[(0, i)] = num[i + 1] - d * den[i + 1];
            if i + 1 < n {
                a[(i + 1, i)] = 1.0;
            }
        }
        if n > 0 {
            b[(0, 0)] = 1.0;
        }
        (a, b, c, d)
    }
}

/// A transfer-function matrix `G[output][input]` with a domain and signal names.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    /// Elements indexed `[output][input]`.
    pub elements: Vec<Vec<Rational>>,
    /// Continuous or discrete.
    pub domain: Domain,
    /// Input names.
    pub inputs: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
}

impl TransferFunction {
    /// Number of outputs and inputs.
    pub fn shape(&self) -> (usize, usize) {
        (self.elements.len(), self.elements.first().map_or(0, |r| r.len()))
    }
    /// Value at the complex point `p`.
    pub fn eval_at(&self, p: C64) -> DMatrix<C64> {
        let (ny, nu) = self.shape();
        DMatrix::from_fn(ny, nu, |i, j| self.elements[i][j].eval_at(p))
    }
    /// State-space realisation: every element realised in controllable canonical form and
    /// the realisations stacked block-diagonally (element `(i, j)` driven by input `j`, feeding
    /// output `i`). Exact, but not minimal for MIMO matrices whose elements share poles.
    ///
    /// # Errors
    /// Rows of unequal length, names that do not fit, an improper element.
    pub fn to_state_space(&self) -> Result<StateSpace> {
        let (ny, nu) = self.shape();
        if ny == 0 || nu == 0 || self.elements.iter().any(|r| r.len() != nu) {
            return Err(Error::data("transfer-function matrix rows must all have the same length"));
        }
        let n: usize = self.elements.iter().flatten().map(|r| r.den.len() - 1).sum();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, nu);
        let mut c = DMatrix::zeros(ny, n);
        let mut d = DMatrix::zeros(ny, nu);
        let mut at = 0;
        for (i, row) in self.elements.iter().enumerate() {
            for (j, el) in row.iter().enumerate() {
                let (ai, bi, ci, di) = el.realize();
                let k = ai.nrows();
                a.view_mut((at, at), (k, k)).copy_from(&ai);
                b.view_mut((at, j), (k, 1)).copy_from(&bi);
                c.view_mut((i, at), (1, k)).copy_from(&ci);
                d[(i, j)] = di;
                at += k;
            }
        }
        StateSpace::new(a, b, c, d, self.domain, self.inputs.clone(), self.outputs.clone())
    }
}
