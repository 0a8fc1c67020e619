//! Model reduction by balanced truncation, square-root method (Moore 1981; Laub, Heath,
//! Paige & Ward 1987; Tombs & Postlethwaite, "Truncated balanced realization of a stable
//! non-minimal state-space system", Int. J. Control 46(4), 1987; Zhou, Doyle & Glover,
//! *Robust and Optimal Control*, §7.2): the Gramians `AP + PAᵀ + BBᵀ = 0`,
//! `AᵀQ + QA + CᵀC = 0` are never formed — their factors `P = L_c L_cᵀ`, `Q = L_o L_oᵀ` come
//! straight from Hammarling's method ([`crate::numerics::lyapunov::lyap_factor`]), so Hankel
//! values far below the largest keep their relative accuracy (an H∞ controller with a pole at
//! −6·10⁴ rad/s beside poles near −10 has Gramians spanning many decades). With the SVD
//! `L_oᵀ L_c = W Σ Vᵀ` the balancing projection of order r is `T = L_c V_r Σ_r^{−1/2}`,
//! `T⁻ = Σ_r^{−1/2} W_rᵀ L_oᵀ`, and `G_r = (T⁻AT, T⁻B, CT, D)`. The Hankel singular values are
//! `Σ`; the error obeys `σ_{r+1} ≤ ‖G − G_r‖∞ ≤ 2 Σ_{i>r} σᵢ` (Glover 1984; Enns 1984).
//! Discrete models: the Gramians of `(A, B, C)` are those of the continuous system
//! `A_c = (A + I)⁻¹(A − I)`, `B_c = √2(A + I)⁻¹B`, `C_c = √2·C(A + I)⁻¹` (the bilinear map
//! preserves them), so the same factors serve; the same bound holds.

use super::{Domain, StateSpace};
use crate::error::{Error, Result};
use crate::numerics::lyapunov::lyap_factor;
use nalgebra::DMatrix;

/// The `reduction` block of a reduced model's file (`frfkit/model@1`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReductionFile {
    /// `balanced-truncation` (square root, Hammarling factors of the Gramians).
    pub method: String,
    /// States before.
    pub states_before: usize,
    /// States kept.
    pub states: usize,
    /// All Hankel singular values of the model before, largest first.
    pub hankel_singular_values: Vec<f64>,
    /// `2 Σ_{i>r} σᵢ`: the bound on `‖G − G_r‖∞` (its lower bound is `σ_{r+1}`).
    pub bound: f64,
}

impl Reduction {
    /// The file block of this reduction.
    pub fn to_file(&self) -> ReductionFile {
        ReductionFile {
            method: "balanced-truncation".to_string(),
            states_before: self.hankel.len(),
            states: self.model.n_states(),
            hankel_singular_values: self.hankel.clone(),
            bound: self.bound,
        }
    }
}

/// A reduced model and what was dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduction {
    /// The balanced truncation of order r.
    pub model: StateSpace,
    /// All Hankel singular values of the original, largest first.
    pub hankel: Vec<f64>,
    /// The a-priori bound `2 Σ_{i>r} σᵢ` on `‖G − G_r‖∞`.
    pub bound: f64,
}

/// Factors `(L_c, L_o)` of the Gramians (module doc).
fn gramian_factors(sys: &StateSpace) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let (a, b, c) = match sys.domain {
        Domain::Continuous => (sys.a.clone(), sys.b.clone(), sys.c.clone()),
        Domain::Discrete { .. } => {
            let n = sys.n_states();
            let eye = DMatrix::<f64>::identity(n, n);
            let inv = (&sys.a + &eye).try_inverse().ok_or_else(|| {
                Error::numerical("balanced truncation: the discrete model has a pole at z = −1")
            })?;
            let s2 = std::f64::consts::SQRT_2;
            (&inv * (&sys.a - &eye), &inv * &sys.b * s2, &sys.c * &inv * s2)
        }
    };
    Ok((lyap_factor(&a, &b)?, lyap_factor(&a.transpose(), &c.transpose())?))
}

/// Balanced truncation of a stable model to `order` states.
///
/// # Errors
/// An unstable model (reduce its stable part), an order above the model's, or an order that
/// keeps a state with a zero Hankel singular value (uncontrollable or unobservable).
pub fn balanced_truncation(sys: &StateSpace, order: usize) -> Result<Reduction> {
    let n = sys.n_states();
    if order > n {
        return Err(Error::usage(format!(
            "balanced truncation: order {order} exceeds the model's {n} states"
        )));
    }
    if n == 0 {
        return Ok(Reduction { model: sys.clone(), hankel: Vec::new(), bound: 0.0 });
    }
    if !sys.is_stable() {
        return Err(Error::data(
            "balanced truncation needs a stable model (an H∞ controller may be unstable: reduce its stable part, or keep its full order)",
        ));
    }
    let (lc, lo) = gramian_factors(sys)?;
    // L_oᵀL_c is 2n × 2n of rank ≤ n (the factors are [Re, Im] of complex n × n ones): its n
    // largest singular values are the Hankel values
    let svd = crate::numerics::linalg::svd_real(&(lo.transpose() * &lc))?;
    let (w, vt) = (svd.u, svd.vt);
    let hankel: Vec<f64> = svd.s[..n].to_vec();
    if order > 0 && hankel[order - 1] <= 1e-14 * hankel[0] {
        return Err(Error::data(format!(
            "balanced truncation: order {order} keeps a state with Hankel singular value {:e} (uncontrollable or unobservable): choose a lower order",
            hankel[order - 1]
        )));
    }
    let scale = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        order,
        hankel[..order].iter().map(|s| s.sqrt().recip()),
    ));
    let t = &lc * vt.rows(0, order).transpose() * &scale;
    let ti = &scale * w.columns(0, order).transpose() * lo.transpose();
    let model = StateSpace::new(
        &ti * &sys.a * &t,
        &ti * &sys.b,
        &sys.c * &t,
        sys.d.clone(),
        sys.domain,
        sys.inputs.clone(),
        sys.outputs.clone(),
    )?;
    let bound = 2.0 * hankel[order..].iter().sum::<f64>();
    Ok(Reduction { model, hankel, bound })
}
